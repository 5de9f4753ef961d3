//! The event model every source produces: pings and headings, whatever the wire or file.

use std::sync::Arc;

/// A sonar's wire protocol: what a ping's frame was decoded from, what a live head speaks, what
/// the simulator writes. The one such enum (`--protocol` on the command line, `protocol` in
/// scene files and recordings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireProtocol {
    /// Tritech SeaNet (mtHeadData).
    #[default]
    Tritech,
    /// Blue Robotics Ping protocol (Ping360 device_data).
    Ping360,
}

impl WireProtocol {
    /// Its name in recordings and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Tritech => "tritech",
            Self::Ping360 => "ping360",
        }
    }

    /// The protocol called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "tritech" => Some(Self::Tritech),
            "ping360" => Some(Self::Ping360),
            _ => None,
        }
    }
}

/// The bytes a ping arrived in, kept so a recording can store exactly what was received.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WireFrame {
    /// Protocol of the bytes.
    pub protocol: WireProtocol,
    /// One complete frame.
    pub bytes: Arc<[u8]>,
}

/// What a device said about the ping besides its profile, kept for display and re-encoding.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeviceMeta {
    /// Bearing in the device's own units (1/16 gradian for Tritech, gradians for Ping360).
    pub raw_bearing: Option<u32>,
    /// Step between pings (deg).
    pub step_deg: Option<f64>,
    /// Configured range (m).
    pub range_m: Option<f64>,
    /// Receiver gain in the device's own units.
    pub gain: Option<f64>,
    /// Sector limits as head angles (deg, clockwise from forward), when not a full circle.
    pub sector_deg: Option<(f64, f64)>,
    /// The wire frame the ping was decoded from, when it came over a wire protocol.
    pub frame: Option<WireFrame>,
}

/// One sonar ping.
#[derive(Debug, Clone, PartialEq)]
pub struct Ping {
    /// Receive time (s since the Unix epoch for live and timestamped logs, else since start).
    pub time_s: f64,
    /// Head angle θs (deg, clockwise from the vehicle's forward axis, [0, 360)).
    pub head_angle_deg: f64,
    /// Range of one bin (m).
    pub bin_length_m: f64,
    /// Intensities 0–255, bin 0 nearest.
    pub intensities: Vec<u8>,
    /// Device fields.
    pub device: DeviceMeta,
}

/// One compass reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading {
    /// Receive time (s, same clock as pings).
    pub time_s: f64,
    /// Heading ψ (deg, compass, clockwise from north).
    pub degrees: f64,
}

/// The vehicle's attitude and depth from the autopilot, recorded on `/vehicle` for later motion
/// compensation (the engine does not use them yet).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vehicle {
    /// Receive time (s, same clock as pings).
    pub time_s: f64,
    /// Roll (deg, right side down positive).
    pub roll_deg: f64,
    /// Pitch (deg, nose up positive).
    pub pitch_deg: f64,
    /// Depth (m, positive down), when the autopilot reports one.
    pub depth_m: Option<f64>,
}

/// Where the vehicle is in a ground-fixed metric frame (north, east; origin arbitrary, only
/// differences are used), from a navigation log, the autopilot's position estimate or a DVL:
/// the engine keeps each wall point where it is on the ground while the vehicle moves.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Nav {
    /// Time of the fix (s, same clock as pings).
    pub time_s: f64,
    /// Position north of the frame's origin (m).
    pub north_m: f64,
    /// Position east of the frame's origin (m).
    pub east_m: f64,
    /// Depth (m, positive down), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<f64>,
    /// Velocity north, east, down (m/s), when the source measures it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_ned: Option<[f64; 3]>,
}

/// Largest coordinate a fix may have (m): 10 000 km holds any local frame and any projected one
/// (UTM northings reach 10 000 km); beyond it a fix is garbage, not a place.
pub const MAX_NAV_COORD_M: f64 = 1.0e7;
/// Fastest velocity a source may report (m/s): ten times a small ROV's top speed; beyond it a
/// report is garbage.
pub const MAX_NAV_REPORTED_SPEED_M_S: f64 = 20.0;
/// Deepest depth a fix may have (m): the deepest ocean is 11 km.
pub const MAX_NAV_DEPTH_M: f64 = 12_000.0;

impl Nav {
    /// Why no vehicle can have this fix (a value that is not finite, a coordinate, depth or
    /// velocity no vehicle reaches), or `None` when it is plausible. Every navigation reader
    /// refuses such fixes before they reach the pairing, and counts them.
    pub fn implausible(&self) -> Option<&'static str> {
        let finite = |x: f64| x.is_finite();
        if !(finite(self.time_s) && finite(self.north_m) && finite(self.east_m)) {
            return Some("not finite");
        }
        if self.north_m.abs() > MAX_NAV_COORD_M || self.east_m.abs() > MAX_NAV_COORD_M {
            return Some("position out of range");
        }
        if self
            .depth_m
            .is_some_and(|d| !d.is_finite() || d.abs() > MAX_NAV_DEPTH_M)
        {
            return Some("depth out of range");
        }
        if let Some(v) = self.velocity_ned
            && !(v.iter().all(|x| x.is_finite())
                && v[0].hypot(v[1]).hypot(v[2]) <= MAX_NAV_REPORTED_SPEED_M_S)
        {
            return Some("velocity out of range");
        }
        None
    }
}

/// Bytes a decoder skipped (garbage, cut frames), kept so a recording holds everything received.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedBytes {
    /// Receive time (ns resolution as recorded; s).
    pub time_ns: u64,
    /// The bytes.
    pub bytes: Vec<u8>,
}

/// Anything a source can report.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A sonar ping.
    Ping(Ping),
    /// A heading reading.
    Heading(Heading),
    /// The vehicle's attitude and depth.
    Vehicle(Vehicle),
    /// The vehicle's position in a ground-fixed frame.
    Nav(Nav),
    /// Bytes that were not part of any frame.
    Skipped(SkippedBytes),
}

impl Event {
    /// When it happened (s, the pings' clock).
    pub fn time_s(&self) -> f64 {
        match self {
            Event::Ping(p) => p.time_s,
            Event::Heading(h) => h.time_s,
            Event::Vehicle(v) => v.time_s,
            Event::Nav(n) => n.time_s,
            Event::Skipped(s) => from_ns(s.time_ns),
        }
    }
}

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

/// What a marker marks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MarkerKind {
    /// The operator's bookmark (its text is the note).
    Bookmark,
    /// An alarm the engine raised.
    Alarm,
    /// The live source changed state (stalled, reconnecting, streaming again).
    Source,
    /// A parameter change.
    Params,
    /// The wall-following drive changed state (engaged, held and why, aborted).
    Drive,
}

/// A marker kept in a recording (`/sonarwall/marker`): made live, shown again on replay.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecordedMarker {
    /// Dive time on the sources' clock (s; the log time of the message).
    pub time_s: f64,
    /// What it marks.
    pub kind: MarkerKind,
    /// What it says.
    pub text: String,
}
