//! Closed-loop wall-following runs judged from the scene's own polylines: the test's geometry,
//! not the engine's nor the runner's.

use sonarwall::control::wall_follow::{FollowParams, Side};
use sonarwall::runtime::closed_loop::{Faults, FollowRun, run_follow};
use sonarwall::source::sim::Scene;
use sonarwall::source::sim::follow_scenes::follow_scene;

/// What a run did, measured by the test.
#[derive(Debug, Clone)]
pub struct Judged {
    /// RMS of the distance to the followed wall less the set distance, over the judged steps.
    pub rms_m: f64,
    /// Largest such error.
    pub max_m: f64,
    /// Nearest the vehicle came to any wall or rock.
    pub closest_m: f64,
    /// Straight-line steps summed.
    pub travelled_m: f64,
    /// Net turn (deg, clockwise positive).
    pub turned_deg: f64,
    /// Where the run ended: the distance to the nearest wall straight ahead, when within 10 m.
    pub ahead_at_end_m: Option<f64>,
    /// Stops the runner reported (time, why).
    pub stops: Vec<(f64, String)>,
}

/// Every straight piece of the scene's walls and its rocks (as 16-gons): (a, b, is a wall).
fn pieces(scene: &Scene) -> Vec<([f64; 2], [f64; 2], bool)> {
    let mut v = Vec::new();
    for w in &scene.walls {
        let n = w.points.len();
        let m = if w.closed { n } else { n - 1 };
        for i in 0..m {
            v.push((w.points[i], w.points[(i + 1) % n], true));
        }
    }
    for r in &scene.rocks {
        for k in 0..16 {
            let at = |k: usize| {
                let t = k as f64 * std::f64::consts::TAU / 16.0;
                [
                    r.center[0] + r.radius_m * t.cos(),
                    r.center[1] + r.radius_m * t.sin(),
                ]
            };
            v.push((at(k), at(k + 1), false));
        }
    }
    v
}

/// The nearest point of segment a–b to p, as an offset from p.
fn offset(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * d[0] - p[0], a[1] + t * d[1] - p[1]]
}

/// The follow scene `name` for `side` (mirrored for the left), with `current_ne`.
pub fn scene(name: &str, side: Side, current_ne: [f64; 2]) -> Scene {
    let mut s = follow_scene(name, side == Side::Left).expect("follow scene");
    s.current_ne = current_ne;
    s
}

/// Runs `scene` following `side` with `seed` and `faults`, judged by the test's geometry: the
/// distance error is the distance to the nearest wall point on the followed side within 30°
/// of abeam, judged after 10 s and where such a point is within 2 m.
pub fn judge(scene: Scene, side: Side, seed: u64, faults: Faults, nav: bool) -> Judged {
    let follow = FollowParams {
        side,
        ..FollowParams::default()
    };
    let mut run = FollowRun::new(scene, follow);
    run.seed = seed;
    run.faults = faults;
    run.nav = nav;
    if !nav {
        run.params.motion.source = sonarwall::engine::params::MotionChoice::Sweep;
    }
    judge_run(&run)
}

/// As [`judge`], for a run made by the caller (the commands through MAVLink, say).
pub fn judge_run(run: &FollowRun) -> Judged {
    let side = run.follow.side;
    let segs = pieces(&run.scene);
    let sign = if side == Side::Left { -1.0 } else { 1.0 };
    let (mut sq, mut n, mut max) = (0.0, 0usize, 0.0_f64);
    let mut closest = f64::INFINITY;
    let mut last: Option<([f64; 2], f64)> = None;
    let (mut travelled, mut turned) = (0.0, 0.0);
    let summary = run_follow(run, |_, step| {
        let p = step.true_ne;
        let h = step.true_heading_deg;
        let mut beside = f64::INFINITY;
        for &(a, b, wall) in &segs {
            let o = offset(p, a, b);
            let d = o[0].hypot(o[1]);
            closest = closest.min(d);
            let rel = (o[1].atan2(o[0]).to_degrees() - h + 540.0).rem_euclid(360.0) - 180.0;
            if wall && (rel - sign * 90.0).abs() <= 30.0 {
                beside = beside.min(d);
            }
        }
        let turning = step.output.angle_error_deg.is_none_or(|a| a.abs() >= 30.0);
        if step.t_s >= 10.0 && beside <= 2.0 && !turning {
            let e = beside - 1.0;
            sq += e * e;
            n += 1;
            max = max.max(e.abs());
        }
        if let Some((q, g)) = last {
            travelled += (p[0] - q[0]).hypot(p[1] - q[1]);
            turned += (h - g + 540.0).rem_euclid(360.0) - 180.0;
        }
        last = Some((p, h));
        Ok(())
    })
    .expect("run");
    let ahead_at_end_m = last.and_then(|(p, h)| {
        let (s, c) = h.to_radians().sin_cos();
        segs.iter()
            .filter_map(|&(a, b, _)| {
                // Ray p + t (c, s) against a–b.
                let d = [b[0] - a[0], b[1] - a[1]];
                let den = c * d[1] - s * d[0];
                if den.abs() < 1e-12 {
                    return None;
                }
                let q = [a[0] - p[0], a[1] - p[1]];
                let t = (q[0] * d[1] - q[1] * d[0]) / den;
                let u = (q[0] * s - q[1] * c) / den;
                (t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
            })
            .min_by(f64::total_cmp)
            .filter(|t| *t <= 10.0)
    });
    Judged {
        rms_m: if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        },
        max_m: max,
        closest_m: closest,
        travelled_m: travelled,
        turned_deg: turned,
        ahead_at_end_m,
        stops: summary
            .stops
            .iter()
            .map(|s| (s.t_s, s.why.clone()))
            .collect(),
    }
}
