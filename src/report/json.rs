//! The JSON line format of `extract` and `live --headless`; other tools parse it, so the field
//! names and meanings are a contract (README, "Output formats").

use serde::Serialize;

use crate::engine::Snapshot;

/// One piece of a wall as printed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SegmentLine {
    /// Bearing of the piece's first point, clockwise (deg).
    pub start_deg: f64,
    /// Bearing of its last point (deg).
    pub end_deg: f64,
}

/// One wall as printed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WallLine {
    /// Id the wall keeps while it persists (never reused within a run).
    pub id: u64,
    /// ρ (m).
    pub rho_m: f64,
    /// α, compass bearing of the perpendicular foot (deg).
    pub alpha_deg: f64,
    /// Wall points in the refit.
    pub points: usize,
    /// RMS perpendicular error (m).
    pub rms_m: f64,
    /// Bearing of the first point, clockwise (deg).
    pub start_deg: f64,
    /// Bearing of the last point (deg).
    pub end_deg: f64,
    /// The wall's pieces, clockwise (a doorway or a shadow splits a wall).
    pub segments: Vec<SegmentLine>,
}

/// The target as printed.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TargetLine {
    /// Id of the wall chosen.
    pub id: u64,
    /// ρ* (m).
    pub rho_m: f64,
    /// α* (deg, compass).
    pub alpha_deg: f64,
    /// α* relative to the vehicle (deg, (−180, 180]).
    pub alpha_robot_deg: f64,
}

/// One line of output.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ExtractLine {
    /// Time since the first ping (s, rounded to the microsecond).
    pub time_s: f64,
    /// Index of the ping this line follows (0-based).
    pub ping: u64,
    /// Vehicle heading at that ping (deg).
    pub heading_deg: f64,
    /// Walls, one per line, in cluster order.
    pub walls: Vec<WallLine>,
    /// The wall to follow, or null.
    pub target: Option<TargetLine>,
}

impl ExtractLine {
    /// The printed form of a snapshot; `t0` is the time of the first ping.
    pub fn from_snapshot(s: &Snapshot, t0: f64) -> Self {
        Self {
            // Microseconds: enough for any sonar, and stable across recording and replay.
            time_s: ((s.time_s - t0) * 1e6).round() / 1e6,
            ping: s.pings.saturating_sub(1),
            heading_deg: s.heading_deg,
            walls: s
                .walls
                .iter()
                .map(|w| WallLine {
                    id: w.id,
                    rho_m: w.line.rho_m,
                    alpha_deg: w.line.alpha_deg,
                    points: w.points,
                    rms_m: w.rms_m,
                    start_deg: w.start_deg,
                    end_deg: w.end_deg,
                    segments: w
                        .segments
                        .iter()
                        .map(|g| SegmentLine {
                            start_deg: g.start_deg,
                            end_deg: g.end_deg,
                        })
                        .collect(),
                })
                .collect(),
            target: s.target.map(|t| TargetLine {
                id: t.id,
                rho_m: t.rho_m,
                alpha_deg: t.alpha_deg,
                alpha_robot_deg: t.alpha_robot_deg,
            }),
        }
    }

    /// One JSON line without the newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}
