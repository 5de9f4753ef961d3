//! The Follow panel of a live sonar driving ArduSub along the wall (`live --drive`): the engaged
//! state big and unmistakable, what holds the vehicle and why, the last command sent, Engage
//! (a second click within 5 s confirms), Disengage and Abort (also Space or Esc, anywhere in the
//! console). The engine thread drives; this panel shows its status and returns commands.

use std::time::{Duration, Instant};

use egui::{Color32, RichText, Ui};

use crate::console::{Command, DriveCommand, DriveStatus};

/// How long an Engage click waits for its confirmation.
const CONFIRM_WINDOW: Duration = Duration::from_secs(5);

/// The panel's own state: an Engage click waiting for its confirmation.
#[derive(Debug, Clone, Default)]
pub struct FollowPanel {
    confirm_until: Option<Instant>,
}

impl FollowPanel {
    /// Draws the panel for `status` at `now`; returns the command the operator gave.
    pub fn show(&mut self, ui: &mut Ui, status: &DriveStatus, now: Instant) -> Option<Command> {
        let mut command = None;
        ui.strong("Follow (drive the vehicle)");
        let driving = status.engaged && status.state.starts_with("driving");
        let (text, colour) = match (status.engaged, driving) {
            (true, true) => ("ENGAGED · DRIVING", Color32::from_rgb(90, 220, 90)),
            (true, false) => ("ENGAGED · HELD", Color32::from_rgb(240, 180, 50)),
            (false, _) => ("NOT ENGAGED", Color32::from_rgb(170, 170, 170)),
        };
        ui.label(RichText::new(text).heading().strong().color(colour));
        ui.label(&status.spec);
        if !status.state.is_empty() {
            ui.label(&status.state);
        }
        if let Some(c) = status.last_command {
            ui.monospace(format!(
                "surge {:+.2} m/s · sway {:+.2} m/s · yaw {:+.1}°/s",
                c.surge_mps, c.sway_mps, c.yaw_rate_dps
            ));
        }
        ui.label(format!(
            "{} commands sent{}",
            status.commands_sent,
            if status.send_errors > 0 {
                format!(", {} failed", status.send_errors)
            } else {
                String::new()
            }
        ));
        let waiting = self.confirm_until.is_some_and(|t| now < t);
        if !waiting {
            self.confirm_until = None;
        }
        ui.horizontal(|ui| {
            if !status.engaged {
                let label = if waiting {
                    "Confirm: engage"
                } else {
                    "Engage…"
                };
                let b = ui.button(RichText::new(label).strong()).on_hover_text(
                    "the vehicle moves by itself once engaged; click again to confirm",
                );
                if b.clicked() {
                    if waiting {
                        self.confirm_until = None;
                        command = Some(Command::Drive(DriveCommand::Engage));
                    } else {
                        self.confirm_until = Some(now + CONFIRM_WINDOW);
                    }
                }
            } else if ui.button("Disengage").clicked() {
                command = Some(Command::Drive(DriveCommand::Disengage));
            }
            let abort = ui
                .button(
                    RichText::new("ABORT")
                        .strong()
                        .color(Color32::from_rgb(255, 90, 70)),
                )
                .on_hover_text("zero command now, then nothing (Space or Esc)");
            if abort.clicked() {
                command = Some(Command::Drive(DriveCommand::Abort));
            }
        });
        ui.small("Space or Esc: abort");
        command
    }
}
