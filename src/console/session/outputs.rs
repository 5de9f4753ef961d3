//! What a [`Session`] publishes (the Foxglove server) and asks of a live head.

use super::{Session, SonarControl};
use crate::console::serving::Serving;

impl Session {
    /// Publishes what this console shows at `spec` (`ws://HOST:PORT`); `control` lets clients
    /// change the parameters. `None` stops publishing.
    pub(super) fn serve(&mut self, spec: Option<&str>, control: bool) -> Result<(), String> {
        self.serving = None; // the old server (and its port) goes first
        if let Some(spec) = spec {
            self.serving = Some(Serving::start(spec, self.params(), control)?);
            self.publish();
        }
        Ok(())
    }

    /// Where this console publishes and how many clients watch, while serving.
    pub fn serving(&self) -> Option<(String, usize)> {
        self.serving.as_ref().map(|s| (s.url(), s.clients()))
    }

    pub(super) fn publish(&mut self) {
        if let Some(sv) = self.serving.as_mut() {
            sv.publish(
                &self.playback,
                super::mode::shown(&self.state, &self.playback),
            );
        }
    }

    /// A live head's protocol and the scan asked of it (None for recordings and remotes).
    pub fn sonar(&self) -> Option<SonarControl> {
        self.sonar
    }

    /// Changes the live head's scan: sent to the head at once (Tritech mtHeadCommand) or used
    /// from its next transmission (Ping360). The sweep image follows a new range.
    pub(super) fn configure_sonar(&mut self, c: crate::source::live::ScanConfig) {
        let Some(l) = self.follower() else {
            return;
        };
        l.configure(c);
        let pings = self.playback.timeline.pings.len();
        if let Some(s) = self.sonar.as_mut() {
            s.config = c;
            s.sent = true;
            s.sent_at_ping = pings;
        }
    }

    /// What the sonar panel shows of a live head: the settings its controls start from and
    /// those asked of it that it has not taken.
    pub fn head_state(&self) -> Option<crate::console::head_state::HeadState> {
        let s = self.sonar?;
        let since = self
            .playback
            .timeline
            .pings
            .len()
            .saturating_sub(s.sent_at_ping);
        Some(crate::console::head_state::head_state(
            s.protocol,
            &s.config,
            s.sent,
            self.head_reports(),
            since,
        ))
    }

    /// What the newest ping says of the head's settings (range, gain, step, sector).
    pub fn head_reports(&self) -> Option<&crate::source::DeviceMeta> {
        self.playback.timeline.pings.last().map(|p| &p.device)
    }
}
