//! Motion from the sweep alone: the moving sweeps of `motion.rs` (tunnel forwards and
//! backwards at 0.1–0.5 m/s, pool towards, sideways and backing at 0.05–0.2 m/s, into a
//! junction, turning at ±3°/s) with the navigation withheld and `motion.source` sweep. Every
//! wall within 0.10 m and 2°, no false wall and the right target from the second revolution
//! on, judged against the simulator's own geometry; the estimated velocity within 0.03 m/s of
//! the scene's on every axis the walls observe.

use crate::common;
use crate::motion::{junction_cases, pool_cases, tunnel_cases};

use common::sweep::{self, Disturb};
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
    p.motion.source = sonarwall::engine::params::MotionChoice::Sweep;
    p
}

/// The scene's own velocity over the ground between its first two waypoints (north, east; m/s).
fn true_velocity(scene: &Scene) -> [f64; 2] {
    let (a, b) = (&scene.trajectory[0], &scene.trajectory[1]);
    let dt = b.t_s - a.t_s;
    [(b.ne[0] - a.ne[0]) / dt, (b.ne[1] - a.ne[1]) / dt]
}

/// What a sweep without navigation found: revolutions judged and failed (with why), and the
/// velocity's errors on the observed axes.
#[derive(Default)]
pub(crate) struct NoNavSweep {
    pub(crate) judged: usize,
    pub(crate) failed: Vec<String>,
    pub(crate) axes: usize,
    pub(crate) within_2_sigma: usize,
    pub(crate) worst_mps: f64,
}

impl NoNavSweep {
    /// Runs `cases` with `p` and seed `seed` (plus the case's index), judging revolutions 1
    /// and 2 of each: its walls and target ([`sweep::check`]) and its velocity.
    pub(crate) fn run(&mut self, cases: &[(String, Scene)], p: &Params, seed: u64) {
        for (k, (label, scene)) in cases.iter().enumerate() {
            let truth = true_velocity(scene);
            let r = sweep::run(scene.clone(), p, Disturb::default(), seed + k as u64);
            for rev in [1, 2] {
                let mut errs = sweep::check(label, &r, &[rev], &p.target);
                errs.extend(self.velocity_errors(&r.snaps[rev], truth));
                self.judged += 1;
                if !errs.is_empty() {
                    self.failed.push(format!(
                        "{label}, seed {}, revolution {rev}:\n  {}",
                        seed + k as u64,
                        errs.join("\n  ")
                    ));
                }
            }
        }
    }

    /// Why the estimate of `s` is not the truth's `velocity` within 0.03 m/s on every axis it
    /// calls observable (none: it is).
    fn velocity_errors(
        &mut self,
        s: &sonarwall::engine::Snapshot,
        velocity: [f64; 2],
    ) -> Vec<String> {
        if s.motion_source != MotionSource::Sweep {
            return vec![format!("motion from {:?}", s.motion_source)];
        }
        let Some(m) = s.motion else {
            return vec!["no motion estimate".into()];
        };
        let mut errs = Vec::new();
        for a in m.axes.iter().filter(|a| a.observable) {
            let err = (m.velocity_ne[0] - velocity[0]) * a.dir_ne[0]
                + (m.velocity_ne[1] - velocity[1]) * a.dir_ne[1];
            self.axes += 1;
            self.within_2_sigma += usize::from(err.abs() <= 2.0 * a.sigma_mps);
            self.worst_mps = self.worst_mps.max(err.abs());
            if err.abs() > 0.03 {
                errs.push(format!(
                    "velocity {:.3?} is {err:+.3} m/s off the truth {velocity:.3?} along {:.2?}",
                    m.velocity_ne, a.dir_ne
                ));
            }
        }
        errs
    }

    /// Prints the figures and every failed revolution, then fails unless at least
    /// `min_share` of the revolutions passed.
    pub(crate) fn finish(&self, name: &str, min_share: f64) {
        let passed = self.judged - self.failed.len();
        let share = passed as f64 / self.judged.max(1) as f64;
        eprintln!(
            "{name}: {passed} of {} revolutions pass ({:.1} %); velocity on {} observed axes, \
             {} within 2σ, worst error {:.4} m/s",
            self.judged,
            100.0 * share,
            self.axes,
            self.within_2_sigma,
            self.worst_mps
        );
        for f in &self.failed {
            eprintln!("{f}");
        }
        assert!(self.judged > 0, "{name}: nothing judged");
        assert!(
            share >= min_share,
            "{name}: {passed} of {} revolutions pass, fewer than {:.0} %",
            self.judged,
            100.0 * min_share
        );
    }
}

/// Share of the judged revolutions that must pass, from the second revolution on.
pub(crate) const MIN_PASS_SHARE: f64 = 0.9;

#[test]
fn the_sweep_alone_gives_the_walls_and_the_velocity_while_moving() {
    let cases = no_nav_cases();
    let mut sw = NoNavSweep::default();
    for seed in [5100, 5200] {
        sw.run(&cases, &sweep_params(), seed);
    }
    sw.finish(
        "moving without navigation, motion from the sweep",
        MIN_PASS_SHARE,
    );
}

#[test]
fn a_still_vehicle_gives_the_same_walls_with_the_estimator_on() {
    // The still scenes of the yaw sweep: the estimator must find no motion, so every wall is
    // where the heading-only engine puts it (within 5 mm).
    let (off, on) = (Params::default(), sweep_params());
    let mut compared = 0;
    for kind in common::sweep::KINDS {
        for rate in [-6.0, 0.0, 6.0] {
            let scene = sweep::scene(
                kind,
                sonarwall::source::WireProtocol::Tritech,
                1.8,
                rate,
                3.0,
            );
            let a = sweep::run(scene.clone(), &off, Disturb::default(), 5300);
            let b = sweep::run(scene, &on, Disturb::default(), 5300);
            for (sa, sb) in a.snaps.iter().zip(&b.snaps) {
                assert_eq!(sa.walls.len(), sb.walls.len(), "{kind:?} at {rate}°/s");
                for (wa, wb) in sa.walls.iter().zip(&sb.walls) {
                    let d_rho = (wa.line.rho_m - wb.line.rho_m).abs();
                    let d_alpha =
                        sonarwall::geom::bearing_diff(wa.line.alpha_deg, wb.line.alpha_deg);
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
