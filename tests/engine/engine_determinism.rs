//! The engine's incremental paths must equal doing everything from scratch: per-ping window
//! refits versus a full refit, continuous play versus loading a revolution at once (a seek),
//! and parameter changes versus a fresh engine with the new parameters.

use sonarwall::engine::params::FitMethod;
use sonarwall::engine::refit::Wall;
use sonarwall::engine::target::Target;
use sonarwall::engine::window_fit::{FitScratch, fit_windows};
use sonarwall::engine::{Engine, Params, Snapshot};
use sonarwall::perf::scan_pings;
use sonarwall::source::feeder::ping_in;

/// Walls without their ids: ids depend on which extractions ran, geometry must not.
fn geometry(s: &Snapshot) -> (Vec<Wall>, Option<Target>) {
    let walls = s
        .walls
        .iter()
        .map(|w| Wall { id: 0, ..w.clone() })
        .collect();
    (walls, s.target.map(|t| Target { id: 0, ..t }))
}

fn same_result(a: &Snapshot, b: &Snapshot) {
    assert_eq!(a.points.len(), b.points.len());
    assert!(a.points == b.points, "wall points differ");
    assert!(a.fits == b.fits, "fits differ");
    assert_eq!(a.clusters, b.clusters);
    assert_eq!(a.fit_cluster, b.fit_cluster);
    assert_eq!(geometry(a), geometry(b));
}

#[test]
fn incremental_fits_equal_a_full_refit_at_every_ping() {
    let pings = scan_pings(200, 300);
    let mut e = Engine::new(Params::default()).expect("params");
    let mut scratch = FitScratch::default();
    let mut full = Vec::new();
    for (i, (p, h)) in pings.iter().chain(pings.iter()).enumerate() {
        let s = e.push(&ping_in(p, *h)).expect("ping").clone();
        fit_windows(
            e.point_sequence(),
            &e.params().fit,
            &e.params().outlier,
            e.step_deg(),
            &mut scratch,
            &mut full,
        );
        assert_eq!(s.fits, full, "ping {i}");
    }
}

#[test]
fn loading_a_revolution_equals_playing_it() {
    let pings = scan_pings(200, 300);
    let mut played = Engine::new(Params::default()).expect("params");
    for (p, h) in &pings {
        played.push(&ping_in(p, *h)).expect("ping");
    }
    let mut loaded = Engine::new(Params::default()).expect("params");
    for (p, h) in &pings {
        loaded.insert(&ping_in(p, *h)).expect("ping");
    }
    loaded.refresh();
    same_result(played.snapshot(), loaded.snapshot());
    assert!(!played.snapshot().walls.is_empty());
}

#[test]
fn set_params_equals_a_fresh_engine() {
    let pings = scan_pings(200, 300);
    let mut p2 = Params::default();
    p2.fit.method = FitMethod::Xy;
    p2.fit.window_points = 9;
    p2.fit.window_deg = 20.0;
    p2.filter.threshold = 60;
    p2.cluster.radius_growth = 1.25;
    let mut a = Engine::new(Params::default()).expect("params");
    let mut b = Engine::new(p2.clone()).expect("params");
    for (p, h) in &pings {
        a.push(&ping_in(p, *h)).expect("ping");
        b.push(&ping_in(p, *h)).expect("ping");
    }
    a.set_params(p2).expect("valid");
    same_result(a.snapshot(), b.snapshot());
}

#[test]
fn reset_forgets_everything() {
    let pings = scan_pings(200, 300);
    let mut a = Engine::new(Params::default()).expect("params");
    for (p, h) in &pings {
        a.push(&ping_in(p, *h)).expect("ping");
    }
    a.reset();
    assert!(a.snapshot().points.is_empty() && a.snapshot().walls.is_empty());
    let mut b = Engine::new(Params::default()).expect("params");
    for (p, h) in &pings[..50] {
        a.push(&ping_in(p, *h)).expect("ping");
        b.push(&ping_in(p, *h)).expect("ping");
    }
    same_result(a.snapshot(), b.snapshot());
}

#[test]
fn a_new_mount_offset_rebins_the_buffered_pings() {
    let pings = scan_pings(200, 300);
    let mut a = Engine::new(Params::default()).expect("params");
    for (p, h) in &pings {
        a.push(&ping_in(p, *h)).expect("ping");
    }
    let before: Vec<f64> = a.snapshot().points.iter().map(|p| p.bearing_deg).collect();
    let mut p = Params::default();
    p.buffer.mount_offset_deg = 90.0;
    let after = a.set_params(p).expect("valid");
    // Every point turns by 90°, ranges unchanged; one slot per ping as before.
    assert_eq!(after.points.len(), before.len());
    let mut turned: Vec<f64> = before.iter().map(|b| (b + 90.0) % 360.0).collect();
    let mut got: Vec<f64> = after.points.iter().map(|p| p.bearing_deg).collect();
    turned.sort_by(f64::total_cmp);
    got.sort_by(f64::total_cmp);
    for (x, y) in turned.iter().zip(&got) {
        assert!((x - y).abs() < 1e-9, "{x} vs {y}");
    }
}
