//! Workloads and measurements for `sonarwall bench` and the criterion benchmarks: both time the
//! same scans, so the README's figures can be reproduced either way.

pub mod fake_heads;
pub mod latency;
pub mod report;
pub mod ws_viewer;

use std::time::{Duration, Instant};

use crate::engine::{Engine, Params};
use crate::source::feeder::ping_in;
use crate::source::sim::{EchoModel, Scene, Simulator};
use crate::source::{Event, Ping};

/// One revolution of simulated pings of the pool at `slots` steps per circle and `bins` bins
/// over 10 m, with the vehicle turning slowly.
pub fn scan_pings(slots: usize, bins: usize) -> Vec<(Ping, f64)> {
    scan_revolutions(slots, bins, 1)
}

/// `revs` revolutions of the same scan, continuing in time: the second one is what a full
/// buffer sees ping by ping.
pub fn scan_revolutions(slots: usize, bins: usize, revs: usize) -> Vec<(Ping, f64)> {
    let mut scene = Scene::rectangular_pool();
    scene.sonar.step_deg = 360.0 / slots as f64;
    scene.sonar.bins = bins;
    scene.sonar.range_m = 10.0;
    scene.sonar.ping_rate_hz = slots as f64 / 10.0;
    scene.trajectory[1].heading_deg = scene.trajectory[0].heading_deg + 30.0; // 1°/s
    scene.duration_s = 10.0 * (revs as f64 * slots as f64 - 0.5) / slots as f64;
    let mut heading = 0.0;
    let mut out = Vec::with_capacity(slots);
    for ev in Simulator::new(scene, EchoModel::default(), 1) {
        match ev {
            Event::Heading(h) => heading = h.degrees,
            Event::Ping(p) => out.push((p, heading)),
            Event::Skipped(_) | Event::Vehicle(_) | Event::Nav(_) => {}
        }
    }
    out
}

/// Speed of the vehicle in the moving workload (m/s): a wall-following ROV's.
pub const MOVING_SPEED_M_S: f64 = 0.2;

/// [`scan_revolutions`] with the vehicle moving east at [`MOVING_SPEED_M_S`] and a navigation
/// source at 5 Hz, each ping with the heading and position the feeder paired it with: the
/// cost of the ground frame (points placed afresh each metre).
pub fn moving_revolutions(
    slots: usize,
    bins: usize,
    revs: usize,
) -> Vec<(Ping, crate::source::feeder::Paired)> {
    let mut scene = Scene::rectangular_pool();
    scene.sonar.step_deg = 360.0 / slots as f64;
    scene.sonar.bins = bins;
    scene.sonar.range_m = 10.0;
    scene.sonar.ping_rate_hz = slots as f64 / 10.0;
    scene.duration_s = 10.0 * (revs as f64 * slots as f64 - 0.5) / slots as f64;
    let end = scene.duration_s + 1.0;
    scene.trajectory[0].ne = [0.0, -2.0];
    scene.trajectory[1].t_s = end;
    scene.trajectory[1].ne = [0.0, -2.0 + MOVING_SPEED_M_S * end];
    scene.trajectory[1].heading_deg = scene.trajectory[0].heading_deg + end; // 1°/s
    scene.nav = Some(crate::source::sim::NavSpec::default());
    let mut feeder = crate::source::feeder::Feeder::new();
    let mut out = Vec::with_capacity(slots * revs);
    for ev in Simulator::new(scene, EchoModel::default(), 1) {
        match ev {
            Event::Ping(p) => {
                let fed = feeder.ping(&p);
                out.push((p, fed.paired()));
            }
            other => {
                feeder.event(&other);
            }
        }
    }
    out
}

/// How the benchmark's engine learns of the vehicle's motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchMotion {
    /// It does not: positions withheld, `motion.source = none` (the paper's still vehicle).
    Still,
    /// From the navigation's positions.
    Nav,
    /// From the sweep: positions withheld, the velocity estimated.
    Sweep,
}

/// Median, 95th percentile and mean of one ping in → snapshot out with a full buffer, on the
/// moving workload with `motion` (the mean carries the occasional full re-extraction: an anchor
/// move, a re-track).
pub fn measure_ping(
    slots: usize,
    bins: usize,
    motion: BenchMotion,
) -> (Duration, Duration, Duration) {
    let all = moving_revolutions(slots, bins, 3);
    let nav = motion == BenchMotion::Nav;
    let mut params = Params::default();
    params.motion.source = match motion {
        BenchMotion::Still => crate::engine::params::MotionChoice::None,
        BenchMotion::Nav => crate::engine::params::MotionChoice::Nav,
        BenchMotion::Sweep => crate::engine::params::MotionChoice::Sweep,
    };
    let mut engine = Engine::new(params).unwrap_or_else(|_| unreachable!("defaults are valid"));
    fn input<'a>(
        p: &'a Ping,
        q: &crate::source::feeder::Paired,
        nav: bool,
    ) -> crate::engine::PingIn<'a> {
        crate::source::feeder::Paired {
            position_ne: q.position_ne.filter(|_| nav),
            ..*q
        }
        .ping_in(p)
    }
    for (p, q) in all.iter().take(slots) {
        let _ = engine.insert(&input(p, q, nav));
    }
    engine.refresh();
    let mut per_ping = Vec::with_capacity(2 * slots);
    for (p, q) in all.iter().skip(slots).take(2 * slots.min(800)) {
        let t = Instant::now();
        let _ = engine.push(&input(p, q, nav));
        per_ping.push(t.elapsed());
    }
    let mean = per_ping.iter().sum::<Duration>() / per_ping.len().max(1) as u32;
    (
        percentile(&mut per_ping, 0.5),
        percentile(&mut per_ping, 0.95),
        mean,
    )
}

/// The map pass over a one-hour dive (54 000 pings, 15 per second, 500 bins, the vehicle moving
/// at [`MOVING_SPEED_M_S`] round the pool with navigation at 5 Hz): the time to build the
/// tunnel's map from events already in memory, and the segments it holds.
pub fn hour_map_pass() -> Result<(Duration, usize), String> {
    let mut scene = Scene::rectangular_pool();
    scene.sonar.step_deg = 1.8;
    scene.sonar.bins = 500;
    scene.sonar.range_m = 10.0;
    scene.sonar.ping_rate_hz = 15.0;
    scene.duration_s = 54_000.0 / 15.0 - 0.5 / 15.0;
    // Back and forth across the pool, 2 m each way, turning slowly.
    let leg = 2.0 / MOVING_SPEED_M_S;
    scene.trajectory = (0..=(scene.duration_s / leg) as usize + 1)
        .map(|k| crate::source::sim::Waypoint {
            t_s: k as f64 * leg,
            ne: [0.0, if k % 2 == 0 { -1.0 } else { 1.0 }],
            heading_deg: 20.0 + 3.0 * k as f64,
        })
        .collect();
    scene.nav = Some(crate::source::sim::NavSpec::default());
    let events: Vec<Event> = Simulator::new(scene, EchoModel::default(), 5).collect();
    let t = Instant::now();
    let map = crate::report::tunnel_map::map_events(
        events.into_iter().map(Ok::<_, std::convert::Infallible>),
        Params::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok((t.elapsed(), map.segments.len()))
}

/// Loads pings into an engine's buffer and extracts once, as after a seek.
pub fn feed(engine: &mut Engine, pings: &[(Ping, f64)]) {
    for (p, h) in pings {
        let _ = engine.insert(&ping_in(p, *h));
    }
    engine.refresh();
}

/// Timings of one scan size.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Slots per circle.
    pub slots: usize,
    /// Bins per ping.
    pub bins: usize,
    /// Walls found (a sanity check that the work was real).
    pub walls: usize,
    /// Median time from one ping in to snapshot out, with a full buffer.
    pub ping_p50: Duration,
    /// 95th percentile of the same.
    pub ping_p95: Duration,
    /// Median time to re-extract the whole buffered scan from raw profiles.
    pub reprocess_p50: Duration,
    /// Median stage breakdown of the re-extraction: filter, fits, clustering, refit.
    pub stages: [Duration; 4],
}

fn percentile(v: &mut [Duration], q: f64) -> Duration {
    v.sort_unstable();
    v.get(((v.len() as f64 - 1.0) * q).round() as usize)
        .copied()
        .unwrap_or_default()
}

/// Measures one scan size: `reps` re-extractions and the first (up to 800) pings of a second
/// revolution, each pushed into the full buffer in time order.
pub fn measure(slots: usize, bins: usize, reps: usize) -> BenchRow {
    let all = scan_revolutions(slots, bins, 2);
    let (first, second) = all.split_at(slots.min(all.len()));
    let mut engine =
        Engine::new(Params::default()).unwrap_or_else(|_| unreachable!("defaults are valid"));
    feed(&mut engine, first);
    let mut per_ping = Vec::with_capacity(second.len().min(800));
    for (p, h) in second.iter().take(800) {
        let t = Instant::now();
        let _ = engine.push(&ping_in(p, *h));
        per_ping.push(t.elapsed());
    }
    let mut full = Vec::with_capacity(reps);
    let mut stages: [Vec<Duration>; 4] = Default::default();
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        let s = engine.reprocess();
        full.push(t.elapsed());
        let tm = s.timings;
        for (v, d) in stages
            .iter_mut()
            .zip([tm.filter, tm.fits, tm.clustering, tm.refit])
        {
            v.push(d);
        }
    }
    let walls = engine.snapshot().walls.len();
    BenchRow {
        slots,
        bins,
        walls,
        ping_p50: percentile(&mut per_ping, 0.5),
        ping_p95: percentile(&mut per_ping, 0.95),
        reprocess_p50: percentile(&mut full, 0.5),
        stages: stages.map(|mut v| percentile(&mut v, 0.5)),
    }
}

/// A raw Tritech capture of about `bytes` bytes: 794-bin scan lines like the offshore capture.
pub fn tritech_capture(bytes: usize) -> Vec<u8> {
    use crate::protocol::tritech::HeadData;
    use crate::source::wire::TritechPing;
    let pings = scan_pings(200, 794);
    let mut out = Vec::with_capacity(bytes + 1000);
    let mut i = 0;
    while out.len() < bytes {
        let (p, _) = &pings[i % pings.len()];
        out.extend_from_slice(&HeadData::from_ping(p, 1500.0).encode());
        i += 1;
    }
    out
}

/// Frames, decodes and converts every scan line of a raw Tritech capture into pings, as the
/// readers do; returns the number of pings.
pub fn decode_tritech(bytes: &[u8]) -> usize {
    use crate::protocol::tritech::{Framer, HeadData};
    use crate::source::wire::{PingOptions, TritechPing};
    let mut f = Framer::new();
    let opts = PingOptions::default();
    let mut n = 0;
    for chunk in bytes.chunks(1 << 16) {
        f.push(chunk);
        while let Some(p) = f.next_packet() {
            if let Ok(h) = HeadData::decode(&p) {
                let ping = h.to_ping(0.0, &opts);
                n += usize::from(!ping.intensities.is_empty());
            }
        }
    }
    n
}

/// Decoding throughput of raw Tritech bytes (MB/s, 1 MB = 10⁶ bytes), best of `reps` passes.
pub fn tritech_decode_mb_s(bytes: &[u8], reps: usize) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        std::hint::black_box(decode_tritech(bytes));
        best = best.min(t.elapsed().as_secs_f64());
    }
    bytes.len() as f64 / best / 1e6
}

/// Throughput of the file reader on a raw Tritech log (file → framer → pings with their wire
/// frames, no extraction): (pings, MB/s). Tells whether disk reading or extraction bounds
/// `extract` on long dives.
pub fn tritech_file_read_mb_s(path: &std::path::Path) -> Result<(usize, f64), String> {
    use crate::source::file::{self, Format, ReadOptions};
    let size = std::fs::metadata(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .len();
    let t = Instant::now();
    let rec = file::open(path, Some(Format::Tritech), &ReadOptions::default())
        .map_err(|e| e.to_string())?;
    let mut pings = 0;
    for ev in rec {
        match ev {
            Ok(Event::Ping(_)) => pings += 1,
            Ok(_) => {}
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok((pings, size as f64 / t.elapsed().as_secs_f64() / 1e6))
}

/// Peak resident set size of this process (kB), from /proc (Linux); `None` elsewhere.
pub fn peak_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// Seek times on the bundled demo: (median, worst) over `n` seeks to spread-out pings.
pub fn demo_seek_times(n: usize) -> Result<(Duration, Duration), String> {
    use crate::console::session::DEMO_MCAP;
    use crate::source::file::{self, ReadOptions};
    use crate::source::replay::Timeline;
    let input = file::Input::bytes("demo.mcap", DEMO_MCAP);
    let mut rec =
        file::open_input(&input, None, &ReadOptions::default()).map_err(|e| e.to_string())?;
    let t = Timeline::load(rec.as_mut()).map_err(|e| e.to_string())?;
    let mut engine = Engine::new(Params::default()).map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(n);
    for k in 0..n.max(1) {
        let i = (k * 7919) % t.len().max(1);
        let s = Instant::now();
        let _ = t.seek(&mut engine, i);
        times.push(s.elapsed());
    }
    times.sort_unstable();
    Ok((times[times.len() / 2], times[times.len() - 1]))
}

/// How long the console's whole-recording history pass takes on the demo, from opening it to
/// the last sample (best of three).
pub fn demo_history_pass() -> Result<Duration, String> {
    use crate::console::Session;
    let mut best = Duration::MAX;
    for _ in 0..3 {
        let mut s = Session::demo(Params::default())?;
        let t = Instant::now();
        while s.history_pass_time().is_none() {
            if t.elapsed() > Duration::from_secs(30) {
                return Err("the history pass did not finish in 30 s".into());
            }
            std::thread::sleep(Duration::from_micros(200));
            s.tick(0.0);
        }
        best = best.min(s.history_pass_time().unwrap_or_default());
    }
    Ok(best)
}

/// Time `extract --every scan` takes over a recording (read, pair, batch-extract, write JSON to
/// nowhere): (pings, pings per second).
pub fn extract_pings_per_s(path: &std::path::Path) -> Result<(u64, f64), String> {
    use crate::report::extract::{Every, extract_recording};
    use crate::source::file::{self, ReadOptions};
    let t = Instant::now();
    let opts = ReadOptions {
        keep_frames: false,
        ..ReadOptions::default()
    };
    let mut rec = file::open(path, None, &opts).map_err(|e| e.to_string())?;
    let sum = extract_recording(
        rec.as_mut(),
        Params::default(),
        Every::Scan,
        &mut std::io::sink(),
    )
    .map_err(|e| format!("{e:?}"))?;
    Ok((sum.pings, sum.pings as f64 / t.elapsed().as_secs_f64()))
}

/// A Girona-format log of `n` pings in `dir` (the pool, 500 bins, 1.8° steps, the vehicle
/// turning): returns the IS.log path.
pub fn girona_log(dir: &std::path::Path, n: usize) -> std::io::Result<std::path::PathBuf> {
    let mut scene = Scene::rectangular_pool();
    scene.sonar.ping_rate_hz = 20.0;
    scene.duration_s = n as f64 / 20.0 - 0.01;
    scene.trajectory[1].t_s = scene.duration_s + 1.0;
    scene.trajectory[1].heading_deg = scene.trajectory[0].heading_deg + 2.0 * scene.duration_s;
    let (pings, headings) = simulated_log(scene, 5, 1_200_000_000.0);
    crate::source::file::write::girona(dir, "bench_", &pings, &headings)
}

/// The pings and headings of a simulated scene, their times shifted by `t0_s` (logs such as
/// Girona's carry Unix times).
pub fn simulated_log(
    scene: Scene,
    seed: u64,
    t0_s: f64,
) -> (Vec<Ping>, Vec<crate::source::Heading>) {
    let (mut pings, mut headings) = (Vec::new(), Vec::new());
    for ev in Simulator::new(scene, EchoModel::default(), seed) {
        match ev {
            Event::Ping(mut p) => {
                p.time_s += t0_s;
                pings.push(p);
            }
            Event::Heading(mut h) => {
                h.time_s += t0_s;
                headings.push(h);
            }
            Event::Skipped(_) | Event::Vehicle(_) | Event::Nav(_) => {}
        }
    }
    (pings, headings)
}
