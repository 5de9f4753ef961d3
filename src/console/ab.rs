//! A/B comparison of two parameter sets on the same scan: what set B finds beside what the set in
//! force (A) finds — walls only one of them has, how far the walls both have lie apart, and the
//! target each would hand the controller; over a whole recording, in how many revolutions the
//! targets differ. The engine for B is fed exactly the pings A's engine is (`Playback`).

use crate::engine::refit::Wall;
use crate::engine::{Params, Snapshot};
use crate::geom::bearing_diff;

/// Two walls are the same wall in A and B when they lie within these of each other.
pub const SAME_WALL_M: f64 = 0.15;
/// See [`SAME_WALL_M`] (deg).
pub const SAME_WALL_DEG: f64 = 5.0;

/// Two targets are the same when within these (and on walls that match).
pub const SAME_TARGET_M: f64 = 0.05;
/// See [`SAME_TARGET_M`] (deg).
pub const SAME_TARGET_DEG: f64 = 2.0;

/// A wall both sets found: (A's ρ m, α deg, B's ρ m, α deg).
pub type Matched = (f64, f64, f64, f64);

/// What differs between A's and B's extraction of one scan.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AbDiff {
    /// Walls only A found: (ρ m, α deg).
    pub only_a: Vec<(f64, f64)>,
    /// Walls only B found.
    pub only_b: Vec<(f64, f64)>,
    /// Walls both found.
    pub both: Vec<Matched>,
    /// A's target (ρ* m, α* robot deg), if any.
    pub target_a: Option<(f64, f64)>,
    /// B's target.
    pub target_b: Option<(f64, f64)>,
}

impl AbDiff {
    /// True when the two targets differ (one has none, or they lie apart).
    pub fn targets_differ(&self) -> bool {
        targets_differ(self.target_a, self.target_b)
    }
}

/// True when two targets (ρ* m, α* deg) differ: one has none, or they lie apart.
pub fn targets_differ(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> bool {
    match (a, b) {
        (None, None) => false,
        (Some(a), Some(b)) => {
            (a.0 - b.0).abs() > SAME_TARGET_M || bearing_diff(a.1, b.1) > SAME_TARGET_DEG
        }
        _ => true,
    }
}

fn same(a: &Wall, b: &Wall) -> bool {
    (a.line.rho_m - b.line.rho_m).abs() <= SAME_WALL_M
        && bearing_diff(a.line.alpha_deg, b.line.alpha_deg) <= SAME_WALL_DEG
}

/// Compares two extractions of the same scan: each of A's walls is matched to the nearest
/// unmatched wall of B within [`SAME_WALL_M`] and [`SAME_WALL_DEG`].
pub fn compare(a: &Snapshot, b: &Snapshot) -> AbDiff {
    let mut taken = vec![false; b.walls.len()];
    let mut d = AbDiff::default();
    for wa in &a.walls {
        let best = b
            .walls
            .iter()
            .enumerate()
            .filter(|(j, wb)| !taken[*j] && same(wa, wb))
            .min_by(|x, y| {
                let dx = (x.1.line.rho_m - wa.line.rho_m).abs();
                let dy = (y.1.line.rho_m - wa.line.rho_m).abs();
                dx.total_cmp(&dy)
            });
        match best {
            Some((j, wb)) => {
                taken[j] = true;
                d.both.push((
                    wa.line.rho_m,
                    wa.line.alpha_deg,
                    wb.line.rho_m,
                    wb.line.alpha_deg,
                ));
            }
            None => d.only_a.push((wa.line.rho_m, wa.line.alpha_deg)),
        }
    }
    for (wb, t) in b.walls.iter().zip(&taken) {
        if !t {
            d.only_b.push((wb.line.rho_m, wb.line.alpha_deg));
        }
    }
    d.target_a = a.target.map(|t| (t.rho_m, t.alpha_robot_deg));
    d.target_b = b.target.map(|t| (t.rho_m, t.alpha_robot_deg));
    d
}

/// The keys whose values differ between two parameter sets: (key, A's value, B's value).
pub fn differing_keys(a: &Params, b: &Params) -> Vec<(&'static str, String, String)> {
    crate::engine::param_table::diff(a, b)
        .into_iter()
        .map(|(k, x, y)| (k, x.to_string(), y.to_string()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::source::Event;
    use crate::source::feeder::ping_in;
    use crate::source::sim::{EchoModel, Scene, Simulator};

    /// The simulated pool's first seconds through an engine.
    fn extracted(p: Params) -> Engine {
        let mut scene = Scene::rectangular_pool();
        scene.duration_s = 12.0;
        let mut e = Engine::new(p).expect("params");
        let mut heading = 0.0;
        for ev in Simulator::new(scene, EchoModel::default(), 1) {
            match ev {
                Event::Heading(h) => heading = h.degrees,
                Event::Ping(p) => {
                    let _ = e.insert(&ping_in(&p, heading));
                }
                _ => {}
            }
        }
        e.refresh();
        e
    }

    #[test]
    fn a_higher_threshold_loses_walls_and_the_comparison_says_so() {
        let a = extracted(Params::default());
        assert!(!a.snapshot().walls.is_empty());
        let same = compare(a.snapshot(), a.snapshot());
        assert!(same.only_a.is_empty() && same.only_b.is_empty());
        assert_eq!(same.both.len(), a.snapshot().walls.len());
        assert!(!same.targets_differ());
        let mut p = Params::default();
        p.filter.threshold = 250;
        let b = extracted(p.clone());
        let d = compare(a.snapshot(), b.snapshot());
        assert_eq!(d.only_a.len(), a.snapshot().walls.len(), "{d:?}");
        assert!(d.only_b.is_empty() && d.targets_differ());
        let keys = differing_keys(&Params::default(), &p);
        assert_eq!(keys.len(), 1);
        assert_eq!(keys[0].0, "filter.threshold");
    }
}
