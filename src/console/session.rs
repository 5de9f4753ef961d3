//! One open source in the console: its [`Playback`] (timeline, cursor, engine, sweep image) and,
//! for a live source, a [`LiveFollower`] (the pipeline's threads and latest snapshot). The UI
//! drives it with [`Command`]s and [`Session::tick`].

mod command;
mod compare;
mod live;
mod marks;
mod mode;
mod navigation;
mod open;
mod outputs;

use super::bookmarks::Bookmarks;
use super::exporting::Export;
use super::history_pass::HistoryPass;
use super::live_follower::LiveFollower;
use super::playback::Playback;
pub use super::playback::{AScan, TargetSample};
use super::serving::Serving;
use super::sweep_image::SweepImage;
use super::wall_ids::LedgerCache;
use crate::engine::{Params, Snapshot};
use crate::source::file::{self, ReadStats};
pub use live::{LiveStart, RATE_WINDOW_S, STALE_AFTER_S};
pub use mode::Mode;
use mode::State;
pub use navigation::TRAIL_POINTS;

/// The bundled demo dive: a vehicle swimming along a tunnel past a side passage, simulated from
/// `assets/demo.toml`, with navigation recorded (the moving sweep, the trail and the map show on
/// first launch).
pub const DEMO_MCAP: &[u8] = include_bytes!("../../assets/demo.mcap");

/// The demo's truth: its scene's walls and the sonar's track (README "Pool calibration").
pub const DEMO_TRUTH: &str = include_str!("../../assets/demo.mcap.truth.json");

/// What the operator asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Start playback.
    Play,
    /// Stop playback.
    Pause,
    /// Play ↔ pause.
    TogglePlay,
    /// Move by this many pings (negative: back).
    Step(i64),
    /// Move by this many revolutions or sweeps.
    StepRevolution(i64),
    /// Go to this ping.
    Seek(usize),
    /// First ping.
    Home,
    /// Last ping.
    End,
    /// Playback speed (× real time, 0.1–50).
    Speed(f64),
    /// New engine parameters (re-extracts the current scan at once).
    Params(Box<Params>),
    /// Bookmark the ping shown, with a note.
    Bookmark(String),
    /// Remove the bookmark at this ping.
    Unbookmark(usize),
    /// Go to the next (true) or previous marker.
    Marker(bool),
    /// Compare with this second parameter set (B) from now on; `None` stops comparing.
    CompareWith(Option<Box<Params>>),
    /// Start recording the live source to this file (never over an existing one: a taken name
    /// gets a suffix), or stop with `None`; the dive goes on.
    Record(Option<std::path::PathBuf>),
    /// Send the controller output here (`udp://HOST:PORT` JSON, `mavlink:udpout:HOST:PORT`
    /// OBSTACLE_DISTANCE) from the live engine thread; `None` closes it.
    Controller(Option<String>),
    /// Pause (true) or resume the controller output; the extraction goes on.
    PauseController(bool),
    /// Engage, disengage or abort the wall-following drive.
    Drive(crate::runtime::drive::DriveCommand),
    /// Publish what is shown over the Foxglove WebSocket protocol at this address
    /// (`ws://HOST:PORT`), letting clients change the parameters when true; `None` stops.
    Serve(Option<(String, bool)>),
    /// Ask the live head for this scan (range, gain, step, sector, …).
    Sonar(crate::source::live::ScanConfig),
    /// Write the whole recording's walls here (`.csv` or `.geojson`) on a thread of its own.
    Export(std::path::PathBuf),
}

/// What is open.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceInfo {
    /// File name or description.
    pub name: String,
    /// Format name.
    pub format: String,
    /// Reader counters.
    pub stats: ReadStats,
}

/// An open source: playback of its timeline, and the live threads behind it when live.
pub struct Session {
    /// What is open.
    pub info: SourceInfo,
    /// Playback speed.
    pub speed: f64,
    playback: Playback,
    /// The source and what is done with it: replay (playing or not), live (following or not).
    state: State,
    /// Parameters the source set, not yet taken by the UI.
    params_from_source: Option<Params>,
    /// Publishing what is shown over the Foxglove WebSocket protocol.
    serving: Option<Serving>,
    /// A live head's protocol and the scan last asked of it.
    sonar: Option<SonarControl>,
    /// The whole-recording target history (recordings only), recomputed on every parameter
    /// change.
    history_pass: Option<HistoryPass>,
    /// When the pass is to start again: parameters still changing (a slider being dragged)
    /// put it off.
    history_due: Option<std::time::Instant>,
    /// The operator's bookmarks (saved beside a recording).
    bookmarks: Bookmarks,
    /// Parameter changes to mark on the timeline: (dive time s, what changed).
    change_marks: Vec<(f64, String)>,
    /// The recording's bytes (a file, or the demo in memory), for exporting it.
    input: Option<file::Input>,
    /// The last export started from the console.
    export: Option<Export>,
    /// The whole-recording pass with the parameters being compared (B).
    history_pass_b: Option<HistoryPass>,
    /// A live source's state changes (stalled, reconnecting, streaming again) as timeline
    /// markers: (ping index, what happened).
    state_marks: Vec<(usize, String)>,
    /// The canonical wall ids of recent parameter sets (recordings).
    ledgers: LedgerCache,
    /// Why the last command could not be carried out, until the UI takes it.
    error: Option<String>,
    /// The live source's last state, to see it change.
    last_state: Option<std::mem::Discriminant<crate::source::live::SourceState>>,
    /// Where a pass of its own (a score, a Tune search) gets the source's events.
    event_source: Option<super::calibrating::EventSource>,
    /// The truth the source comes with (beside the recording, the demo's, a scene's), or why
    /// the one beside it could not be read.
    own_truth: Option<Result<(crate::calibration::Truth, super::calibrating::TruthOrigin), String>>,
}

/// How long parameters must stay put before the whole-recording pass starts again.
const HISTORY_DEBOUNCE: std::time::Duration = std::time::Duration::from_millis(300);

/// A live recording as the operator sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    /// The file, seconds recorded and bytes written, while recording.
    pub file: Option<(std::path::PathBuf, f64, u64)>,
    /// Why the last recording stopped by itself, or could not start.
    pub error: Option<String>,
    /// The name asked for, when it was taken and the recording went to a suffixed one.
    pub renamed_from: Option<std::path::PathBuf>,
    /// Garbage bytes from the link counted but not kept (past the recording's bound).
    pub skipped_not_kept: u64,
}

/// What the console asks of a live head, and whether it has asked yet (a Tritech head started
/// without `--range` keeps its own settings until the operator changes one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SonarControl {
    /// The head's protocol.
    pub protocol: crate::source::WireProtocol,
    /// The scan asked for (or the defaults the panel starts from).
    pub config: crate::source::live::ScanConfig,
    /// True once a configuration was sent.
    pub sent: bool,
    /// Pings on the timeline when it was last sent (the head has had the pings since to take
    /// it).
    pub sent_at_ping: usize,
}

impl Session {
    /// The state every source starts from: a live source plays (follows) at once, a recording
    /// waits paused.
    fn new(
        info: SourceInfo,
        playback: Playback,
        live: Option<LiveFollower>,
        sonar: Option<SonarControl>,
    ) -> Self {
        let state = match live {
            Some(follower) => State::Live {
                follower: Box::new(follower),
                following: true,
            },
            None => State::Replay { playing: false },
        };
        Self {
            info,
            speed: 1.0,
            playback,
            state,
            params_from_source: None,
            serving: None,
            sonar,
            history_pass: None,
            history_due: None,
            bookmarks: Bookmarks::in_memory(),
            change_marks: Vec::new(),
            input: None,
            export: None,
            history_pass_b: None,
            state_marks: Vec::new(),
            ledgers: LedgerCache::default(),
            error: None,
            last_state: None,
            event_source: None,
            own_truth: None,
        }
    }

    /// True for a live source of any kind (a sonar here or a remote sonarwall).
    pub fn is_live(&self) -> bool {
        self.follower().is_some()
    }

    /// True for a remote sonarwall.
    pub fn is_remote(&self) -> bool {
        self.follower().is_some_and(LiveFollower::is_remote)
    }

    /// Parameters the source set (a remote viewer's remote) since the last call; the console
    /// already uses them, the caller shows them.
    pub fn take_params_from_source(&mut self) -> Option<Params> {
        self.params_from_source.take()
    }

    /// The live source's state and events dropped, when live.
    pub fn live_status(&self) -> Option<(crate::source::live::SourceStatus, u64)> {
        self.follower().map(LiveFollower::status)
    }

    /// The live heading input's state, when a live source has one.
    pub fn heading_status(&self) -> Option<crate::source::live::heading_status::HeadingStatus> {
        self.follower().and_then(LiveFollower::heading_status)
    }

    /// True while a live source is shown as it arrives (its engine thread's snapshots).
    fn following_live(&self) -> bool {
        self.is_playing() && self.follower().is_some_and(|l| l.latest().is_some())
    }

    /// Extraction faults since the last call, of the console's engine and of a live engine
    /// thread (one line each, the same fault once): which parameters failed on which ping and
    /// what runs now. The parameters shown are the engine's ([`Session::params`]) afterwards.
    pub fn take_faults(&mut self) -> Vec<String> {
        let mut lines: Vec<String> = (self.playback.engine.take_faults().iter())
            .map(ToString::to_string)
            .collect();
        if let Some(l) = self.follower() {
            for f in l.take_faults() {
                let line = format!("live: {f}");
                if !lines.iter().any(|x| line.ends_with(x.as_str())) {
                    lines.push(line);
                }
            }
        }
        lines
    }

    /// Fault injection for tests of the defence end to end: the console engine's first
    /// extraction once `ping` pings are in fails as a failing stage would, once.
    pub fn fail_at_ping(&mut self, ping: u64) {
        self.playback.engine.fail_at_ping(Some(ping));
    }

    /// Why the last command failed (a port taken, an export refused), once.
    pub fn take_error(&mut self) -> Option<String> {
        self.error.take()
    }

    /// Number of pings.
    pub fn len(&self) -> usize {
        self.playback.len()
    }

    /// True without pings.
    pub fn is_empty(&self) -> bool {
        self.playback.is_empty()
    }

    /// The first ping whose profile is held (a live timeline lets the oldest go; 0 otherwise).
    pub fn profiles_from(&self) -> usize {
        self.playback.timeline.profiles_from()
    }

    /// Index of the ping shown, if any.
    pub fn index(&self) -> Option<usize> {
        self.playback.index()
    }

    /// Time of ping `i` since the first ping (s).
    pub fn time_of(&self, i: usize) -> f64 {
        self.playback.time_of(i)
    }

    /// The ping nearest a time since the first ping (s).
    pub fn ping_at_time(&self, t_s: f64) -> usize {
        self.playback.ping_at_time(t_s)
    }

    /// True at the last ping of a recording.
    pub fn at_end(&self) -> bool {
        self.follower().is_none() && self.playback.at_end()
    }

    /// Length of the recording (s).
    pub fn duration_s(&self) -> f64 {
        self.len()
            .checked_sub(1)
            .map(|i| self.time_of(i))
            .unwrap_or(0.0)
    }

    /// The latest extraction: the live engine thread's while following, else the console's.
    pub fn snapshot(&self) -> &Snapshot {
        mode::shown(&self.state, &self.playback)
    }

    /// The parameters in force.
    pub fn params(&self) -> &Params {
        self.playback.engine.params()
    }

    /// The sweep raster.
    pub fn image_mut(&mut self) -> &mut SweepImage {
        &mut self.playback.image
    }

    /// Alarms raised so far with the ping index of each, oldest first.
    pub fn alarms(&self) -> Vec<(usize, crate::engine::alarms::Alarm)> {
        self.playback.alarms()
    }

    /// The parameter set in force, as the target history's samples name it.
    pub fn params_generation(&self) -> u32 {
        self.playback.params_generation()
    }

    /// The recording's file, when the source is one (not the demo in memory, not live).
    pub fn recording_path(&self) -> Option<&std::path::Path> {
        self.input
            .as_ref()
            .filter(|i| !i.in_memory())
            .map(|i| i.path())
    }

    /// Where a pass of its own gets the source's events (none for a live dive).
    pub fn event_source(&self) -> Option<super::calibrating::EventSource> {
        self.event_source.clone()
    }

    /// The truth the source comes with, or why the one beside it could not be read.
    pub fn own_truth(
        &self,
    ) -> Option<&Result<(crate::calibration::Truth, super::calibrating::TruthOrigin), String>> {
        self.own_truth.as_ref()
    }

    /// True when the source gave any heading (a compass, a vehicle's attitude): without one the
    /// screen says "no heading", not 0°.
    pub fn has_heading(&self) -> bool {
        !self.playback.timeline().headings.is_empty() || self.heading_status().is_some()
    }

    /// Target history for the strip chart.
    pub fn history(&self) -> &std::collections::BTreeMap<i64, TargetSample> {
        self.playback.history()
    }

    /// Engine time per ping, smoothed (µs).
    pub fn engine_us(&self) -> f64 {
        self.playback.engine_us()
    }

    /// Pings per second and revolution time (s): of the recording around the current ping,
    /// or for a live source what arrived in the last two seconds (0 once the head is quiet).
    /// The revolution time is `None` until a revolution has been completed.
    pub fn rates(&self) -> (f64, Option<f64>) {
        let (pps, rev) = self.playback.rates();
        if self.follower().is_some() {
            return (self.live_rate(), rev);
        }
        (pps, rev)
    }

    /// Index of the revolution the current ping belongs to, and how many there are.
    pub fn revolution(&self) -> (usize, usize) {
        self.playback.revolution()
    }

    /// The A-scan of the ping nearest a global bearing: the newest one while following a live
    /// source (the engine thread holds the scan), else the buffered one.
    pub fn a_scan(&self, bearing_deg: f64) -> Option<AScan> {
        if self.following_live() {
            self.playback.a_scan_newest(bearing_deg)
        } else {
            self.playback.a_scan(bearing_deg)
        }
    }
}

#[cfg(test)]
mod tests;
