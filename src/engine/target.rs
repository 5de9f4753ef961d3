//! Stage 7 — the controller target (section 7): the nearest wall whose normal, seen from the
//! vehicle, lies in the followed sector (front-right by default, as in the paper).

use super::angle::wrap180;
use super::params::TargetParams;
use super::refit::Wall;

/// What the wall-following controller receives.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Target {
    /// ρ* (m).
    pub rho_m: f64,
    /// α* as a compass bearing (deg, [0, 360)).
    pub alpha_deg: f64,
    /// α* relative to the vehicle, α − ψ (deg, (−180, 180]).
    pub alpha_robot_deg: f64,
    /// Index of the chosen wall in the snapshot.
    pub wall: usize,
}

/// True when a robot-relative angle lies in the sector; a sector with min > max wraps astern.
pub fn in_sector(alpha_robot_deg: f64, p: &TargetParams) -> bool {
    let a = alpha_robot_deg;
    if p.sector_min_deg <= p.sector_max_deg {
        a >= p.sector_min_deg && a <= p.sector_max_deg
    } else {
        a >= p.sector_min_deg || a <= p.sector_max_deg
    }
}

/// Chooses the target among `walls` for vehicle heading ψ = `heading_deg`.
pub fn select(walls: &[Wall], heading_deg: f64, p: &TargetParams) -> Option<Target> {
    walls
        .iter()
        .enumerate()
        .filter_map(|(i, w)| {
            let ar = wrap180(w.line.alpha_deg - heading_deg);
            in_sector(ar, p).then_some(Target {
                rho_m: w.line.rho_m,
                alpha_deg: w.line.alpha_deg,
                alpha_robot_deg: ar,
                wall: i,
            })
        })
        .min_by(|a, b| a.rho_m.total_cmp(&b.rho_m))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::line_fit::Line;

    fn wall(rho: f64, alpha: f64) -> Wall {
        Wall {
            line: Line {
                rho_m: rho,
                alpha_deg: alpha,
            },
            points: 10,
            rms_m: 0.0,
            start_deg: 0.0,
            end_deg: 0.0,
            start_ne: [0.0; 2],
            end_ne: [0.0; 2],
            cluster: 0,
            slots: Vec::new(),
        }
    }

    #[test]
    fn nearest_wall_in_front_right() {
        let walls = [
            wall(1.0, 200.0),
            wall(3.0, 120.0),
            wall(2.0, 150.0),
            wall(0.5, 10.0),
        ];
        // Heading 100°: α_r = 100, 20, 50, −90 → in [0, 90]: walls 1 and 2; nearest is 2.
        let t = select(&walls, 100.0, &TargetParams::default()).expect("target");
        assert_eq!(t.wall, 2);
        assert!((t.alpha_robot_deg - 50.0).abs() < 1e-12);
        assert_eq!(t.alpha_deg, 150.0);
    }

    #[test]
    fn sector_edges_and_wrap() {
        let walls = [wall(1.0, 90.0)];
        assert!(
            select(&walls, 0.0, &TargetParams::default()).is_some(),
            "90° is inside"
        );
        assert!(
            select(&walls, 359.0, &TargetParams::default()).is_none(),
            "91° is outside"
        );
        // α_r across ±180: heading 10°, α 350° → −20°.
        let left = TargetParams {
            sector_min_deg: -90.0,
            sector_max_deg: 0.0,
        };
        let t = select(&[wall(2.0, 350.0)], 10.0, &left).expect("left wall");
        assert!((t.alpha_robot_deg + 20.0).abs() < 1e-12);
        let astern = TargetParams {
            sector_min_deg: 170.0,
            sector_max_deg: -170.0,
        };
        assert!(select(&[wall(2.0, 185.0)], 0.0, &astern).is_some());
        assert!(select(&[wall(2.0, 90.0)], 0.0, &astern).is_none());
    }

    #[test]
    fn no_wall_in_sector_is_none() {
        assert!(select(&[], 0.0, &TargetParams::default()).is_none());
        assert!(select(&[wall(1.0, 270.0)], 0.0, &TargetParams::default()).is_none());
    }
}
