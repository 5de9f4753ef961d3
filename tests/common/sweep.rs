//! Ground-truth sweeps of the scan geometry: scenes written here (a rectangular room, an
//! octagonal cistern, a tunnel with a side opening), simulated ping by ping with the crate's
//! simulator, extracted once per scan, and judged against the simulator's truth.
#![allow(dead_code)]

use sonarwall::engine::params::TargetParams;
use sonarwall::engine::{Engine, Params, Snapshot};
use sonarwall::geom::{bearing_diff, wrap180};
use sonarwall::source::WireProtocol;
use sonarwall::source::feeder::Feeder;
use sonarwall::source::sim::truth::{MIN_BEAMS, TruthRevolution, simulate_with_truth};
use sonarwall::source::sim::{EchoModel, NavSpec, Rng, Scene, SonarSetup, WallSpec, Waypoint};
use sonarwall::source::{Event, Heading};

/// Accuracy every wall must meet.
pub const RHO_TOL_M: f64 = 0.10;
/// Accuracy of α.
pub const ALPHA_TOL_DEG: f64 = 2.0;

/// The three scenes of the sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// 9 m × 6 m room, the vehicle off-centre.
    Room,
    /// Octagonal cistern, apothem 3.5 m.
    Octagon,
    /// A 4 m wide tunnel with a 3 m opening to a side passage on its east wall.
    Tunnel,
}

/// Every scene kind.
pub const KINDS: [Kind; 3] = [Kind::Room, Kind::Octagon, Kind::Tunnel];

fn walls(kind: Kind) -> Vec<WallSpec> {
    let w = |points: Vec<[f64; 2]>, closed: bool| WallSpec {
        points,
        closed,
        roughness_m: 0.01,
        smooth: false,
    };
    match kind {
        Kind::Room => vec![w(
            vec![[3.5, -4.0], [3.5, 5.0], [-2.5, 5.0], [-2.5, -4.0]],
            true,
        )],
        Kind::Octagon => {
            // Apothem 3.5 m about (0.3, −0.2); face normals at 22.5° + k·45°.
            let r = 3.5 / (22.5f64).to_radians().cos();
            let c = [0.3, -0.2];
            let pts = (0..8)
                .map(|k| {
                    let a = (45.0 * k as f64).to_radians();
                    [c[0] + r * a.cos(), c[1] + r * a.sin()]
                })
                .collect();
            vec![w(pts, true)]
        }
        Kind::Tunnel => vec![
            // West wall, the south end, the east wall up to the opening, the side passage's
            // south wall; then its north wall, the east wall beyond the opening, the north end.
            w(
                vec![
                    [9.0, -2.0],
                    [-9.0, -2.0],
                    [-9.0, 2.0],
                    [1.0, 2.0],
                    [1.0, 7.0],
                    [4.0, 7.0],
                ],
                false,
            ),
            w(vec![[4.0, 7.0], [4.0, 2.0], [9.0, 2.0], [9.0, -2.0]], false),
        ],
    }
}

/// A scene of `kind`: the sonar at `step_deg` (Tritech) or in gradians (Ping360), the heading
/// held for one revolution, then turning at `yaw_dps` for `turn_revs` revolutions.
pub fn scene(
    kind: Kind,
    protocol: WireProtocol,
    step_deg: f64,
    yaw_dps: f64,
    turn_revs: f64,
) -> Scene {
    let rate = 20.0;
    let rev_s = 360.0 / step_deg / rate;
    let duration = rev_s * (1.0 + turn_revs) + 0.5 / rate;
    let h0 = 30.0;
    let range = if kind == Kind::Tunnel { 10.0 } else { 8.0 };
    Scene {
        name: format!("{kind:?}"),
        sonar: SonarSetup {
            protocol,
            range_m: range,
            bins: (range / 0.02) as usize,
            step_deg,
            sector_deg: None,
            ping_rate_hz: rate,
            gain: 1.0,
            beam_width_deg: 3.0,
        },
        walls: walls(kind),
        rocks: Vec::new(),
        trajectory: vec![
            Waypoint {
                t_s: 0.0,
                ne: [0.0, 0.0],
                heading_deg: h0,
            },
            Waypoint {
                t_s: rev_s,
                ne: [0.0, 0.0],
                heading_deg: h0,
            },
            Waypoint {
                t_s: duration + 1.0,
                ne: [0.0, 0.0],
                heading_deg: h0 + yaw_dps * (duration + 1.0 - rev_s),
            },
        ],
        duration_s: duration,
        nav: None,
        current_ne: [0.0; 2],
    }
}

/// The navigation the motion sweeps get: a dead reckoning at 5 Hz that travels 0.5 % too
/// far, with 1 cm of noise per fix, in a frame whose origin is nowhere near the scene's.
pub fn rough_nav() -> NavSpec {
    NavSpec {
        rate_hz: 5.0,
        noise_m: 0.01,
        scale_error: 0.005,
        origin_ne: [5_320.0, -1_780.0],
    }
}

/// A scene of `kind` at 1.8° steps (Tritech) the vehicle moves through for `revs` revolutions:
/// from `start_ne` at `velocity_ne` (m/s), heading `heading_deg`, turning at `yaw_dps` after
/// the first revolution (as the yaw sweeps do: a first look that covers the circle), with
/// [`rough_nav`].
pub fn moving(
    kind: Kind,
    start_ne: [f64; 2],
    velocity_ne: [f64; 2],
    heading_deg: f64,
    yaw_dps: f64,
    revs: f64,
) -> Scene {
    let mut s = scene(kind, WireProtocol::Tritech, 1.8, 0.0, revs - 1.0);
    let (rev_s, end) = (s.trajectory[1].t_s, s.duration_s + 1.0);
    let at = |t: f64| {
        [
            start_ne[0] + velocity_ne[0] * t,
            start_ne[1] + velocity_ne[1] * t,
        ]
    };
    s.trajectory = vec![
        Waypoint {
            t_s: 0.0,
            ne: start_ne,
            heading_deg,
        },
        Waypoint {
            t_s: rev_s,
            ne: at(rev_s),
            heading_deg,
        },
        Waypoint {
            t_s: end,
            ne: at(end),
            heading_deg: heading_deg + yaw_dps * (end - rev_s),
        },
    ];
    s.nav = Some(rough_nav());
    s
}

/// `scene` with the vehicle moving `travel_m` in a straight line along `direction_deg` over the
/// whole run, ending `end_m` along that line from where it stood (headings kept), and
/// [`rough_nav`].
pub fn with_motion(mut scene: Scene, travel_m: f64, direction_deg: f64, end_m: f64) -> Scene {
    let end = scene.duration_s;
    let (s, c) = direction_deg.to_radians().sin_cos();
    let v = travel_m / end;
    for w in &mut scene.trajectory {
        let d = v * w.t_s - travel_m + end_m;
        w.ne = [w.ne[0] + d * c, w.ne[1] + d * s];
    }
    scene.nav = Some(rough_nav());
    scene
}

/// Disturbances applied to the simulated stream.
#[derive(Debug, Clone, Copy, Default)]
pub struct Disturb {
    /// Fraction of pings dropped.
    pub drop: f64,
    /// Standard deviation of heading noise (deg).
    pub heading_noise_deg: f64,
    /// A navigation bug put in on purpose (the position check must see it).
    pub nav_fault: NavFault,
}

/// A navigation bug put into the fixes on their way to the feeder.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum NavFault {
    /// The fixes as recorded.
    #[default]
    None,
    /// Each fix carries the position of the one before it: a lag of one fix.
    LagOneFix,
    /// North runs the wrong way (mirrored about the first fix).
    FlipNorth,
    /// East runs the wrong way.
    FlipEast,
    /// The track 1 % too long (about the frame's origin).
    Scale1Pct,
}

/// Where the navigation puts the vehicle at `t_s` when it is right: the scene's waypoints
/// interpolated linearly (the test's own reading of the scene), in the navigation's frame
/// (its origin plus its scale error times the position), without its noise.
pub fn nav_truth(scene: &Scene, t_s: f64) -> Option<[f64; 2]> {
    let nav = scene.nav?;
    let tr = &scene.trajectory;
    let (first, last) = (tr.first()?, tr.last()?);
    let ne = if t_s <= first.t_s {
        first.ne
    } else if t_s >= last.t_s {
        last.ne
    } else {
        let i = tr.iter().position(|w| w.t_s > t_s)?;
        let (a, b) = (&tr[i - 1], &tr[i]);
        let f = (t_s - a.t_s) / (b.t_s - a.t_s);
        [
            a.ne[0] + (b.ne[0] - a.ne[0]) * f,
            a.ne[1] + (b.ne[1] - a.ne[1]) * f,
        ]
    };
    let k = 1.0 + nav.scale_error;
    Some([nav.origin_ne[0] + k * ne[0], nav.origin_ne[1] + k * ne[1]])
}

/// Puts `fault` into the fixes (see [`NavFault`]).
fn faulted(
    fixes: impl Iterator<Item = sonarwall::source::Nav>,
    fault: NavFault,
) -> Vec<sonarwall::source::Nav> {
    let fixes: Vec<_> = fixes.collect();
    let Some(first) = fixes.first().copied() else {
        return fixes;
    };
    (0..fixes.len())
        .map(|i| {
            let mut n = fixes[i];
            match fault {
                NavFault::None => {}
                NavFault::LagOneFix => {
                    let before = fixes[i.saturating_sub(1)];
                    (n.north_m, n.east_m) = (before.north_m, before.east_m);
                }
                NavFault::FlipNorth => n.north_m = 2.0 * first.north_m - n.north_m,
                NavFault::FlipEast => n.east_m = 2.0 * first.east_m - n.east_m,
                NavFault::Scale1Pct => (n.north_m, n.east_m) = (1.01 * n.north_m, 1.01 * n.east_m),
            }
            n
        })
        .collect()
}

/// Largest distance allowed between the engine's position and the navigation's truth (m):
/// 1 cm of noise per fix, averaged over a second's track.
pub const POSITION_TOL_M: f64 = 0.03;

/// One run: the truth at every revolution and the snapshot extracted at each.
pub struct Run {
    /// Truth per revolution.
    pub truth: Vec<TruthRevolution>,
    /// Snapshot after the truth's ping, per revolution.
    pub snaps: Vec<Snapshot>,
    /// The head's step (deg).
    pub step_deg: f64,
    /// Half the beam's width (deg).
    pub half_beam_deg: f64,
    /// Where the navigation puts the vehicle at each revolution's last ping when it is right
    /// ([`nav_truth`]); `None` without navigation.
    pub positions: Vec<Option<[f64; 2]>>,
}

/// Simulates a scene and extracts once per revolution (per-scan batch extraction).
pub fn run(scene: Scene, params: &Params, d: Disturb, seed: u64) -> Run {
    let sector = params.target.clone();
    let step_deg = scene.sonar.step_deg;
    let half_beam_deg = scene.sonar.beam_width_deg / 2.0;
    let nav_scene = scene.clone();
    let (events, truth) = simulate_with_truth(scene, EchoModel::default(), seed, &sector);
    let mut fixes = faulted(
        events.iter().filter_map(|e| match e {
            Event::Nav(n) => Some(*n),
            _ => None,
        }),
        d.nav_fault,
    )
    .into_iter();
    let mut engine = Engine::new(params.clone()).expect("valid params");
    let mut rng = Rng::new(seed ^ 0xD15);
    // The crate's one path from events to the engine: headings held, positions along the
    // navigation's track.
    let mut feeder = Feeder::new();
    let mut ping = 0u64;
    let mut snaps = Vec::new();
    let mut next = 0;
    for ev in &events {
        match ev {
            Event::Heading(h) => feeder.heading(Heading {
                time_s: h.time_s,
                degrees: h.degrees + d.heading_noise_deg * rng.gauss(),
            }),
            Event::Nav(_) => feeder.nav(fixes.next().expect("one fix each")),
            Event::Ping(p) => {
                let dropped = rng.uniform() < d.drop;
                let fed = feeder.ping(p);
                if !dropped {
                    engine.insert(&fed.ping_in(p)).expect("finite");
                }
                if next < truth.len() && truth[next].ping == ping {
                    snaps.push(engine.refresh().clone());
                    next += 1;
                }
                ping += 1;
            }
            Event::Skipped(_) | Event::Vehicle(_) => {}
        }
    }
    let positions = truth
        .iter()
        .map(|t| nav_truth(&nav_scene, t.time_s))
        .collect();
    Run {
        truth,
        snaps,
        step_deg,
        half_beam_deg,
        positions,
    }
}

fn near(rho: f64, alpha: f64, w_rho: f64, w_alpha: f64) -> bool {
    (rho - w_rho).abs() <= RHO_TOL_M && bearing_diff(alpha, w_alpha) <= ALPHA_TOL_DEG
}

/// Distinct physical lines of a truth revolution (collinear segments are one line), each with
/// the beams the echo model makes loud enough to hear that met it this revolution, and in all
/// revolutions so far (`seen`, per segment). Required walls follow from the truth alone: what
/// the engine's own detector found never excuses a missing wall.
fn lines(t: &TruthRevolution, seen: &[usize]) -> Vec<(f64, f64, usize, usize)> {
    let mut out: Vec<(f64, f64, usize, usize)> = Vec::new();
    for w in &t.walls {
        let total = seen.get(w.segment).copied().unwrap_or(0);
        match out
            .iter_mut()
            .find(|l| (l.0 - w.rho_m).abs() < 1e-6 && bearing_diff(l.1, w.alpha_deg) < 1e-6)
        {
            Some(l) => {
                l.2 += w.heard;
                l.3 += total;
            }
            None => out.push((w.rho_m, w.alpha_deg, w.heard, total)),
        }
    }
    out
}

/// The target sector's test, written here (both edges in; a sector whose minimum exceeds its
/// maximum wraps through ±180°), not the engine's.
fn in_sector(a: f64, p: &TargetParams) -> bool {
    let (lo, hi) = (p.sector_min_deg, p.sector_max_deg);
    if lo <= hi {
        lo <= a && a <= hi
    } else {
        a >= lo || a <= hi
    }
}

/// Arc a wall must be seen over to be required (deg): what [`MIN_BEAMS`] beams cover at the
/// Micron's default 1.8° step. At finer steps 12 beams can be a few centimetres of wall, which
/// no line fit can hold to 2°.
pub const MIN_ARC_DEG: f64 = 12.0 * 1.8;

/// True when a wall hit by `beams` beams of `step_deg` must be found.
pub fn required(beams: usize, step_deg: f64) -> bool {
    beams >= MIN_BEAMS && beams as f64 * step_deg >= MIN_ARC_DEG - 1e-9
}

/// Looser tolerance for walls the sonar saw too little of to be required (weak, oblique or
/// partly hidden): a wall reported there must still be that wall, not a phantom.
const LOOSE_RHO_M: f64 = 0.25;
const LOOSE_ALPHA_DEG: f64 = 5.0;

/// Distance from point `q` to the segment `ab` (m).
pub fn to_segment(q: [f64; 2], [a, b]: [[f64; 2]; 2]) -> f64 {
    let (dn, de) = (b[0] - a[0], b[1] - a[1]);
    let len2 = (dn * dn + de * de).max(1e-12);
    let u = (((q[0] - a[0]) * dn + (q[1] - a[1]) * de) / len2).clamp(0.0, 1.0);
    (q[0] - a[0] - u * dn).hypot(q[1] - a[1] - u * de)
}

/// Wall points of the snapshot within 0.15 m of the truth's segments on a line: what
/// Algorithm 1 actually found on that wall (not on others crossing its line).
fn detected(s: &Snapshot, t: &TruthRevolution, rho: f64, alpha: f64) -> usize {
    let segments: Vec<[[f64; 2]; 2]> = t
        .walls
        .iter()
        .filter(|w| (w.rho_m - rho).abs() < 1e-6 && bearing_diff(w.alpha_deg, alpha) < 1e-6)
        .map(|w| w.ends_ne)
        .collect();
    s.points
        .iter()
        .map(|p| s.point_ne(p))
        .filter(|&q| segments.iter().any(|&g| to_segment(q, g) <= 0.15))
        .count()
}

/// What is wrong with one extraction against its truth; empty when it is right. `seen` counts
/// beams per segment over every revolution so far (walls still buffered from earlier looks).
pub fn judge(
    t: &TruthRevolution,
    s: &Snapshot,
    seen: &[usize],
    sector: &TargetParams,
    (step_deg, half_beam_deg): (f64, f64),
) -> Vec<String> {
    let mut errs = Vec::new();
    let ls = lines(t, seen);
    let needed = |_rho: f64, _alpha: f64, heard: usize| required(heard, step_deg);
    let n_needed = ls.iter().filter(|l| needed(l.0, l.1, l.2)).count();
    if n_needed < 2 {
        errs.push(format!(
            "only {n_needed} walls seen well enough to judge: the scene is too weak"
        ));
    }
    for &(rho, alpha, beams, _) in &ls {
        if needed(rho, alpha, beams)
            && !s
                .walls
                .iter()
                .any(|w| near(rho, alpha, w.line.rho_m, w.line.alpha_deg))
        {
            errs.push(format!(
                "missing wall ({rho:.2} m, {alpha:.1}°, {beams} beams)"
            ));
        }
    }
    for w in &s.walls {
        let (wr, wa) = (w.line.rho_m, w.line.alpha_deg);
        let real = ls.iter().any(|l| {
            near(l.0, l.1, wr, wa)
                || (!needed(l.0, l.1, l.2)
                    && (l.0 - wr).abs() <= LOOSE_RHO_M
                    && bearing_diff(l.1, wa) <= LOOSE_ALPHA_DEG)
        });
        if !real {
            errs.push(format!(
                "false wall ({:.2} m, {:.1}°, {} points)",
                w.line.rho_m, w.line.alpha_deg, w.points
            ));
        }
    }
    errs.extend(
        s.walls
            .iter()
            .filter_map(|w| off_its_wall(t, w, half_beam_deg)),
    );
    for l in &ls {
        let n = s
            .walls
            .iter()
            .filter(|w| near(l.0, l.1, w.line.rho_m, w.line.alpha_deg))
            .count();
        if n > 1 {
            errs.push(format!(
                "{n} walls for the line ({:.2} m, {:.1}°)",
                l.0, l.1
            ));
        }
    }
    // The target: a real wall in the sector, and no wall the sonar saw well (required) in the
    // sector clearly nearer. A wall whose normal lies within 2° of a sector edge may count
    // either way.
    let ar = |a: f64| wrap180(a - t.heading_deg);
    let widened = |m: f64| TargetParams {
        sector_min_deg: sector.sector_min_deg + m,
        sector_max_deg: sector.sector_max_deg - m,
        switch_margin_m: 0.0,
    };
    let known_inner: Vec<_> = ls
        .iter()
        .filter(|l| required(l.3, step_deg) && in_sector(ar(l.1), &widened(ALPHA_TOL_DEG)))
        .collect();
    match s.target {
        Some(tg) => {
            let matched = ls.iter().find(|l| {
                in_sector(ar(l.1), &widened(-ALPHA_TOL_DEG))
                    && ((l.0 - tg.rho_m).abs() <= LOOSE_RHO_M
                        && bearing_diff(l.1, tg.alpha_deg) <= LOOSE_ALPHA_DEG)
            });
            match matched {
                None => errs.push(format!(
                    "target ({:.2} m, {:.1}°, {:+.1}° robot) is no wall in the sector",
                    tg.rho_m, tg.alpha_deg, tg.alpha_robot_deg
                )),
                Some(l) => {
                    if let Some(k) = known_inner.iter().find(|k| k.0 < l.0 - RHO_TOL_M) {
                        errs.push(format!(
                            "target ({:.2} m, {:.1}°) but the wall ({:.2} m, {:.1}°) is nearer",
                            tg.rho_m, tg.alpha_deg, k.0, k.1
                        ));
                    }
                }
            }
        }
        None => {
            if !known_inner.is_empty() {
                errs.push(format!(
                    "no target, but {} walls are in the sector",
                    known_inner.len()
                ));
            }
        }
    }
    errs
}

/// How far a wall's segment may stray from the truth's segments of its line (m), plus what
/// the beam's half-width spans at its range: its ends are its first and last points, placed
/// on the beam's centre while the echo came from its edge (3° beams: 0.24 m more at 9 m).
pub const END_TOL_M: f64 = 0.15;

/// Why a wall that matches a truth line is not where that line's segments are: a piece of one
/// of its segments (sampled every 5 cm) farther than [`END_TOL_M`] from every truth segment of
/// the line — an end past the wall's end, or a segment bridging an opening. `None` when every
/// piece lies on the wall, or when the wall matches no truth line (a false wall, judged above).
/// `half_beam_deg` is half the beam's width.
pub fn off_its_wall(
    t: &TruthRevolution,
    w: &sonarwall::engine::refit::Wall,
    half_beam_deg: f64,
) -> Option<String> {
    let spread = half_beam_deg.to_radians().tan();
    let segs: Vec<[[f64; 2]; 2]> = t
        .walls
        .iter()
        .filter(|tw| near(tw.rho_m, tw.alpha_deg, w.line.rho_m, w.line.alpha_deg))
        .map(|tw| tw.ends_ne)
        .collect();
    if segs.is_empty() {
        return None;
    }
    for seg in &w.segments {
        let (a, b) = (seg.start_ne, seg.end_ne);
        let n = (((b[0] - a[0]).hypot(b[1] - a[1]) / 0.05).ceil() as usize).clamp(1, 10_000);
        for k in 0..=n {
            let f = k as f64 / n as f64;
            let q = [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f];
            let d = segs
                .iter()
                .map(|sg| to_segment(q, *sg))
                .fold(f64::INFINITY, f64::min);
            if d > END_TOL_M + q[0].hypot(q[1]) * spread {
                return Some(format!(
                    "wall ({:.2} m, {:.1}°): its segment from ({:.2}, {:.2}) to ({:.2}, {:.2}) \
                     runs {d:.2} m off the wall at ({:.2}, {:.2})",
                    w.line.rho_m, w.line.alpha_deg, a[0], a[1], b[0], b[1], q[0], q[1]
                ));
            }
        }
    }
    None
}

/// Judges revolutions `revs` (indices into the run's truth) of a run; returns the failures
/// prefixed with `label`.
pub fn check(label: &str, r: &Run, revs: &[usize], sector: &TargetParams) -> Vec<String> {
    let step_deg = r.step_deg;
    let n_seg = r
        .truth
        .iter()
        .flat_map(|t| t.walls.iter().map(|w| w.segment + 1))
        .max()
        .unwrap_or(0);
    let mut seen = vec![0usize; n_seg];
    let mut out = Vec::new();
    // Every revolution asked for is judged: one the run never reached is a failure, not a pass.
    for &i in revs {
        if i >= r.truth.len().min(r.snaps.len()) {
            out.push(format!(
                "{label}: revolution {i} was asked for, but the run has {}",
                r.truth.len().min(r.snaps.len())
            ));
        }
    }
    for (i, (t, s)) in r.truth.iter().zip(&r.snaps).enumerate() {
        for w in &t.walls {
            seen[w.segment] += w.heard;
        }
        if revs.contains(&i) {
            let mut errs = judge(t, s, &seen, sector, (step_deg, r.half_beam_deg));
            if let Some(e) = position_error(r.positions.get(i).copied().flatten(), s) {
                errs.push(e);
            }
            for e in &errs {
                out.push(format!("{label}, revolution {i} (ping {}): {e}", t.ping));
            }
            if !errs.is_empty() {
                out.push(format!("    extracted: {}", describe(s)));
            }
        }
    }
    out
}

/// Why the engine's position at a judged revolution is not the navigation's truth (`None`
/// when it is within [`POSITION_TOL_M`], or when there is no navigation).
fn position_error(truth: Option<[f64; 2]>, s: &Snapshot) -> Option<String> {
    let t = truth?;
    let Some(p) = s.position_ne else {
        return Some("no position, with navigation".into());
    };
    let d = (p[0] - t[0]).hypot(p[1] - t[1]);
    (d > POSITION_TOL_M).then(|| {
        format!(
            "position {d:.3} m off the navigation's truth (engine {:.3} N {:.3} E, truth {:.3} N {:.3} E)",
            p[0], p[1], t[0], t[1]
        )
    })
}

/// The walls and target of a snapshot, for failure messages.
pub fn describe(s: &Snapshot) -> String {
    let walls: Vec<String> = s
        .walls
        .iter()
        .map(|w| {
            format!(
                "#{} ({:.2} m, {:.1}°, {} pts, {} seg, {:.0}–{:.0}°)",
                w.id,
                w.line.rho_m,
                w.line.alpha_deg,
                w.points,
                w.segments.len(),
                w.start_deg,
                w.end_deg
            )
        })
        .collect();
    let target = s
        .target
        .map(|t| format!("#{} ({:.2} m, {:.1}°)", t.id, t.rho_m, t.alpha_deg))
        .unwrap_or_else(|| "none".into());
    format!("{}; target {target}", walls.join(" "))
}

/// The signed errors (Δρ m, Δα deg) of every wall that matches a truth line (within the
/// tolerances), over revolutions `revs` of a run.
fn matched_errors<'a>(r: &'a Run, revs: &'a [usize]) -> impl Iterator<Item = (f64, f64)> + 'a {
    r.truth
        .iter()
        .zip(&r.snaps)
        .enumerate()
        .filter(move |(i, _)| revs.contains(i))
        .flat_map(|(_, (t, s))| {
            s.walls.iter().filter_map(move |w| {
                let tw = t
                    .walls
                    .iter()
                    .find(|tw| near(tw.rho_m, tw.alpha_deg, w.line.rho_m, w.line.alpha_deg))?;
                Some((
                    w.line.rho_m - tw.rho_m,
                    wrap180(w.line.alpha_deg - tw.alpha_deg),
                ))
            })
        })
}

/// Errors of the walls that match a truth line (within the tolerances), over the judged
/// revolutions: (Σ Δρ², Σ Δα², count).
pub fn wall_errors(r: &Run, revs: &[usize]) -> (f64, f64, usize) {
    matched_errors(r, revs).fold((0.0, 0.0, 0), |acc, (dr, da)| {
        (acc.0 + dr * dr, acc.1 + da * da, acc.2 + 1)
    })
}

/// Signed errors of the walls that match a truth line, over judged revolutions: a bias shows in
/// the mean, scatter in the RMS.
#[derive(Debug, Default, Clone, Copy)]
pub struct Errors {
    /// Walls matched.
    pub n: usize,
    rho: (f64, f64),
    alpha: (f64, f64),
}

impl Errors {
    /// Adds the matched walls of revolutions `revs` of a run.
    pub fn add(&mut self, r: &Run, revs: &[usize]) {
        for (dr, da) in matched_errors(r, revs) {
            self.n += 1;
            self.rho = (self.rho.0 + dr, self.rho.1 + dr * dr);
            self.alpha = (self.alpha.0 + da, self.alpha.1 + da * da);
        }
    }
    /// Mean and RMS of ρ errors (m).
    pub fn rho_m(&self) -> (f64, f64) {
        let n = self.n.max(1) as f64;
        (self.rho.0 / n, (self.rho.1 / n).sqrt())
    }
    /// Mean and RMS of α errors (deg).
    pub fn alpha_deg(&self) -> (f64, f64) {
        let n = self.n.max(1) as f64;
        (self.alpha.0 / n, (self.alpha.1 / n).sqrt())
    }
}

/// Bounds on a sweep's errors: the measured figures with a margin (README, accuracy).
#[derive(Debug, Clone, Copy)]
pub struct Bounds {
    /// |mean ρ error| (m).
    pub rho_bias_m: f64,
    /// RMS ρ error (m).
    pub rho_rms_m: f64,
    /// |mean α error| (deg).
    pub alpha_bias_deg: f64,
    /// RMS α error (deg).
    pub alpha_rms_deg: f64,
}

/// A sweep being judged: its failures, runs, judged revolutions and errors.
#[derive(Debug, Default)]
pub struct Sweep {
    fails: Vec<String>,
    runs: usize,
    judged: usize,
    /// Runs that failed as a recorded known limitation.
    known: usize,
    errors: Errors,
}

impl Sweep {
    /// Judges revolutions `revs` of one run.
    pub fn judge(&mut self, label: &str, r: &Run, revs: &[usize], sector: &TargetParams) {
        self.fails.extend(check(label, r, revs, sector));
        self.runs += 1;
        self.judged += revs.len();
        self.errors.add(r, revs);
    }
    /// The failures so far.
    pub fn failures(&self) -> &[String] {
        &self.fails
    }
    /// Prints what was judged and the errors, then fails on any failure or bound exceeded.
    pub fn finish(self, name: &str, b: Bounds) {
        let (rm, rr) = self.errors.rho_m();
        let (am, ar) = self.errors.alpha_deg();
        let line = format!(
            "{name}: {} runs ({} known limitations), {} revolutions judged, {} walls matched; \
             ρ error mean {:+.4} m, RMS {:.4} m; α error mean {:+.3}°, RMS {:.3}°",
            self.runs, self.known, self.judged, self.errors.n, rm, rr, am, ar
        );
        eprintln!("{line}");
        let mut fails = self.fails;
        if self.errors.n == 0 {
            fails.push(format!("{name}: no wall matched"));
        }
        for (what, v, bound) in [
            ("|mean ρ error| (m)", rm.abs(), b.rho_bias_m),
            ("RMS ρ error (m)", rr, b.rho_rms_m),
            ("|mean α error| (°)", am.abs(), b.alpha_bias_deg),
            ("RMS α error (°)", ar, b.alpha_rms_deg),
        ] {
            if v > bound {
                fails.push(format!("{name}: {what} {v:.4} exceeds {bound}"));
            }
        }
        report(&fails, self.runs);
    }
}

/// Yaw rates of the noisy sweep (°/s).
pub const NOISY_RATES: [f64; 5] = [-12.0, -4.5, 0.0, 4.5, 12.0];
/// Head steps of the noisy sweep (deg).
pub const NOISY_STEPS: [f64; 2] = [0.9, 1.8];
/// The noisy sweep's disturbance: 2 % of pings dropped, 0.5° of heading noise.
pub const NOISY: Disturb = Disturb {
    drop: 0.02,
    heading_noise_deg: 0.5,
    nav_fault: NavFault::None,
};

/// Runs of the noisy sweep known to fail (scene, yaw rate, step, seed, and the failures it
/// makes): a limitation recorded, not hidden. Each still fails as recorded and in no other way
/// (a fix must remove it from here), and no other run may. Nine
/// of the 630 runs (seeds 900–904 in the debug suite, 20 seeds per configuration in release):
/// - the tunnel's side-passage far wall (4.0 m, 0°), met obliquely (27°–60° off its normal)
///   by 16–44 beams, comes out 0.10–0.17 m and 2–3.7° off (or split) when 0.5° of heading
///   noise lands on those beams;
/// - Octagon at +12°/s, 0.9°, seed 7412: a false wall (4.01 m, 327°) of 7 points.
pub const KNOWN_NOISY_FAILURES: &[(Kind, f64, f64, u64, &[Expected])] = &[
    (Kind::Tunnel, 4.5, 1.8, 903, FAR_WALL),
    (
        Kind::Octagon,
        12.0,
        0.9,
        7412,
        &[("false wall", 4.01, 327.3)],
    ),
    (Kind::Tunnel, 0.0, 1.8, 7215, FAR_WALL),
    (Kind::Tunnel, 12.0, 0.9, 7405, FAR_WALL),
    (Kind::Tunnel, 12.0, 0.9, 7417, FAR_WALL),
    (Kind::Tunnel, 12.0, 1.8, 7401, FAR_WALL),
    (Kind::Tunnel, 12.0, 1.8, 7415, &[("missing wall", 4.0, 0.0)]),
    (
        Kind::Tunnel,
        4.5,
        0.9,
        7311,
        &[("missing wall", 4.0, 0.0), ("false wall", 3.9, 358.4)],
    ),
    (Kind::Tunnel, -4.5, 0.9, 7113, FAR_WALL),
];

/// The tunnel's side-passage far wall (ρ 4 m, α 0°) pulled off by the heading noise: missing
/// where it is, and a false wall 0.1–0.17 m and 2–3.7° beside it.
const FAR_WALL: &[Expected] = &[("missing wall", 4.0, 0.0), ("false wall", 4.1, 2.5)];

/// One run of the noisy sweep, judged into `sw`. A run in [`KNOWN_NOISY_FAILURES`] must fail as
/// recorded there and in no other way; its walls that do match count in the errors all the same.
pub fn noisy_run(sw: &mut Sweep, kind: Kind, rate: f64, step: f64, seed: u64) {
    let p = Params::default();
    let scene = scene(kind, WireProtocol::Tritech, step, rate, 3.0);
    let r = run(scene, &p, NOISY, seed);
    let label = format!("{kind:?} at {rate:+.1}°/s, {step}° steps, noisy, seed {seed}");
    let known = KNOWN_NOISY_FAILURES
        .iter()
        .find(|&&(k, r, s, n, _)| (k, r, s, n) == (kind, rate, step, seed));
    if let Some(&(.., expected)) = known {
        let errs = check(&label, &r, &[1, 3], &p.target);
        sw.fails.extend(
            unexpected(&errs, expected)
                .into_iter()
                .map(|e| format!("{label} (on KNOWN_NOISY_FAILURES): {e}")),
        );
        sw.runs += 1;
        sw.judged += 2;
        sw.known += 1;
        sw.errors.add(&r, &[1, 3]);
        return;
    }
    sw.judge(&label, &r, &[1, 3], &p.target);
}

/// The head steps every sweep is run at: Tritech 0.225°–3.6° and Ping360 1, 2 and 4 gradians.
pub const HEAD_STEPS: [(WireProtocol, f64); 8] = [
    (WireProtocol::Tritech, 0.225),
    (WireProtocol::Tritech, 0.45),
    (WireProtocol::Tritech, 0.9),
    (WireProtocol::Tritech, 1.8),
    (WireProtocol::Tritech, 3.6),
    (WireProtocol::Ping360, 0.9),
    (WireProtocol::Ping360, 1.8),
    (WireProtocol::Ping360, 3.6),
];

/// A recorded failure of a known limitation: its kind ("missing wall", "false wall", …) and the
/// wall it names (ρ m, α deg).
pub type Expected = (&'static str, f64, f64);

/// The kind and wall of one failure line of [`check`] ("…: false wall (1.53 m, 171.3°, …").
fn failure_of(line: &str) -> Option<(&str, f64, f64)> {
    let (_, rest) = line.rsplit_once("): ")?;
    let (kind, wall) = rest.split_once(" (")?;
    let mut parts = wall.split(", ");
    let rho = parts.next()?.strip_suffix(" m")?.parse().ok()?;
    let alpha = parts
        .next()?
        .trim_end_matches(')')
        .strip_suffix('°')?
        .parse()
        .ok()?;
    Some((kind, rho, alpha))
}

/// What is wrong with a known limitation's failures `errs` against the recorded `expected`:
/// a failure not recorded (another kind, another wall: a new regression inside a listed case),
/// a recorded one that no longer happens, or none at all (it passes now: take it off the list).
/// Walls match within the sweep's tolerances.
pub fn unexpected(errs: &[String], expected: &[Expected]) -> Vec<String> {
    let got: Vec<&String> = errs.iter().filter(|e| !e.starts_with("    ")).collect();
    if got.is_empty() {
        return vec!["passes now: take it off the list".into()];
    }
    let same =
        |(k, r, a): (&str, f64, f64), (ek, er, ea): &Expected| k == *ek && near(r, a, *er, *ea);
    let mut out: Vec<String> = got
        .iter()
        .filter(|e| failure_of(e).is_none_or(|f| !expected.iter().any(|x| same(f, x))))
        .map(|e| format!("not the recorded failure: {e}"))
        .collect();
    for x in expected {
        if !got
            .iter()
            .any(|e| failure_of(e).is_some_and(|f| same(f, x)))
        {
            out.push(format!(
                "the recorded {} ({} m, {}°) no longer happens",
                x.0, x.1, x.2
            ));
        }
    }
    out
}

/// Fails with the first 25 failures of a sweep of `runs` runs, when there are any.
pub fn report(fails: &[String], runs: usize) {
    assert!(
        fails.is_empty(),
        "{} failures over {runs} runs:\n{}",
        fails.len(),
        fails
            .iter()
            .take(25)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}
