//! Workloads and measurements for `sonarwall bench` and the criterion benchmarks: both time the
//! same scans, so the README's figures can be reproduced either way.

use std::time::{Duration, Instant};

use crate::engine::{Engine, Params, PingIn};
use crate::source::sim::{EchoModel, Scene, Simulator};
use crate::source::{Event, Ping};

/// One revolution of simulated pings of the pool at `slots` steps per circle and `bins` bins
/// over 10 m, with the vehicle turning slowly.
pub fn scan_pings(slots: usize, bins: usize) -> Vec<(Ping, f64)> {
    let mut scene = Scene::rectangular_pool();
    scene.step_deg = 360.0 / slots as f64;
    scene.bins = bins;
    scene.bin_length_m = 10.0 / bins as f64;
    scene.ping_rate_hz = slots as f64 / 10.0;
    scene.turn_rate_dps = 1.0;
    scene.duration_s = 10.0 * (slots as f64 - 0.5) / slots as f64;
    let mut heading = 0.0;
    let mut out = Vec::with_capacity(slots);
    for ev in Simulator::new(scene, EchoModel::default(), 1) {
        match ev {
            Event::Heading(h) => heading = h.degrees,
            Event::Ping(p) => out.push((p, heading)),
        }
    }
    out
}

/// Loads pings into an engine's buffer and extracts once, as after a seek.
pub fn feed(engine: &mut Engine, pings: &[(Ping, f64)]) {
    for (p, h) in pings {
        let _ = engine.insert(&ping_in(p, *h));
    }
    engine.refresh();
}

/// The engine's view of a simulated ping.
pub fn ping_in(p: &Ping, heading_deg: f64) -> PingIn<'_> {
    PingIn {
        time_s: p.time_s,
        head_angle_deg: p.head_angle_deg,
        heading_deg,
        bin_length_m: p.bin_length_m,
        intensities: &p.intensities,
        step_deg: p.device.step_deg,
    }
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

/// Measures one scan size: `reps` re-extractions and up to 400 pings of a second revolution,
/// each pushed into the full buffer.
pub fn measure(slots: usize, bins: usize, reps: usize) -> BenchRow {
    let pings = scan_pings(slots, bins);
    let mut engine =
        Engine::new(Params::default()).unwrap_or_else(|_| unreachable!("defaults are valid"));
    feed(&mut engine, &pings);
    let mut per_ping = Vec::with_capacity(pings.len().min(400));
    for (p, h) in pings.iter().step_by((pings.len() / 400).max(1)) {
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
