//! Stage 6 — refitting (section 6, end): each cluster's line is fitted again over the union of
//! its windows' wall points, which recovers the information a small window leaves out, and
//! becomes a wall with its extent and its segments (pieces of the line separated by a gap, such
//! as a doorway or the shadow of a boulder), so the console draws segments, not infinite lines.

use super::line_fit::{self, Line, PolarPoint};
use super::params::{FitMethod, RefitParams};
use super::window_fit::{SeqPoint, WindowFit, is_gap};
use crate::geom::wrap360;

/// One piece of a wall: consecutive wall points with no gap between them.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSegment {
    /// Bearing of the first point, clockwise (deg, [0, 360)).
    pub start_deg: f64,
    /// Bearing of the last point (deg, [0, 360)).
    pub end_deg: f64,
    /// The first point projected onto the wall's line (north, east) (m).
    pub start_ne: [f64; 2],
    /// The last point projected onto the line (m).
    pub end_ne: [f64; 2],
    /// Wall points in this piece.
    pub points: usize,
}

/// One extracted wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// Identity kept from one extraction to the next while the wall persists (stage 6c).
    pub id: u64,
    /// The refitted line.
    pub line: Line,
    /// Wall points used in the refit.
    pub points: usize,
    /// RMS perpendicular distance of those points from the line (m).
    pub rms_m: f64,
    /// Bearing of the first point, clockwise (deg, [0, 360)).
    pub start_deg: f64,
    /// Bearing of the last point, clockwise (deg, [0, 360)).
    pub end_deg: f64,
    /// Segment start: the first point projected onto the line (north, east) (m).
    pub start_ne: [f64; 2],
    /// Segment end: the last point projected onto the line (north, east) (m).
    pub end_ne: [f64; 2],
    /// The pieces of the wall, clockwise from `start_deg`.
    pub segments: Vec<WallSegment>,
    /// The cluster this wall came from (the first, when several merged).
    pub cluster: usize,
    /// Indices into the snapshot's wall points (its point sequence) of the points used,
    /// clockwise from `start_deg`.
    pub members: Vec<usize>,
    /// Time since its newest point was taken (s): a controller can discount a wall the beam
    /// has not seen for a while.
    pub age_s: f64,
}

/// How the refit splits a wall into segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentRule {
    /// Nominal step (deg).
    pub step_deg: f64,
    /// The window gap factor.
    pub gap_factor: f64,
    /// A gap narrower than this never splits a wall (deg).
    pub min_gap_deg: f64,
}

/// Most rounds of trimming and refitting.
const TRIM_ROUNDS: usize = 4;

/// Reusable buffers for refitting.
#[derive(Debug, Default, Clone)]
pub struct RefitScratch {
    intervals: Vec<(usize, usize)>,
    positions: Vec<usize>,
    points: Vec<PolarPoint>,
    weights: Vec<f64>,
}

/// Positions covered by a set of windows, given each window's centre position: merged
/// intervals, ascending, no duplicates. `out` is cleared first.
pub fn union_of_windows<'a>(
    members: impl Iterator<Item = (usize, &'a WindowFit)>,
    n: usize,
    s: &mut RefitScratch,
    out: &mut Vec<usize>,
) {
    out.clear();
    s.intervals.clear();
    if n == 0 {
        return;
    }
    for (c, f) in members {
        let start = super::window_fit::ring_back(c, f.left, n);
        s.intervals.push((start, start + f.len().min(n)));
    }
    s.intervals.sort_unstable();
    let mut covered_to = 0usize; // exclusive, in unwrapped positions
    let mut first = true;
    let mut wrap_end = 0usize;
    for &(a, b) in &s.intervals {
        let from = if first { a } else { a.max(covered_to) };
        first = false;
        out.extend(from..b);
        covered_to = covered_to.max(b);
        wrap_end = wrap_end.max(b);
    }
    // Positions past n wrapped around: fold them back, keeping the set unique and sorted.
    if wrap_end > n {
        for k in out.iter_mut() {
            if *k >= n {
                *k -= n;
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// True when `q` lies within `trim` of the line with normal `(cos α, sin α)` and distance `rho`:
/// the trimming's one test.
#[inline]
fn within(q: &PolarPoint, (ca, sa): (f64, f64), rho: f64, trim: f64) -> bool {
    (q.north * ca + q.east * sa - rho).abs() <= trim
}

/// Points of `points` within `trim` of `line`.
fn inliers(points: &[PolarPoint], line: &Line, trim: f64) -> usize {
    let n = line.normal();
    points
        .iter()
        .filter(|q| within(q, n, line.rho_m, trim))
        .count()
}

/// Refits the points at `positions` (ascending) of `seq`; `None` when too few remain. `seed`
/// is the cluster's centre line (a window's fit in the same frame), when there is one: the
/// trimming starts from it instead of from the fit over every point when it holds more of
/// them, since windows that straddled corners can pull the fit over the union far enough
/// aside that trimming against it drops the wall's own points and keeps the corner's.
#[allow(clippy::too_many_arguments)]
pub fn refit_points(
    seq: &[SeqPoint],
    positions: &[usize],
    method: FitMethod,
    p: &RefitParams,
    rule: &SegmentRule,
    cluster: usize,
    seed: Option<&Line>,
    s: &mut RefitScratch,
) -> Option<Wall> {
    if positions.len() < p.min_points {
        return None;
    }
    s.positions.clear();
    s.positions.extend_from_slice(positions);
    s.points.clear();
    s.points.extend(s.positions.iter().map(|&k| seq[k].point));
    let mut line = line_fit::fit(method, &s.points)?;
    if let Some(trim) = p.trim_m {
        if let Some(seed) = seed
            && inliers(&s.points, seed, trim) > inliers(&s.points, &line, trim)
        {
            line = *seed;
        }
        // Trim and refit until no point is dropped (at most a few rounds): a window that
        // straddled a corner brings the next wall's first points, and one round of trimming
        // against a line they pulled aside may keep some of them.
        for _ in 0..TRIM_ROUNDS {
            let before = s.positions.len();
            let mut keep = 0;
            let n = line.normal();
            for i in 0..s.positions.len() {
                let pt = s.points[i];
                if within(&pt, n, line.rho_m, trim) {
                    s.points[keep] = pt;
                    s.positions[keep] = s.positions[i];
                    keep += 1;
                }
            }
            s.points.truncate(keep);
            s.positions.truncate(keep);
            if keep < p.min_points {
                return None;
            }
            if keep == before {
                break;
            }
            line = line_fit::fit(method, &s.points)?;
        }
    }
    if let Some(sigma_b) = p.bearing_sigma_deg {
        let (ca, sa) = line.normal();
        let sb = sigma_b.to_radians();
        let sr2 = p.range_sigma_m * p.range_sigma_m;
        s.weights.clear();
        // Each point's error along the beam it was measured on: from where the vehicle was
        // (the frame's origin when it has not moved).
        s.weights
            .extend(s.points.iter().zip(&s.positions).map(|(q, &k)| {
                let from = seq[k].from_ne;
                let (bn, be, r) = if from == [0.0; 2] {
                    (q.north, q.east, q.range_m)
                } else {
                    let (bn, be) = (q.north - from[0], q.east - from[1]);
                    (bn, be, bn.hypot(be))
                };
                let c = if r > 0.0 {
                    ((bn * ca + be * sa) / r).clamp(-1.0, 1.0)
                } else {
                    1.0
                };
                let lateral = r * sb;
                1.0 / (sr2 + lateral * lateral * (1.0 - c * c))
            }));
        if let Some(l) = line_fit::fit_weighted(method, &s.points, &s.weights) {
            line = l;
        }
    }
    let (ca, sa) = line.normal();
    let rms = (s
        .points
        .iter()
        .map(|q| (q.north * ca + q.east * sa - line.rho_m).powi(2))
        .sum::<f64>()
        / s.points.len() as f64)
        .sqrt();
    // Clockwise order starting after the largest empty arc, so a wall across north is one piece.
    let first = start_after_largest_gap(seq, &s.positions);
    s.positions.rotate_left(first);
    s.points.rotate_left(first);
    let segments = split(seq, &s.positions, &line, rule);
    let (a, b) = (s.points[0], s.points[s.points.len() - 1]);
    // The extent in the beams' bearings (a moving vehicle's points lie elsewhere about the
    // anchor), through radians as the points' own bearings were without motion, so the printed
    // values stay what they were.
    let beam = |k: usize| wrap360(seq[s.positions[k]].bearing_deg.to_radians().to_degrees());
    Some(Wall {
        id: 0,
        line,
        points: s.points.len(),
        rms_m: rms,
        start_deg: beam(0),
        end_deg: beam(s.positions.len() - 1),
        start_ne: project(&line, a),
        end_ne: project(&line, b),
        segments,
        cluster,
        members: s.positions.clone(),
        age_s: 0.0,
    })
}

/// Pieces of a wall whose points (clockwise) are at `positions`.
fn split(
    seq: &[SeqPoint],
    positions: &[usize],
    line: &Line,
    rule: &SegmentRule,
) -> Vec<WallSegment> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 0..positions.len() {
        let last = i + 1 == positions.len();
        let breaks = !last && {
            let (a, b) = (&seq[positions[i]], &seq[positions[i + 1]]);
            wrap360(b.bearing_deg - a.bearing_deg) > rule.min_gap_deg
                && is_gap(a, b, rule.step_deg, rule.gap_factor)
        };
        if last || breaks {
            let (a, b) = (&seq[positions[start]], &seq[positions[i]]);
            out.push(WallSegment {
                start_deg: a.bearing_deg,
                end_deg: b.bearing_deg,
                start_ne: project(line, a.point),
                end_ne: project(line, b.point),
                points: i + 1 - start,
            });
            start = i + 1;
        }
    }
    out
}

/// Index (into ascending `positions`) of the point that follows the largest circular gap in
/// bearing.
fn start_after_largest_gap(seq: &[SeqPoint], positions: &[usize]) -> usize {
    let mut best = (0usize, -1.0f64);
    for i in 0..positions.len() {
        let prev = positions[(i + positions.len() - 1) % positions.len()];
        let gap = wrap360(seq[positions[i]].bearing_deg - seq[prev].bearing_deg);
        let gap = if gap == 0.0 && positions.len() == 1 {
            360.0
        } else {
            gap
        };
        if gap > best.1 {
            best = (i, gap);
        }
    }
    best.0
}

impl Wall {
    /// A wall that is only a line (no points, no extent): for tests of the stages after the
    /// refit.
    #[cfg(test)]
    pub(crate) fn on_line(rho_m: f64, alpha_deg: f64, id: u64) -> Self {
        Self {
            id,
            line: Line { rho_m, alpha_deg },
            points: 10,
            rms_m: 0.0,
            start_deg: 0.0,
            end_deg: 0.0,
            start_ne: [0.0; 2],
            end_ne: [0.0; 2],
            segments: Vec::new(),
            cluster: 0,
            members: Vec::new(),
            age_s: 0.0,
        }
    }
}

/// Exact points of the line (ρ, α) at bearings k × 1.8°, as a point sequence in bearing order:
/// for the refit and merge tests.
#[cfg(test)]
pub(crate) fn seq_on_line(rho: f64, alpha: f64, ks: impl Iterator<Item = usize>) -> Vec<SeqPoint> {
    let mut v: Vec<SeqPoint> = ks
        .map(|k| {
            let b = k as f64 * 1.8;
            SeqPoint {
                entry: k,
                bearing_deg: b,
                spacing_deg: 1.8,
                ping: k as u64,
                point: PolarPoint::from_range_bearing(rho / (b - alpha).to_radians().cos(), b),
                from_ne: [0.0; 2],
            }
        })
        .collect();
    v.sort_by(|a, b| a.bearing_deg.total_cmp(&b.bearing_deg));
    v
}

/// The length of wall actually seen (m): its pieces' lengths summed (a wall seen through a
/// doorway's gap is as long as its pieces, not as the gap).
pub fn length_m(w: &Wall) -> f64 {
    let piece = |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]).hypot(b[1] - a[1]);
    if w.segments.is_empty() {
        return piece(w.start_ne, w.end_ne);
    }
    w.segments.iter().map(|s| piece(s.start_ne, s.end_ne)).sum()
}

/// The bearing a wall spans, clockwise from its first point to its last (deg).
pub fn span_deg(w: &Wall) -> f64 {
    wrap360(w.end_deg - w.start_deg)
}

/// Foot of the perpendicular from a point onto the line, as (north, east).
pub fn project(line: &Line, q: PolarPoint) -> [f64; 2] {
    let (s, c) = line.alpha_deg.to_radians().sin_cos();
    let d = line.signed_distance(q.north, q.east);
    [q.north - d * c, q.east - d * s]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::outlier::RejectReason;

    #[test]
    fn a_point_exactly_the_trim_away_is_kept() {
        let q = |north: f64| PolarPoint {
            range_m: north,
            bearing_rad: 0.0,
            north,
            east: 0.0,
        };
        // Line ρ = 1, α = 0: a point at 1.25 m north lies exactly 0.25 m off.
        assert!(within(&q(1.25), (1.0, 0.0), 1.0, 0.25));
        assert!(within(&q(0.75), (1.0, 0.0), 1.0, 0.25));
        assert!(!within(&q(1.25), (1.0, 0.0), 1.0, 0.249_999));
        let line = Line {
            rho_m: 1.0,
            alpha_deg: 0.0,
        };
        assert_eq!(inliers(&[q(1.0), q(1.25), q(1.5)], &line, 0.25), 2);
    }

    fn window(left: usize, right: usize) -> WindowFit {
        WindowFit {
            center: 0,
            center_deg: 0.0,
            from_deg: 0.0,
            to_deg: 0.0,
            left,
            right,
            line: Line {
                rho_m: 0.0,
                alpha_deg: 0.0,
            },
            mse_m2: 0.0,
            max_error_m: 0.0,
            rejected: None::<RejectReason>,
        }
    }

    const RULE: SegmentRule = SegmentRule {
        step_deg: 1.8,
        gap_factor: 2.5,
        min_gap_deg: 0.0,
    };

    fn refit(
        seq: &[SeqPoint],
        ws: &[(usize, WindowFit)],
        p: &RefitParams,
        m: FitMethod,
    ) -> Option<Wall> {
        let mut s = RefitScratch::default();
        let mut pos = Vec::new();
        union_of_windows(ws.iter().map(|(c, w)| (*c, w)), seq.len(), &mut s, &mut pos);
        refit_points(seq, &pos, m, p, &RULE, 0, None, &mut s)
    }

    #[test]
    fn union_of_windows_refits_exactly_with_extent() {
        let seq = seq_on_line(2.0, 90.0, 30..=70); // positions 0..=40
        let ws = [(3, window(3, 3)), (6, window(3, 3)), (35, window(5, 5))];
        let w = refit(&seq, &ws, &RefitParams::default(), FitMethod::Polar).expect("wall");
        assert_eq!(w.points, 10 + 11);
        assert!((w.line.rho_m - 2.0).abs() < 1e-9 && (w.line.alpha_deg - 90.0).abs() < 1e-9);
        assert!(w.rms_m < 1e-9);
        assert!((w.start_deg - 54.0).abs() < 1e-9 && (w.end_deg - 126.0).abs() < 1e-9);
        assert!((w.start_ne[1] - 2.0).abs() < 1e-9 && (w.end_ne[1] - 2.0).abs() < 1e-9);
        assert!(w.start_ne[0] > 0.0 && w.end_ne[0] < 0.0);
        // Positions 0–9 and 30–40: the points in between are not the wall's, so two pieces.
        assert_eq!(w.segments.len(), 2);
        assert_eq!(w.segments[0].points, 10);
        assert!((w.segments[1].start_deg - 108.0).abs() < 1e-9);
    }

    #[test]
    fn a_wall_across_north_starts_west_of_it() {
        let seq = seq_on_line(3.0, 0.0, (190..200).chain(0..10));
        // Sorted by bearing: 0..10 are positions 0–9, 190..200 are 10–19.
        let ws = [(15, window(5, 14))];
        let w = refit(&seq, &ws, &RefitParams::default(), FitMethod::Xy).expect("wall");
        assert_eq!(w.points, 20);
        assert!((w.start_deg - 342.0).abs() < 1e-9 && (w.end_deg - 16.2).abs() < 1e-9);
        assert_eq!(w.segments.len(), 1, "one piece through north");
    }

    #[test]
    fn trimming_drops_a_stray_point() {
        let mut seq = seq_on_line(2.0, 180.0, 95..=105);
        seq[5].point = PolarPoint::from_range_bearing(1.7, 100.0 * 1.8); // a rock, 0.3 m short
        let ws = [(5, window(5, 5))];
        let plain = refit(
            &seq,
            &ws,
            &RefitParams {
                trim_m: None,
                ..RefitParams::default()
            },
            FitMethod::Polar,
        )
        .expect("wall");
        let p = RefitParams {
            trim_m: Some(0.2),
            ..RefitParams::default()
        };
        let trimmed = refit(&seq, &ws, &p, FitMethod::Polar).expect("wall");
        assert_eq!(trimmed.points, 10);
        assert!(trimmed.rms_m < 1e-9 && plain.rms_m > 0.05);
    }

    #[test]
    fn trimming_starts_from_the_centre_line_when_corner_points_pull_the_fit_aside() {
        // A face (ρ 3.3 m, α 202.5°) seen from 180° to 225°, and the first points of the next
        // face round the corner at 180° (ρ 3.3 m, α 157.5°), as windows straddling the corner
        // bring them.
        let corner = 9;
        let mut seq = seq_on_line(3.3, 157.5, 100 - corner..100);
        seq.extend(seq_on_line(3.3, 202.5, 100..=125));
        let all: Vec<usize> = (0..seq.len()).collect();
        let p = RefitParams::default();
        let centre = Line {
            rho_m: 3.31,
            alpha_deg: 202.9,
        };
        let mut s = RefitScratch::default();
        let m = FitMethod::Polar;
        let seeded = refit_points(&seq, &all, m, &p, &RULE, 0, Some(&centre), &mut s).expect("w");
        let plain = refit_points(&seq, &all, m, &p, &RULE, 0, None, &mut s).expect("wall");
        assert!(
            (seeded.line.alpha_deg - 202.5).abs() < 1e-6,
            "{:?}",
            seeded.line
        );
        assert_eq!(
            seeded.points, 26,
            "every point of the face, none of the next"
        );
        // Trimming from the fit over every point keeps the corner and half the face: what the
        // seed is for.
        assert!(
            (plain.line.alpha_deg - 202.5).abs() > 5.0,
            "{:?}",
            plain.line
        );
        assert_eq!(plain.points, 13);
    }

    #[test]
    fn a_seed_that_keeps_no_more_points_than_the_fit_is_not_taken() {
        // Eleven points exactly on ρ 2 m, α 180°; a seed 5 cm out keeps them all within the
        // 8 cm trim, as the fit over all of them does: a tie. The fit is kept, and nothing is
        // trimmed, so the wall is the points' own line. Taking the seed on a tie would leave
        // the wall on the seed (nothing trimmed means no refit; without the weighted final fit,
        // as in the paper).
        let seq = seq_on_line(2.0, 180.0, 95..=105);
        let all: Vec<usize> = (0..seq.len()).collect();
        let p = RefitParams {
            bearing_sigma_deg: None,
            ..RefitParams::default()
        };
        assert_eq!(p.trim_m, Some(0.08));
        let seed = Line {
            rho_m: 2.05,
            alpha_deg: 180.0,
        };
        let mut s = RefitScratch::default();
        let w = refit_points(
            &seq,
            &all,
            FitMethod::Polar,
            &p,
            &RULE,
            0,
            Some(&seed),
            &mut s,
        )
        .expect("wall");
        assert_eq!(w.points, 11);
        assert!((w.line.rho_m - 2.0).abs() < 1e-9, "{:?}", w.line);
    }

    #[test]
    fn exactly_the_fewest_points_make_a_wall_before_and_after_trimming() {
        let p = RefitParams {
            min_points: 8,
            trim_m: Some(0.2),
            min_span_deg: 0.0,
            min_length_m: 0.0,
            ..RefitParams::default()
        };
        let m = FitMethod::Polar;
        let mut s = RefitScratch::default();
        // Eight points on the wall: a wall; seven: none.
        let seq = seq_on_line(2.0, 180.0, 96..=103);
        let all: Vec<usize> = (0..seq.len()).collect();
        assert!(refit_points(&seq, &all, m, &p, &RULE, 0, None, &mut s).is_some());
        assert!(refit_points(&seq, &all[..7], m, &p, &RULE, 0, None, &mut s).is_none());
        // Nine points over 43°, one a rock 0.6 m short: trimming keeps the eight on the wall,
        // a wall; with a second rock seven are left: none.
        let rock = |seq: &mut Vec<SeqPoint>, i: usize| {
            let b = seq[i].bearing_deg;
            seq[i].point = PolarPoint::from_range_bearing(1.4 / (b - 180.0).to_radians().cos(), b)
        };
        let mut nine = seq_on_line(2.0, 180.0, (88..=112).step_by(3));
        rock(&mut nine, 4);
        let all: Vec<usize> = (0..9).collect();
        let w = refit_points(&nine, &all, m, &p, &RULE, 0, None, &mut s).expect("eight kept");
        assert_eq!(w.points, 8);
        assert!((w.line.rho_m - 2.0).abs() < 1e-9, "{:?}", w.line);
        rock(&mut nine, 6);
        assert!(refit_points(&nine, &all, m, &p, &RULE, 0, None, &mut s).is_none());
    }

    #[test]
    fn too_few_points_is_none() {
        let seq = seq_on_line(2.0, 0.0, 0..2);
        let ws = [(0, window(0, 1))];
        assert!(refit(&seq, &ws, &RefitParams::default(), FitMethod::Polar).is_none());
    }
}
