//! How a [`Session`] carries out the operator's [`Command`]s and moves on with wall time.

use super::{Command, HISTORY_DEBOUNCE, Session, State};
use crate::console::markers::{self, MarkerKind};
use crate::console::serving::Serving;
use crate::runtime::EngineCommand;

impl Session {
    /// Carries out a command.
    pub fn command(&mut self, c: Command) {
        let last = self.len().saturating_sub(1);
        let live = self.follower().is_some();
        match c {
            Command::Play if live => self.set_playing(true),
            Command::Pause if live => {
                // Leave the engine thread's picture for the console's own, at the same ping.
                self.set_playing(false);
                if let Some(i) = self.index() {
                    self.playback.seek(i);
                }
            }
            Command::Play => {
                if self.index() == Some(last) {
                    self.playback.seek(0);
                }
                self.set_playing(!self.is_empty());
            }
            Command::Pause => self.set_playing(false),
            Command::TogglePlay => {
                let c = if self.is_playing() {
                    Command::Pause
                } else {
                    Command::Play
                };
                self.command(c);
            }
            Command::Step(n) => {
                self.set_playing(false);
                let cur = self.index().map(|i| i as i64).unwrap_or(-1);
                let to = (cur + n).clamp(0, last as i64) as usize;
                if n == 1 && self.index().is_some_and(|i| i + 1 == to) {
                    self.playback.advance();
                } else {
                    self.playback.seek(to);
                }
            }
            Command::StepRevolution(n) => {
                self.set_playing(false);
                let to = self.playback.revolution_step(n);
                self.playback.seek(to.min(last));
            }
            Command::Seek(i) => self.playback.seek(i.min(last)),
            Command::Home => self.playback.seek(0),
            Command::End => self.playback.seek(last),
            Command::Speed(s) => self.speed = s.clamp(0.1, 50.0),
            Command::Bookmark(note) => {
                if let Some(i) = self.index() {
                    let t = self.time_of(i);
                    self.bookmarks.add(i, t, &note);
                    self.mark_live(i, MarkerKind::Bookmark, note.trim());
                }
            }
            Command::Record(path) => self.record(path),
            Command::Controller(spec) => self.live_command(EngineCommand::Controller(spec)),
            Command::PauseController(on) => self.live_command(EngineCommand::PauseController(on)),
            Command::Drive(c) => self.live_command(EngineCommand::Drive(c)),
            Command::Unbookmark(i) => self.bookmarks.remove(i),
            Command::Serve(to) => {
                let r = match &to {
                    Some((spec, control)) => self.serve(Some(spec), *control),
                    None => self.serve(None, false),
                };
                self.error = r.err();
            }
            Command::Sonar(c) => self.configure_sonar(c),
            Command::Export(out) => self.error = self.export_walls(&out).err(),
            Command::Marker(forward) => {
                if let Some(i) = markers::step(&self.markers(), self.index(), forward) {
                    self.playback.seek(i.min(last));
                }
            }
            Command::CompareWith(p) => {
                if self.playback.set_b(p.map(|p| *p)).is_ok() {
                    self.restart_history_pass();
                }
            }
            Command::Params(p) => {
                if let Some(l) = self.follower() {
                    l.set_params(&p);
                }
                if let Some(sv) = &self.serving {
                    sv.params(self.snapshot().time_s, &p);
                }
                // Parameters used before bring their ids back at once; new ones keep the last
                // ids (walls matched to where they were) until their own pass has finished.
                if self.follower().is_none()
                    && let Some(ids) = self.ledgers.get(&p)
                {
                    self.playback.ids = ids.clone();
                }
                self.playback.set_params(*p);
                self.history_pass = None;
                self.history_due = Some(std::time::Instant::now() + HISTORY_DEBOUNCE);
            }
        }
        self.publish();
    }

    /// Advances by `dt_s` of wall time: plays the recording on, or takes in what the live
    /// source sent. Returns the number of pings taken in.
    pub fn tick(&mut self, dt_s: f64) -> usize {
        if let Some(p) = self.serving.as_ref().and_then(Serving::take_control) {
            self.command(Command::Params(Box::new(p.clone())));
            self.params_from_source = Some(p);
        }
        let n = self.advance(dt_s);
        if self
            .history_due
            .is_some_and(|due| std::time::Instant::now() >= due)
        {
            self.history_due = None;
            self.restart_history_pass();
        }
        for h in [self.history_pass.as_mut(), self.history_pass_b.as_mut()]
            .into_iter()
            .flatten()
        {
            h.poll();
        }
        // The finished pass numbers the walls of the recording: what is shown takes its ids.
        if let Some(ids) = self
            .history_pass
            .as_mut()
            .and_then(|h| h.take_finished_ids())
        {
            self.ledgers.put(self.params().clone(), ids.clone());
            self.playback.ids = ids;
            self.playback.relabel_shown();
        }
        self.publish();
        n
    }

    pub(super) fn advance(&mut self, dt_s: f64) -> usize {
        if let State::Live {
            follower: live,
            following,
        } = &mut self.state
        {
            let n = live.drain(&mut self.playback, *following);
            if let Some(p) = live.take_params() {
                self.playback.set_params(p.clone());
                self.params_from_source = Some(p);
            }
            let (pings, decode) = live.counters();
            self.info.stats.pings = pings;
            self.info.stats.decode = decode;
            let state = live.status().0.state;
            let kind = std::mem::discriminant(&state);
            if self.last_state.is_some_and(|k| k != kind) {
                let at = self.playback.len().saturating_sub(1);
                let t = self.playback.time_of(at);
                self.state_marks
                    .push((at, format!("source at {t:.1} s: {state}")));
                let text = format!("source: {state}");
                self.mark_live(at, MarkerKind::Source, &text);
            }
            self.last_state = Some(kind);
            return n;
        }
        if !self.is_playing() {
            return 0;
        }
        let n = self.playback.play(dt_s.clamp(0.0, 0.5) * self.speed);
        if self.playback.at_end() {
            self.set_playing(false);
        }
        n
    }
}
