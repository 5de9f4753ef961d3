//! The JSON line format of `extract` and `live --headless`; other tools parse it, so the field
//! names and meanings are a contract (README, "Output formats").

use serde::{Deserialize, Serialize};

use crate::engine::Snapshot;

/// One piece of a wall as printed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct SegmentLine {
    /// Bearing of the piece's first point, clockwise (deg).
    pub start_deg: f64,
    /// Bearing of its last point (deg).
    pub end_deg: f64,
}

/// One wall as printed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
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
    /// Time since its newest point (s, to the microsecond): how stale the wall is.
    #[serde(default)]
    pub age_s: f64,
}

/// The target as printed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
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

/// Where the vehicle's motion came from, and what the sweep made of it, as printed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
pub struct MotionLine {
    /// "nav", "sweep" or "none".
    pub source: crate::engine::motion::MotionSource,
    /// The velocity estimated from the sweep (north, east; m/s, to 0.1 mm/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_ne: Option<[f64; 2]>,
    /// Its σ, north and east (m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_sigma_ne: Option<[f64; 2]>,
    /// Axes the walls observe: "both", "one" or "none" (along an unobserved axis the vehicle is
    /// taken to stand still, or to keep the velocity last observed for one revolution).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observable: Option<String>,
    /// The direction of the observed axis (north, east; unit) when only one is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observed_axis_ne: Option<[f64; 2]>,
}

impl MotionLine {
    /// The printed form of a snapshot's motion.
    pub fn from_snapshot(s: &Snapshot) -> Self {
        let r4 = |x: f64| (x * 1e4).round() / 1e4;
        let mut line = Self {
            source: s.motion_source,
            ..Self::default()
        };
        if let Some(m) = &s.motion {
            line.velocity_ne = Some(m.velocity_ne.map(r4));
            line.velocity_sigma_ne = Some(m.sigma_ne().map(|x| r4(x.min(1e3))));
            line.observable = Some(
                match m.observable_axes() {
                    2 => "both",
                    1 => "one",
                    _ => "none",
                }
                .into(),
            );
            if m.observable_axes() == 1 {
                line.observed_axis_ne = m
                    .axes
                    .iter()
                    .find(|a| a.observable)
                    .map(|a| a.dir_ne.map(r4));
            }
        }
        line
    }
}

/// One line of output.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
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
    /// The vehicle's position at that ping (ground frame, north, east; m), when navigation is
    /// known: walls and target are as seen from there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_ne: Option<[f64; 2]>,
    /// Where the motion came from and the sweep's estimate of it.
    #[serde(default)]
    pub motion: MotionLine,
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
                    age_s: (w.age_s * 1e6).round() / 1e6,
                })
                .collect(),
            target: s.target.map(|t| TargetLine {
                id: t.id,
                rho_m: t.rho_m,
                alpha_deg: t.alpha_deg,
                alpha_robot_deg: t.alpha_robot_deg,
            }),
            position_ne: s.position_ne,
            motion: MotionLine::from_snapshot(s),
        }
    }

    /// One JSON line without the newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

/// Adds the `/extraction` channel (JSON, described by [`EXTRACTION_SCHEMA`]) to a recording.
pub fn extraction_channel<W: std::io::Write + std::io::Seek>(
    r: &mut crate::source::record::Recorder<W>,
) -> std::io::Result<u16> {
    r.json_channel(
        crate::source::record::EXTRACTION,
        "sonarwall.Extraction",
        EXTRACTION_SCHEMA,
    )
}

/// JSON Schema of the `/extraction` messages.
pub const EXTRACTION_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "sonarwall extraction",
  "type": "object",
  "required": ["time_s", "ping", "heading_deg", "walls", "target", "motion"],
  "properties": {
    "time_s": {"type": "number", "description": "seconds since the first ping"},
    "ping": {"type": "integer"},
    "heading_deg": {"type": "number"},
    "position_ne": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2,
      "description": "vehicle north, east in the navigation frame (m), present with navigation or motion from the sweep"},
    "motion": {"type": "object", "required": ["source"],
      "properties": {"source": {"enum": ["nav", "sweep", "none"]},
        "velocity_ne": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2,
          "description": "velocity estimated from the sweep, north, east (m/s)"},
        "velocity_sigma_ne": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "observable": {"enum": ["both", "one", "none"]},
        "observed_axis_ne": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}}},
    "walls": {"type": "array", "items": {"type": "object",
      "required": ["id", "rho_m", "alpha_deg", "points", "rms_m", "start_deg", "end_deg", "segments", "age_s"],
      "properties": {"id": {"type": "integer", "description": "kept while the wall persists"},
        "rho_m": {"type": "number"}, "alpha_deg": {"type": "number"}, "points": {"type": "integer"},
        "rms_m": {"type": "number"}, "start_deg": {"type": "number"}, "end_deg": {"type": "number"},
        "age_s": {"type": "number", "description": "seconds since the wall's newest point"},
        "segments": {"type": "array", "items": {"type": "object", "required": ["start_deg", "end_deg"],
          "properties": {"start_deg": {"type": "number"}, "end_deg": {"type": "number"}}}}}}},
    "target": {"oneOf": [{"type": "null"}, {"type": "object", "required": ["id", "rho_m", "alpha_deg", "alpha_robot_deg"],
      "properties": {"id": {"type": "integer"}, "rho_m": {"type": "number"}, "alpha_deg": {"type": "number"},
        "alpha_robot_deg": {"type": "number"}}}]}
  }
}"#;

#[cfg(test)]
mod schema_tests {
    use super::{ExtractLine, SegmentLine, TargetLine, WallLine};

    /// Keys of a JSON object.
    fn keys(v: &serde_json::Value) -> Vec<String> {
        v.as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// Names in a schema's `required` list.
    fn required(v: &serde_json::Value) -> Vec<String> {
        v["required"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default()
    }

    #[test]
    fn the_extraction_schema_requires_every_key_extract_writes() {
        let schema: serde_json::Value =
            serde_json::from_str(super::EXTRACTION_SCHEMA).expect("the schema is JSON");
        let line = ExtractLine {
            time_s: 1.0,
            ping: 3,
            heading_deg: 10.0,
            walls: vec![WallLine {
                id: 7,
                rho_m: 2.0,
                alpha_deg: 90.0,
                points: 30,
                rms_m: 0.01,
                start_deg: 40.0,
                end_deg: 140.0,
                segments: vec![SegmentLine {
                    start_deg: 40.0,
                    end_deg: 140.0,
                }],
                age_s: 0.5,
            }],
            target: Some(TargetLine {
                id: 7,
                rho_m: 2.0,
                alpha_deg: 90.0,
                alpha_robot_deg: 80.0,
            }),
            position_ne: None,
            motion: Default::default(),
        };
        let v: serde_json::Value = serde_json::from_str(&line.to_json()).expect("json");
        let mut top = keys(&v);
        top.sort();
        let mut want = required(&schema);
        want.sort();
        assert_eq!(top, want);
        let wall_schema = &schema["properties"]["walls"]["items"];
        for k in keys(&v["walls"][0]) {
            assert!(
                required(wall_schema).contains(&k),
                "wall key {k} missing from the schema"
            );
        }
        let target_schema = &schema["properties"]["target"]["oneOf"][1];
        for k in keys(&v["target"]) {
            assert!(
                required(target_schema).contains(&k),
                "target key {k} missing from the schema"
            );
        }
    }
}
