//! Checks that time a run, or read a recording thousands of times: they run in an optimised
//! build (`scripts/test` runs `cargo test --profile checks --test release_checks`, the crate
//! optimised as in release; `--release` runs them too); a debug build
//! lists them as ignored, with that reason, so nothing here passes unseen.
//!
//! - Single-byte damage (a byte deleted, inserted, or flipped) at every offset of the first
//!   2 kB and every 997th after of the demo MCAP, a `record --from` MCAP and every recording
//!   in `../shared/data`: at most the damaged record's pings are lost, and no ping appears
//!   that was not there.
//! - 200 whole parameter sets drawn at once from the table's ranges each extract a 600-ping
//!   scan within 2 s.
//! - Whole parameter sets drawn from every key's full accepted range extract the real
//!   recordings and the demo after every ping without a panic.

mod common;

use std::time::{Duration, Instant};

use sonarwall::source::Event;
use sonarwall::source::file::{Input, ReadOptions, open_input};

/// Every this many bytes a damage is made.
const STRIDE: usize = 997;
/// Every offset of a file's first this many bytes is damaged.
const HEAD_BYTES: usize = 2048;

/// The pings of `bytes` (read as the format `name` is detected as) and where each starts.
fn pings_of(name: &str, bytes: Vec<u8>) -> (usize, Vec<u64>) {
    let input = Input::bytes(name, bytes);
    let Ok(mut rec) = open_input(&input, None, &ReadOptions::default()) else {
        return (0, Vec::new());
    };
    let n = rec
        .as_mut()
        .filter(|e| matches!(e, Ok(Event::Ping(_))))
        .count();
    (n, rec.ping_offsets().to_vec())
}

/// One damage at `at`: 0 deletes the byte, 1 inserts one before it, 2 flips its bits.
fn damaged(bytes: &[u8], at: usize, kind: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    match kind {
        0 => {
            b.remove(at);
        }
        1 => b.insert(at, 0xA5),
        _ => b[at] ^= 0xFF,
    }
    b
}

/// The damages of one recording that lost more pings than allowed: (offset, kind, lost).
/// `allowed` is how many pings one damaged record may hold.
fn excess_losses(name: &str, bytes: &[u8], allowed: usize) -> (Vec<(usize, usize, i64)>, usize) {
    let (whole, _) = pings_of(name, bytes.to_vec());
    assert!(whole > 0, "{name}: no pings undamaged");
    // Every offset of the first 2 kB (headers, the first records, what detection reads),
    // then every 997th.
    let cases: Vec<(usize, usize)> = (0..HEAD_BYTES.min(bytes.len()))
        .chain(
            (1..)
                .map(|k| k * STRIDE)
                .skip_while(|&at| at < HEAD_BYTES)
                .take_while(|&at| at < bytes.len()),
        )
        .flat_map(|at| (0..3).map(move |kind| (at, kind)))
        .collect();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let bad: Vec<(usize, usize, i64)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let cases = &cases;
                s.spawn(move || {
                    cases
                        .iter()
                        .skip(t)
                        .step_by(threads)
                        .filter_map(|&(at, kind)| {
                            let (n, _) = pings_of(name, damaged(bytes, at, kind));
                            let lost = whole as i64 - n as i64;
                            (lost < 0 || lost > allowed as i64).then_some((at, kind, lost))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("damage thread"))
            .collect()
    });
    (bad, cases.len())
}

/// The recordings to damage: the demo, a `record --from` copy of a simulated raw Tritech
/// stream, and every recording in `../shared/data`.
fn recordings() -> Vec<(String, Vec<u8>)> {
    let mut out = vec![(
        "demo.mcap".to_string(),
        sonarwall::console::session::DEMO_MCAP.to_vec(),
    )];
    let dir = common::temp_dir("release-damage");
    let raw = dir.join("pool.tritech");
    let mcap = dir.join("pool.mcap");
    let (code, _, err) = common::sonarwall(&[
        "simulate",
        "--scene",
        "pool",
        "--protocol",
        "tritech",
        "--out",
        raw.to_str().expect("path"),
    ]);
    assert_eq!(code, 0, "simulate: {err}");
    let (code, _, err) = common::sonarwall(&[
        "record",
        "--from",
        raw.to_str().expect("path"),
        "--out",
        mcap.to_str().expect("path"),
    ]);
    assert_eq!(code, 0, "record --from: {err}");
    out.push((
        "record-from.mcap".into(),
        std::fs::read(&mcap).expect("record --from output"),
    ));
    let _ = std::fs::remove_dir_all(&dir);
    if let Some(data) = common::shared_data() {
        for name in common::SHARED_RECORDINGS {
            let bytes = std::fs::read(data.join(name))
                .unwrap_or_else(|e| panic!("{}: {e}", data.join(name).display()));
            out.push((name.to_string(), bytes));
        }
    }
    out
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "reads recordings thousands of times: scripts/test runs it with --profile checks"
)]
fn one_damaged_byte_at_every_997th_offset_loses_at_most_the_damaged_record() {
    let mut report = Vec::new();
    let mut failures = Vec::new();
    for (name, bytes) in recordings() {
        let t = Instant::now();
        let (bad, n) = excess_losses(&name, &bytes, 1);
        report.push(format!(
            "{name}: {n} damages, {} over the bound ({:.1} s)",
            bad.len(),
            t.elapsed().as_secs_f64()
        ));
        for (at, kind, lost) in bad.into_iter().take(8) {
            let what = ["deleted", "inserted before", "flipped"][kind];
            failures.push(format!("{name}: byte {at} {what}: {lost} pings lost"));
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Time to extract a 600-ping scan once, then after each of 10 more pings.
fn extraction_time_600(p: &sonarwall::engine::Params) -> Duration {
    use sonarwall::perf::{feed, scan_pings};
    use sonarwall::source::feeder::ping_in;
    let pings = scan_pings(600, 500);
    let mut engine = sonarwall::engine::Engine::new(p.clone()).expect("valid");
    let (scan, more) = pings.split_at(590);
    let t = Instant::now();
    feed(&mut engine, scan);
    for (ping, heading) in more {
        let _ = engine.push(&ping_in(ping, *heading));
    }
    t.elapsed()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "a time budget for the optimised build: scripts/test runs it with --profile checks"
)]
fn two_hundred_whole_parameter_sets_each_extract_a_600_ping_scan_within_two_seconds() {
    let budget = Duration::from_secs(2);
    let mut slowest = (Duration::ZERO, 0u64);
    let mut over = Vec::new();
    let mut total = Duration::ZERO;
    for seed in 0..200u64 {
        let p = common::param_draw::params(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x600);
        assert!(p.validate().is_ok(), "seed {seed}");
        let took = extraction_time_600(&p);
        total += took;
        if took > slowest.0 {
            slowest = (took, seed);
        }
        if took > budget {
            over.push(format!("seed {seed}: {took:?} for\n{}", p.to_toml()));
        }
    }
    eprintln!(
        "200 whole sets: {:?} on average, slowest {:?} (seed {})",
        total / 200,
        slowest.0,
        slowest.1
    );
    assert!(over.is_empty(), "{}", over.join("\n"));
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "600 simulated dives: scripts/test runs it with --profile checks"
)]
fn the_noisy_sweep_over_twenty_seeds_per_configuration() {
    use common::sweep::{self, Bounds, KINDS, Sweep};
    let mut sw = Sweep::default();
    for kind in KINDS {
        for (i, rate) in sweep::NOISY_RATES.into_iter().enumerate() {
            for step in sweep::NOISY_STEPS {
                for k in 0..20u64 {
                    sweep::noisy_run(&mut sw, kind, rate, step, 7000 + 100 * i as u64 + k);
                }
            }
        }
    }
    sw.finish(
        "noisy, 20 seeds per configuration",
        Bounds {
            rho_bias_m: 0.005,
            rho_rms_m: 0.015,
            alpha_bias_deg: 0.2,
            alpha_rms_deg: 0.45,
        },
    );
}

/// The events of every real recording (and the demo), for extracting them many times over.
fn real_events() -> Vec<(String, Vec<Event>)> {
    let mut inputs = vec![(
        "demo.mcap".to_string(),
        Input::bytes("demo.mcap", sonarwall::console::session::DEMO_MCAP.to_vec()),
    )];
    if let Some(data) = common::shared_data() {
        for name in common::SHARED_RECORDINGS {
            let bytes = std::fs::read(data.join(name))
                .unwrap_or_else(|e| panic!("{}: {e}", data.join(name).display()));
            inputs.push((name.to_string(), Input::bytes(name, bytes)));
        }
    }
    inputs
        .into_iter()
        .map(|(name, input)| {
            let mut rec = open_input(&input, None, &ReadOptions::default())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let events: Vec<Event> = rec.as_mut().filter_map(Result::ok).collect();
            (name, events)
        })
        .collect()
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "extracts every real recording per ping under 304 parameter sets: scripts/test runs it with --profile checks"
)]
fn no_parameter_set_the_table_accepts_crashes_the_engine_on_real_recordings() {
    use sonarwall::report::extract::{Every, Extractor};
    let recordings = real_events();
    let mut crashes = Vec::new();
    let (mut sets, mut pings, mut walls) = (0usize, 0u64, 0u64);
    // The slider grid that once crashed on the V4LOG, then sets over the full ranges.
    let mut grid = Vec::new();
    for min_range_m in [0.0, 0.3, 2.0] {
        for window_points in [2, 9, 25, 41] {
            for max_window_deg in [1.0, 30.0, 90.0] {
                for min_potential in [0.0, 0.5, 5.0, 20.0] {
                    let mut p = sonarwall::engine::Params::default();
                    p.filter.min_range_m = min_range_m;
                    p.fit.window_points = window_points;
                    p.fit.min_points = p.fit.min_points.min(window_points);
                    p.fit.max_window_deg = max_window_deg;
                    p.fit.window_deg = p.fit.window_deg.min(max_window_deg);
                    p.cluster.min_potential = min_potential;
                    grid.push(p);
                }
            }
        }
    }
    let full = (0..160u64).map(|seed| {
        common::param_draw::params_full_range(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ 7)
    });
    for (seed, p) in grid.into_iter().chain(full).enumerate() {
        assert!(p.validate().is_ok(), "set {seed}: a set the table refuses");
        sets += 1;
        for (name, events) in &recordings {
            let run = std::panic::catch_unwind(|| {
                let mut x = Extractor::new(p.clone(), Every::Ping).expect("valid");
                let mut walls = 0u64;
                for ev in events {
                    let _ = x.push(ev);
                    walls += x.engine().snapshot().walls.len() as u64;
                    if let Some(f) = x.take_faults().first() {
                        panic!("{f}");
                    }
                }
                (x.summary().pings, walls)
            });
            match run {
                Ok((n, w)) => {
                    pings += n;
                    walls += w;
                }
                Err(e) => {
                    let why = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    crashes.push(format!("set {seed} on {name}: {why}\n{}", p.to_toml()));
                }
            }
        }
    }
    eprintln!(
        "{sets} parameter sets × {} recordings: {pings} pings extracted, {walls} walls, {} crashes",
        recordings.len(),
        crashes.len()
    );
    // The sets must exercise the later stages, not only refuse every echo.
    assert!(2 * walls > pings, "{walls} walls over {pings} pings");
    assert!(crashes.is_empty(), "{}", crashes.join("\n"));
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "150 closed-loop runs: scripts/test runs it with --profile checks"
)]
fn wall_following_holds_over_twenty_seeds_per_scene_with_noise_and_a_cross_current() {
    use common::follow::{judge, scene};
    use sonarwall::control::wall_follow::Side;
    use sonarwall::runtime::closed_loop::Faults;
    let mut failed = Vec::new();
    // Runs whose largest distance error passed 0.30 m.
    let mut over_max = Vec::new();
    let mut worst = (0.0_f64, 0.0_f64, f64::INFINITY);
    for side in [Side::Right, Side::Left] {
        // A current across the tunnel's first leg, and along the pool's long side.
        let cross = if side == Side::Right { 0.1 } else { -0.1 };
        for seed in 0..20u64 {
            let j = judge(
                scene("bends", side, [0.0, cross]),
                side,
                9000 + seed,
                Faults::default(),
                true,
            );
            worst = (
                worst.0.max(j.rms_m),
                worst.1.max(j.max_m),
                worst.2.min(j.closest_m),
            );
            if !(j.rms_m <= 0.10 && j.closest_m >= 0.5 && j.travelled_m >= 95.0) {
                failed.push(format!("bends {side:?} seed {seed}: {j:?}"));
            }
            if j.max_m > 0.30 {
                over_max.push(format!("bends {side:?} seed {seed}: max {:.3} m", j.max_m));
            }
            let pool = judge(
                scene("pool", side, [0.1, 0.0]),
                side,
                9100 + seed,
                Faults::default(),
                true,
            );
            let laps = pool.turned_deg.abs() / 360.0;
            if !(laps >= 3.0 && pool.closest_m >= 0.5 && pool.rms_m <= 0.10) {
                failed.push(format!(
                    "pool {side:?} seed {seed}: {laps:.2} laps, {pool:?}"
                ));
            }
        }
        for seed in 0..15u64 {
            let end = judge(
                scene("dead-end", side, [0.0, cross]),
                side,
                9200 + seed,
                Faults::default(),
                true,
            );
            if !(end.ahead_at_end_m.is_some_and(|a| a >= 0.8) && end.closest_m >= 0.5) {
                failed.push(format!("dead-end {side:?} seed {seed}: {end:?}"));
            }
        }
    }
    // The same hold through MAVLink over loopback UDP to a fake ArduSub in GUIDED that flies
    // the set-points it decodes.
    for seed in 0..10u64 {
        use sonarwall::control::wall_follow::FollowParams;
        use sonarwall::runtime::closed_loop::FollowRun;
        let mut run = FollowRun::new(
            scene("bends", Side::Right, [0.0, 0.1]),
            FollowParams::default(),
        );
        run.seed = 9300 + seed;
        run.mavlink = Some(sonarwall::runtime::drive::DriveMode::Velocity);
        let j = common::follow::judge_run(&run);
        worst = (
            worst.0.max(j.rms_m),
            worst.1.max(j.max_m),
            worst.2.min(j.closest_m),
        );
        if !(j.rms_m <= 0.10 && j.max_m <= 0.30 && j.closest_m >= 0.5 && j.travelled_m >= 95.0) {
            failed.push(format!("bends over MAVLink seed {seed}: {j:?}"));
        }
    }
    eprintln!(
        "bends: worst RMS {:.3} m, worst max {:.3} m, closest approach {:.2} m",
        worst.0, worst.1, worst.2
    );
    assert!(
        failed.is_empty(),
        "{} runs failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    eprintln!("over 0.30 m at worst: {over_max:?}");
    assert!(over_max.is_empty(), "{}", over_max.join("\n"));
}
