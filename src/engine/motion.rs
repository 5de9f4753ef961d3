//! Motion from the sweep: the vehicle's velocity over the ground estimated from the wall echoes
//! alone, for vehicles with a compass and no navigation (beyond the paper, which assumes the
//! vehicle stands still).
//!
//! The walls are still while the vehicle moves. Each echo of the last `window_revs`
//! revolutions is placed at the vehicle's position at its ping along a constant-velocity track
//! ending at the vehicle now, `x = v τ + r` (τ ≤ 0 the echo's age, r its range along its global
//! bearing), and the velocity is the one that puts the echoes of each wall on one line. The
//! residual `n·x − ρ` of an echo against its wall (n the wall's normal) is linear in v and in
//! the wall's ρ and α, so a few reweighted Gauss–Newton rounds solve it, with each echo
//! associated again to the nearest wall every round. The walls' ρ and α are eliminated (a
//! Schur complement); what remains, the information on v, says what is observable: along a
//! straight tunnel, motion along the walls moves no echo off its wall, so that axis carries
//! no information and is reported unobservable, and the estimate along it is still (zero), not
//! invented. An end wall, an opening, a corner or a boulder makes it observable.
//!
//! Echoes of two revolutions see every wall twice, a revolution apart, which is what makes the
//! motion across a wall observable: within one pass a wall's own tilt absorbs it. The estimate
//! is a whole-window solve (not a filter that counts the same echoes again at every update),
//! blended with a still prior of `prior_sigma_mps`, capped at `max_speed_mps`; a velocity not
//! significantly different from zero is reported as still, so a still vehicle never looks
//! moving. Pure and deterministic: no I/O, no clock.

use std::collections::VecDeque;

use super::params::MotionParams;

/// One wall echo kept for the estimator: when, how far and along which global bearing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Echo {
    /// Ping time (s).
    pub time_s: f64,
    /// Range of the wall bin (m).
    pub range_m: f64,
    /// Global bearing of the ping (deg).
    pub bearing_deg: f64,
}

/// A wall as the estimator starts from: its line as the vehicle sees it now (n·x = ρ, n =
/// (cos α, sin α) in north, east) and its ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallGuess {
    /// Distance of the line from the vehicle (m).
    pub rho_m: f64,
    /// Direction of its normal (rad, clockwise from north).
    pub alpha_rad: f64,
    /// One end (north, east; m).
    pub start_ne: [f64; 2],
    /// The other end.
    pub end_ne: [f64; 2],
    /// Mean time of the echoes the wall was fitted from, relative to now (s, ≤ 0): the pivot
    /// the wall turns about when the track's velocity changes.
    pub mean_age_s: f64,
}

/// Where the vehicle's motion comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionSource {
    /// The vehicle is taken to stand still (the paper's assumption).
    #[default]
    None,
    /// Positions from a navigation source (DVL, autopilot).
    Nav,
    /// Velocity estimated from the sweep itself.
    Sweep,
}

impl MotionSource {
    /// Its name in outputs and on screen.
    pub fn name(self) -> &'static str {
        match self {
            MotionSource::None => "none",
            MotionSource::Nav => "nav",
            MotionSource::Sweep => "sweep",
        }
    }
}

/// The estimate of one solve: the velocity, how sure it is, and along which axes the walls
/// showed it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionEstimate {
    /// Velocity over the ground (north, east; m/s).
    pub velocity_ne: [f64; 2],
    /// Its covariance ((m/s)²), north–east.
    pub covariance: [[f64; 2]; 2],
    /// The principal axes of the walls' information: unit direction (north, east), σ of the
    /// velocity along it (m/s) and whether the walls observe it (σ ≤ `observable_sigma_mps`).
    pub axes: [Axis; 2],
    /// Echoes on a wall in the solve.
    pub echoes: usize,
    /// Walls that took part.
    pub walls: usize,
    /// The velocity differs significantly from zero.
    pub moving: bool,
}

/// One principal axis of the velocity's information.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Axis {
    /// Unit direction (north, east).
    pub dir_ne: [f64; 2],
    /// σ of the velocity along it (m/s).
    pub sigma_mps: f64,
    /// The walls show the motion along it.
    pub observable: bool,
}

impl MotionEstimate {
    /// σ of the velocity's north and east components (m/s).
    pub fn sigma_ne(&self) -> [f64; 2] {
        [self.covariance[0][0].sqrt(), self.covariance[1][1].sqrt()]
    }

    /// How many axes the walls observe (0, 1 or 2).
    pub fn observable_axes(&self) -> usize {
        self.axes.iter().filter(|a| a.observable).count()
    }

    /// "both", "one axis" or "none", for status lines.
    pub fn observability(&self) -> &'static str {
        match self.observable_axes() {
            2 => "both axes",
            1 => "one axis",
            _ => "unobservable",
        }
    }

    /// Speed (m/s).
    pub fn speed_mps(&self) -> f64 {
        self.velocity_ne[0].hypot(self.velocity_ne[1])
    }
}

/// Gauss–Newton rounds per solve.
const ROUNDS: usize = 5;
/// Fewest echoes older than the buffer before the velocity is solved at all.
const MIN_OLD_ECHOES: usize = 2 * MIN_WALL_ECHOES;
/// Fewest echoes a wall needs to take part (its ρ and α take two).
const MIN_WALL_ECHOES: usize = 6;
/// Smallest residual scale (m): about a bin of a short range.
const MIN_SIGMA_M: f64 = 0.01;
/// Largest velocity change one round may make (m/s).
const MAX_ROUND_STEP_MPS: f64 = 0.5;
/// How far beyond a wall's ends an echo may still be its (m).
const END_MARGIN_M: f64 = 0.5;
/// Squared Mahalanobis distance from zero above which a still vehicle starts moving, and
/// below which a moving one stops (χ² with 2 degrees of freedom: p ≈ 0.002 and 0.05).
const START_MOVING_D2: f64 = 12.0;
const STOP_MOVING_D2: f64 = 6.0;
/// A solve moves the velocity far only when the revolutions agree better by this factor
/// (its match score times this exceeds the score at the track's velocity, plus
/// [`MIN_SCORE_GAIN`]): a converged estimate is not given up for a near tie.
const SWITCH_SHARE: f64 = 0.9;
/// The least gain in match score (echoes' worth) that moves the velocity far.
const MIN_SCORE_GAIN: f64 = 3.0;
/// The residuals of neighbouring echoes on a rough wall are not independent; the velocity's
/// covariance is the least-squares one times this.
const CORRELATION_INFLATION: f64 = 4.0;

/// The echoes the estimator keeps: those of the last window.
#[derive(Debug, Clone, Default)]
pub struct EchoHistory {
    echoes: VecDeque<Echo>,
}

impl EchoHistory {
    /// Adds the echo of the newest ping.
    pub fn push(&mut self, e: Echo) {
        self.echoes.push_back(e);
    }

    /// Forgets echoes older than `oldest_s`.
    pub fn trim(&mut self, oldest_s: f64) {
        while self.echoes.front().is_some_and(|e| e.time_s < oldest_s) {
            self.echoes.pop_front();
        }
    }

    /// Forgets every echo.
    pub fn clear(&mut self) {
        self.echoes.clear();
    }

    /// Echoes kept.
    pub fn len(&self) -> usize {
        self.echoes.len()
    }

    /// True when no echo is kept.
    pub fn is_empty(&self) -> bool {
        self.echoes.is_empty()
    }

    /// The echoes, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &Echo> {
        self.echoes.iter()
    }
}

/// One echo in the solve: its age (s, ≤ 0) and its offset from the vehicle at its ping.
#[derive(Debug, Clone, Copy)]
struct Placed {
    tau: f64,
    r: [f64; 2],
}

/// Per-wall sums of one round: the normal equations' blocks for (δv; δρ, δα).
#[derive(Debug, Clone, Copy, Default)]
struct WallSums {
    hvv: [[f64; 2]; 2],
    hvb: [[f64; 2]; 2],
    hbb: [[f64; 2]; 2],
    gv: [f64; 2],
    gb: [f64; 2],
    n: usize,
}

/// What one Gauss–Newton solve found.
#[derive(Debug, Clone, Copy)]
struct Solve {
    /// The velocity (north, east; m/s).
    v: [f64; 2],
    /// Its information matrix (1/(m/s)²).
    info: [[f64; 2]; 2],
    /// Echoes on a wall that took part.
    echoes: usize,
    /// Walls that took part.
    walls: usize,
}

/// The velocity the echoes' walls imply, starting from `v0` (the track the walls were fitted
/// along), with its information matrix. `None` when no wall has enough echoes.
fn gauss_newton(
    echoes: &[Placed],
    walls: &[WallGuess],
    v0: [f64; 2],
    gate_m: f64,
) -> Option<Solve> {
    let mut v = v0;
    let mut lines: Vec<(f64, f64)> = walls.iter().map(|w| (w.rho_m, w.alpha_rad)).collect();
    let mut sigma = gate_m / 3.0;
    let mut sums = vec![WallSums::default(); walls.len()];
    let mut info = [[0.0; 2]; 2];
    let (mut used_echoes, mut used_walls) = (0, 0);
    for _ in 0..ROUNDS {
        sums.iter_mut().for_each(|s| *s = WallSums::default());
        let (mut sq, mut wsum) = (0.0, 0.0);
        for e in echoes {
            let x = [v[0] * e.tau + e.r[0], v[1] * e.tau + e.r[1]];
            // The walls' ends are where the buffer's echoes reached; an older echo on the
            // track lies as far beyond them as the vehicle moved since.
            let reach = END_MARGIN_M + v[0].hypot(v[1]) * e.tau.abs();
            let Some((j, res, along)) = nearest_wall(x, walls, &lines, gate_m, reach) else {
                continue;
            };
            let k = 2.0 * sigma;
            let w = if res.abs() <= k { 1.0 } else { k / res.abs() };
            let (c, s) = (lines[j].1.cos(), lines[j].1.sin());
            let a = [c * e.tau, s * e.tau];
            let b = [-1.0, along];
            let ws = &mut sums[j];
            for r in 0..2 {
                for q in 0..2 {
                    ws.hvv[r][q] += w * a[r] * a[q];
                    ws.hvb[r][q] += w * a[r] * b[q];
                    ws.hbb[r][q] += w * b[r] * b[q];
                }
                ws.gv[r] += w * a[r] * res;
                ws.gb[r] += w * b[r] * res;
            }
            ws.n += 1;
            sq += w * res * res;
            wsum += w;
        }
        let mut s_mat = [[0.0; 2]; 2];
        let mut g = [0.0; 2];
        let mut eliminated: Vec<Option<[[f64; 2]; 2]>> = Vec::with_capacity(walls.len());
        (used_echoes, used_walls) = (0, 0);
        for ws in &sums {
            let inv = (ws.n >= MIN_WALL_ECHOES).then(|| inverse(ws.hbb)).flatten();
            eliminated.push(inv);
            let Some(hbb_inv) = inv else { continue };
            // S += Hvv − Hvb Hbb⁻¹ Hbvᵀ; g += gv − Hvb Hbb⁻¹ gb.
            let m = mul(ws.hvb, hbb_inv);
            let red = mul(m, transpose(ws.hvb));
            let gred = apply(m, ws.gb);
            for r in 0..2 {
                for q in 0..2 {
                    s_mat[r][q] += ws.hvv[r][q] - red[r][q];
                }
                g[r] += ws.gv[r] - gred[r];
            }
            used_echoes += ws.n;
            used_walls += 1;
        }
        if used_walls == 0 {
            return None;
        }
        let params = 2 * used_walls + 2;
        sigma = if wsum > params as f64 {
            (sq / (wsum - params as f64)).sqrt().max(MIN_SIGMA_M)
        } else {
            MIN_SIGMA_M.max(sigma)
        };
        info = scale(s_mat, 1.0 / (sigma * sigma * CORRELATION_INFLATION));
        // A small ridge keeps an unobservable axis from taking a step.
        let ridge = 1e-9 * (s_mat[0][0] + s_mat[1][1]).max(1e-12);
        let reg = [
            [s_mat[0][0] + ridge, s_mat[0][1]],
            [s_mat[1][0], s_mat[1][1] + ridge],
        ];
        let Some(reg_inv) = inverse(reg) else { break };
        let mut dv = apply(reg_inv, [-g[0], -g[1]]);
        let step = dv[0].hypot(dv[1]);
        if !step.is_finite() {
            break;
        }
        if step > MAX_ROUND_STEP_MPS {
            dv = [
                dv[0] * MAX_ROUND_STEP_MPS / step,
                dv[1] * MAX_ROUND_STEP_MPS / step,
            ];
        }
        for ((ws, inv), line) in sums.iter().zip(&eliminated).zip(&mut lines) {
            let Some(hbb_inv) = inv else { continue };
            // δb = −Hbb⁻¹ (gb + Hvbᵀ δv).
            let hv = apply(transpose(ws.hvb), dv);
            let db = apply(*hbb_inv, [ws.gb[0] + hv[0], ws.gb[1] + hv[1]]);
            line.0 -= db[0];
            line.1 -= db[1];
        }
        v = [v[0] + dv[0], v[1] + dv[1]];
        if step < 1e-5 {
            break;
        }
    }
    Some(Solve {
        v,
        info,
        echoes: used_echoes,
        walls: used_walls,
    })
}

/// The wall an echo at `x` (from the vehicle now) lies on: the nearest line within `gate_m`
/// whose segment, stretched by `reach_m` at both ends, the echo falls beside; with the signed
/// residual and the echo's coordinate along the line.
fn nearest_wall(
    x: [f64; 2],
    walls: &[WallGuess],
    lines: &[(f64, f64)],
    gate_m: f64,
    reach_m: f64,
) -> Option<(usize, f64, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for (j, (w, &(rho, alpha))) in walls.iter().zip(lines).enumerate() {
        let (s, c) = alpha.sin_cos();
        let res = c * x[0] + s * x[1] - rho;
        if res.abs() > gate_m || best.is_some_and(|b| b.1.abs() <= res.abs()) {
            continue;
        }
        let along = -s * x[0] + c * x[1];
        let (a, b) = (
            -s * w.start_ne[0] + c * w.start_ne[1],
            -s * w.end_ne[0] + c * w.end_ne[1],
        );
        if along < a.min(b) - reach_m || along > a.max(b) + reach_m {
            continue;
        }
        best = Some((j, res, along));
    }
    best
}

/// Width of a bin of the coarse search's velocity histogram (m/s).
const COARSE_BIN_MPS: f64 = 0.01;
/// How far beyond a wall's ends the coarse search takes echoes (m): the velocity it looks for
/// moves them along the wall too.
const COARSE_END_MARGIN_M: f64 = 1.0;
/// Echoes closer in time than this to a wall's own echoes say little of its motion (s).
const COARSE_MIN_LEVER_S: f64 = 1.0;
/// Modes of the vote taken per wall: parallel walls a few metres apart make a second mode
/// where an old echo of one lands on the other.
const MODES_PER_WALL: usize = 3;
/// Bins between two modes of one wall.
const MODE_SEPARATION_BINS: usize = 5;

/// The coarse search: how far a better velocity moves each wall's echoes of the revolution
/// before the buffer's (older than `span_s`) and, from those, the velocity change. For wall j
/// with normal n, an old echo's residual is e = −δ (τ − τ̄) with δ = n·(v_true − v): every
/// echo votes for δ = −e/(τ − τ̄), and a mode of the votes is a candidate δ. Needed because
/// one revolution of a wrong velocity moves the old echoes far beyond any gate. Returns the
/// candidate velocity changes (north, east; m/s): every wall's strongest mode together, then
/// each wall's modes alone along its normal; empty when no wall gave a clear mode.
fn coarse_changes(
    echoes: &[Placed],
    walls: &[WallGuess],
    v: [f64; 2],
    span_s: f64,
    max_mps: f64,
) -> Vec<[f64; 2]> {
    let bins = (2.0 * max_mps / COARSE_BIN_MPS).ceil() as usize + 1;
    let mut votes = vec![0u32; bins];
    let mut info = [[0.0; 2]; 2];
    let mut rhs = [0.0; 2];
    let mut out = Vec::new();
    for w in walls {
        votes.iter_mut().for_each(|c| *c = 0);
        let (s, c) = w.alpha_rad.sin_cos();
        let (a, b) = (
            -s * w.start_ne[0] + c * w.start_ne[1],
            -s * w.end_ne[0] + c * w.end_ne[1],
        );
        for e in echoes.iter().filter(|e| e.tau < -span_s) {
            let x = [v[0] * e.tau + e.r[0], v[1] * e.tau + e.r[1]];
            let along = -s * x[0] + c * x[1];
            if along < a.min(b) - COARSE_END_MARGIN_M || along > a.max(b) + COARSE_END_MARGIN_M {
                continue;
            }
            let lever = e.tau - w.mean_age_s;
            if lever.abs() < COARSE_MIN_LEVER_S {
                continue;
            }
            let delta = -(c * x[0] + s * x[1] - w.rho_m) / lever;
            if delta.abs() <= max_mps {
                votes[((delta + max_mps) / COARSE_BIN_MPS).round() as usize] += 1;
            }
        }
        // The wall's strongest modes, each the densest three bins away from the ones before.
        let mut modes: Vec<(usize, u32)> = Vec::new();
        for _ in 0..MODES_PER_WALL {
            let Some((k, n)) = (1..bins.saturating_sub(1))
                .filter(|k| {
                    modes
                        .iter()
                        .all(|m| m.0.abs_diff(*k) > MODE_SEPARATION_BINS)
                })
                .map(|k| (k, votes[k - 1] + votes[k] + votes[k + 1]))
                .max_by_key(|&(k, n)| (n, std::cmp::Reverse(k.abs_diff(bins / 2))))
            else {
                break;
            };
            if (n as usize) < MIN_WALL_ECHOES {
                break;
            }
            modes.push((k, n));
        }
        for (rank, &(k, n)) in modes.iter().enumerate() {
            let delta = k as f64 * COARSE_BIN_MPS - max_mps;
            // Each mode alone, as a move along the wall's normal.
            out.push([delta * c, delta * s]);
            if rank == 0 {
                let weight = n as f64;
                for r in 0..2 {
                    let nr = [c, s][r];
                    rhs[r] += weight * nr * delta;
                    for q in 0..2 {
                        info[r][q] += weight * nr * [c, s][q];
                    }
                }
            }
        }
    }
    // Every wall's strongest mode together; an axis no wall faces takes no change.
    let ridge = 1e-3 * (info[0][0] + info[1][1]);
    if let Some(inv) = inverse([
        [info[0][0] + ridge, info[0][1]],
        [info[1][0], info[1][1] + ridge],
    ]) {
        out.insert(0, apply(inv, rhs));
    }
    out
}

/// `walls` as they are when the track's velocity changes by `dv`: each turns about its
/// echoes' mean time, so it moves by `dv · τ̄` (m).
fn moved_walls(walls: &[WallGuess], dv: [f64; 2]) -> Vec<WallGuess> {
    walls
        .iter()
        .map(|w| {
            let d = [dv[0] * w.mean_age_s, dv[1] * w.mean_age_s];
            let (s, c) = w.alpha_rad.sin_cos();
            WallGuess {
                rho_m: w.rho_m + c * d[0] + s * d[1],
                start_ne: [w.start_ne[0] + d[0], w.start_ne[1] + d[1]],
                end_ne: [w.end_ne[0] + d[0], w.end_ne[1] + d[1]],
                ..*w
            }
        })
        .collect()
}

/// Share of the echoes on the walls with both axes observed that locks the estimate on, and
/// below which a locked estimate is lost.
const LOCK_SHARE: f64 = 0.7;
const LOSE_LOCK_SHARE: f64 = 0.5;

/// A velocity change up to this is a refinement, taken on the solve's word (m/s); a larger one
/// must make the revolutions agree clearly better ([`SWITCH_SHARE`]).
const SMALL_STEP_MPS: f64 = 0.02;

/// How near a recent echo an old one must land to count as the same wall seen again (m).
const MATCH_TOL_M: f64 = 0.25;
/// The grid search's first pass: its tolerance (m), step (m/s) and reach from the track's
/// velocity (m/s). A tolerance of a metre keeps the peak of a revolution's lever (10–20 s)
/// wider than the step.
const GRID_TOL_M: f64 = 1.0;
const GRID_STEP_MPS: f64 = 0.05;
const GRID_REACH_MPS: f64 = 1.0;
/// Echoes the coarse pass looks at, at most.
const GRID_ECHOES: usize = 400;
/// The second pass: its step (m/s), over one first-pass step either side, at [`MATCH_TOL_M`].
const FINE_STEP_MPS: f64 = 0.01;

/// Widest bearing gap between two neighbouring recent pings that still draws a wall between
/// their echoes (deg), and the longest such piece of wall, at least (m) and as a share of its
/// range (a wall met at grazing incidence spreads neighbouring echoes far apart): beyond, the
/// spot is unknown.
const RAY_GAP_DEG: f64 = 6.0;
const RAY_PIECE_M: f64 = 1.0;
const RAY_PIECE_SHARE: f64 = 0.3;

/// How well the echoes of the two revolutions agree under velocity `v`, each echo placed along
/// `v`'s track: every echo older than `span_s` is held against the piece of wall the two
/// recent pings either side of it drew (their echoes, joined): on it (+ 1 − d²/tol², d the
/// distance from the piece's line, |d| < `tol_m`), in front of it, where those pings saw
/// through (−1: the old echo is misplaced), or behind it (0: hidden, unknown); where no recent
/// ping drew a wall it counts for nothing. A point-to-line scan match between the revolutions,
/// free of the walls the last extraction fitted along the old track and of the bias of
/// counting overlap. Returns each old echo's term in `terms`, NaN where it is unknown; two
/// velocities are compared over the echoes both can test ([`agreement`]). `recent` is scratch.
fn match_terms(
    echoes: &[Placed],
    v: [f64; 2],
    span_s: f64,
    tol_m: f64,
    recent: &mut Vec<(f64, [f64; 2], [f64; 2])>,
    terms: &mut Vec<f64>,
) {
    use crate::geom::bearing_of;
    recent.clear();
    recent.extend(echoes.iter().filter(|e| e.tau >= -span_s).map(|e| {
        let p = [v[0] * e.tau, v[1] * e.tau];
        (bearing_of(e.r), p, [p[0] + e.r[0], p[1] + e.r[1]])
    }));
    let n = recent.len();
    terms.clear();
    if n < 2 {
        terms.extend(echoes.iter().filter(|e| e.tau < -span_s).map(|_| f64::NAN));
        return;
    }
    recent.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let mid = recent
        .iter()
        .fold([0.0; 2], |s, r| [s[0] + r.1[0], s[1] + r.1[1]]);
    let mid = [mid[0] / n as f64, mid[1] / n as f64];
    let tol2 = tol_m * tol_m;
    for e in echoes.iter().filter(|e| e.tau < -span_s) {
        terms.push(f64::NAN);
        let x = [v[0] * e.tau + e.r[0], v[1] * e.tau + e.r[1]];
        // The pings either side of the echo's bearing from where the vehicle was at them:
        // found from the window's mean position, then again from the first pair's.
        let pair = |from: [f64; 2]| {
            let b = bearing_of([x[0] - from[0], x[1] - from[1]]);
            let k = recent.partition_point(|r| r.0 < b);
            (&recent[(k + n - 1) % n], &recent[k % n])
        };
        let (a, _) = pair(mid);
        let (a, c) = pair(a.1);
        let gap = crate::geom::wrap360(c.0 - a.0);
        let (h1, h2) = (a.2, c.2);
        let piece = [h2[0] - h1[0], h2[1] - h1[1]];
        let len = piece[0].hypot(piece[1]);
        let range = (h1[0] - a.1[0]).hypot(h1[1] - a.1[1]);
        if gap > RAY_GAP_DEG || len > RAY_PIECE_M.max(RAY_PIECE_SHARE * range) || len < 1e-9 {
            continue;
        }
        // Signed distance from the piece's line, positive away from the pings.
        let normal = [-piece[1] / len, piece[0] / len];
        let side = |q: [f64; 2]| (q[0] - h1[0]) * normal[0] + (q[1] - h1[1]) * normal[1];
        let sign = if side(a.1) > 0.0 { -1.0 } else { 1.0 };
        let d = sign * side(x);
        let term = if d * d < tol2 {
            1.0 - d * d / tol2
        } else if d < 0.0 {
            -1.0
        } else {
            0.0
        };
        if let Some(t) = terms.last_mut() {
            *t = term;
        }
    }
}

/// The match scores of two velocities over the old echoes both can test (their terms from
/// [`match_terms`]): what each makes of the same evidence.
fn agreement(a: &[f64], b: &[f64]) -> (f64, f64) {
    a.iter()
        .zip(b)
        .filter(|(x, y)| !x.is_nan() && !y.is_nan())
        .fold((0.0, 0.0), |(sa, sb), (x, y)| (sa + x, sb + y))
}

/// Scratch of the match between revolutions.
#[derive(Default)]
struct MatchScratch {
    recent: Vec<(f64, [f64; 2], [f64; 2])>,
}

impl MatchScratch {
    /// The terms of velocity `v` ([`match_terms`]).
    fn terms(&mut self, echoes: &[Placed], v: [f64; 2], span_s: f64, tol_m: f64) -> Vec<f64> {
        let mut out = Vec::new();
        match_terms(echoes, v, span_s, tol_m, &mut self.recent, &mut out);
        out
    }
}

/// The velocity that makes the two revolutions agree best, searched on a grid about `v0`
/// (coarse, then fine) within `max_mps`: how the estimator finds the motion from still, or
/// after a knock, when the echoes of a revolution ago lie metres from where the track puts
/// them. Ties go to the velocity nearer `v0` (along a straight tunnel every velocity along it
/// agrees as well as any other).
fn grid_search(echoes: &[Placed], v0: [f64; 2], span_s: f64, max_mps: f64) -> [f64; 2] {
    let mut scratch = MatchScratch::default();
    // The best so far: its terms, its distance from v0 and its velocity; each candidate is
    // held against it over the echoes both can test.
    let mut best: (Option<Vec<f64>>, f64, [f64; 2]) = (None, f64::INFINITY, v0);
    let mut consider =
        |echoes: &[Placed], v: [f64; 2], tol: f64, best: &mut (Option<Vec<f64>>, f64, [f64; 2])| {
            if v[0].hypot(v[1]) > max_mps {
                return;
            }
            let terms = scratch.terms(echoes, v, span_s, tol);
            let dist = (v[0] - v0[0]).hypot(v[1] - v0[1]);
            let better = best.0.as_ref().is_none_or(|b| {
                let (sc, sb) = agreement(&terms, b);
                sc > sb + 1e-9 || (sc > sb - 1e-9 && dist < best.1)
            });
            if better {
                *best = (Some(terms), dist, v);
            }
        };
    // The coarse pass on every k-th echo (at most [`GRID_ECHOES`]): its metre of tolerance
    // needs no more, and it is what the search costs.
    let k = echoes.len().div_ceil(GRID_ECHOES).max(1);
    let few: Vec<Placed> = echoes.iter().step_by(k).copied().collect();
    let n = (GRID_REACH_MPS / GRID_STEP_MPS).round() as i32;
    for i in -n..=n {
        for j in -n..=n {
            if i * i + j * j <= n * n {
                let v = [
                    v0[0] + i as f64 * GRID_STEP_MPS,
                    v0[1] + j as f64 * GRID_STEP_MPS,
                ];
                consider(&few, v, GRID_TOL_M, &mut best);
            }
        }
    }
    let centre = best.2;
    let mut fine: (Option<Vec<f64>>, f64, [f64; 2]) = (None, f64::INFINITY, centre);
    let m = (GRID_STEP_MPS / FINE_STEP_MPS).round() as i32;
    for i in -m..=m {
        for j in -m..=m {
            let v = [
                centre[0] + i as f64 * FINE_STEP_MPS,
                centre[1] + j as f64 * FINE_STEP_MPS,
            ];
            consider(echoes, v, MATCH_TOL_M, &mut fine);
        }
    }
    fine.2
}

/// Of the solve from the track's velocity `v0` (`here`) and the coarse search's, the one whose
/// velocity makes the two revolutions agree best ([`match_score`]) among those allowed: a
/// refinement of `v0`, or a move that raises the agreement at `v0` by a clear margin
/// ([`SWITCH_SHARE`]). Parallel walls make far moves that fit a few echoes to the wrong wall
/// as well as the right one; those are refused, and the answer is `v0` with the information
/// of `here`.
fn choose(
    here: Option<Solve>,
    coarse: &[Solve],
    v0: [f64; 2],
    echoes: &[Placed],
    span_s: f64,
) -> Option<Solve> {
    let mut scratch = MatchScratch::default();
    let baseline = scratch.terms(echoes, v0, span_s, MATCH_TOL_M);
    // Each candidate's gain over v0 on the echoes both can test.
    let gains = here.iter().chain(coarse).filter_map(|c| {
        let (sc, s0) = agreement(&scratch.terms(echoes, c.v, span_s, MATCH_TOL_M), &baseline);
        let step = (c.v[0] - v0[0]).hypot(c.v[1] - v0[1]);
        (step <= SMALL_STEP_MPS || sc * SWITCH_SHARE > s0 + MIN_SCORE_GAIN).then_some((*c, sc - s0))
    });
    let gains: Vec<(Solve, f64)> = gains.collect();
    let best = gains
        .into_iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c);
    best.or(here.map(|h| Solve { v: v0, ..h }))
}

/// The state the estimator carries from one solve to the next: whether the vehicle was moving
/// (for the hysteresis of the still test).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionMemory {
    /// The last solve found the vehicle moving.
    pub moving: bool,
    /// When the walls last observed both axes (s).
    pub observed_s: Option<f64>,
    /// The estimate is locked on: both axes observed with most echoes on the walls.
    pub locked: bool,
}

/// Solves for the vehicle's velocity at `now_s` from `history` against `walls` (fitted from
/// the echoes of the last `span_s`, the buffer), starting from the track's velocity `v0`: the
/// coarse search first, then Gauss–Newton. Returns `None` when no wall has enough echoes (the
/// caller falls back to still).
pub fn estimate(
    history: &EchoHistory,
    now_s: f64,
    span_s: f64,
    walls: &[WallGuess],
    v0: [f64; 2],
    p: &MotionParams,
    memory: &mut MotionMemory,
) -> Option<MotionEstimate> {
    let placed: Vec<Placed> = history
        .iter()
        .filter(|e| e.time_s <= now_s && e.range_m.is_finite() && e.bearing_deg.is_finite())
        .map(|e| {
            let (s, c) = e.bearing_deg.to_radians().sin_cos();
            Placed {
                tau: e.time_s - now_s,
                r: [e.range_m * c, e.range_m * s],
            }
        })
        .collect();
    // Gauss–Newton from the track's velocity and from the coarse search's ([`choose`]).
    // Until the echoes reach a revolution back, every wall has been seen once: its own tilt
    // absorbs any motion, and a solve would invent one.
    if placed.iter().filter(|e| e.tau < -span_s).count() < MIN_OLD_ECHOES {
        return None;
    }
    // While locked on, the coarse search stays out: its far modes are what a locked estimate
    // must not be pulled to. The lock is lost when the echoes leave the walls (a knock).
    let here = gauss_newton(&placed, walls, v0, p.gate_m);
    let share = |s: &Solve| s.echoes as f64 / placed.len().max(1) as f64;
    if here.is_none_or(|h| share(&h) < LOSE_LOCK_SHARE) {
        memory.locked = false;
    }
    let coarse: Vec<Solve> = if memory.locked {
        Vec::new()
    } else {
        let found = grid_search(&placed, v0, span_s, p.max_speed_mps);
        let dv = [found[0] - v0[0], found[1] - v0[1]];
        coarse_changes(&placed, walls, v0, span_s, p.max_speed_mps)
            .into_iter()
            .chain([dv])
            .filter_map(|dv| {
                let start = [v0[0] + dv[0], v0[1] + dv[1]];
                gauss_newton(&placed, &moved_walls(walls, dv), start, p.gate_m)
            })
            .collect()
    };
    let best = choose(here, &coarse, v0, &placed, span_s)?;
    let (v_meas, info, echoes, used) = (best.v, best.info, best.echoes, best.walls);
    if !(v_meas[0].is_finite() && v_meas[1].is_finite()) {
        return None;
    }
    // Blend with the still prior: P = (I + I₀)⁻¹, v = P I v_meas.
    let prior = 1.0 / (p.prior_sigma_mps * p.prior_sigma_mps);
    let post_info = [
        [info[0][0] + prior, info[0][1]],
        [info[1][0], info[1][1] + prior],
    ];
    let cov = inverse(post_info)?;
    let mut v = apply(cov, apply(info, v_meas));
    let axes = axes_of(info, p.observable_sigma_mps, prior);
    if axes.iter().all(|a| a.observable) {
        memory.observed_s = Some(now_s);
        if share(&best) >= LOCK_SHARE {
            memory.locked = true;
        }
    }
    // Along an axis the walls do not observe, the velocity last observed holds for one
    // revolution (an end wall leaving the view says nothing of a change), then the vehicle is
    // taken to stand still along it.
    let hold = memory.observed_s.is_some_and(|t| now_s - t <= span_s);
    for a in &axes {
        if !a.observable {
            let along = v[0] * a.dir_ne[0] + v[1] * a.dir_ne[1];
            let keep = if hold {
                v0[0] * a.dir_ne[0] + v0[1] * a.dir_ne[1]
            } else {
                0.0
            };
            v = [
                v[0] + (keep - along) * a.dir_ne[0],
                v[1] + (keep - along) * a.dir_ne[1],
            ];
        }
    }
    // The still test looks at the observed axes; a velocity held along an unobserved axis
    // keeps a moving vehicle moving until the hold expires.
    let d2: f64 = axes
        .iter()
        .filter(|a| a.observable)
        .map(|a| (v[0] * a.dir_ne[0] + v[1] * a.dir_ne[1]).powi(2) / a.sigma_mps.powi(2))
        .sum();
    let held = hold && axes.iter().any(|a| !a.observable);
    let moving = if memory.moving {
        d2 >= STOP_MOVING_D2 || held
    } else {
        d2 >= START_MOVING_D2
    };
    memory.moving = moving;
    if !moving {
        v = [0.0; 2];
    }
    let speed = v[0].hypot(v[1]);
    if speed > p.max_speed_mps {
        v = [
            v[0] * p.max_speed_mps / speed,
            v[1] * p.max_speed_mps / speed,
        ];
    }
    Some(MotionEstimate {
        velocity_ne: v,
        covariance: cov,
        axes,
        echoes,
        walls: used,
        moving,
    })
}

/// The principal axes of an information matrix, the better-observed first: observable when the
/// walls alone give a σ within `observable_sigma`; the σ reported is the posterior's with the
/// still prior's information `prior` (isotropic, so the axes are the same), finite even along
/// an axis the walls do not see at all.
fn axes_of(info: [[f64; 2]; 2], observable_sigma: f64, prior: f64) -> [Axis; 2] {
    let (a, b, d) = (info[0][0], info[0][1], info[1][1]);
    let mean = 0.5 * (a + d);
    let rad = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (mean + rad, (mean - rad).max(0.0));
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    let (s, c) = theta.sin_cos();
    let axis = |dir: [f64; 2], l: f64| Axis {
        dir_ne: dir,
        sigma_mps: 1.0 / (l + prior).sqrt(),
        observable: l > 0.0 && 1.0 / l.sqrt() <= observable_sigma,
    };
    [axis([c, s], l1), axis([-s, c], l2)]
}

fn inverse(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let size = m[0][0].abs() + m[1][1].abs();
    (det.is_finite() && det.abs() > 1e-12 * size * size && det != 0.0).then(|| {
        [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ]
    })
}

fn mul(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let mut out = [[0.0; 2]; 2];
    for r in 0..2 {
        for q in 0..2 {
            out[r][q] = a[r][0] * b[0][q] + a[r][1] * b[1][q];
        }
    }
    out
}

fn transpose(a: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

fn apply(a: [[f64; 2]; 2], x: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * x[0] + a[0][1] * x[1],
        a[1][0] * x[0] + a[1][1] * x[1],
    ]
}

fn scale(a: [[f64; 2]; 2], k: f64) -> [[f64; 2]; 2] {
    [[a[0][0] * k, a[0][1] * k], [a[1][0] * k, a[1][1] * k]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Echoes of a vehicle moving at `v` (north, east; m/s) from the origin at t = 0 to
    /// `v·t_end`, pinging every `dt` s while the head turns 1.8° a ping, off the walls x·n = d
    /// given as (normal bearing deg, distance from the origin m): ray casting written here.
    fn echoes(v: [f64; 2], walls: &[(f64, f64)], t_end: f64, dt: f64) -> EchoHistory {
        let mut h = EchoHistory::default();
        let mut t = 0.0;
        let mut k = 0;
        while t <= t_end + 1e-9 {
            let bearing = (k as f64 * 1.8) % 360.0;
            let pos = [v[0] * t, v[1] * t];
            let (s, c) = bearing.to_radians().sin_cos();
            let mut best = f64::INFINITY;
            for &(nb, d) in walls {
                let (ns, nc) = nb.to_radians().sin_cos();
                let denom = c * nc + s * ns;
                if denom > 1e-6 {
                    let r = (d - (pos[0] * nc + pos[1] * ns)) / denom;
                    if r > 0.0 && r < 20.0 {
                        best = best.min(r);
                    }
                }
            }
            if best.is_finite() {
                h.push(Echo {
                    time_s: t,
                    range_m: best,
                    bearing_deg: bearing,
                });
            }
            t += dt;
            k += 1;
        }
        h
    }

    /// The walls as seen from `pos`, 6 m long either side of the foot of the normal.
    fn guesses(walls: &[(f64, f64)], pos: [f64; 2]) -> Vec<WallGuess> {
        walls
            .iter()
            .map(|&(nb, d)| {
                let a = nb.to_radians();
                let (s, c) = a.sin_cos();
                let rho = d - (pos[0] * c + pos[1] * s);
                let foot = [rho * c, rho * s];
                WallGuess {
                    rho_m: rho,
                    alpha_rad: a,
                    start_ne: [foot[0] + 6.0 * s, foot[1] - 6.0 * c],
                    end_ne: [foot[0] - 6.0 * s, foot[1] + 6.0 * c],
                    mean_age_s: 0.0,
                }
            })
            .collect()
    }

    #[test]
    fn a_box_shows_the_velocity_on_both_axes() {
        // A 6 × 8 m room; the vehicle drifts 0.2 m/s east and 0.1 m/s north for two
        // revolutions of 10 s.
        let walls = [(0.0, 3.0), (90.0, 4.0), (180.0, 3.0), (270.0, 4.0)];
        let v = [0.1, 0.2];
        let h = echoes(v, &walls, 20.0, 0.05);
        let now = [v[0] * 20.0, v[1] * 20.0];
        let mut mem = MotionMemory::default();
        let e = estimate(
            &h,
            20.0,
            10.0,
            &guesses(&walls, now),
            [0.0; 2],
            &MotionParams::default(),
            &mut mem,
        )
        .expect("an estimate");
        assert!(
            (e.velocity_ne[0] - 0.1).abs() < 0.01 && (e.velocity_ne[1] - 0.2).abs() < 0.01,
            "{e:?}"
        );
        assert_eq!(e.observable_axes(), 2, "{e:?}");
        assert!(e.moving);
    }

    #[test]
    fn a_straight_tunnel_does_not_show_motion_along_it() {
        // Walls 2 m east and west; the vehicle moves 0.3 m/s north: nothing says so.
        let walls = [(90.0, 2.0), (270.0, 2.0)];
        let v = [0.3, 0.0];
        let h = echoes(v, &walls, 20.0, 0.05);
        let mut mem = MotionMemory::default();
        let e = estimate(
            &h,
            20.0,
            10.0,
            &guesses(&walls, [6.0, 0.0]),
            [0.0; 2],
            &MotionParams::default(),
            &mut mem,
        )
        .expect("an estimate");
        assert_eq!(e.observable_axes(), 1, "{e:?}");
        let along_obs = e.axes[0];
        // The observable axis is across the tunnel (east), and the estimate there is still.
        assert!(along_obs.dir_ne[1].abs() > 0.99, "{e:?}");
        assert!(
            e.velocity_ne[0].abs() < 1e-9 && e.velocity_ne[1].abs() < 0.01,
            "{e:?}"
        );
    }

    #[test]
    fn a_still_vehicle_is_still_and_no_walls_is_no_estimate() {
        let walls = [(0.0, 3.0), (90.0, 4.0), (180.0, 3.0), (270.0, 4.0)];
        let h = echoes([0.0; 2], &walls, 20.0, 0.05);
        let mut mem = MotionMemory::default();
        let p = MotionParams::default();
        let e = estimate(
            &h,
            20.0,
            10.0,
            &guesses(&walls, [0.0; 2]),
            [0.0; 2],
            &p,
            &mut mem,
        )
        .expect("an estimate");
        assert_eq!(e.velocity_ne, [0.0; 2]);
        assert!(!e.moving);
        assert!(estimate(&h, 20.0, 10.0, &[], [0.0; 2], &p, &mut mem).is_none());
        assert!(
            estimate(
                &EchoHistory::default(),
                20.0,
                10.0,
                &guesses(&walls, [0.0; 2]),
                [0.0; 2],
                &p,
                &mut mem
            )
            .is_none()
        );
    }

    #[test]
    fn the_speed_never_exceeds_its_bound() {
        let walls = [(0.0, 3.0), (90.0, 4.0), (180.0, 3.0), (270.0, 4.0)];
        let v = [0.0, 0.2];
        let h = echoes(v, &walls, 20.0, 0.05);
        let p = MotionParams {
            max_speed_mps: 0.1,
            ..MotionParams::default()
        };
        let mut mem = MotionMemory::default();
        let e = estimate(
            &h,
            20.0,
            10.0,
            &guesses(&walls, [0.0, 4.0]),
            [0.0; 2],
            &p,
            &mut mem,
        )
        .expect("an estimate");
        assert!(e.speed_mps() <= 0.1 + 1e-12, "{e:?}");
    }
}
