//! Motion from the sweep alone: the moving sweeps of `motion.rs` (tunnel forwards and
//! backwards at 0.1–0.5 m/s, pool towards, sideways and backing at 0.05–0.2 m/s, into a
//! junction, turning at ±3°/s) with the navigation withheld and `motion.from_sweep` on. Every
//! wall within 0.10 m and 2°, no false wall and the right target from the second revolution
//! on, judged against the simulator's own geometry; the estimated velocity within 0.03 m/s of
//! the scene's on every axis the walls observe.

use crate::common;
use crate::motion::{junction_cases, pool_cases, tunnel_cases};

use common::sweep::{self, Disturb, Sweep};
use sonarwall::engine::Params;
use sonarwall::engine::motion::MotionSource;
use sonarwall::source::sim::Scene;

/// Every moving case of `motion.rs`, without navigation.
pub(crate) fn no_nav_cases() -> Vec<(String, Scene)> {
    let mut cases = tunnel_cases();
    cases.extend(pool_cases());
    cases.extend(junction_cases());
    for (_, s) in &mut cases {
        s.nav = None;
    }
    cases
}

/// The default parameters with the motion estimated from the sweep.
pub(crate) fn sweep_params() -> Params {
    let mut p = Params::default();
    p.motion.from_sweep = true;
    p
}

/// The scene's own velocity over the ground between its first two waypoints (north, east; m/s).
fn true_velocity(scene: &Scene) -> [f64; 2] {
    let (a, b) = (&scene.trajectory[0], &scene.trajectory[1]);
    let dt = b.t_s - a.t_s;
    [(b.ne[0] - a.ne[0]) / dt, (b.ne[1] - a.ne[1]) / dt]
}

/// What the velocity checks found: revolutions judged, and those whose error on an observed
/// axis was within 2σ.
#[derive(Default)]
pub(crate) struct VelocityStats {
    pub(crate) axes: usize,
    pub(crate) within_2_sigma: usize,
    pub(crate) worst_mps: f64,
}

/// Runs `cases` with `p` and seeds from `seed`, judging revolutions 1 and 2 of each and its
/// velocity; the failures land in the sweep.
pub(crate) fn judge_no_nav(
    cases: &[(String, Scene)],
    p: &Params,
    seed: u64,
    sw: &mut Sweep,
    stats: &mut VelocityStats,
) -> Vec<String> {
    let mut fails = Vec::new();
    for (k, (label, scene)) in cases.iter().enumerate() {
        let truth = true_velocity(scene);
        let r = sweep::run(scene.clone(), p, Disturb::default(), seed + k as u64);
        sw.judge(label, &r, &[1, 2], &p.target);
        for rev in [1, 2] {
            let s = &r.snaps[rev];
            if s.motion_source != MotionSource::Sweep {
                fails.push(format!("{label}, revolution {rev}: motion from {:?}", s.motion_source));
                continue;
            }
            let Some(m) = s.motion else {
                fails.push(format!("{label}, revolution {rev}: no motion estimate"));
                continue;
            };
            for a in m.axes.iter().filter(|a| a.observable) {
                let err = (m.velocity_ne[0] - truth[0]) * a.dir_ne[0]
                    + (m.velocity_ne[1] - truth[1]) * a.dir_ne[1];
                stats.axes += 1;
                stats.within_2_sigma += usize::from(err.abs() <= 2.0 * a.sigma_mps);
                stats.worst_mps = stats.worst_mps.max(err.abs());
                if err.abs() > 0.03 {
                    fails.push(format!(
                        "{label}, revolution {rev}: velocity {:.3?} is {err:+.3} m/s off the \
                         truth {truth:.3?} along {:.2?}",
                        m.velocity_ne, a.dir_ne
                    ));
                }
            }
        }
    }
    fails
}

#[test]
fn the_sweep_alone_gives_the_walls_and_the_velocity_while_moving() {
    let cases = no_nav_cases();
    let (mut sw, mut stats) = (Sweep::default(), VelocityStats::default());
    let mut fails = Vec::new();
    for seed in [5100, 5200] {
        fails.extend(judge_no_nav(&cases, &sweep_params(), seed, &mut sw, &mut stats));
    }
    eprintln!(
        "velocity from the sweep: {} observed axes, {} within 2σ, worst error {:.4} m/s",
        stats.axes, stats.within_2_sigma, stats.worst_mps
    );
    fails.extend(sw.failures().iter().cloned());
    sweep::report(&fails, cases.len() * 2);
}

#[test]
fn a_still_vehicle_gives_the_same_walls_with_the_estimator_on() {
    // The still scenes of the yaw sweep: the estimator must find no motion, so every wall is
    // where the heading-only engine puts it (within 5 mm).
    let (off, on) = (Params::default(), sweep_params());
    let mut compared = 0;
    for kind in common::sweep::KINDS {
        for rate in [-6.0, 0.0, 6.0] {
            let scene = sweep::scene(kind, sonarwall::source::WireProtocol::Tritech, 1.8, rate, 3.0);
            let a = sweep::run(scene.clone(), &off, Disturb::default(), 5300);
            let b = sweep::run(scene, &on, Disturb::default(), 5300);
            for (sa, sb) in a.snaps.iter().zip(&b.snaps) {
                assert_eq!(sa.walls.len(), sb.walls.len(), "{kind:?} at {rate}°/s");
                for (wa, wb) in sa.walls.iter().zip(&sb.walls) {
                    let d_rho = (wa.line.rho_m - wb.line.rho_m).abs();
                    let d_alpha = sonarwall::geom::bearing_diff(wa.line.alpha_deg, wb.line.alpha_deg);
                    assert!(
                        d_rho <= 0.005 && d_alpha <= 0.05,
                        "{kind:?} at {rate}°/s: {:?} against {:?}",
                        wb.line,
                        wa.line
                    );
                    compared += 1;
                }
                if let Some(m) = sb.motion {
                    assert_eq!(m.velocity_ne, [0.0; 2], "{kind:?} at {rate}°/s: {m:?}");
                }
            }
        }
    }
    assert!(compared > 50, "{compared} walls compared");
}
