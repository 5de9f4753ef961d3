//! Undo / Redo buttons and the change log of the parameters (when, which key, old → new),
//! newest first, at the top of the tuning panel.

use egui::Ui;

use crate::console::param_history::ParamHistory;

/// A step the operator asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Undo the last change.
    Undo,
    /// Redo the last undone change.
    Redo,
}

/// Entries listed.
const SHOWN: usize = 50;

/// Draws the buttons and the log.
pub fn show(ui: &mut Ui, h: &ParamHistory) -> Option<Step> {
    let mut step = None;
    let (undo, redo) = h.depth();
    ui.horizontal(|ui| {
        if ui
            .add_enabled(undo > 0, egui::Button::new("Undo"))
            .on_hover_text(super::shortcuts::tip(
                "undo the last parameter change",
                "undo the last parameter change",
            ))
            .clicked()
        {
            step = Some(Step::Undo);
        }
        if ui
            .add_enabled(redo > 0, egui::Button::new("Redo"))
            .on_hover_text(super::shortcuts::tip(
                "redo the change undone last",
                "redo (also Ctrl+Y)",
            ))
            .clicked()
        {
            step = Some(Step::Redo);
        }
    });
    egui::CollapsingHeader::new(format!("change log ({})", h.log.len()))
        .id_salt("change log")
        .show(ui, |ui| {
            if h.log.is_empty() {
                ui.label("no change yet");
            }
            for c in h.log.iter().rev().take(SHOWN) {
                ui.label(c.to_string()).on_hover_text(c.details());
            }
        });
    step
}
