//! The frame wall points are kept in while the vehicle moves (beyond the paper, which assumes
//! the heading is all that changes between pings).
//!
//! Each wall point is placed where it is on the ground: the vehicle's position at its ping plus
//! the range along its global bearing. The points are held relative to an *anchor*, the
//! vehicle's latest position snapped to a grid of [`ANCHOR_GRID_M`]: the window fits, the
//! outlier test and the clustering in (ρ, α) work in polar coordinates about the anchor, close
//! enough to the vehicle that (ρ, α) behave as the paper's, and a point keeps its coordinates
//! until the vehicle crosses into another grid cell (then every point is placed afresh, as after
//! a filter change). The anchor depends only on the latest position, so extracting once per scan
//! and after every ping agree. Walls and the target are reported as the vehicle sees them now.
//!
//! Without navigation every position is zero, the anchor is the origin and every number is what
//! the heading-only engine computes, bit for bit.

use super::line_fit::{Line, PolarPoint};
use super::refit::Wall;
use super::window_fit::SeqPoint;
use crate::geom::bearing_of;

/// Spacing of the anchor grid (m): at most 0.71 m between the anchor and the vehicle, and a
/// fresh placement of every point once per metre travelled.
pub const ANCHOR_GRID_M: f64 = 1.0;

/// The vehicle's latest position and the anchor the points are kept about.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundFrame {
    /// Position at the latest ping (ground frame, north, east; m); `None` until a ping came
    /// with one.
    pub position: Option<[f64; 2]>,
    /// Origin of the frame points and fits are kept in (ground frame; m).
    pub anchor: [f64; 2],
}

impl GroundFrame {
    /// Where a ping was taken: its own position, else the latest known (a navigation dropout
    /// holds the last fix), else the origin (no navigation at all).
    pub fn position_of(&self, ping: Option<[f64; 2]>) -> [f64; 2] {
        ping.or(self.position).unwrap_or([0.0; 2])
    }

    /// The anchor for a vehicle at `p`: `p` snapped to the grid.
    pub fn anchor_for(p: [f64; 2]) -> [f64; 2] {
        let snap = |x: f64| (x / ANCHOR_GRID_M).round() * ANCHOR_GRID_M;
        [snap(p[0]), snap(p[1])]
    }

    /// The anchor relative to the vehicle at the latest ping (north, east; m): what to add to a
    /// point kept about the anchor to have it as the vehicle sees it now.
    pub fn origin_from_vehicle(&self) -> [f64; 2] {
        let p = self.position.unwrap_or([0.0; 2]);
        [self.anchor[0] - p[0], self.anchor[1] - p[1]]
    }
}

/// A wall point at `range_m` along `bearing_deg` from a vehicle `d` (north, east; m) from the
/// anchor, in polar coordinates about the anchor. At the anchor itself, exactly
/// [`PolarPoint::from_range_bearing`].
pub fn place(range_m: f64, bearing_deg: f64, d: [f64; 2]) -> PolarPoint {
    if d == [0.0; 2] {
        return PolarPoint::from_range_bearing(range_m, bearing_deg);
    }
    let (s, c) = bearing_deg.to_radians().sin_cos();
    let (north, east) = (d[0] + range_m * c, d[1] + range_m * s);
    PolarPoint {
        range_m: north.hypot(east),
        bearing_rad: bearing_of([north, east]).to_radians(),
        north,
        east,
    }
}

/// A line of a frame whose origin lies at `origin_ne`, in the frame whose origin is the
/// vehicle: n·x = ρ becomes n·x = ρ + n·origin.
pub fn shift_line(l: &Line, origin_ne: [f64; 2]) -> Line {
    let a = l.alpha_deg.to_radians();
    Line::from_signed(l.rho_m + a.cos() * origin_ne[0] + a.sin() * origin_ne[1], a)
}

/// A wall refitted about the anchor as the vehicle sees it: its line, its ends and pieces, and
/// the bearings of its first and last points (`seq`: the points its members index).
pub fn shift_wall(w: &mut Wall, origin_ne: [f64; 2], seq: &[SeqPoint]) {
    let add = |p: [f64; 2]| [p[0] + origin_ne[0], p[1] + origin_ne[1]];
    w.line = shift_line(&w.line, origin_ne);
    w.start_ne = add(w.start_ne);
    w.end_ne = add(w.end_ne);
    let at = |m: Option<&usize>| {
        m.and_then(|&m| seq.get(m))
            .map(|q| [q.point.north, q.point.east])
    };
    if let Some(p) = at(w.members.first()) {
        w.start_deg = bearing_of(add(p));
    }
    if let Some(p) = at(w.members.last()) {
        w.end_deg = bearing_of(add(p));
    }
    for s in &mut w.segments {
        s.start_ne = add(s.start_ne);
        s.end_ne = add(s.end_ne);
        s.start_deg = bearing_of(s.start_ne);
        s.end_deg = bearing_of(s.end_ne);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_placed_where_it_is_on_the_ground() {
        // Vehicle 2 m north of the anchor looks east 3 m: the point is 2 N, 3 E of the anchor.
        let p = place(3.0, 90.0, [2.0, 0.0]);
        assert!((p.north - 2.0).abs() < 1e-12 && (p.east - 3.0).abs() < 1e-12);
        assert!((p.range_m - 13f64.sqrt()).abs() < 1e-12);
        assert!((p.bearing_rad - 3f64.atan2(2.0)).abs() < 1e-12);
        assert_eq!(
            place(3.0, 90.0, [0.0; 2]),
            PolarPoint::from_range_bearing(3.0, 90.0)
        );
    }

    #[test]
    fn a_line_seen_from_elsewhere_keeps_its_points() {
        // The wall north = 5 about an anchor that lies 1 m north, 2 m east of the vehicle is
        // the wall north = 6 for the vehicle; seen from 7 m north of the anchor it lies behind.
        let l = Line::from_signed(5.0, 0.0);
        let v = shift_line(&l, [1.0, 2.0]);
        assert!(
            (v.rho_m - 6.0).abs() < 1e-12 && v.alpha_deg.abs() < 1e-9,
            "{v:?}"
        );
        let behind = shift_line(&l, [-7.0, 0.0]);
        assert!((behind.rho_m - 2.0).abs() < 1e-12 && (behind.alpha_deg - 180.0).abs() < 1e-9);
    }

    #[test]
    fn anchors_snap_to_the_grid() {
        assert_eq!(GroundFrame::anchor_for([0.4, -0.6]), [0.0, -1.0]);
        assert_eq!(GroundFrame::anchor_for([1003.7, 2.5]), [1004.0, 3.0]);
        let f = GroundFrame {
            position: Some([1003.7, 2.5]),
            anchor: [1004.0, 3.0],
        };
        let o = f.origin_from_vehicle();
        assert!((o[0] - 0.3).abs() < 1e-9 && (o[1] - 0.5).abs() < 1e-12);
        assert_eq!(GroundFrame::default().origin_from_vehicle(), [0.0; 2]);
    }
}
