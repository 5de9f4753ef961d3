//! The whole-recording passes of a [`Session`] and the A/B comparison built on them.

use super::Session;
use crate::console::ab::{self, AbDiff};
use crate::console::history_pass::{HistoryPass, HistorySample};
use crate::engine::{Params, Snapshot};

impl Session {
    /// Starts the whole-recording pass again with the parameters in force, and with B's while
    /// comparing (a recording only: a live timeline keeps growing, and its history is what was
    /// played).
    pub(super) fn restart_history_pass(&mut self) {
        self.history_pass = None;
        self.history_pass_b = None;
        if self.follower().is_none() && !self.is_empty() {
            let input = std::sync::Arc::new(self.playback.pass_input());
            if let Some(b) = self.playback.b() {
                self.history_pass_b = HistoryPass::start(input.clone(), b.params().clone()).ok();
            }
            self.history_pass = HistoryPass::start(input, self.params().clone()).ok();
        }
    }

    /// B's parameters, while comparing.
    pub fn b_params(&self) -> Option<&crate::engine::Params> {
        self.playback.b().map(crate::engine::Engine::params)
    }

    /// B's extraction of the scan shown, while comparing (not while following a live engine
    /// thread, whose picture B does not see).
    pub fn b_snapshot(&self) -> Option<&Snapshot> {
        if self.following_live() {
            return None;
        }
        self.playback.b().map(|e| e.snapshot())
    }

    /// While comparing: B's parameters and what differs between A's and B's extraction of the
    /// scan shown.
    pub fn ab(&self) -> Option<(&Params, AbDiff)> {
        let b = self.playback.b()?;
        // A is what is shown (live: the engine thread's newest), so the table and the main
        // readout name one target.
        Some((b.params(), ab::compare(self.snapshot(), b.snapshot())))
    }

    /// While comparing a recording, over the whole of it: (revolutions whose targets differ
    /// between A and B, revolutions compared, still computing).
    pub fn ab_revolutions(&self) -> Option<(usize, usize, bool)> {
        let (a, b) = (self.history_pass.as_ref()?, self.history_pass_b.as_ref()?);
        let running = a.finished().is_none() || b.finished().is_none();
        // The last sample of each revolution, where both passes have one.
        type Targets = (Option<(f64, f64)>, Option<(f64, f64)>);
        let mut last: std::collections::BTreeMap<usize, Targets> = Default::default();
        for (x, y) in a.samples().iter().zip(b.samples()) {
            let t = |s: &HistorySample| s.target.map(|t| (t.0, t.1));
            last.insert(self.playback.revolution_of(x.ping), (t(x), t(y)));
        }
        let differ = last
            .values()
            .filter(|(x, y)| ab::targets_differ(*x, *y))
            .count();
        Some((differ, last.len(), running))
    }

    /// The whole-recording target history: its samples so far, and the share done while it
    /// runs (`None` once finished; 0 while waiting for parameters to settle).
    pub fn whole_history(&self) -> Option<(&[HistorySample], Option<f64>)> {
        match &self.history_pass {
            Some(h) => {
                let running = h.finished().is_none().then(|| h.progress());
                Some((h.samples(), running))
            }
            None => self.history_due.map(|_| (&[][..], Some(0.0))),
        }
    }

    /// How long the last whole-recording pass took, once finished.
    pub fn history_pass_time(&self) -> Option<std::time::Duration> {
        self.history_pass.as_ref().and_then(HistoryPass::finished)
    }
}
