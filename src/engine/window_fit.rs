//! Stage 3 — window line fits (section 5, Algorithm 2): a line through the wall points around
//! every wall point, each checked by the outlier rule (stage 4).
//!
//! Windows are made by angle, not by slot index: a window centred on a point gathers its
//! nearest neighbours in bearing (at least `window_points`, the paper's WindowSize of
//! consecutive readings) and every point within ±`window_deg`/2, never beyond ±`max_window_deg`/2
//! and never across a gap. A gap is judged against the spacing of the pings actually buffered:
//! two neighbours further apart than `gap_factor` × (the larger of their beams' advance per ping
//! and the nominal step). So a turning vehicle, whose pings land unevenly, or a dropped ping
//! break nothing, while the edge of a sector scan or a stretch with no echo does.

use super::line_fit::{self, Line, PolarPoint};
use super::outlier::{self, RejectReason};
use super::params::{FitParams, OutlierParams};
use crate::geom::wrap360;

/// A wall point as windows see it: one per buffered ping with a wall, in bearing order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeqPoint {
    /// Buffer entry the point came from.
    pub entry: usize,
    /// Global bearing (deg, [0, 360)).
    pub bearing_deg: f64,
    /// The beam's advance per ping where this point was taken (deg).
    pub spacing_deg: f64,
    /// Running number of its ping (chooses window centres at fine steps).
    pub ping: u64,
    /// The point, about the frame's origin.
    pub point: PolarPoint,
    /// Where the vehicle was at its ping, relative to the frame's origin (m): zero when it has
    /// not moved (the engine's ground frame).
    pub from_ne: [f64; 2],
}

/// One window's line and verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowFit {
    /// Buffer entry of the point the window is centred on.
    pub center: usize,
    /// Bearing of the centre point (deg).
    pub center_deg: f64,
    /// Bearing of the window's first point, clockwise (deg).
    pub from_deg: f64,
    /// Bearing of its last point (deg).
    pub to_deg: f64,
    /// Points before the centre in bearing order.
    pub left: usize,
    /// Points after the centre.
    pub right: usize,
    /// The fitted line.
    pub line: Line,
    /// Mean squared point error (m²).
    pub mse_m2: f64,
    /// Largest point error (m).
    pub max_error_m: f64,
    /// `None` when accepted; otherwise why the outlier rule dropped it.
    pub rejected: Option<RejectReason>,
}

impl WindowFit {
    /// Number of points in the window.
    pub fn len(&self) -> usize {
        self.left + self.right + 1
    }

    /// Never true: a window holds at least its centre.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Positions in the point sequence this window covers, in order, given the centre's
    /// position `c` in a sequence of `n` points.
    pub fn positions(&self, c: usize, n: usize) -> impl Iterator<Item = usize> + '_ {
        let first = (c + n - self.left % n.max(1)) % n.max(1);
        (0..self.len()).map(move |i| (first + i) % n)
    }
}

/// Reusable buffers, so fitting a scan per ping does not allocate.
#[derive(Debug, Default, Clone)]
pub struct FitScratch {
    points: Vec<PolarPoint>,
    from: Vec<[f64; 2]>,
    entries: Vec<usize>,
}

/// True when the clockwise step from `a` to its neighbour `b` is a gap.
pub fn is_gap(a: &SeqPoint, b: &SeqPoint, step_deg: f64, gap_factor: f64) -> bool {
    let d = wrap360(b.bearing_deg - a.bearing_deg);
    d > gap_factor * step_deg.max(a.spacing_deg).max(b.spacing_deg)
}

/// Every how many pings a window is centred: 1 (every point, as in the paper) unless the step is
/// so fine that more than `window_points` points fall within `window_deg`; then neighbouring
/// windows would share almost all their points, and centring one every few pings keeps about
/// `window_points` window lines per window width. The refit still uses every point.
pub fn centre_stride(fit: &FitParams, step_deg: f64) -> u64 {
    if fit.window_deg <= 0.0 || step_deg.is_nan() || step_deg <= 0.0 {
        return 1;
    }
    let per_window = fit.window_deg / step_deg;
    ((per_window / fit.window_points as f64).floor() as u64).clamp(1, 64)
}

/// True when a window is centred on this point.
#[inline]
pub fn is_centre(p: &SeqPoint, stride: u64) -> bool {
    // Stride 1 (every ping a centre) is the usual case; skip the division there.
    stride == 1 || p.ping.is_multiple_of(stride)
}

/// How far (deg) a window can reach from its centre: a change of the point set within this of
/// a centre may change its window, and nothing further away can.
pub fn reach_deg(fit: &FitParams) -> f64 {
    fit.max_window_deg / 2.0
}

/// Fits every window of the sequence into `out` (cleared first), in sequence order.
pub fn fit_windows(
    seq: &[SeqPoint],
    fit: &FitParams,
    outliers: &OutlierParams,
    step_deg: f64,
    scratch: &mut FitScratch,
    out: &mut Vec<WindowFit>,
) {
    out.clear();
    let stride = centre_stride(fit, step_deg);
    out.extend(
        (0..seq.len())
            .filter(|&c| is_centre(&seq[c], stride))
            .filter_map(|c| fit_window_at(seq, c, fit, outliers, step_deg, scratch)),
    );
}

/// The extent (points left, points right) of the window centred on position `c`.
pub fn window_extent(seq: &[SeqPoint], c: usize, fit: &FitParams, step_deg: f64) -> (usize, usize) {
    let n = seq.len();
    if n < 2 || c >= n {
        return (0, 0);
    }
    let cb = seq[c].bearing_deg;
    let half = fit.window_deg / 2.0;
    let max_half = fit.max_window_deg / 2.0;
    let prev = |i: usize| if i == 0 { n - 1 } else { i - 1 };
    let next = |i: usize| if i + 1 == n { 0 } else { i + 1 };
    // `lo` and `hi` are the window's first and last positions; the next candidates are
    // prev(lo) and next(hi). Each side closes for good at a gap or past max_half.
    let (mut lo, mut hi) = (c, c);
    let (mut l, mut r) = (0usize, 0usize);
    // Angular distance of the next candidate on each side, if it may be taken.
    let left_candidate = |lo: usize, taken: usize| -> Option<f64> {
        if taken >= n {
            return None;
        }
        let j = prev(lo);
        if is_gap(&seq[j], &seq[lo], step_deg, fit.gap_factor) {
            return None;
        }
        let d = wrap360(cb - seq[j].bearing_deg);
        (d <= max_half).then_some(d)
    };
    let right_candidate = |hi: usize, taken: usize| -> Option<f64> {
        if taken >= n {
            return None;
        }
        let j = next(hi);
        if is_gap(&seq[hi], &seq[j], step_deg, fit.gap_factor) {
            return None;
        }
        let d = wrap360(seq[j].bearing_deg - cb);
        (d <= max_half).then_some(d)
    };
    let mut lc = left_candidate(lo, 1);
    let mut rc = right_candidate(hi, 1);
    // Nearest first up to the paper's count …
    while l + r + 1 < fit.window_points {
        let take_left = match (lc, rc) {
            (Some(a), Some(b)) => a <= b,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        // Only the side that moved has a new candidate; the other's stays as it was unless
        // the whole circle is now taken.
        if take_left {
            lo = prev(lo);
            l += 1;
            lc = left_candidate(lo, l + r + 1);
            if l + r + 1 >= n {
                rc = None;
            }
        } else {
            hi = next(hi);
            r += 1;
            rc = right_candidate(hi, l + r + 1);
            if l + r + 1 >= n {
                lc = None;
            }
        }
    }
    // … then everything within the angular half-width.
    while lc.is_some_and(|d| d <= half) {
        lo = prev(lo);
        l += 1;
        lc = left_candidate(lo, l + r + 1);
    }
    rc = right_candidate(hi, l + r + 1);
    while rc.is_some_and(|d| d <= half) {
        hi = next(hi);
        r += 1;
        rc = right_candidate(hi, l + r + 1);
    }
    (l, r)
}

/// The window centred on position `c`, fitted and assessed; `None` when it holds fewer than
/// `min_points`. Depends only on the points within [`reach_deg`] of the centre, which lets the
/// engine refit just the windows a new ping can change.
pub fn fit_window_at(
    seq: &[SeqPoint],
    c: usize,
    fit: &FitParams,
    outliers: &OutlierParams,
    step_deg: f64,
    scratch: &mut FitScratch,
) -> Option<WindowFit> {
    let extent = window_extent(seq, c, fit, step_deg);
    fit_window_with_extent(seq, c, extent, fit, outliers, scratch)
}

/// `i mod n` on the ring of sequence positions, without a division when `i < 2n`, the usual
/// case (a division costs tens of cycles, and windows wrap positions several times each).
#[inline]
pub fn wrap_index(i: usize, n: usize) -> usize {
    if i < n {
        i
    } else if i < 2 * n {
        i - n
    } else {
        i % n
    }
}

/// The position `back` places before position `c` on the ring of `n` positions.
#[inline]
pub fn ring_back(c: usize, back: usize, n: usize) -> usize {
    wrap_index(c + n - wrap_index(back, n), n)
}

/// The clockwise arc of bearings (from, to) that the window centred on `c` with extent `(l, r)`
/// looked at to find its extent: its points and the next candidate on each side. A change of
/// the point set outside this arc leaves the window as it is; `None` when the window spans (or
/// nearly spans) the whole sequence, which any change may affect. The arc holds the centre's
/// bearing: when the points it looked at go round the whole circle, its ends can share a
/// bearing (two pings at one bearing) and the arc from one to the other is empty, so that
/// case is `None` too.
pub fn examined_arc(seq: &[SeqPoint], c: usize, (l, r): (usize, usize)) -> Option<(f64, f64)> {
    let n = seq.len();
    if n == 0 || c >= n || l + r + 3 > n {
        return None;
    }
    let before = ring_back(c, l + 1, n);
    let after = wrap_index(c + r + 1, n);
    let (from, to) = (seq[before].bearing_deg, seq[after].bearing_deg);
    (wrap360(seq[c].bearing_deg - from) <= wrap360(to - from)).then_some((from, to))
}

/// As [`fit_window_at`], for a window whose extent [`window_extent`] already gave.
pub fn fit_window_with_extent(
    seq: &[SeqPoint],
    c: usize,
    (l, r): (usize, usize),
    fit: &FitParams,
    outliers: &OutlierParams,
    scratch: &mut FitScratch,
) -> Option<WindowFit> {
    let n = seq.len();
    let centre = seq.get(c)?;
    let len = l + r + 1;
    if len < fit.min_points {
        return None;
    }
    scratch.points.clear();
    scratch.from.clear();
    scratch.entries.clear();
    let first = ring_back(c, l, n);
    // The window's positions, through the end of the sequence and on from its start.
    let (tail, head) = (
        first..n.min(first + len),
        0..(first + len).saturating_sub(n),
    );
    for i in tail.chain(head) {
        let p = &seq[i];
        scratch.points.push(p.point);
        scratch.from.push(p.from_ne);
        scratch.entries.push(p.entry);
    }
    let line = line_fit::fit(fit.method, &scratch.points)?;
    let a = outlier::assess(
        &line,
        &scratch.points,
        &scratch.from,
        &scratch.entries,
        outliers,
    );
    Some(WindowFit {
        center: centre.entry,
        center_deg: centre.bearing_deg,
        from_deg: seq[first].bearing_deg,
        to_deg: seq[wrap_index(c + r, n)].bearing_deg,
        left: l,
        right: r,
        line,
        mse_m2: a.mse_m2,
        max_error_m: a.max_error_m,
        rejected: a.rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::params::FitMethod;

    /// Exact points of (ρ, α) every `step` degrees between two bearings.
    fn scan(rho: f64, alpha: f64, from_deg: f64, to_deg: f64, step: f64) -> Vec<SeqPoint> {
        let span = wrap360(to_deg - from_deg);
        let n = (span / step).round() as usize + 1;
        let mut v: Vec<SeqPoint> = (0..n)
            .map(|i| {
                let b = wrap360(from_deg + i as f64 * step);
                SeqPoint {
                    entry: i,
                    bearing_deg: b,
                    spacing_deg: step,
                    ping: 0,
                    point: PolarPoint::from_range_bearing(rho / (b - alpha).to_radians().cos(), b),
                    from_ne: [0.0; 2],
                }
            })
            .collect();
        v.sort_by(|a, b| a.bearing_deg.total_cmp(&b.bearing_deg));
        v
    }

    #[test]
    fn an_examined_arc_round_the_whole_ring_between_two_pings_at_one_bearing_is_open() {
        // The V4LOG's sector: 27 points 3.6° apart from 316.8° to 46.8°, the first bearing
        // twice (a ping at the sector's edge, then the turn). A window of 25 points at 3.6°
        // looks at every position but one gap: its arc's ends are the two pings at 316.8°,
        // so the arc from one to the other is empty, and no change would refit it.
        let mut seq = scan(1.0, 0.0, 316.8, 46.8, 3.6);
        let mut twin = seq
            .iter()
            .find(|q| (q.bearing_deg - 316.8).abs() < 1e-9)
            .cloned();
        if let Some(t) = twin.as_mut() {
            t.entry = 99;
            seq.push(*t);
        }
        seq.sort_by(|a, b| (a.bearing_deg.total_cmp(&b.bearing_deg)).then(a.entry.cmp(&b.entry)));
        assert_eq!(seq.len(), 27);
        let c = seq
            .iter()
            .position(|q| (q.bearing_deg - 3.6).abs() < 1e-9)
            .expect("centre");
        assert_eq!(
            examined_arc(&seq, c, (12, 12)),
            None,
            "the arc holds the whole ring"
        );
        // A window that looks at less than the ring keeps its arc, which holds its centre.
        let (from, to) = examined_arc(&seq, c, (3, 3)).expect("an arc");
        assert!(
            (from - 349.2).abs() < 1e-9 && (to - 18.0).abs() < 1e-9,
            "{from} {to}"
        );
    }

    fn fits(seq: &[SeqPoint], p: &FitParams, step: f64) -> Vec<WindowFit> {
        let mut out = Vec::new();
        fit_windows(
            seq,
            p,
            &OutlierParams::default(),
            step,
            &mut FitScratch::default(),
            &mut out,
        );
        out
    }

    #[test]
    fn every_point_gets_a_window_and_clean_lines_pass() {
        let seq = scan(3.0, 45.0, 18.0, 72.0, 1.8); // 31 points
        let out = fits(&seq, &FitParams::default(), 1.8);
        // Windows of 7 points (±5.4°, inside the 12° width); at the ends the window takes its
        // 7 nearest on one side.
        assert_eq!(out.len(), 31);
        for f in &out {
            assert_eq!(f.rejected, None);
            assert!((f.line.rho_m - 3.0).abs() < 1e-9 && (f.line.alpha_deg - 45.0).abs() < 1e-9);
        }
        assert_eq!((out[15].left, out[15].right), (3, 3));
        assert_eq!((out[0].left, out[0].right), (0, 6));
        assert!((out[0].from_deg - 18.0).abs() < 1e-9);
    }

    #[test]
    fn centres_thin_out_only_at_fine_steps() {
        let p = FitParams::default();
        assert_eq!(centre_stride(&p, 1.8), 1);
        assert_eq!(centre_stride(&p, 0.9), 1);
        assert_eq!(centre_stride(&p, 0.45), 3);
        assert_eq!(centre_stride(&p, 0.225), 7);
        let paper = FitParams {
            window_deg: 0.0,
            ..FitParams::default()
        };
        assert_eq!(
            centre_stride(&paper, 0.225),
            1,
            "the paper: a window at every point"
        );
    }

    #[test]
    fn fine_steps_average_over_the_same_arc() {
        // At 0.225° a window spans the 12° width: 53 points, not 7 points over 1.6°.
        let seq = scan(3.0, 45.0, 18.0, 72.0, 0.225);
        let out = fits(&seq, &FitParams::default(), 0.225);
        let mid = &out[out.len() / 2];
        assert_eq!((mid.left, mid.right), (26, 26));
        // The paper's count-only window takes 7.
        let paper = FitParams {
            window_deg: 0.0,
            ..FitParams::default()
        };
        let mid = fits(&seq, &paper, 0.225)[seq.len() / 2];
        assert_eq!((mid.left, mid.right), (3, 3));
    }

    #[test]
    fn coarse_steps_still_gather_enough_points() {
        // 3.6° steps: the 7 nearest span ±10.8°, within the 30° limit.
        let seq = scan(3.0, 45.0, 0.0, 90.0, 3.6);
        let out = fits(&seq, &FitParams::default(), 3.6);
        let mid = &out[out.len() / 2];
        assert_eq!(mid.len(), 7);
    }

    #[test]
    fn beams_coarser_than_the_step_are_judged_by_their_own_advance() {
        // The head advances 7.2° a ping (a fast sweep) while the step is 1.8°: neighbours 4
        // steps apart, one beam's own advance — no gap, and windows still gather points.
        let seq = scan(3.0, 45.0, 0.0, 90.0, 7.2);
        assert!(!is_gap(&seq[3], &seq[4], 1.8, 3.5));
        assert!(is_gap(&seq[3], &seq[5], 1.8, 3.5) == (14.4 > 3.5 * 7.2));
        let out = fits(&seq, &FitParams::default(), 1.8);
        let mid = &out[out.len() / 2];
        assert!(mid.len() >= 3, "{mid:?}");
    }

    #[test]
    fn uneven_spacing_from_a_turn_is_no_gap_but_a_missing_stretch_is() {
        // Pings 2.25° apart (a vehicle turning with the head): no gap against a 1.8° step.
        let seq = scan(3.0, 45.0, 18.0, 72.0, 2.25);
        let out = fits(&seq, &FitParams::default(), 1.8);
        assert!(out.iter().all(|f| f.len() == 7));
        // One missing point: spacing doubles, still no gap.
        let mut one = scan(3.0, 45.0, 18.0, 72.0, 1.8);
        one.remove(15);
        one[15].spacing_deg = 3.6;
        let out = fits(&one, &FitParams::default(), 1.8);
        assert_eq!(out.len(), one.len());
        assert!(out.iter().all(|f| f.len() == 7));
        // Three missing points with the spacing of the sweep: a gap no window bridges.
        let mut three = scan(3.0, 45.0, 18.0, 72.0, 1.8);
        three.drain(14..17);
        let out = fits(&three, &FitParams::default(), 1.8);
        for (c, f) in out.iter().enumerate() {
            let covered: Vec<f64> = f
                .positions(c, three.len())
                .map(|i| three[i].bearing_deg)
                .collect();
            let bridges = covered.windows(2).any(|w| w[1] - w[0] > 5.0);
            assert!(!bridges, "window {f:?} bridges the gap");
        }
    }

    #[test]
    fn windows_wrap_through_north() {
        let seq = scan(2.0, 0.0, 340.2, 19.8, 1.8);
        let p = FitParams {
            method: FitMethod::Xy,
            ..FitParams::default()
        };
        let out = fits(&seq, &p, 1.8);
        let at0 = out
            .iter()
            .find(|f| crate::geom::bearing_diff(f.center_deg, 0.0) < 1e-6)
            .expect("window at north");
        assert_eq!(at0.len(), 7);
        assert!((at0.from_deg - 354.6).abs() < 1e-6);
        assert!(
            at0.line.rho_m > 1.999 && crate::geom::bearing_diff(at0.line.alpha_deg, 0.0) < 1e-6
        );
    }

    #[test]
    fn polar_and_xy_agree_on_clean_lines() {
        let seq = scan(4.0, 300.0, 270.0, 330.0, 1.8);
        let a = fits(
            &seq,
            &FitParams {
                method: FitMethod::Polar,
                ..Default::default()
            },
            1.8,
        );
        let b = fits(
            &seq,
            &FitParams {
                method: FitMethod::Xy,
                ..Default::default()
            },
            1.8,
        );
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x.line.rho_m - y.line.rho_m).abs() < 1e-9);
            assert!(crate::geom::bearing_diff(x.line.alpha_deg, y.line.alpha_deg) < 1e-7);
        }
    }
}
