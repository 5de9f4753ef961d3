//! Angle helpers shared by every layer (codecs, engine, sources, console), so that wrapping
//! conventions live in one place. Uses nothing else in the crate.

/// Wraps degrees into [0, 360): the range of compass bearings and of a line's α.
pub fn wrap360(deg: f64) -> f64 {
    // The common cases without a division; each equals rem_euclid exactly.
    if (0.0..360.0).contains(&deg) {
        return deg;
    }
    if (-360.0..0.0).contains(&deg) {
        let w = deg + 360.0;
        return if w >= 360.0 { 0.0 } else { w };
    }
    if (360.0..720.0).contains(&deg) {
        return deg - 360.0;
    }
    let w = deg.rem_euclid(360.0);
    // rem_euclid can return 360.0 for tiny negative inputs through rounding.
    if w >= 360.0 { 0.0 } else { w }
}

/// The global bearing of a beam (paper, section 2): vehicle heading ψ plus head angle θs plus
/// the head's mounting offset, in [0, 360). The one place this sum is written.
pub fn global_bearing(heading_deg: f64, head_angle_deg: f64, mount_offset_deg: f64) -> f64 {
    wrap360(heading_deg + head_angle_deg + mount_offset_deg)
}

/// The compass bearing of a point (north, east) from the origin (deg, [0, 360)): the one place
/// a point's bearing is computed.
pub fn bearing_of(ne: [f64; 2]) -> f64 {
    wrap360(ne[1].atan2(ne[0]).to_degrees())
}

/// Wraps degrees into (−180, 180]: the range of robot-relative angles such as α_r.
pub fn wrap180(deg: f64) -> f64 {
    let w = wrap360(deg);
    if w > 180.0 { w - 360.0 } else { w }
}

/// Smallest absolute difference of two bearings in degrees, in [0, 180].
pub fn bearing_diff(a: f64, b: f64) -> f64 {
    wrap180(a - b).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap360_maps_into_range() {
        assert_eq!(wrap360(-90.0), 270.0);
        assert_eq!(wrap360(360.0), 0.0);
        assert_eq!(wrap360(725.0), 5.0);
        assert!(wrap360(-1e-18) < 360.0);
    }

    #[test]
    fn the_fast_paths_equal_rem_euclid() {
        let mut x = -1000.0f64;
        while x < 1000.0 {
            let slow = {
                let w = x.rem_euclid(360.0);
                if w >= 360.0 { 0.0 } else { w }
            };
            assert_eq!(wrap360(x).to_bits(), slow.to_bits(), "{x}");
            x += 0.0137;
        }
    }

    #[test]
    fn wrap180_is_half_open_at_minus_180() {
        assert_eq!(wrap180(180.0), 180.0);
        assert_eq!(wrap180(-180.0), 180.0);
        assert_eq!(wrap180(190.0), -170.0);
        assert_eq!(wrap180(-10.0), -10.0);
    }

    #[test]
    fn bearing_diff_crosses_north() {
        assert!((bearing_diff(359.0, 1.0) - 2.0).abs() < 1e-12);
        assert!((bearing_diff(90.0, 270.0) - 180.0).abs() < 1e-12);
    }
}
