//! Stage 3 — window line fits (section 5, Algorithm 2): a line through the wall points of
//! `window` consecutive slots around every slot, each checked by the outlier rule (stage 4).
//! A window stops at the first empty slot on either side, so it never bridges a gap in the data
//! or the edge of a sector scan.

use super::line_fit::{self, Line, PolarPoint};
use super::outlier::{self, RejectReason};
use super::params::{FitParams, OutlierParams};

/// One window's line and verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowFit {
    /// The slot the window is centred on.
    pub center_slot: usize,
    /// First slot of the window; it covers `len` consecutive slots from here (modulo the circle).
    pub first_slot: usize,
    /// Number of slots, and so of wall points, in the window.
    pub len: usize,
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
    /// The slots this window covers, in order.
    pub fn slots(&self, n_slots: usize) -> impl Iterator<Item = usize> + '_ {
        // first_slot < n_slots and len ≤ n_slots, so one conditional subtraction wraps.
        (0..self.len).map(move |i| {
            let k = self.first_slot + i;
            if k >= n_slots { k - n_slots } else { k }
        })
    }
}

/// Reusable buffers, so fitting a scan per ping does not allocate.
#[derive(Debug, Default, Clone)]
pub struct FitScratch {
    points: Vec<PolarPoint>,
    slots: Vec<usize>,
}

/// Fits every window of the scan. `points[k]` is slot k's wall point, if any; results are
/// appended to `out` (cleared first) in ascending centre slot.
pub fn fit_windows(
    points: &[Option<PolarPoint>],
    fit: &FitParams,
    outliers: &OutlierParams,
    scratch: &mut FitScratch,
    out: &mut Vec<WindowFit>,
) {
    out.clear();
    out.extend((0..points.len()).filter_map(|c| fit_window_at(points, c, fit, outliers, scratch)));
}

/// Slots on each side of the centre that a window reaches: (left, right).
pub fn reach(window: usize, n_slots: usize) -> (usize, usize) {
    let window = window.min(n_slots).max(1);
    let left = (window - 1) / 2;
    (left, window - 1 - left)
}

/// The window centred on slot `c`, fitted and assessed; `None` when the slot has no point or
/// the window holds fewer than `min_points`. Depends only on the slots within [`reach`] of `c`,
/// which lets the engine refit just the windows a new ping touches.
pub fn fit_window_at(
    points: &[Option<PolarPoint>],
    c: usize,
    fit: &FitParams,
    outliers: &OutlierParams,
    scratch: &mut FitScratch,
) -> Option<WindowFit> {
    let n = points.len();
    points.get(c)?.as_ref()?;
    let (left, right) = reach(fit.window, n);
    let mut l = 0;
    while l < left && points[(c + n - l - 1) % n].is_some() {
        l += 1;
    }
    let mut r = 0;
    while r < right && points[(c + r + 1) % n].is_some() {
        r += 1;
    }
    let len = l + r + 1;
    if len < fit.min_points {
        return None;
    }
    let first = (c + n - l) % n;
    scratch.points.clear();
    scratch.slots.clear();
    for i in 0..len {
        let k = (first + i) % n;
        if let Some(p) = points[k] {
            scratch.points.push(p);
            scratch.slots.push(k);
        }
    }
    let line = line_fit::fit(fit.method, &scratch.points)?;
    let a = outlier::assess(&line, &scratch.points, &scratch.slots, outliers);
    Some(WindowFit {
        center_slot: c,
        first_slot: first,
        len,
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

    /// Slots of 1.8°, filled with exact points of (ρ, α) between two bearings.
    fn scan(rho: f64, alpha: f64, from_deg: f64, to_deg: f64) -> Vec<Option<PolarPoint>> {
        (0..200)
            .map(|k| {
                let b = k as f64 * 1.8;
                let d = crate::engine::angle::wrap180(b - from_deg);
                let span = crate::engine::angle::wrap360(to_deg - from_deg);
                (d >= 0.0 && d <= span).then(|| {
                    PolarPoint::from_range_bearing(rho / (b - alpha).to_radians().cos(), b)
                })
            })
            .collect()
    }

    #[test]
    fn every_filled_slot_gets_a_window_and_clean_lines_pass() {
        let pts = scan(3.0, 45.0, 18.0, 72.0); // slots 10..=40
        let mut out = Vec::new();
        let p = FitParams::default();
        fit_windows(
            &pts,
            &p,
            &OutlierParams::default(),
            &mut FitScratch::default(),
            &mut out,
        );
        // Windows of 7 need 5 points: slots 10 and 11 have only 4 and 5… slot 10 has 4 → skipped.
        assert_eq!(out.first().map(|f| f.center_slot), Some(11));
        assert_eq!(out.last().map(|f| f.center_slot), Some(39));
        assert_eq!(out.len(), 29);
        for f in &out {
            assert_eq!(f.rejected, None);
            assert!((f.line.rho_m - 3.0).abs() < 1e-9 && (f.line.alpha_deg - 45.0).abs() < 1e-9);
        }
        assert_eq!(out[0].first_slot, 10);
        assert_eq!(out[0].len, 5);
    }

    #[test]
    fn windows_do_not_bridge_gaps() {
        let mut pts = scan(3.0, 45.0, 18.0, 72.0);
        pts[25] = None;
        let mut out = Vec::new();
        fit_windows(
            &pts,
            &FitParams::default(),
            &OutlierParams::default(),
            &mut FitScratch::default(),
            &mut out,
        );
        for f in &out {
            let covered: Vec<usize> = f.slots(200).collect();
            assert!(!covered.contains(&25), "window {f:?} bridges the gap");
        }
    }

    #[test]
    fn windows_wrap_through_north_in_a_full_circle() {
        let pts = scan(2.0, 0.0, 340.0, 20.0);
        let mut out = Vec::new();
        let p = FitParams {
            method: FitMethod::Xy,
            ..FitParams::default()
        };
        fit_windows(
            &pts,
            &p,
            &OutlierParams::default(),
            &mut FitScratch::default(),
            &mut out,
        );
        let at0 = out
            .iter()
            .find(|f| f.center_slot == 0)
            .expect("window at north");
        assert_eq!(at0.first_slot, 197);
        assert_eq!(at0.len, 7);
        assert!(
            at0.line.rho_m > 1.999
                && crate::engine::angle::bearing_diff(at0.line.alpha_deg, 0.0) < 1e-6
        );
    }

    #[test]
    fn polar_and_xy_agree_on_clean_lines() {
        let pts = scan(4.0, 300.0, 270.0, 330.0);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut s = FitScratch::default();
        let o = OutlierParams::default();
        fit_windows(
            &pts,
            &FitParams {
                method: FitMethod::Polar,
                ..Default::default()
            },
            &o,
            &mut s,
            &mut a,
        );
        fit_windows(
            &pts,
            &FitParams {
                method: FitMethod::Xy,
                ..Default::default()
            },
            &o,
            &mut s,
            &mut b,
        );
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x.line.rho_m - y.line.rho_m).abs() < 1e-9);
            assert!(crate::engine::angle::bearing_diff(x.line.alpha_deg, y.line.alpha_deg) < 1e-7);
        }
    }
}
