//! Motion from the sweep in the hard cases, each with its stated behaviour (docs/motion.md):
//! open water, one wall, a vehicle knocked from still to moving, a dropout of pings. Judged
//! after every ping against the simulator's own trajectory: never NaN, never above the 2 m/s
//! bound, and never claiming an axis the walls cannot show.

use sonarwall::engine::Params;
use sonarwall::engine::motion::{MotionEstimate, MotionSource};
use sonarwall::report::{Every, Extractor};
use sonarwall::source::Event;
use sonarwall::source::sim::{EchoModel, Scene, Simulator, SonarSetup, WallSpec, Waypoint};

/// A Micron-like head all round (1.8°, 20 pings a second: 10 s a revolution), 10 m range.
fn sonar() -> SonarSetup {
    SonarSetup {
        range_m: 10.0,
        bins: 500,
        step_deg: 1.8,
        ping_rate_hz: 20.0,
        ..SonarSetup::default()
    }
}

fn wall(points: Vec<[f64; 2]>) -> WallSpec {
    WallSpec {
        points,
        closed: false,
        roughness_m: 0.015,
        smooth: false,
    }
}

/// A scene with `walls` and the vehicle along `track` (t, north, east), heading north.
fn scene(walls: Vec<WallSpec>, track: &[(f64, f64, f64)]) -> Scene {
    Scene {
        sonar: sonar(),
        walls,
        trajectory: track
            .iter()
            .map(|&(t_s, n, e)| Waypoint {
                t_s,
                ne: [n, e],
                heading_deg: 0.0,
            })
            .collect(),
        duration_s: track.last().map_or(30.0, |w| w.0),
        ..Scene::default()
    }
}

/// Every ping's motion estimate (time, estimate) with the sweep as the source; pings whose
/// time falls in `drop` are withheld.
fn estimates(s: Scene, seed: u64, drop: Option<(f64, f64)>) -> Vec<(f64, Option<MotionEstimate>)> {
    let mut p = Params::default();
    p.motion.source = sonarwall::engine::params::MotionChoice::Sweep;
    let mut ex = Extractor::new(p, Every::Scan).expect("params");
    let mut out = Vec::new();
    for ev in Simulator::new(s, EchoModel::default(), seed) {
        let t = ev.time_s();
        if drop.is_some_and(|(a, b)| (a..b).contains(&t)) {
            continue;
        }
        let is_ping = matches!(ev, Event::Ping(_));
        ex.push(&ev);
        if is_ping {
            let snap = ex.engine().snapshot();
            assert_eq!(snap.motion_source, MotionSource::Sweep);
            out.push((t, snap.motion));
        }
    }
    out
}

/// Why `e` breaks the bounds every estimate keeps: finite, within 2 m/s, σ finite.
fn bound_errors(t: f64, e: &MotionEstimate) -> Option<String> {
    let [n, ea] = e.velocity_ne;
    let finite = n.is_finite() && ea.is_finite() && e.axes.iter().all(|a| a.sigma_mps.is_finite());
    let speed = n.hypot(ea);
    (!finite || speed > 2.0 + 1e-9)
        .then(|| format!("{t:.1} s: {:?} (speed {speed:.3})", e.velocity_ne))
}

#[test]
fn in_open_water_nothing_is_estimated_and_nothing_moves() {
    // No wall within range: a rock 30 m off is all there is.
    let s = scene(
        vec![wall(vec![[30.0, -5.0], [30.0, 5.0]])],
        &[(0.0, 0.0, 0.0), (40.0, 8.0, 0.0)],
    );
    for (t, e) in estimates(s, 1, None) {
        if let Some(e) = e {
            assert!(bound_errors(t, &e).is_none(), "{:?}", bound_errors(t, &e));
            assert!(
                e.axes.iter().all(|a| !a.observable),
                "{t:.1} s: an axis observed with no walls: {e:?}"
            );
        }
    }
}

#[test]
fn along_one_straight_wall_the_along_axis_is_never_claimed_and_across_it_holds_still() {
    // One wall 2 m east, north–south; the vehicle moves north along it at 0.2 m/s.
    let s = scene(
        vec![wall(vec![[-30.0, 2.0], [40.0, 2.0]])],
        &[(0.0, 0.0, 0.0), (40.0, 8.0, 0.0)],
    );
    let all = estimates(s, 2, None);
    let mut judged = 0;
    for (t, e) in &all {
        let Some(e) = e else { continue };
        if let Some(err) = bound_errors(*t, e) {
            panic!("{err}");
        }
        for a in e.axes.iter().filter(|a| a.observable) {
            // The observed axis is across the wall (east), never along it (north).
            assert!(a.dir_ne[1].abs() > 0.9, "{t:.1} s: observed {:?}", a.dir_ne);
            // Along it the truth is 0 m/s (the wall's normal is east).
            let v = e.velocity_ne[0] * a.dir_ne[0] + e.velocity_ne[1] * a.dir_ne[1];
            if *t >= 20.0 {
                judged += 1;
                assert!(v.abs() <= 0.03, "{t:.1} s: {v:.3} m/s across the wall");
            }
        }
    }
    assert!(
        judged > 0,
        "no estimate across the wall after two revolutions"
    );
}

#[test]
fn a_vehicle_knocked_from_still_to_moving_is_followed_within_two_revolutions_and_never_overshoots()
{
    // A tunnel 3 m wide north–south closed 12 m north: still for 20 s, then 0.3 m/s south
    // (away from the end wall), so both axes are observable.
    let s = scene(
        vec![wall(vec![
            [-40.0, 1.5],
            [12.0, 1.5],
            [12.0, -1.5],
            [-40.0, -1.5],
        ])],
        &[(0.0, 0.0, 0.0), (20.0, 0.0, 0.0), (60.0, -12.0, 0.0)],
    );
    let all = estimates(s, 3, None);
    let mut late = Vec::new();
    for (t, e) in &all {
        let Some(e) = e else { continue };
        if let Some(err) = bound_errors(*t, e) {
            panic!("{err}");
        }
        // Never faster than twice the true speed.
        assert!(
            e.velocity_ne[0].hypot(e.velocity_ne[1]) <= 0.6,
            "{t:.1} s: {e:?}"
        );
        // Two revolutions (20 s) after the knock: on the observed axes within 0.05 m/s.
        if *t >= 40.0 {
            for a in e.axes.iter().filter(|a| a.observable) {
                let v = e.velocity_ne[0] * a.dir_ne[0] + e.velocity_ne[1] * a.dir_ne[1];
                let truth = -0.3 * a.dir_ne[0];
                if (v - truth).abs() > 0.05 {
                    late.push(format!(
                        "{t:.1} s: {v:.3} vs {truth:.3} along {:?}",
                        a.dir_ne
                    ));
                }
            }
        }
    }
    assert!(
        late.is_empty(),
        "{} late: {:?}",
        late.len(),
        &late[..late.len().min(5)]
    );
}

#[test]
fn after_a_dropout_of_pings_the_estimate_starts_again_from_still() {
    // The knocked tunnel, with 6 s of pings lost while the vehicle moves.
    let s = scene(
        vec![wall(vec![
            [-40.0, 1.5],
            [12.0, 1.5],
            [12.0, -1.5],
            [-40.0, -1.5],
        ])],
        &[(0.0, 0.0, 0.0), (60.0, -12.0, 0.0)],
    );
    let all = estimates(s, 4, Some((25.0, 31.0)));
    for (t, e) in &all {
        let Some(e) = e else { continue };
        if let Some(err) = bound_errors(*t, e) {
            panic!("{err}");
        }
        assert!(
            e.velocity_ne[0].hypot(e.velocity_ne[1]) <= 0.6,
            "{t:.1} s: {e:?}"
        );
    }
    // Right after the gap the estimator has forgotten: no estimate, or a still one, until a
    // revolution of new echoes has come.
    let just_after: Vec<_> = all
        .iter()
        .filter(|(t, _)| (31.0..33.0).contains(t))
        .collect();
    assert!(!just_after.is_empty());
    for (t, e) in just_after {
        if let Some(e) = e {
            assert!(
                e.velocity_ne[0].hypot(e.velocity_ne[1]) < 0.05
                    || e.axes.iter().all(|a| !a.observable),
                "{t:.1} s after the gap: {e:?}"
            );
        }
    }
}
