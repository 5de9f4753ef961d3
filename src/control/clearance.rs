//! How far the vehicle can go in a direction before it meets a wall: the nearest piece of any
//! extracted wall inside a corridor as wide as the vehicle, along a direction given relative to
//! its heading. The follower slows and stops on it; walls are as the vehicle sees them now
//! (north, east offsets from the sonar), so no pose is needed.

use crate::engine::refit::Wall;

/// The nearest wall along `direction_deg` (clockwise from the heading `heading_deg`) inside a
/// corridor of half-width `half_width_m` (m); `None` when the corridor is clear of walls.
pub fn clearance_m(
    walls: &[Wall],
    heading_deg: f64,
    direction_deg: f64,
    half_width_m: f64,
) -> Option<f64> {
    nearest_along(walls, heading_deg, direction_deg, half_width_m).map(|(d, _)| d)
}

/// As [`clearance_m`], with the index of the wall met.
pub fn nearest_along(
    walls: &[Wall],
    heading_deg: f64,
    direction_deg: f64,
    half_width_m: f64,
) -> Option<(f64, usize)> {
    let (s, c) = (heading_deg + direction_deg).to_radians().sin_cos();
    // Forward and to the right along the corridor.
    let to_ray = |p: [f64; 2]| [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
    let mut best: Option<(f64, usize)> = None;
    for (i, w) in walls.iter().enumerate() {
        let pieces: Vec<[[f64; 2]; 2]> = if w.segments.is_empty() {
            vec![[w.start_ne, w.end_ne]]
        } else {
            w.segments.iter().map(|g| [g.start_ne, g.end_ne]).collect()
        };
        for [a, b] in pieces {
            if let Some(x) = corridor_hit(to_ray(a), to_ray(b), half_width_m)
                && best.is_none_or(|(d, _)| x < d)
            {
                best = Some((x, i));
            }
        }
    }
    best
}

/// The nearest lateral distance of `points` (north, east offsets) beside the vehicle on the
/// side `side_sign` (+1 right), among those from `behind_m` behind to `ahead_m` ahead of it;
/// the second nearest when there are two or more, so one stray echo does not count.
pub fn nearest_beside(
    points: &[[f64; 2]],
    heading_deg: f64,
    side_sign: f64,
    behind_m: f64,
    ahead_m: f64,
) -> Option<f64> {
    let (s, c) = heading_deg.to_radians().sin_cos();
    let (mut first, mut second) = (f64::INFINITY, f64::INFINITY);
    for p in points {
        let x = c * p[0] + s * p[1];
        let y = side_sign * (-s * p[0] + c * p[1]);
        if x >= -behind_m && x <= ahead_m && y > 0.0 {
            if y < first {
                second = first;
                first = y;
            } else if y < second {
                second = y;
            }
        }
    }
    match (first.is_finite(), second.is_finite()) {
        (_, true) => Some(second),
        (true, false) => Some(first),
        _ => None,
    }
}

/// The smallest forward distance of the part of segment `a`–`b` (in the corridor's frame:
/// forward, right) with |right| ≤ `w` and forward > 0.
fn corridor_hit(a: [f64; 2], b: [f64; 2], w: f64) -> Option<f64> {
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    let dy = b[1] - a[1];
    if dy.abs() < 1e-12 {
        if a[1].abs() > w {
            return None;
        }
    } else {
        let (ta, tb) = ((-w - a[1]) / dy, (w - a[1]) / dy);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
        if t0 > t1 {
            return None;
        }
    }
    let x = |t: f64| a[0] + (b[0] - a[0]) * t;
    let (x0, x1) = (x(t0), x(t1));
    match (x0 > 0.0, x1 > 0.0) {
        (true, true) => Some(x0.min(x1)),
        (false, false) => None,
        // The segment passes the vehicle's beam line: it is touching it now.
        _ => Some(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(a: [f64; 2], b: [f64; 2]) -> Wall {
        let mut w = Wall::on_line(1.0, 0.0, 1);
        w.start_ne = a;
        w.end_ne = b;
        w.segments.clear();
        w
    }

    #[test]
    fn a_wall_across_the_way_is_as_far_as_its_crossing_and_a_side_wall_is_no_obstacle() {
        // Heading north; a wall 3 m north across the way, another 1 m east along it.
        let walls = [wall([3.0, -2.0], [3.0, 2.0]), wall([-5.0, 1.0], [5.0, 1.0])];
        let ahead = clearance_m(&walls, 0.0, 0.0, 0.3).expect("wall ahead");
        assert!((ahead - 3.0).abs() < 1e-9, "{ahead}");
        // To the right (east) the side wall is 1 m away.
        let right = clearance_m(&walls, 0.0, 90.0, 0.3).expect("wall right");
        assert!((right - 1.0).abs() < 1e-9, "{right}");
        // To the left nothing.
        assert_eq!(clearance_m(&walls, 0.0, -90.0, 0.3), None);
    }

    #[test]
    fn a_wall_just_outside_the_corridor_does_not_count_and_one_inside_does() {
        // Heading east; a short wall piece 2 m east, 0.4 m to the south (the right).
        let walls = [wall([-0.4, 2.0], [-1.0, 2.0])];
        assert_eq!(clearance_m(&walls, 90.0, 0.0, 0.35), None);
        let d = clearance_m(&walls, 90.0, 0.0, 0.45).expect("inside");
        assert!((d - 2.0).abs() < 1e-9);
    }

    #[test]
    fn the_nearest_point_beside_counts_only_its_side_and_the_stretch_alongside() {
        // Heading east: right is south. Points 0.5 and 0.6 m south 1 m ahead, 0.3 m south 3 m
        // ahead (beyond the stretch), 0.2 m north (the other side).
        let pts = [[-0.5, 1.0], [-0.6, 1.1], [-0.3, 3.0], [0.2, 0.5]];
        let d = nearest_beside(&pts, 90.0, 1.0, 0.5, 1.5).expect("beside");
        assert!((d - 0.6).abs() < 1e-9, "the second nearest: {d}");
        let l = nearest_beside(&pts, 90.0, -1.0, 0.5, 1.5).expect("left");
        assert!((l - 0.2).abs() < 1e-9, "{l}");
        assert_eq!(nearest_beside(&pts, 90.0, 1.0, 0.5, 0.5), None);
    }

    #[test]
    fn a_slanted_wall_meets_the_corridor_at_its_nearest_edge() {
        // Heading north; a wall from (1, -1) to (3, 1): in the corridor |east| ≤ 0.5 it runs
        // from 1.5 to 2.5 m north.
        let walls = [wall([1.0, -1.0], [3.0, 1.0])];
        let d = clearance_m(&walls, 0.0, 0.0, 0.5).expect("hit");
        assert!((d - 1.5).abs() < 1e-9, "{d}");
    }
}
