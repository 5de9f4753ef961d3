//! Keyboard shortcuts: play, step, seek, bookmark, markers, undo and redo, a live head's range
//! and gain, the shortcut list (the table of them all is `ui::shortcuts`).

use egui::{Key, Ui};

use super::ConsoleApp;
use crate::console::Command;

impl ConsoleApp {
    /// Turns the keys pressed this frame into commands (unless a text field has the keyboard).
    pub(super) fn keyboard(&mut self, ui: &Ui) {
        // A live drive aborts on Space or Esc, whatever has the keyboard: nothing else those
        // keys do matters more.
        if self.session.as_ref().and_then(|s| s.drive()).is_some() {
            let abort = ui.input(|i| i.key_pressed(Key::Space) || i.key_pressed(Key::Escape));
            if abort {
                self.command(Command::Drive(crate::console::DriveCommand::Abort));
                return;
            }
        }
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let mut cmds = Vec::new();
        let mut undo = None;
        ui.input(|i| {
            let shift = i.modifiers.shift;
            if i.key_pressed(Key::Space) {
                cmds.push(Command::TogglePlay);
            }
            // One step per press or repeat, however many came in this frame.
            let steps =
                i.num_presses(Key::ArrowRight) as i64 - i.num_presses(Key::ArrowLeft) as i64;
            if steps != 0 {
                cmds.push(if shift {
                    Command::StepRevolution(steps)
                } else {
                    Command::Step(steps)
                });
            }
            if i.key_pressed(Key::Home) {
                cmds.push(Command::Home);
            }
            if i.key_pressed(Key::End) {
                cmds.push(Command::End);
            }
            if i.key_pressed(Key::B) && !i.modifiers.command {
                cmds.push(Command::Bookmark(std::mem::take(
                    &mut self.rows.bookmark_note,
                )));
            }
            if i.key_pressed(Key::OpenBracket) {
                cmds.push(Command::Marker(false));
            }
            if i.key_pressed(Key::CloseBracket) {
                cmds.push(Command::Marker(true));
            }
            if i.modifiers.command && i.key_pressed(Key::Z) {
                undo = Some(!shift);
            }
            if i.modifiers.command && i.key_pressed(Key::Y) {
                undo = Some(false);
            }
            if i.key_pressed(Key::F1) || i.key_pressed(Key::Questionmark) {
                self.show_shortcuts = !self.show_shortcuts;
            }
            if i.key_pressed(Key::Escape) {
                self.show_shortcuts = false;
            }
            let range = match (i.key_pressed(Key::PageUp), i.key_pressed(Key::PageDown)) {
                (true, false) => 1,
                (false, true) => -1,
                _ => 0,
            };
            let gain = match (
                i.key_pressed(Key::Plus) || i.key_pressed(Key::Equals),
                i.key_pressed(Key::Minus),
            ) {
                (true, false) => 1,
                (false, true) => -1,
                _ => 0,
            };
            if let Some(c) = self.head_step(range, gain) {
                cmds.push(Command::Sonar(c));
            }
        });
        for c in cmds {
            self.command(c);
        }
        if self.show_shortcuts {
            super::super::shortcuts::window(ui.ctx(), &mut self.show_shortcuts);
        }
        match undo {
            Some(true) => self.undo_params(),
            Some(false) => self.redo_params(),
            None => {}
        }
    }
}

impl ConsoleApp {
    /// A live head's scan with the range `range` steps along the offered ranges and the gain
    /// `gain` steps (10 for a Tritech head, one setting for a Ping360) from what the panel
    /// shows; `None` when nothing changes or no head is live.
    fn head_step(&self, range: i32, gain: i32) -> Option<crate::source::live::ScanConfig> {
        use super::super::sonar_panel::RANGES_M;
        if range == 0 && gain == 0 {
            return None;
        }
        let s = self.session.as_ref()?;
        let (sonar, state) = (s.sonar()?, s.head_state()?);
        let mut c = state.shown;
        if range != 0 {
            let next = if range > 0 {
                RANGES_M.iter().find(|&&r| r > c.range_m + 1e-6)
            } else {
                RANGES_M.iter().rev().find(|&&r| r < c.range_m - 1e-6)
            };
            c.range_m = *next?;
        }
        if gain != 0 {
            let (step, max) = match sonar.protocol {
                crate::source::WireProtocol::Tritech => (10, 210),
                crate::source::WireProtocol::Ping360 => (1, 2),
            };
            c.gain = (i32::from(c.gain) + gain * step).clamp(0, max) as u8;
        }
        (c != state.shown).then_some(c)
    }
}
