//! Recording and replay in MCAP, so sessions open in Foxglove and other robotics tools.
//!
//! Channels (topic — encoding — content):
//! - `/sonar/raw` — `application/octet-stream` — one message per decoded frame, exactly the bytes
//!   received; channel metadata `protocol` = `tritech` | `ping360`.
//! - `/sonar/skipped` — `application/octet-stream` — bytes a decoder skipped (garbage, cut frames).
//! - `/sonar/ping` — `json` — pings from sources without a wire frame (Girona text, simulator
//!   in-process): `{time_s, head_angle_deg, bin_length_m, intensities, step_deg, range_m}`.
//! - `/heading` — `json` — `{"degrees": …}`, the heading paired with the pings.
//! - `/params` — `json` — the full engine parameters whenever the operator changes them.
//! - `/extraction` — `json` with a JSON Schema — the `extract` line of each update.
//!
//! Messages are written unchunked and the file is flushed as it goes, so a recording cut at any
//! byte (power loss topside) still replays up to its last complete message. Log times are
//! nanoseconds of the sources' clock.

mod reader;
mod writer;

pub use reader::{McapReader, is_mcap};
pub use writer::Recorder;

/// The MCAP magic bytes.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Topic of raw wire frames.
pub const RAW: &str = "/sonar/raw";
/// Topic of skipped bytes.
pub const SKIPPED: &str = "/sonar/skipped";
/// Topic of pings without a wire frame.
pub const PING: &str = "/sonar/ping";
/// Topic of headings.
pub const HEADING: &str = "/heading";
/// Topic of parameter changes.
pub const PARAMS: &str = "/params";
/// Topic of extraction results.
pub const EXTRACTION: &str = "/extraction";

/// Seconds to MCAP nanoseconds (negative and non-finite times clamp to 0). Whole seconds and the
/// fraction are converted apart, so Unix times survive the round trip through [`from_ns`]
/// exactly (their f64 spacing is far above a nanosecond).
pub fn to_ns(t_s: f64) -> u64 {
    if !(t_s.is_finite() && t_s > 0.0) {
        return 0;
    }
    let secs = t_s.floor();
    let frac = ((t_s - secs) * 1e9).round() as u64;
    (secs as u64)
        .saturating_mul(1_000_000_000)
        .saturating_add(frac)
}

/// MCAP nanoseconds to seconds.
pub fn from_ns(ns: u64) -> f64 {
    (ns / 1_000_000_000) as f64 + (ns % 1_000_000_000) as f64 / 1e9
}

/// Copies a whole recording into an MCAP file (pings as their wire frames where they have one);
/// returns the source's counters.
pub fn record_from(
    rec: &mut dyn crate::source::file::Recording,
    out: &std::path::Path,
) -> Result<crate::source::file::ReadStats, crate::report::dump::DumpError> {
    use crate::report::dump::DumpError;
    let mut w = Recorder::create(out).map_err(DumpError::Output)?;
    for ev in &mut *rec {
        w.event(&ev.map_err(DumpError::Input)?)
            .map_err(DumpError::Output)?;
    }
    w.finish().map_err(DumpError::Output)?;
    Ok(rec.stats())
}

/// A ping as JSON on `/sonar/ping`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PingJson {
    /// Time (s).
    pub time_s: f64,
    /// Head angle (deg).
    pub head_angle_deg: f64,
    /// Bin length (m).
    pub bin_length_m: f64,
    /// Intensities.
    pub intensities: Vec<u8>,
    /// Step (deg).
    pub step_deg: Option<f64>,
    /// Range (m).
    pub range_m: Option<f64>,
}

/// JSON Schema of the `/extraction` messages.
pub const EXTRACTION_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "sonarwall extraction",
  "type": "object",
  "required": ["time_s", "ping", "heading_deg", "walls", "target"],
  "properties": {
    "time_s": {"type": "number", "description": "seconds since the first ping"},
    "ping": {"type": "integer"},
    "heading_deg": {"type": "number"},
    "walls": {"type": "array", "items": {"type": "object",
      "required": ["id", "rho_m", "alpha_deg", "points", "rms_m", "start_deg", "end_deg", "segments"],
      "properties": {"id": {"type": "integer", "description": "kept while the wall persists"},
        "rho_m": {"type": "number"}, "alpha_deg": {"type": "number"}, "points": {"type": "integer"},
        "rms_m": {"type": "number"}, "start_deg": {"type": "number"}, "end_deg": {"type": "number"},
        "segments": {"type": "array", "items": {"type": "object", "required": ["start_deg", "end_deg"],
          "properties": {"start_deg": {"type": "number"}, "end_deg": {"type": "number"}}}}}}},
    "target": {"oneOf": [{"type": "null"}, {"type": "object", "required": ["id", "rho_m", "alpha_deg", "alpha_robot_deg"],
      "properties": {"id": {"type": "integer"}, "rho_m": {"type": "number"}, "alpha_deg": {"type": "number"},
        "alpha_robot_deg": {"type": "number"}}}]}
  }
}"#;

#[cfg(test)]
mod schema_tests {
    use crate::report::json::{ExtractLine, SegmentLine, TargetLine, WallLine};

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
            }],
            target: Some(TargetLine {
                id: 7,
                rho_m: 2.0,
                alpha_deg: 90.0,
                alpha_robot_deg: 80.0,
            }),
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
