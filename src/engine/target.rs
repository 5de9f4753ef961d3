//! Stage 7 — the controller target (section 7): the nearest wall whose normal, seen from the
//! vehicle, lies in the followed sector (front-right by default, as in the paper). An optional
//! hysteresis (`switch_margin_m`) keeps the current target while it stays within that margin of
//! the nearest wall, so the target does not flip between two walls within noise.

use super::params::TargetParams;
use super::refit::Wall;
use crate::geom::wrap180;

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
    /// Id of the chosen wall.
    pub id: u64,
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

/// Chooses the target among `walls` for vehicle heading ψ = `heading_deg`; `previous` is the
/// id of the last target, which the hysteresis favours.
pub fn select(
    walls: &[Wall],
    heading_deg: f64,
    p: &TargetParams,
    previous: Option<u64>,
) -> Option<Target> {
    let candidates = walls.iter().enumerate().filter_map(|(i, w)| {
        let ar = wrap180(w.line.alpha_deg - heading_deg);
        in_sector(ar, p).then_some(Target {
            rho_m: w.line.rho_m,
            alpha_deg: w.line.alpha_deg,
            alpha_robot_deg: ar,
            wall: i,
            id: w.id,
        })
    });
    let mut nearest: Option<Target> = None;
    let mut kept: Option<Target> = None;
    for c in candidates {
        if nearest.is_none_or(|n| c.rho_m < n.rho_m) {
            nearest = Some(c);
        }
        if previous == Some(c.id) {
            kept = Some(c);
        }
    }
    match (nearest, kept) {
        (Some(n), Some(k)) if p.switch_margin_m > 0.0 && k.rho_m <= n.rho_m + p.switch_margin_m => {
            Some(k)
        }
        (n, _) => n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(rho: f64, alpha: f64) -> Wall {
        Wall::on_line(rho, alpha, (rho * 100.0).round() as u64)
    }

    #[test]
    fn the_hysteresis_keeps_a_target_exactly_at_the_margin_and_none_without_one() {
        // Walls at 1.0 m (α 30°) and 1.25 m (α 60°), both in the front-right quadrant.
        let (near, kept) = (Wall::on_line(1.0, 30.0, 7), Wall::on_line(1.25, 60.0, 8));
        let walls = [near, kept];
        let p = |m: f64| TargetParams {
            switch_margin_m: m,
            ..TargetParams::default()
        };
        let id = |m: f64| select(&walls, 0.0, &p(m), Some(8)).map(|t| t.id);
        assert_eq!(id(0.25), Some(8), "0.25 m farther than the nearest: kept");
        assert_eq!(
            id(0.249_999),
            Some(7),
            "a hair more than the margin: the nearest"
        );
        // No margin is the paper's rule: of two walls at the same range the first found,
        // whichever was the target before.
        let tie = [Wall::on_line(1.0, 30.0, 7), Wall::on_line(1.0, 60.0, 8)];
        assert_eq!(select(&tie, 0.0, &p(0.0), Some(8)).map(|t| t.id), Some(7));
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
        let t = select(&walls, 100.0, &TargetParams::default(), None).expect("target");
        assert_eq!(t.wall, 2);
        assert!((t.alpha_robot_deg - 50.0).abs() < 1e-12);
        assert_eq!(t.alpha_deg, 150.0);
    }

    #[test]
    fn both_edges_of_the_sector_are_inside() {
        // The front-right quadrant is [0°, 90°] relative to the vehicle, both edges included:
        // a wall dead ahead (α_r = 0) and one abeam (α_r = 90) are candidates, 1° beyond not.
        let p = TargetParams::default();
        assert!(
            select(&[wall(1.0, 30.0)], 30.0, &p, None).is_some(),
            "0° is inside"
        );
        assert!(
            select(&[wall(1.0, 120.0)], 30.0, &p, None).is_some(),
            "90° is inside"
        );
        assert!(
            select(&[wall(1.0, 29.0)], 30.0, &p, None).is_none(),
            "−1° is outside"
        );
        let wrapped = TargetParams {
            sector_min_deg: 170.0,
            sector_max_deg: -170.0,
            switch_margin_m: 0.0,
        };
        assert!(select(&[wall(1.0, 170.0)], 0.0, &wrapped, None).is_some());
        assert!(select(&[wall(1.0, 190.0)], 0.0, &wrapped, None).is_some());
    }

    #[test]
    fn sector_edges_and_wrap() {
        let walls = [wall(1.0, 90.0)];
        assert!(
            select(&walls, 0.0, &TargetParams::default(), None).is_some(),
            "90° is inside"
        );
        assert!(
            select(&walls, 359.0, &TargetParams::default(), None).is_none(),
            "91° is outside"
        );
        // α_r across ±180: heading 10°, α 350° → −20°.
        let left = TargetParams {
            sector_min_deg: -90.0,
            sector_max_deg: 0.0,
            switch_margin_m: 0.0,
        };
        let t = select(&[wall(2.0, 350.0)], 10.0, &left, None).expect("left wall");
        assert!((t.alpha_robot_deg + 20.0).abs() < 1e-12);
        let astern = TargetParams {
            sector_min_deg: 170.0,
            sector_max_deg: -170.0,
            switch_margin_m: 0.0,
        };
        assert!(select(&[wall(2.0, 185.0)], 0.0, &astern, None).is_some());
        assert!(select(&[wall(2.0, 90.0)], 0.0, &astern, None).is_none());
    }

    #[test]
    fn hysteresis_keeps_the_current_target_within_the_margin() {
        let walls = [wall(2.0, 30.0), wall(2.05, 60.0)];
        let p0 = TargetParams::default();
        // The paper: always the nearest.
        assert_eq!(select(&walls, 0.0, &p0, Some(205)).map(|t| t.id), Some(200));
        let p = TargetParams {
            switch_margin_m: 0.1,
            ..p0
        };
        assert_eq!(select(&walls, 0.0, &p, Some(205)).map(|t| t.id), Some(205));
        assert_eq!(select(&walls, 0.0, &p, None).map(|t| t.id), Some(200));
        // Beyond the margin the nearer wall takes over.
        let far = [wall(2.0, 30.0), wall(2.3, 60.0)];
        assert_eq!(select(&far, 0.0, &p, Some(230)).map(|t| t.id), Some(200));
    }

    #[test]
    fn no_wall_in_sector_is_none() {
        assert!(select(&[], 0.0, &TargetParams::default(), None).is_none());
        assert!(select(&[wall(1.0, 270.0)], 0.0, &TargetParams::default(), None).is_none());
    }
}
