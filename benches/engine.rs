//! Criterion benchmarks of each engine stage and of whole-scan extraction at the sizes the
//! README reports: 200, 800, 1600 and 6400 pings per revolution × 500 and 1500 bins.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sonarwall::engine::clustering::{self, ClusterScratch};
use sonarwall::engine::params::{FitMethod, FitParams, OutlierParams};
use sonarwall::engine::refit::{self, RefitScratch, SegmentRule};
use sonarwall::engine::wall_filter;
use sonarwall::engine::window_fit::{self, FitScratch};
use sonarwall::engine::{Engine, Params};
use sonarwall::perf::{feed, scan_pings, scan_revolutions};
use sonarwall::source::feeder::ping_in;

const SIZES: [(usize, usize); 8] = [
    (200, 500),
    (200, 1500),
    (800, 500),
    (800, 1500),
    (1600, 500),
    (1600, 1500),
    (6400, 500),
    (6400, 1500),
];

fn loaded(slots: usize, bins: usize) -> (Engine, Vec<(sonarwall::source::Ping, f64)>) {
    let pings = scan_pings(slots, bins);
    let mut e = Engine::new(Params::default()).expect("defaults are valid");
    feed(&mut e, &pings);
    (e, pings)
}

fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("stage");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let p = Params::default();
    for bins in [500, 1500] {
        let pings = scan_pings(200, bins);
        g.bench_with_input(BenchmarkId::new("filter_ping", bins), &pings, |b, pings| {
            let mut i = 0;
            b.iter(|| {
                let (ping, _) = &pings[i % pings.len()];
                i += 1;
                black_box(wall_filter::detect(
                    &ping.intensities,
                    ping.bin_length_m,
                    &p.filter,
                ))
            })
        });
    }
    for slots in [200, 800, 1600, 6400] {
        let (e, _) = loaded(slots, 500);
        let seq = e.point_sequence().to_vec();
        let step = e.step_deg();
        for method in [FitMethod::Polar, FitMethod::Xy] {
            let fp = FitParams {
                method,
                ..FitParams::default()
            };
            let mut scratch = FitScratch::default();
            let mut out = Vec::new();
            g.bench_function(
                BenchmarkId::new(format!("window_fits_{method:?}"), slots),
                |b| {
                    b.iter(|| {
                        window_fit::fit_windows(
                            &seq,
                            &fp,
                            &OutlierParams::default(),
                            step,
                            &mut scratch,
                            &mut out,
                        );
                        black_box(out.len())
                    })
                },
            );
        }
        let s = e.snapshot();
        let lines: Vec<_> = s
            .fits
            .iter()
            .filter(|f| f.rejected.is_none())
            .map(|f| f.line)
            .collect();
        let (mut cs, mut out, mut labels) = (ClusterScratch::default(), Vec::new(), Vec::new());
        g.bench_function(BenchmarkId::new("clustering", slots), |b| {
            b.iter(|| {
                clustering::cluster(&lines, &p.cluster, &mut cs, &mut out, &mut labels);
                black_box(out.len())
            })
        });
        let mut rs = RefitScratch::default();
        let mut union = Vec::new();
        let pos_of = |entry: usize| seq.iter().position(|q| q.entry == entry).unwrap_or(0);
        let fit_pos: Vec<usize> = s.fits.iter().map(|f| pos_of(f.center)).collect();
        let rule = SegmentRule {
            step_deg: step,
            gap_factor: p.fit.gap_factor,
            min_gap_deg: p.fit.window_deg / 2.0,
        };
        g.bench_function(BenchmarkId::new("refit", slots), |b| {
            b.iter(|| {
                for (ci, cl) in s.clusters.iter().enumerate() {
                    refit::union_of_windows(
                        cl.members.iter().map(|&m| (fit_pos[m], &s.fits[m])),
                        seq.len(),
                        &mut rs,
                        &mut union,
                    );
                    black_box(refit::refit_points(
                        &seq,
                        &union,
                        p.fit.method,
                        &p.refit,
                        &rule,
                        ci,
                        Some(&cl.center_line),
                        &mut rs,
                    ));
                }
            })
        });
    }
    g.finish();
}

fn whole_scan(c: &mut Criterion) {
    let mut g = c.benchmark_group("scan");
    g.measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_millis(500))
        .sample_size(30);
    for (slots, bins) in SIZES {
        // A full buffer, then the next revolution ping by ping in time order.
        let all = scan_revolutions(slots, bins, 2);
        let (first, pings) = all.split_at(slots.min(all.len()));
        let mut e = Engine::new(Params::default()).expect("defaults are valid");
        feed(&mut e, first);
        let id = format!("{slots}x{bins}");
        g.bench_function(BenchmarkId::new("ping_in_snapshot_out", &id), |b| {
            let mut i = 0;
            b.iter(|| {
                let (p, h) = &pings[i % pings.len()];
                i += 1;
                black_box(e.push(&ping_in(p, *h)).map(|s| s.walls.len()).unwrap_or(0))
            })
        });
        g.bench_function(BenchmarkId::new("reextract_from_raw", &id), |b| {
            b.iter(|| black_box(e.reprocess().walls.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, stages, whole_scan);
criterion_main!(benches);
