//! Scenes: wall segments in a north/east world frame and the vehicle's trajectory through it.

use crate::engine::angle::wrap360;
use crate::engine::line_fit::Line;

/// Vehicle pose at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position north (m).
    pub north: f64,
    /// Position east (m).
    pub east: f64,
    /// Heading (deg).
    pub heading_deg: f64,
}

/// A wall as the vehicle should see it: its line relative to the sonar, and how many beams of
/// the last revolution hit it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthWall {
    /// The wall's line relative to the sonar position.
    pub line: Line,
    /// Index of the segment in the scene.
    pub segment: usize,
}

/// A simulated environment and sonar set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Human-readable name.
    pub name: String,
    /// Wall segments as [[n0, e0], [n1, e1]] (m).
    pub walls: Vec<[[f64; 2]; 2]>,
    /// Vehicle start position (north, east) (m).
    pub start_ne: [f64; 2],
    /// Drift velocity (north, east) (m/s).
    pub drift_ne: [f64; 2],
    /// Heading at t = 0 (deg).
    pub heading_deg: f64,
    /// Turn rate (deg/s, positive clockwise).
    pub turn_rate_dps: f64,
    /// Range of one bin (m).
    pub bin_length_m: f64,
    /// Bins per ping.
    pub bins: usize,
    /// Head step per ping (deg).
    pub step_deg: f64,
    /// Sector limits as head angles (deg), or a full circle.
    pub sector_deg: Option<(f64, f64)>,
    /// Pings per second.
    pub ping_rate_hz: f64,
    /// Length of the simulation (s).
    pub duration_s: f64,
}

impl Scene {
    /// A 10 m × 8 m pool with the vehicle off-centre, turning slowly: the built-in demo scan.
    pub fn rectangular_pool() -> Self {
        let (n0, n1, e0, e1) = (-3.0, 5.0, -4.0, 6.0);
        Self {
            name: "rectangular pool".into(),
            walls: vec![
                [[n1, e0], [n1, e1]],
                [[n1, e1], [n0, e1]],
                [[n0, e1], [n0, e0]],
                [[n0, e0], [n1, e0]],
            ],
            start_ne: [0.0, 0.0],
            drift_ne: [0.0, 0.0],
            heading_deg: 20.0,
            turn_rate_dps: 2.0,
            bin_length_m: 0.02,
            bins: 500,
            step_deg: 1.8,
            sector_deg: None,
            ping_rate_hz: 20.0,
            duration_s: 30.0,
        }
    }

    /// Vehicle pose at time `t_s`.
    pub fn pose(&self, t_s: f64) -> Pose {
        Pose {
            north: self.start_ne[0] + self.drift_ne[0] * t_s,
            east: self.start_ne[1] + self.drift_ne[1] * t_s,
            heading_deg: wrap360(self.heading_deg + self.turn_rate_dps * t_s),
        }
    }

    /// Nearest wall along a beam from (n, e) at a global bearing: (range, incidence deg, segment).
    pub fn ray(&self, n: f64, e: f64, bearing_deg: f64) -> Option<(f64, f64, usize)> {
        let (s, c) = bearing_deg.to_radians().sin_cos();
        let mut best: Option<(f64, f64, usize)> = None;
        for (i, [a, b]) in self.walls.iter().enumerate() {
            let (dn, de) = (b[0] - a[0], b[1] - a[1]);
            let den = c * de - s * dn;
            if den.abs() < 1e-12 {
                continue;
            }
            let (qn, qe) = (a[0] - n, a[1] - e);
            let t = (qn * de - qe * dn) / den; // range along the beam
            let u = (qn * s - qe * c) / den; // position along the segment
            if t > 1e-6 && (0.0..=1.0).contains(&u) && best.is_none_or(|b| t < b.0) {
                let len = dn.hypot(de);
                let cos_inc = ((c * de - s * dn) / len).abs();
                best = Some((t, cos_inc.clamp(0.0, 1.0).acos().to_degrees(), i));
            }
        }
        best
    }

    /// Every wall's line relative to the vehicle at time `t_s`.
    pub fn truth(&self, t_s: f64) -> Vec<TruthWall> {
        let p = self.pose(t_s);
        self.walls
            .iter()
            .enumerate()
            .map(|(i, [a, b])| {
                let (dn, de) = (b[0] - a[0], b[1] - a[1]);
                let len = dn.hypot(de).max(1e-12);
                // Unit normal (−de, dn)/len; ρ = (a − p)·normal, flipped to be ≥ 0.
                let (nn, ne) = (-de / len, dn / len);
                let rho = (a[0] - p.north) * nn + (a[1] - p.east) * ne;
                TruthWall {
                    line: Line::from_signed(rho, ne.atan2(nn)),
                    segment: i,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_the_nearest_wall() {
        let s = Scene::rectangular_pool();
        let (r, inc, seg) = s.ray(0.0, 0.0, 0.0).expect("north wall");
        assert!((r - 5.0).abs() < 1e-12 && inc.abs() < 1e-9 && seg == 0);
        let (r, inc, seg) = s.ray(0.0, 0.0, 90.0).expect("east wall");
        assert!((r - 6.0).abs() < 1e-12 && inc.abs() < 1e-9 && seg == 1);
        let (r, inc, _) = s.ray(0.0, 0.0, 45.0).expect("north wall at 45°");
        assert!((r - 5.0 * 2f64.sqrt()).abs() < 1e-9 && (inc - 45.0).abs() < 1e-9);
    }

    #[test]
    fn truth_lines_follow_the_convention() {
        let s = Scene::rectangular_pool();
        let t = s.truth(0.0);
        let got: Vec<(f64, f64)> = t.iter().map(|w| (w.line.rho_m, w.line.alpha_deg)).collect();
        let want = [(5.0, 0.0), (6.0, 90.0), (3.0, 180.0), (4.0, 270.0)];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && crate::engine::angle::bearing_diff(g.1, w.1) < 1e-9,
                "{g:?} vs {w:?}"
            );
        }
    }
}
