//! The live side of a [`Session`]: opening a sonar on this machine, its recording and controller
//! output (both owned by the engine thread, set by commands), how old its data is, Disconnect
//! (which keeps the timeline), and the server handed from one source to the next.

use std::path::PathBuf;

use super::{RecordingInfo, Session, SonarControl, SourceInfo};
use crate::console::live_follower::LiveFollower;
use crate::console::playback::Playback;
use crate::console::serving::Serving;
use crate::engine::Params;
use crate::runtime::{ControllerStatus, EngineCommand};
use crate::source::file::ReadStats;
use crate::source::live::now_s;
use crate::source::record::{MarkerKind, RecordedMarker};
use crate::source::replay::Timeline;

/// Live data older than this (s) is stale: the sweep says NO DATA, walls and target are marked
/// with their age, and the rate reads what arrived in the last [`RATE_WINDOW_S`].
pub const STALE_AFTER_S: f64 = 1.5;
/// The window live rates are counted over (s): a head that went quiet reads 0 after it.
pub const RATE_WINDOW_S: f64 = 2.0;

/// A live sonar to open: where it is, where headings come from, and the outputs asked for on
/// the command line (the console's source row asks for neither: Connect never records).
#[derive(Debug, Clone)]
pub struct LiveStart {
    /// The sonar's port and how to keep it talking.
    pub serial: crate::source::live::SerialConfig,
    /// Where headings come from.
    pub heading: crate::source::live::heading::HeadingInput,
    /// Record from the first ping (`live --record`); an existing file is never overwritten.
    pub record: Option<std::path::PathBuf>,
    /// Feed the wall-following controller from the first ping (`live --controller`).
    pub controller: Option<String>,
    /// A Water Linked DVL for the vehicle's position (`HOST:PORT`, `live --nav`).
    pub dvl: Option<String>,
    /// Drive an ArduSub vehicle along the wall (`live --drive`), from the Follow panel.
    pub drive: Option<crate::runtime::drive::DriveRequest>,
}

impl LiveStart {
    /// A sonar with a heading input, no recording and no controller output.
    pub fn new(
        serial: crate::source::live::SerialConfig,
        heading: crate::source::live::heading::HeadingInput,
    ) -> Self {
        Self {
            serial,
            heading,
            record: None,
            controller: None,
            dvl: None,
            drive: None,
        }
    }
}

/// What a live source's port is, as the status bar names it.
fn link_kind(port: &str) -> &'static str {
    match port.split_once("://").map(|(scheme, _)| scheme) {
        Some("udp") => "UDP",
        Some("tcp") => "TCP",
        Some("ws") => "WebSocket",
        _ => "serial",
    }
}

impl Session {
    /// A live sonar on a serial port or network address. The engine runs on its own thread
    /// (the pipeline headless `live` runs, with the same controller output) and the console
    /// shows its latest snapshot while following; every event is passed on to the console's
    /// timeline, so pausing, stepping and scrubbing work on the history.
    pub fn live(start: &LiveStart, params: Params) -> Result<Self, String> {
        let cfg = start.serial.clone();
        let name = format!("live: {} ({})", cfg.port, cfg.protocol.name());
        let link = link_kind(&cfg.port);
        let range = cfg.configure.map(|c| c.range_m).unwrap_or(30.0);
        let sonar = SonarControl {
            protocol: cfg.protocol,
            config: cfg.configure.unwrap_or_default(),
            sent: cfg.configure.is_some(),
            sent_at_ping: 0,
        };
        let pipeline = crate::runtime::live::start(crate::runtime::LiveConfig {
            serial: cfg,
            heading: start.heading.clone(),
            dvl: start.dvl.clone(),
            params: params.clone(),
            every: crate::report::Every::Scan,
            controller: start.controller.clone(),
            record: start.record.clone(),
            forward: true,
            serve: None,
            serve_control: false,
            drive: start.drive.clone(),
        })?;
        let info = SourceInfo {
            name,
            format: link.into(),
            stats: ReadStats::default(),
        };
        let mut playback = Playback::new(Timeline::live(), params, Some(range))?;
        playback.alarms_from_source();
        Ok(Self::new(
            info,
            playback,
            Some(LiveFollower::new(pipeline)),
            Some(sonar),
        ))
    }

    /// Hands a command to the live engine thread (nothing for a recording or a remote).
    pub(super) fn live_command(&self, c: EngineCommand) {
        if let Some(l) = self.follower() {
            l.send(c);
        }
    }

    /// Keeps a marker made live (a bookmark, a source change) in the recording being written,
    /// at the time of ping `i`.
    pub(super) fn mark_live(&self, i: usize, kind: MarkerKind, text: &str) {
        let Some(p) = self.playback.timeline.pings.get(i) else {
            return;
        };
        if self.follower().is_some() {
            self.live_command(EngineCommand::Marker(RecordedMarker {
                time_s: p.time_s,
                kind,
                text: text.to_string(),
            }));
        }
    }

    /// The live recording: file, how long it has run, its size so far; or why it stopped.
    pub fn recording(&self) -> Option<RecordingInfo> {
        let st = self.follower()?.recording()?;
        Some(RecordingInfo {
            file: st.active.as_ref().map(|(p, since)| {
                let bytes = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
                (p.clone(), since.elapsed().as_secs_f64(), bytes)
            }),
            error: st.error,
            renamed_from: st.renamed_from,
            skipped_not_kept: st.skipped_not_kept,
        })
    }

    /// Starts recording the live source to `path` (MCAP; a taken name gets a suffix), or stops
    /// with `None`; the dive goes on.
    pub(super) fn record(&self, path: Option<PathBuf>) {
        if let Some(l) = self.follower() {
            l.record(path);
        }
    }

    /// The controller output of a live sonar on this machine: where it sends, its rate, the
    /// last datagram.
    pub fn controller(&self) -> Option<ControllerStatus> {
        self.follower().and_then(LiveFollower::controller)
    }

    /// The wall-following drive of a live sonar on this machine, when one was asked for.
    pub fn drive(&self) -> Option<crate::runtime::drive::DriveStatus> {
        self.follower().and_then(LiveFollower::drive)
    }

    /// How long ago the newest live ping arrived (s); `None` for a recording or before the
    /// first ping.
    pub fn data_age_s(&self) -> Option<f64> {
        let (st, _) = self.live_status()?;
        st.last_ping_s.map(|t| (now_s() - t).max(0.0))
    }

    /// The age of the live data when it is stale (older than [`STALE_AFTER_S`]): the screen
    /// must say so.
    pub fn stale_age_s(&self) -> Option<f64> {
        self.data_age_s().filter(|&a| a > STALE_AFTER_S)
    }

    /// Live pings a second over the last [`RATE_WINDOW_S`] of wall time (so a quiet head reads
    /// 0), from their receive times.
    pub(super) fn live_rate(&self) -> f64 {
        let Some(age) = self.data_age_s() else {
            return 0.0;
        };
        let pings = &self.playback.timeline.pings;
        let Some(last) = pings.last() else {
            return 0.0;
        };
        // Receive times on the console's clock: the newest is `age` old.
        let now = last.time_s + age;
        let n = pings
            .iter()
            .rev()
            .take(100_000)
            .take_while(|p| now - p.time_s <= RATE_WINDOW_S)
            .count();
        n as f64 / RATE_WINDOW_S
    }

    /// Closes the live source (its threads stop and its recording is finished) and keeps what
    /// was seen as a timeline to replay, scrub and bookmark.
    pub fn disconnect(&mut self) {
        if self.close_live().is_none() {
            return;
        }
        self.sonar = None;
        self.info.name = format!("{} — disconnected", self.info.name);
        if let Some(i) = self.index() {
            self.playback.seek(i);
        }
        self.restart_history_pass();
    }

    /// Takes the server away from this source, to hand it to the next one (it keeps its port and
    /// its clients).
    pub fn take_serving(&mut self) -> Option<Serving> {
        self.serving.take()
    }

    /// Publishes this source through a server that served another one: the same port and
    /// clients, what this source shows.
    pub fn adopt_serving(&mut self, mut sv: Serving) {
        sv.new_source(self.params());
        self.serving = Some(sv);
        self.publish();
    }
}
