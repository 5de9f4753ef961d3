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

/// Pings of the pool with the heading jittering and every 13th ping dropped: uneven spacing,
/// pings landing between older ones, holes.
fn jittery_pings(slots: usize, pings: usize) -> Vec<(sonarwall::source::Ping, f64)> {
    let mut seed = 7u64;
    sonarwall::perf::scan_revolutions(slots, 300, 2)
        .into_iter()
        .take(pings)
        .enumerate()
        .filter(|(i, _)| i % 13 != 5)
        .map(|(_, (p, h))| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let jitter = ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 1.5;
            (p, h + jitter)
        })
        .collect()
}

#[test]
fn incremental_fits_equal_a_full_refit_with_jitter_and_drops_at_any_step() {
    for slots in [200, 800, 1600] {
        let mut e = Engine::new(Params::default()).expect("params");
        let (mut scratch, mut full) = (FitScratch::default(), Vec::new());
        for (i, (p, h)) in jittery_pings(slots, slots + 300).iter().enumerate() {
            let s = e.push(&ping_in(p, *h)).expect("ping").clone();
            if i < slots / 2 {
                continue;
            }
            let params = e.params();
            fit_windows(
                e.point_sequence(),
                &params.fit,
                &params.outlier,
                e.step_deg(),
                &mut scratch,
                &mut full,
            );
            assert_eq!(s.fits, full, "{slots} slots, ping {i}");
        }
    }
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
fn every_ping_equals_a_full_reextraction_with_jitter_and_drops() {
    // A ping that replaces an entry in place patches the fit list and the clustered lines
    // where they stand; one that moves points or changes a verdict lists them afresh. Either
    // way each ping's result must equal re-extracting the buffer from nothing.
    for slots in [200, 800] {
        let pings = jittery_pings(slots, slots + slots / 2);
        let mut each = Engine::new(Params::default()).expect("params");
        let mut twin = Engine::new(Params::default()).expect("params");
        for (i, (p, h)) in pings.iter().enumerate() {
            let ping = ping_in(p, *h);
            let a = each.push(&ping).expect("ping").clone();
            twin.insert(&ping).expect("ping");
            if i >= slots / 2 {
                same_result(&a, twin.reprocess());
            }
        }
        assert!(!each.snapshot().walls.is_empty(), "{slots} slots: no walls");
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

#[test]
fn algorithm_1_run_ahead_equals_running_it_in_the_engine() {
    use sonarwall::engine::wall_filter::Detected;
    let pings = scan_pings(200, 300);
    let params = Params::default();
    let mut plain = Engine::new(params.clone()).expect("params");
    let mut ahead = Engine::new(params.clone()).expect("params");
    // Found with other settings: the engine must notice and run Algorithm 1 itself.
    let mut stale = Engine::new(params.clone()).expect("params");
    let mut other = params.filter.clone();
    other.threshold = params.filter.threshold.saturating_add(40);
    // The profile moved in instead of copied (batch extraction), with right and stale results.
    let mut moved = Engine::new(params.clone()).expect("params");
    let mut moved_stale = Engine::new(params.clone()).expect("params");
    let mut differed = 0;
    for (i, (p, h)) in pings.iter().enumerate() {
        let ping = ping_in(p, *h);
        plain.insert(&ping).expect("ping");
        let d = Detected::new(&p.intensities, p.bin_length_m, &params.filter);
        ahead.insert_detected(&ping, &d).expect("ping");
        let wrong = Detected::new(&p.intensities, p.bin_length_m, &other);
        differed += usize::from(wrong.hit != d.hit);
        stale.insert_detected(&ping, &wrong).expect("ping");
        let bare = sonarwall::engine::PingIn {
            intensities: &[],
            ..ping
        };
        let mut profile = p.intensities.clone();
        moved
            .insert_detected_owned(&bare, &mut profile, &d)
            .expect("ping");
        let mut profile = p.intensities.clone();
        moved_stale
            .insert_detected_owned(&bare, &mut profile, &wrong)
            .expect("ping");
        if i % 50 == 49 {
            let a = plain.refresh().clone();
            same_result(&a, ahead.refresh());
            same_result(&a, stale.refresh());
            same_result(&a, moved.refresh());
            same_result(&a, moved_stale.refresh());
        }
    }
    // The buffers hold the same profiles: re-running Algorithm 1 on them agrees.
    let a = plain.reprocess().clone();
    same_result(&a, moved.reprocess());
    same_result(&a, moved_stale.reprocess());
    assert!(
        differed > 0,
        "the other settings must find other walls for the test to mean anything"
    );
}

#[test]
fn caches_kept_from_ping_to_ping_change_no_result() {
    // The engine keeps window fits, clustering potentials and cluster refits from one ping to
    // the next. An engine extracting after every ping, one extracting only now and then, and a
    // new engine given the same pings must agree exactly (ids aside), with jitter and drops.
    for slots in [200, 800, 1600] {
        let pings = jittery_pings(slots, 2 * slots);
        let mut each = Engine::new(Params::default()).expect("params");
        let mut seldom = Engine::new(Params::default()).expect("params");
        let mut checked = 0;
        for (i, (p, h)) in pings.iter().enumerate() {
            let ping = ping_in(p, *h);
            let a = each.push(&ping).expect("ping").clone();
            seldom.insert(&ping).expect("ping");
            if i % 37 == 36 {
                same_result(&a, seldom.refresh());
                checked += 1;
            }
            if i % 151 == 150 {
                let mut fresh = Engine::new(Params::default()).expect("params");
                for (q, g) in &pings[..=i] {
                    fresh.insert(&ping_in(q, *g)).expect("ping");
                }
                same_result(&a, fresh.refresh());
            }
        }
        assert!(checked > 8, "{slots} slots");
        assert!(
            !each.snapshot().walls.is_empty(),
            "{slots} slots: no walls to compare"
        );
    }
}
