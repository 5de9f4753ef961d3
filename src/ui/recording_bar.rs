//! The recording indicator of a live source: REC, the file, how long and how big it is, and a
//! Stop button; when not recording, a Record button (to the file in the record box, or a
//! time-stamped name); why a recording stopped by itself, in the error colour.

use std::path::PathBuf;

use egui::{Color32, RichText, Ui};

use crate::console::file_browser::size_text;
use crate::console::session::RecordingInfo;

/// What the operator asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordAction {
    /// Start recording to this file.
    Start(PathBuf),
    /// Stop recording.
    Stop,
}

/// `h:mm:ss` or `m:ss`.
fn duration_text(s: f64) -> String {
    let s = s.max(0.0) as u64;
    let (h, m, s) = (s / 3600, (s / 60) % 60, s % 60);
    if h > 0 {
        format!("{h}:{m:02}:{s:02}")
    } else {
        format!("{m}:{s:02}")
    }
}

/// A file name for a recording started without one.
fn default_name() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from(format!("dive-{secs}.mcap"))
}

/// Draws the indicator; `record_path` is the record box's text.
pub fn ui(ui: &mut Ui, info: &RecordingInfo, record_path: &str) -> Option<RecordAction> {
    let mut action = None;
    ui.horizontal(|ui| {
        match &info.file {
            Some((path, secs, bytes)) => {
                ui.label(
                    RichText::new("REC")
                        .strong()
                        .color(Color32::from_rgb(230, 60, 60)),
                );
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                ui.label(format!(
                    "{name} · {} · {}",
                    duration_text(*secs),
                    size_text(*bytes)
                ))
                .on_hover_text(path.display().to_string());
                if ui.button("Stop recording").clicked() {
                    action = Some(RecordAction::Stop);
                }
            }
            None => {
                let path = match record_path.trim() {
                    "" => default_name(),
                    p => PathBuf::from(p),
                };
                if ui
                    .button("Record")
                    .on_hover_text(format!("record the dive to {}", path.display()))
                    .clicked()
                {
                    action = Some(RecordAction::Start(path));
                }
            }
        }
        if let Some(e) = &info.error {
            ui.label(
                RichText::new(super::display_bar::elide(e, 80)).color(ui.visuals().error_fg_color),
            )
            .on_hover_text(e);
        }
    });
    action
}

#[cfg(test)]
mod tests {
    use super::duration_text;

    #[test]
    fn durations_read_as_a_clock() {
        assert_eq!(duration_text(75.4), "1:15");
        assert_eq!(duration_text(3725.0), "1:02:05");
    }
}
