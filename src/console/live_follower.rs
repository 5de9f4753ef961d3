//! A live source behind the console: the running [`LivePipeline`] (a sonar on this machine) or
//! a [`RemoteHandle`] (another sonarwall's `--serve`), and the latest extraction to show. Each
//! drain appends what arrived to the playback's timeline and, while following, shows the new
//! pings with that extraction, so pausing, stepping and scrubbing work on the history with the
//! console's own engine.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam_channel::Receiver;

use super::playback::Playback;
use crate::engine::{Params, Snapshot};
use crate::report::json::ExtractLine;
use crate::runtime::{EngineCommand, Forwarded, LivePipeline};
use crate::source::Event;
use crate::source::live::SourceStatus;
use crate::source::live::remote::{RemoteHandle, spawn_remote};
use crate::source::record::from_ns;

/// Most events taken in per drain (one UI frame).
const MAX_EVENTS_PER_DRAIN: usize = 20_000;
/// Events queued between a remote reader and the console.
const REMOTE_QUEUE: usize = 50_000;

/// Where the live events and extractions come from.
enum Feed {
    /// A sonar on this machine: the engine thread extracts.
    Pipeline(LivePipeline),
    /// A remote sonarwall: it extracts, this console shows.
    Remote {
        handle: RemoteHandle,
        events: Receiver<Event>,
        dropped: Arc<AtomicU64>,
        /// `/extraction` and `/params` messages already taken.
        seen: (u64, u64),
    },
}

/// Threads of a live source and what they last published.
pub struct LiveFollower {
    feed: Feed,
    /// The latest extraction while following.
    latest: Option<Arc<Snapshot>>,
    /// Parameters the source sent that the console has not taken yet.
    params: Option<Params>,
    /// The time (bits) of the last snapshot put in the id ledger.
    ledgered: Option<u64>,
    /// The tunnel's map of the dive so far: the engine thread's walls once per revolution.
    map: crate::report::tunnel_map::TunnelMap,
    /// Revolutions of the timeline already on the map.
    mapped_revolutions: usize,
}

impl LiveFollower {
    /// Follows a started pipeline (it must forward its events).
    pub fn new(pipeline: LivePipeline) -> Self {
        Self {
            feed: Feed::Pipeline(pipeline),
            latest: None,
            params: None,
            ledgered: None,
            map: Default::default(),
            mapped_revolutions: 0,
        }
    }

    /// Follows the sonarwall serving at `url` (`ws://HOST:PORT`).
    pub fn remote(url: &str) -> Result<Self, String> {
        let (tx, events) = crate::source::live::event_channel(REMOTE_QUEUE);
        let dropped = tx.dropped_counter();
        let handle = spawn_remote(url, tx)?;
        Ok(Self {
            feed: Feed::Remote {
                handle,
                events,
                dropped,
                seen: (0, 0),
            },
            latest: None,
            params: None,
            ledgered: None,
            map: Default::default(),
            mapped_revolutions: 0,
        })
    }

    /// The engine thread's extraction faults since the last call (a sonar on this machine).
    pub fn take_faults(&self) -> Vec<crate::engine::guard::EngineFault> {
        match &self.feed {
            Feed::Pipeline(p) => p
                .engine
                .faults
                .lock()
                .map(|mut f| std::mem::take(&mut *f))
                .unwrap_or_default(),
            Feed::Remote { .. } => Vec::new(),
        }
    }

    /// True for a remote sonarwall (a pure viewer).
    pub fn is_remote(&self) -> bool {
        matches!(self.feed, Feed::Remote { .. })
    }

    /// The source's state and the events dropped so far.
    pub fn status(&self) -> (SourceStatus, u64) {
        match &self.feed {
            Feed::Pipeline(p) => (p.serial.status(), p.dropped.load(Ordering::Relaxed)),
            Feed::Remote {
                handle, dropped, ..
            } => (handle.status(), dropped.load(Ordering::Relaxed)),
        }
    }

    /// The heading input's state, when the pipeline has one.
    pub fn heading_status(&self) -> Option<crate::source::live::heading_status::HeadingStatus> {
        match &self.feed {
            Feed::Pipeline(p) => p.heading.as_ref().map(|h| h.status()),
            Feed::Remote { .. } => None,
        }
    }

    /// The DVL reader's state, when the pipeline has one.
    pub fn dvl_status(&self) -> Option<crate::source::live::dvl::DvlStatus> {
        match &self.feed {
            Feed::Pipeline(p) => p.dvl.as_ref().map(|d| d.status()),
            Feed::Remote { .. } => None,
        }
    }

    /// The tunnel's map of the dive so far.
    pub fn map(&self) -> &crate::report::tunnel_map::TunnelMap {
        &self.map
    }

    /// The latest extraction, while following.
    pub fn latest(&self) -> Option<&Snapshot> {
        self.latest.as_deref()
    }

    /// Parameters the source sent since the last call (a remote's, when they change).
    pub fn take_params(&mut self) -> Option<Params> {
        self.params.take()
    }

    /// Sends new parameters to the engine thread (a remote extracts with its own).
    pub fn set_params(&self, p: &Params) {
        if let Feed::Pipeline(pl) = &self.feed {
            let _ = pl
                .engine
                .commands
                .send(EngineCommand::Params(Box::new(p.clone())));
        }
    }

    /// The engine thread's recording, for a sonar on this machine.
    pub fn recording(&self) -> Option<crate::runtime::recording::RecordingStatus> {
        match &self.feed {
            Feed::Pipeline(p) => p.engine.recording.lock().ok().map(|r| r.clone()),
            Feed::Remote { .. } => None,
        }
    }

    /// Starts (Some) or stops (None) the engine thread's recording.
    pub fn record(&self, path: Option<std::path::PathBuf>) {
        self.send(match path {
            Some(p) => EngineCommand::StartRecording(p),
            None => EngineCommand::StopRecording,
        });
    }

    /// Hands a command to the engine thread (a remote sonarwall's engine is not this
    /// console's: nothing happens).
    pub fn send(&self, c: EngineCommand) {
        if let Feed::Pipeline(p) = &self.feed {
            let _ = p.engine.commands.send(c);
        }
    }

    /// The engine thread's controller output, for a sonar on this machine.
    pub fn controller(&self) -> Option<crate::runtime::ControllerStatus> {
        match &self.feed {
            Feed::Pipeline(p) => p.engine.controller.lock().ok().map(|c| c.clone()),
            Feed::Remote { .. } => None,
        }
    }

    /// The engine thread's wall-following drive, when one runs.
    pub fn drive(&self) -> Option<crate::runtime::drive::DriveStatus> {
        match &self.feed {
            Feed::Pipeline(p) => p
                .engine
                .drive
                .as_ref()
                .and_then(|d| d.lock().ok().map(|d| d.clone())),
            Feed::Remote { .. } => None,
        }
    }

    /// Changes the live head's scan (a remote sonarwall's head is not this console's to set).
    pub fn configure(&self, c: crate::source::live::ScanConfig) {
        if let Feed::Pipeline(pl) = &self.feed {
            pl.serial.configure(c);
        }
    }

    /// The newest extraction the source made.
    fn newest(&mut self) -> Option<Arc<Snapshot>> {
        match &mut self.feed {
            Feed::Pipeline(p) => p.engine.latest.lock().ok().and_then(|l| l.clone()),
            Feed::Remote { handle, seen, .. } => {
                let r = handle.results();
                if r.params_count != seen.1 {
                    seen.1 = r.params_count;
                    self.params = r.params.clone();
                }
                if r.count == seen.0 {
                    return self.latest.clone();
                }
                seen.0 = r.count;
                let (t_ns, json) = r.extraction?;
                let line: ExtractLine = serde_json::from_slice(&json).ok()?;
                // The line counts time from the remote's first ping; its log time is absolute.
                let t0 = from_ns(t_ns) - line.time_s;
                Some(Arc::new(line.to_snapshot(t0)))
            }
        }
    }

    /// Appends what arrived to `playback`; while `following`, shows the new pings with the
    /// latest extraction. Returns the pings taken in.
    pub fn drain(&mut self, playback: &mut Playback, following: bool) -> usize {
        // A pipeline's pings come paired with the engine thread's heading; a remote viewer
        // pairs what the remote sends.
        let events: Vec<Forwarded> = match &self.feed {
            Feed::Pipeline(p) => p
                .forwarded
                .as_ref()
                .map(|rx| rx.try_iter().take(MAX_EVENTS_PER_DRAIN).collect())
                .unwrap_or_default(),
            Feed::Remote { events, .. } => events
                .try_iter()
                .take(MAX_EVENTS_PER_DRAIN)
                .map(|event| Forwarded {
                    event,
                    paired: None,
                })
                .collect(),
        };
        let newest = self.newest();
        let mut new = Vec::new();
        for f in events {
            if let Some(i) = playback.append_paired(f.event, f.paired) {
                new.push(i);
            }
        }
        // The engine thread is the canonical run: its ids are the ids, paused or not.
        if let Some(s) = newest.as_deref()
            && self.ledgered != Some(s.time_s.to_bits())
            && let Some(i) = ping_at(playback, s.time_s)
        {
            self.ledgered = Some(s.time_s.to_bits());
            playback
                .ids
                .record(i, s.walls.iter().map(|w| (w.line, w.id)));
        }
        // Once per revolution, the engine thread's walls join the map.
        let revolutions = playback.timeline.revolutions.len();
        if revolutions > self.mapped_revolutions
            && let Some(s) = newest.as_deref()
        {
            self.map.add(s);
            self.mapped_revolutions = revolutions;
        }
        self.latest = if following { newest } else { None };
        // The engine thread's alarms, paused or not: the ones the controller was sent.
        if let Feed::Pipeline(p) = &self.feed
            && let Ok(mut raised) = p.engine.alarms.lock()
        {
            playback.add_alarms(&std::mem::take(&mut *raised));
        }
        if following && let Some((&last, earlier)) = new.split_last() {
            for &i in earlier {
                playback.shown(i, None);
            }
            // The extraction belongs to the newest ping: one history sample per drain.
            let x = self.latest.as_deref().map(|s| playback.extracted(s));
            playback.shown(last, x);
        } else if following && !playback.at_end() && !playback.is_empty() {
            // Back to following after a pause: the cursor jumps to the newest ping.
            playback.shown(playback.len() - 1, None);
        }
        new.len()
    }

    /// Pings the source has forwarded and its decoder counters, for the source info.
    pub fn counters(&self) -> (u64, crate::protocol::DecodeStats) {
        let st = self.status().0;
        (st.pings, st.decode)
    }
}

/// The timeline's ping received at `time_s` (the one a snapshot was extracted after), once it
/// has been taken in.
fn ping_at(playback: &Playback, time_s: f64) -> Option<usize> {
    let pings = &playback.timeline.pings;
    let i = pings.partition_point(|p| p.time_s < time_s);
    pings
        .get(i)
        .filter(|p| (p.time_s - time_s).abs() < 1e-9)
        .map(|_| i)
}
