//! What a heading input reports, in the operator's words: which source, whether the autopilot
//! has been heard, whether headings are streaming or have gone stale. The walls are drawn
//! with the last heading either way, so a stale compass must be visible.

use std::sync::{Arc, Mutex};

/// A heading older than this is stale (ArduSub streams ATTITUDE at 10 Hz, NMEA compasses 1–20 Hz).
pub const HEADING_STALE_S: f64 = 2.0;

/// The counters and times a heading reader keeps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeadingStatus {
    /// What the input is, e.g. `mavlink:udpout:192.168.2.2:14660`.
    pub source: String,
    /// True when a HEARTBEAT from an autopilot is expected first (MAVLink).
    pub mavlink: bool,
    /// The autopilot followed (system, component), once heard.
    pub autopilot: Option<(u32, u8)>,
    /// Headings received.
    pub headings: u64,
    /// Receive time of the last heading (Unix s).
    pub last_heading_s: Option<f64>,
    /// The last heading (deg).
    pub last_degrees: Option<f64>,
    /// Frames or sentences that failed to decode.
    pub bad: u64,
    /// The last open or read failure.
    pub last_error: Option<String>,
    /// Position fixes received (MAVLink LOCAL_POSITION_NED).
    pub navs: u64,
    /// Receive time of the last position fix (Unix s).
    pub last_nav_s: Option<f64>,
    /// The NMEA talker and sentence followed ("HCHDT"), once heard: one port may carry
    /// several (a gyro's HDT and a compass's HDG), and mixing them makes every heading random.
    pub talker: Option<String>,
    /// Sentences from other talkers, not used.
    pub other_talkers: u64,
    /// MAVLink messages from components other than the autopilot followed, not used.
    pub ignored: u64,
    /// Position estimates refused: no vehicle has them ([`crate::source::Nav::implausible`]).
    pub refused_navs: u64,
}

/// The state of a heading input at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingState {
    /// MAVLink: no autopilot HEARTBEAT (nor ATTITUDE) yet.
    NoHeartbeat,
    /// Heard, but no heading yet.
    Waiting,
    /// Headings arriving.
    Streaming,
    /// The last heading is this old (s).
    Stale(f64),
}

impl HeadingStatus {
    /// A status for the input `source`.
    pub fn new(source: impl Into<String>, mavlink: bool) -> Self {
        Self {
            source: source.into(),
            mavlink,
            ..Default::default()
        }
    }

    /// The state at `now_s` (Unix s).
    pub fn state(&self, now_s: f64) -> HeadingState {
        match self.last_heading_s {
            Some(t) if now_s - t > HEADING_STALE_S => HeadingState::Stale((now_s - t).max(0.0)),
            Some(_) => HeadingState::Streaming,
            None if self.mavlink && self.autopilot.is_none() => HeadingState::NoHeartbeat,
            None => HeadingState::Waiting,
        }
    }

    /// One line for a status bar or a log: source, state and counters.
    pub fn describe(&self, now_s: f64) -> String {
        let state = self.state(now_s);
        let who = match self.autopilot {
            Some((sys, comp)) => format!(" (autopilot {sys}/{comp})"),
            None => String::new(),
        };
        let talker = match &self.talker {
            Some(t) if self.other_talkers > 0 => {
                format!(" ({t}; {} from other talkers ignored)", self.other_talkers)
            }
            Some(t) => format!(" ({t})"),
            None => String::new(),
        };
        let mut s = format!("heading {}{who}{talker}: {state}", self.source);
        if let (HeadingState::Streaming, Some(d)) = (state, self.last_degrees) {
            s.push_str(&format!(" · {d:.1}°"));
        }
        s.push_str(&self.describe_nav(now_s));
        if self.ignored > 0 {
            s.push_str(&format!(
                " · {} from other components ignored",
                self.ignored
            ));
        }
        if self.refused_navs > 0 {
            s.push_str(&format!(
                " · {} positions refused (implausible)",
                self.refused_navs
            ));
        }
        if self.bad > 0 {
            s.push_str(&format!(" · {} bad", self.bad));
        }
        if let Some(e) = &self.last_error {
            s.push_str(&format!(" · {e}"));
        }
        s
    }
}

impl HeadingStatus {
    /// The position estimate's state, for the same line: streaming, stale with its age, or
    /// none yet (an autopilot without one: the walls assume the vehicle stands still).
    pub fn describe_nav(&self, now_s: f64) -> String {
        match self.last_nav_s {
            Some(t) if now_s - t > crate::source::nav_track::STALE_AFTER_S => format!(
                " · position STALE: last fix {:.1} s ago (walls keep its frame)",
                (now_s - t).max(0.0)
            ),
            Some(_) => format!(" · position streaming ({} fixes)", self.navs),
            None if self.mavlink => " · no position estimate (walls assume a still vehicle)".into(),
            None => String::new(),
        }
    }
}

impl std::fmt::Display for HeadingState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HeadingState::NoHeartbeat => write!(f, "no heartbeat from the autopilot yet"),
            HeadingState::Waiting => write!(f, "waiting — no heading yet"),
            HeadingState::Streaming => write!(f, "streaming"),
            HeadingState::Stale(a) => write!(f, "STALE: last heading {a:.1} s ago"),
        }
    }
}

/// The status shared between a heading thread and whoever displays it.
pub type SharedHeadingStatus = Arc<Mutex<HeadingStatus>>;

/// Applies `f` to the shared status (a poisoned lock is skipped: the status is advisory).
pub fn update(status: &SharedHeadingStatus, f: impl FnOnce(&mut HeadingStatus)) {
    if let Ok(mut s) = status.lock() {
        f(&mut s);
    }
}

/// Records one heading received at `time_s`.
pub fn heard(status: &SharedHeadingStatus, time_s: f64, degrees: f64) {
    update(status, |s| {
        s.headings += 1;
        s.last_heading_s = Some(time_s);
        s.last_degrees = Some(degrees);
        s.last_error = None;
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn states_follow_the_heartbeat_and_the_age_of_the_last_heading() {
        let mut s = HeadingStatus::new("mavlink:udpout:127.0.0.1:14660", true);
        assert_eq!(s.state(100.0), HeadingState::NoHeartbeat);
        s.autopilot = Some((1, 1));
        assert_eq!(s.state(100.0), HeadingState::Waiting);
        s.last_heading_s = Some(100.0);
        s.last_degrees = Some(93.25);
        assert_eq!(s.state(101.0), HeadingState::Streaming);
        assert!(s.describe(101.0).contains("autopilot 1/1"));
        assert!(s.describe(101.0).contains("93.2°"), "{}", s.describe(101.0));
        assert_eq!(s.state(103.5), HeadingState::Stale(3.5));
        assert!(s.describe(103.5).contains("STALE: last heading 3.5 s ago"));
        let nmea = HeadingStatus::new("udp://127.0.0.1:10110", false);
        assert_eq!(nmea.state(0.0), HeadingState::Waiting);
    }
}
