//! Stage 6 — refitting (section 6, end): each cluster's line is fitted again over the union of
//! its windows' wall points, which recovers the information a small window leaves out, and
//! becomes a wall segment with its extent, so the console draws segments, not infinite lines.

use super::angle::wrap360;
use super::line_fit::{self, Line, PolarPoint};
use super::params::{FitMethod, RefitParams};
use super::window_fit::WindowFit;

/// One extracted wall.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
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
    /// The cluster this wall came from (index into the snapshot's clusters).
    pub cluster: usize,
    /// The slots whose points made the refit, clockwise from `start_deg`.
    pub slots: Vec<usize>,
}

/// Reusable buffers for refitting.
#[derive(Debug, Default, Clone)]
pub struct RefitScratch {
    mark: Vec<u32>,
    generation: u32,
    slots: Vec<usize>,
    points: Vec<PolarPoint>,
}

/// Refits one cluster given the windows of its members; `None` when too few points remain.
pub fn refit_cluster<'a>(
    members: impl Iterator<Item = &'a WindowFit>,
    slot_points: &[Option<PolarPoint>],
    method: FitMethod,
    p: &RefitParams,
    cluster: usize,
    s: &mut RefitScratch,
) -> Option<Wall> {
    let n = slot_points.len();
    if s.mark.len() != n {
        s.mark = vec![0; n];
        s.generation = 0;
    }
    s.generation = s.generation.wrapping_add(1);
    if s.generation == 0 {
        s.mark.iter_mut().for_each(|m| *m = 0);
        s.generation = 1;
    }
    s.slots.clear();
    for f in members {
        for k in f.slots(n) {
            if s.mark[k] != s.generation && slot_points[k].is_some() {
                s.mark[k] = s.generation;
                s.slots.push(k);
            }
        }
    }
    s.slots.sort_unstable();
    if s.slots.len() < p.min_points {
        return None;
    }
    s.points.clear();
    s.points
        .extend(s.slots.iter().filter_map(|&k| slot_points[k]));
    let mut line = line_fit::fit(method, &s.points)?;
    if let Some(trim) = p.trim_m {
        let before = s.slots.len();
        let mut keep = 0;
        for i in 0..s.slots.len() {
            let pt = s.points[i];
            if line.signed_distance(pt.north, pt.east).abs() <= trim {
                s.points[keep] = pt;
                s.slots[keep] = s.slots[i];
                keep += 1;
            }
        }
        s.points.truncate(keep);
        s.slots.truncate(keep);
        if keep < p.min_points {
            return None;
        }
        if keep < before {
            line = line_fit::fit(method, &s.points)?;
        }
    }
    let rms = (s
        .points
        .iter()
        .map(|q| line.signed_distance(q.north, q.east).powi(2))
        .sum::<f64>()
        / s.points.len() as f64)
        .sqrt();
    // Clockwise order starting after the largest empty arc, so a wall across north is one piece.
    let first = start_after_largest_gap(&s.slots, n);
    s.slots.rotate_left(first);
    s.points.rotate_left(first);
    let (a, b) = (s.points[0], s.points[s.points.len() - 1]);
    Some(Wall {
        line,
        points: s.points.len(),
        rms_m: rms,
        start_deg: wrap360(a.bearing_rad.to_degrees()),
        end_deg: wrap360(b.bearing_rad.to_degrees()),
        start_ne: project(&line, a),
        end_ne: project(&line, b),
        cluster,
        slots: s.slots.clone(),
    })
}

/// Index (into sorted `slots`) of the slot that follows the largest circular gap.
fn start_after_largest_gap(slots: &[usize], n: usize) -> usize {
    let mut best = (0usize, 0usize);
    for i in 0..slots.len() {
        let prev = slots[(i + slots.len() - 1) % slots.len()];
        let gap = (slots[i] + n - prev) % n;
        let gap = if gap == 0 { n } else { gap };
        if gap > best.1 {
            best = (i, gap);
        }
    }
    best.0
}

/// Foot of the perpendicular from a point onto the line, as (north, east).
fn project(line: &Line, q: PolarPoint) -> [f64; 2] {
    let (s, c) = line.alpha_deg.to_radians().sin_cos();
    let d = line.signed_distance(q.north, q.east);
    [q.north - d * c, q.east - d * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slots_on_line(
        rho: f64,
        alpha: f64,
        ks: impl Iterator<Item = usize>,
    ) -> Vec<Option<PolarPoint>> {
        let mut v = vec![None; 200];
        for k in ks {
            let b = k as f64 * 1.8;
            v[k] = Some(PolarPoint::from_range_bearing(
                rho / (b - alpha).to_radians().cos(),
                b,
            ));
        }
        v
    }

    fn window(first: usize, len: usize) -> WindowFit {
        WindowFit {
            center_slot: first,
            first_slot: first,
            len,
            line: Line {
                rho_m: 0.0,
                alpha_deg: 0.0,
            },
            mse_m2: 0.0,
            max_error_m: 0.0,
            rejected: None,
        }
    }

    #[test]
    fn union_of_windows_refits_exactly_with_extent() {
        let pts = slots_on_line(2.0, 90.0, 30..=70);
        let ws = [window(30, 7), window(33, 7), window(60, 11)];
        let w = refit_cluster(
            ws.iter(),
            &pts,
            FitMethod::Polar,
            &RefitParams::default(),
            0,
            &mut RefitScratch::default(),
        )
        .expect("wall");
        assert_eq!(w.points, 7 + 3 + 11);
        assert!((w.line.rho_m - 2.0).abs() < 1e-9 && (w.line.alpha_deg - 90.0).abs() < 1e-9);
        assert!(w.rms_m < 1e-9);
        assert!((w.start_deg - 54.0).abs() < 1e-9 && (w.end_deg - 126.0).abs() < 1e-9);
        // Projection of a point on the line is itself: east = 2 everywhere.
        assert!((w.start_ne[1] - 2.0).abs() < 1e-9 && (w.end_ne[1] - 2.0).abs() < 1e-9);
        assert!(w.start_ne[0] > 0.0 && w.end_ne[0] < 0.0);
    }

    #[test]
    fn a_wall_across_north_starts_west_of_it() {
        let pts = slots_on_line(3.0, 0.0, (190..200).chain(0..10));
        let ws = [window(190, 20)];
        let w = refit_cluster(
            ws.iter(),
            &pts,
            FitMethod::Xy,
            &RefitParams::default(),
            0,
            &mut RefitScratch::default(),
        )
        .expect("wall");
        assert_eq!(w.slots.first(), Some(&190));
        assert_eq!(w.slots.last(), Some(&9));
        assert!((w.start_deg - 342.0).abs() < 1e-9 && (w.end_deg - 16.2).abs() < 1e-9);
    }

    #[test]
    fn trimming_drops_a_stray_point() {
        let mut pts = slots_on_line(2.0, 180.0, 95..=105);
        let b = 100.0 * 1.8;
        pts[100] = Some(PolarPoint::from_range_bearing(1.7, b)); // a rock, 0.3 m short
        let ws = [window(95, 11)];
        let plain = refit_cluster(
            ws.iter(),
            &pts,
            FitMethod::Polar,
            &RefitParams {
                trim_m: None,
                ..RefitParams::default()
            },
            0,
            &mut RefitScratch::default(),
        )
        .expect("wall");
        let p = RefitParams {
            trim_m: Some(0.2),
            ..RefitParams::default()
        };
        let trimmed = refit_cluster(
            ws.iter(),
            &pts,
            FitMethod::Polar,
            &p,
            0,
            &mut RefitScratch::default(),
        )
        .expect("wall");
        assert_eq!(trimmed.points, 10);
        assert!(trimmed.rms_m < 1e-9 && plain.rms_m > 0.05);
    }

    #[test]
    fn too_few_points_is_none() {
        let pts = slots_on_line(2.0, 0.0, 0..2);
        let ws = [window(0, 2)];
        assert!(
            refit_cluster(
                ws.iter(),
                &pts,
                FitMethod::Polar,
                &RefitParams::default(),
                0,
                &mut RefitScratch::default()
            )
            .is_none()
        );
    }
}
