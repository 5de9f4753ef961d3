//! Alarms from the extraction, ping by ping: a wall nearer than `alarms.near_m` (the nearest
//! point of any wall segment, at any bearing), the target lost (no wall in the target sector
//! for `alarms.lost_revolutions` revolutions' worth of pings), the target switched (another
//! wall id became the target). Each is raised once when it starts; a wall that stays too close
//! is not raised again until it has gone away. Deterministic, like the rest of the engine: the
//! console and the controller each keep a watch over the same snapshots and agree.

use super::params::AlarmParams;
use super::refit::Wall;
use super::snapshot::Snapshot;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AlarmKind {
    /// Wall `id` came within `distance_m` of the sonar.
    TooClose {
        /// The wall.
        id: u64,
        /// Nearest distance of its segments (m).
        distance_m: f64,
    },
    /// No wall in the target sector for the configured revolutions.
    TargetLost,
    /// The target moved from one wall to another.
    TargetSwitched {
        /// The previous target's id.
        from: u64,
        /// The new target's id.
        to: u64,
    },
}

/// One alarm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Alarm {
    /// Time of the ping that raised it (s, the sources' clock).
    pub time_s: f64,
    /// What happened.
    #[serde(flatten)]
    pub kind: AlarmKind,
}

impl std::fmt::Display for Alarm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.kind {
            AlarmKind::TooClose { id, distance_m } => {
                write!(f, "wall {id} too close: {distance_m:.2} m")
            }
            AlarmKind::TargetLost => write!(f, "target lost: no wall in the sector"),
            AlarmKind::TargetSwitched { from, to } => {
                write!(f, "target switched: wall {from} -> wall {to}")
            }
        }
    }
}

/// Distance from the sonar to the segment a–b (north, east; m).
fn segment_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (-(a[0] * d[0] + a[1] * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a[0] + t * d[0]).hypot(a[1] + t * d[1])
}

/// Distance from the sonar to the nearest point of a wall's segments (m).
pub fn wall_distance(w: &Wall) -> f64 {
    w.segments
        .iter()
        .map(|g| segment_distance(g.start_ne, g.end_ne))
        .fold(segment_distance(w.start_ne, w.end_ne), f64::min)
}

/// The state alarms are raised from.
#[derive(Debug, Clone, Default)]
pub struct AlarmWatch {
    /// Walls too close now (so each is raised once per approach).
    close: Vec<u64>,
    /// The target at the last ping.
    target: Option<u64>,
    /// Pings since the target was last seen, and whether "lost" was raised.
    without_target: u64,
    lost_raised: bool,
}

impl AlarmWatch {
    /// A watch with nothing seen.
    pub fn new() -> Self {
        Self::default()
    }

    /// The walls of `s` were renumbered (the console took the canonical run's ids): what the
    /// watch remembers takes the new numbers, so a renumbering raises nothing by itself.
    pub fn renumbered(&mut self, s: &Snapshot, p: &AlarmParams) {
        if let Some(t) = s.target {
            self.target = Some(t.id);
        }
        if p.near_m > 0.0 {
            self.close = s
                .walls
                .iter()
                .filter(|w| wall_distance(w) < p.near_m)
                .map(|w| w.id)
                .collect();
        }
    }

    /// The alarms the newest snapshot raises.
    pub fn update(&mut self, s: &Snapshot, p: &AlarmParams) -> Vec<Alarm> {
        let mut out = Vec::new();
        let at = |kind| Alarm {
            time_s: s.time_s,
            kind,
        };
        if p.near_m > 0.0 {
            let mut close = Vec::new();
            for w in &s.walls {
                let d = wall_distance(w);
                if d < p.near_m {
                    close.push(w.id);
                    if !self.close.contains(&w.id) {
                        out.push(at(AlarmKind::TooClose {
                            id: w.id,
                            distance_m: d,
                        }));
                    }
                }
            }
            self.close = close;
        }
        // While the first revolution builds, walls appear one after another and the target
        // moves to each nearer one found: that is the scan forming, not the target switching.
        let per_rev = (360.0 / s.step_deg.max(0.05)).round() as u64;
        match (self.target, s.target.map(|t| t.id)) {
            (Some(a), Some(b)) if a != b && s.pings >= per_rev => {
                out.push(at(AlarmKind::TargetSwitched { from: a, to: b }))
            }
            _ => {}
        }
        match s.target {
            Some(t) => {
                self.target = Some(t.id);
                self.without_target = 0;
                self.lost_raised = false;
            }
            None => {
                self.without_target += 1;
                let per_rev = (360.0 / s.step_deg.max(0.05)).round() as u64;
                // Only once a target had been seen: a dive that starts without one is not lost.
                if self.target.is_some()
                    && !self.lost_raised
                    && self.without_target >= per_rev * u64::from(p.lost_revolutions.max(1))
                {
                    self.lost_raised = true;
                    out.push(at(AlarmKind::TargetLost));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::line_fit::Line;
    use crate::engine::refit::{Wall, WallSegment};
    use crate::engine::target::Target;

    fn wall(id: u64, a: [f64; 2], b: [f64; 2]) -> Wall {
        Wall {
            id,
            line: Line {
                rho_m: 1.0,
                alpha_deg: 0.0,
            },
            points: 10,
            rms_m: 0.01,
            start_deg: 0.0,
            end_deg: 10.0,
            start_ne: a,
            end_ne: b,
            segments: vec![WallSegment {
                start_deg: 0.0,
                end_deg: 10.0,
                start_ne: a,
                end_ne: b,
                points: 10,
            }],
            cluster: 0,
            members: Vec::new(),
            age_s: 0.0,
        }
    }

    fn snap(walls: Vec<Wall>, target: Option<u64>) -> Snapshot {
        Snapshot {
            time_s: 1.0,
            pings: 100,
            step_deg: 90.0, // four pings a revolution
            target: target.map(|id| Target {
                rho_m: 1.0,
                alpha_deg: 0.0,
                alpha_robot_deg: 0.0,
                wall: 0,
                id,
            }),
            walls,
            ..Snapshot::default()
        }
    }

    #[test]
    fn the_nearest_point_of_a_segment_not_its_line() {
        // The line passes 0.3 m from the sonar, the segment ends 2 m along it.
        assert!((segment_distance([0.3, 2.0], [0.3, 5.0]) - 0.3f64.hypot(2.0)).abs() < 1e-12);
        assert!((segment_distance([0.3, -1.0], [0.3, 1.0]) - 0.3).abs() < 1e-12);
    }

    #[test]
    fn the_distance_to_a_slanting_segment_and_to_a_point() {
        // From (1, -2) to (4, 2): the foot of the perpendicular is a fifth of the way along,
        // at (1.6, -1.2), 2 m from the sonar (3-4-5 triangles).
        assert!((segment_distance([1.0, -2.0], [4.0, 2.0]) - 2.0).abs() < 1e-12);
        // A segment of no length is its point.
        assert!((segment_distance([3.0, 4.0], [3.0, 4.0]) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_wall_exactly_at_the_alarm_distance_is_not_too_close() {
        let p = AlarmParams::default();
        let at = p.near_m;
        let mut w = AlarmWatch::new();
        let edge = wall(4, [at, -1.0], [at, 1.0]);
        assert!(w.update(&snap(vec![edge], None), &p).is_empty());
        let inside = wall(4, [at - 1e-9, -1.0], [at - 1e-9, 1.0]);
        assert_eq!(w.update(&snap(vec![inside], None), &p).len(), 1);
    }

    #[test]
    fn the_target_moving_while_the_first_revolution_builds_is_no_switch() {
        let p = AlarmParams::default();
        let mut w = AlarmWatch::new();
        let far = |id| wall(id, [3.0, -1.0], [3.0, 1.0]);
        let first = |pings, target| Snapshot {
            pings,
            ..snap(vec![far(1), far(2)], Some(target))
        };
        // Four pings a revolution: at pings 1-3 the target may move; from ping 4 it switches.
        assert!(w.update(&first(1, 1), &p).is_empty());
        assert!(w.update(&first(3, 2), &p).is_empty());
        let a = w.update(&first(4, 1), &p);
        assert_eq!(
            a.iter().map(|x| x.kind).collect::<Vec<_>>(),
            [AlarmKind::TargetSwitched { from: 2, to: 1 }]
        );
    }

    #[test]
    fn a_renumbering_raises_nothing() {
        let p = AlarmParams::default();
        let mut w = AlarmWatch::new();
        let near = |id| wall(id, [0.4, -1.0], [0.4, 1.0]);
        assert_eq!(w.update(&snap(vec![near(2)], Some(2)), &p).len(), 1);
        // The same wall, the same target, under the canonical run's number.
        w.renumbered(&snap(vec![near(1)], Some(1)), &p);
        assert!(w.update(&snap(vec![near(1)], Some(1)), &p).is_empty());
    }

    #[test]
    fn alarms_are_raised_once_when_they_start() {
        let p = AlarmParams::default();
        let mut w = AlarmWatch::new();
        let near = wall(4, [0.4, -1.0], [0.4, 1.0]);
        let far = wall(5, [3.0, -1.0], [3.0, 1.0]);
        let a = w.update(&snap(vec![near.clone(), far.clone()], Some(5)), &p);
        assert_eq!(a.len(), 1);
        assert_eq!(a[0].to_string(), "wall 4 too close: 0.40 m");
        assert!(
            w.update(&snap(vec![near.clone(), far.clone()], Some(5)), &p)
                .is_empty()
        );
        // Gone and back: raised again. The target moving to wall 4: switched.
        assert!(w.update(&snap(vec![far.clone()], Some(5)), &p).is_empty());
        let a = w.update(&snap(vec![near, far], Some(4)), &p);
        assert_eq!(a.len(), 2, "{a:?}");
        assert!(
            a.iter()
                .any(|x| x.kind == AlarmKind::TargetSwitched { from: 5, to: 4 })
        );
        // No target for two revolutions (eight pings): lost, once.
        let mut lost = 0;
        for _ in 0..20 {
            lost += w
                .update(&snap(Vec::new(), None), &p)
                .iter()
                .filter(|x| x.kind == AlarmKind::TargetLost)
                .count();
        }
        assert_eq!(lost, 1);
        let json = serde_json::to_value(Alarm {
            time_s: 2.0,
            kind: AlarmKind::TargetLost,
        })
        .expect("json");
        assert_eq!(
            json,
            serde_json::json!({"time_s": 2.0, "kind": "target_lost"})
        );
    }
}
