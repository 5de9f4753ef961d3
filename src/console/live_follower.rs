//! A live source behind the console: the running [`LivePipeline`] and the engine thread's latest
//! snapshot. Each drain appends what arrived to the playback's timeline and, while following,
//! shows the new pings with the thread's extraction, so pausing, stepping and scrubbing work on
//! the history with the console's own engine.

use std::sync::Arc;

use super::playback::Playback;
use crate::engine::{Params, Snapshot};
use crate::runtime::{EngineCommand, LivePipeline};
use crate::source::live::SourceStatus;

/// Most events taken in per drain (one UI frame).
const MAX_EVENTS_PER_DRAIN: usize = 20_000;

/// Threads of a live source and what they last published.
pub struct LiveFollower {
    pipeline: LivePipeline,
    /// The engine thread's latest snapshot while following.
    latest: Option<Arc<Snapshot>>,
}

impl LiveFollower {
    /// Follows a started pipeline (it must forward its events).
    pub fn new(pipeline: LivePipeline) -> Self {
        Self {
            pipeline,
            latest: None,
        }
    }

    /// The source's state and the events dropped so far.
    pub fn status(&self) -> (SourceStatus, u64) {
        (
            self.pipeline.serial.status(),
            self.pipeline
                .dropped
                .load(std::sync::atomic::Ordering::Relaxed),
        )
    }

    /// The heading input's state, when the pipeline has one.
    pub fn heading_status(&self) -> Option<crate::source::live::heading_status::HeadingStatus> {
        self.pipeline.heading.as_ref().map(|h| h.status())
    }

    /// The engine thread's snapshot, while following.
    pub fn latest(&self) -> Option<&Snapshot> {
        self.latest.as_deref()
    }

    /// Sends new parameters to the engine thread.
    pub fn set_params(&self, p: &Params) {
        let _ = self
            .pipeline
            .engine
            .commands
            .send(EngineCommand::Params(Box::new(p.clone())));
    }

    /// Appends what arrived to `playback`; while `following`, shows the new pings with the
    /// thread's latest extraction. Returns the pings taken in.
    pub fn drain(&mut self, playback: &mut Playback, following: bool) -> usize {
        let events: Vec<crate::source::Event> = self
            .pipeline
            .forwarded
            .as_ref()
            .map(|rx| rx.try_iter().take(MAX_EVENTS_PER_DRAIN).collect())
            .unwrap_or_default();
        self.latest = if following {
            self.pipeline
                .engine
                .latest
                .lock()
                .ok()
                .and_then(|l| l.clone())
        } else {
            None
        };
        let mut new = Vec::new();
        for ev in events {
            if let Some(i) = playback.append(ev) {
                new.push(i);
            }
        }
        if following && let Some((&last, earlier)) = new.split_last() {
            for &i in earlier {
                playback.shown(i, None);
            }
            // The thread's extraction belongs to the newest ping: one history sample per drain.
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
        let st = self.pipeline.serial.status();
        (st.pings, st.decode)
    }
}
