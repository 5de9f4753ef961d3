//! Parameter changes: A/B actions, undo and redo, and the change log marked on the timeline.

use super::super::ab_panel;
use super::ConsoleApp;
use crate::console::Command;
use crate::console::param_history::How;

impl ConsoleApp {
    /// Dive time of the ping shown (s), for the change log.
    pub(super) fn shown_time(&self) -> f64 {
        self.session
            .as_ref()
            .and_then(|s| s.index().map(|i| s.time_of(i)))
            .unwrap_or(0.0)
    }

    /// Carries out an A/B action: B is kept here and handed to the session.
    pub(super) fn ab_action(&mut self, a: ab_panel::AbAction) {
        use ab_panel::AbAction;
        let a_params = self.settings.params.clone();
        match a {
            AbAction::Start | AbAction::CopyAToB => self.work.b_params = Some(a_params),
            AbAction::Stop => self.work.b_params = None,
            AbAction::SetB(p) => self.work.b_params = Some(*p),
            AbAction::Swap => {
                if let Some(b) = self.work.b_params.replace(a_params) {
                    self.change_params(b, How::Loaded("B (swapped)".into()), false);
                }
            }
            AbAction::LoadB(path) => {
                let max = crate::engine::params::MAX_TOML_BYTES;
                let loaded = crate::source::user_files::read_text(std::path::Path::new(&path), max)
                    .and_then(|t| crate::engine::Params::from_toml(&t).map_err(|e| e.to_string()));
                match loaded {
                    Ok(p) => {
                        self.work.b_params = Some(p);
                        self.rows.params_file.message = Some(Ok(format!("B loaded from {path}")));
                    }
                    Err(e) => self.rows.params_file.message = Some(Err(format!("{path}: {e}"))),
                }
            }
        }
        let b = self.work.b_params.clone().map(Box::new);
        self.command(Command::CompareWith(b));
    }

    /// Hands the changes made since the source opened to the session as timeline markers, when
    /// there are new ones.
    pub(super) fn send_change_marks(&mut self) {
        let Some(s) = self.session.as_mut() else {
            return;
        };
        let log = self
            .work
            .history
            .log
            .get(self.work.marks_from..)
            .unwrap_or_default();
        if s.change_marks().len() == log.len() {
            return;
        }
        let marks = log.iter().map(|c| (c.time_s, c.to_string())).collect();
        s.set_change_marks(marks);
    }

    /// A parameter change the operator made (`how`; `held`: the pointer is still down on the
    /// control): kept for undo and the change log, then applied.
    pub(super) fn change_params(&mut self, p: crate::engine::Params, how: How, held: bool) {
        let t = self.shown_time();
        self.work
            .history
            .changed(&self.settings.params, &p, t, how, held);
        self.apply_params(p);
    }

    fn apply_params(&mut self, p: crate::engine::Params) {
        self.settings.params = p.clone();
        self.command(Command::Params(Box::new(p)));
    }

    /// Undoes the last parameter change (Ctrl+Z).
    pub fn undo_params(&mut self) {
        let t = self.shown_time();
        if let Some(p) = self.work.history.undo(&self.settings.params, t) {
            self.apply_params(p);
        }
    }

    /// Redoes the last undone change (Ctrl+Shift+Z, Ctrl+Y).
    pub fn redo_params(&mut self) {
        let t = self.shown_time();
        if let Some(p) = self.work.history.redo(&self.settings.params, t) {
            self.apply_params(p);
        }
    }
}
