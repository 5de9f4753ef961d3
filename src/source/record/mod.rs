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

pub mod naming;
pub mod writer;

use crate::source::Event;
pub use crate::source::event::{from_ns, to_ns};
pub use writer::Recorder;

use crate::source::input::{InputError, ReadStats, Recording};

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
/// Topic of the vehicle's attitude and depth from the autopilot.
pub const VEHICLE: &str = "/vehicle";
/// Topic of the vehicle's position in a ground-fixed frame (JSON [`crate::source::Nav`]).
pub const NAV: &str = "/nav";
/// JSON schema of `/nav`.
pub const NAV_SCHEMA: &str = r#"{"title":"sonarwall.Nav","type":"object","properties":{"time_s":{"type":"number","description":"time of the fix (s)"},"north_m":{"type":"number","description":"north of an arbitrary ground-fixed origin (m)"},"east_m":{"type":"number","description":"east of that origin (m)"},"depth_m":{"type":"number","description":"depth, positive down (m)"},"velocity_ned":{"type":"array","items":{"type":"number"},"minItems":3,"maxItems":3,"description":"velocity north, east, down (m/s)"}},"required":["time_s","north_m","east_m"]}"#;
/// JSON Schema of a `/vehicle` message.
pub const VEHICLE_SCHEMA: &str = r#"{"title":"sonarwall.Vehicle","type":"object","properties":{"time_s":{"type":"number","description":"receive time (s)"},"roll_deg":{"type":"number","description":"roll, right side down positive (deg)"},"pitch_deg":{"type":"number","description":"pitch, nose up positive (deg)"},"depth_m":{"type":["number","null"],"description":"depth, positive down (m)"}},"required":["time_s","roll_deg","pitch_deg"]}"#;
/// Topic of parameter changes.
pub const PARAMS: &str = "/params";
/// Topic of extraction results.
pub const EXTRACTION: &str = "/extraction";
/// Topic of the operator's and the console's markers (bookmarks, alarms, source state
/// changes made live), read back as timeline markers.
pub const MARKER: &str = "/sonarwall/marker";
/// JSON Schema of a `/sonarwall/marker` message.
pub const MARKER_SCHEMA: &str = r#"{"title":"sonarwall.Marker","type":"object","properties":{"time_s":{"type":"number","description":"dive time on the sources' clock (s)"},"kind":{"enum":["bookmark","alarm","source","params"]},"text":{"type":"string"}},"required":["time_s","kind","text"]}"#;

pub use crate::source::event::{MarkerKind, RecordedMarker};

/// What a higher layer adds to a recording as its events go in (the extraction results and
/// their Foxglove views): called after each event is written, with the event as it will
/// replay, and once at the end.
pub trait Annotator<W: std::io::Write + std::io::Seek> {
    /// After `ev` was written.
    fn event(&mut self, r: &mut Recorder<W>, ev: &Event) -> std::io::Result<()>;
    /// Before the recording is closed.
    fn finish(&mut self, r: &mut Recorder<W>) -> std::io::Result<()>;
}

/// An annotator that adds nothing (a bare copy).
pub struct NoAnnotation;

impl<W: std::io::Write + std::io::Seek> Annotator<W> for NoAnnotation {
    fn event(&mut self, _: &mut Recorder<W>, _: &Event) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self, _: &mut Recorder<W>) -> std::io::Result<()> {
        Ok(())
    }
}

/// The file type recordings are written through.
pub type FileRecorder = Recorder<std::io::BufWriter<std::fs::File>>;

/// Copies a whole recording into an MCAP file (pings as their wire frames where they have one)
/// with what `annotate` adds; returns the source's counters.
pub fn record_from(
    rec: &mut dyn Recording,
    out: &std::path::Path,
    annotate: &mut dyn Annotator<std::io::BufWriter<std::fs::File>>,
) -> Result<ReadStats, RecordError> {
    let mut w = Recorder::create(out).map_err(RecordError::Output)?;
    for ev in &mut *rec {
        let ev = ev.map_err(RecordError::Input)?;
        w.event(&ev).map_err(RecordError::Output)?;
        annotate.event(&mut w, &ev).map_err(RecordError::Output)?;
    }
    annotate.finish(&mut w).map_err(RecordError::Output)?;
    w.finish().map_err(RecordError::Output)?;
    Ok(rec.stats())
}

/// Why copying a recording stopped.
#[derive(Debug)]
pub enum RecordError {
    /// The input could not be read.
    Input(InputError),
    /// Writing the recording failed.
    Output(std::io::Error),
}

impl std::fmt::Display for RecordError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Input(e) => write!(f, "{e}"),
            Self::Output(e) => write!(f, "output: {e}"),
        }
    }
}

impl std::error::Error for RecordError {}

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

impl PingJson {
    /// A ping as `/sonar/ping` carries it (pings without a wire frame).
    pub fn from_ping(p: &crate::source::Ping) -> Self {
        Self {
            time_s: p.time_s,
            head_angle_deg: p.head_angle_deg,
            bin_length_m: p.bin_length_m,
            intensities: p.intensities.clone(),
            step_deg: p.device.step_deg,
            range_m: p.device.range_m,
        }
    }
}
