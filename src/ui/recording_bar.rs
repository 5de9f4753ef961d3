//! The recording row of a live source: REC, the file, how long and how big it is, and a Stop
//! button; when not recording, the recordings folder, a name (empty: time-stamped) and a Record
//! button. Nothing is ever recorded over: a taken name is kept and the row says which name the
//! recording got instead. Why a recording stopped by itself shows in the error colour.

use std::path::{Path, PathBuf};

use egui::{Color32, RichText, Ui};

use super::settings::Settings;
use crate::console::Command;
use crate::console::file_browser::size_text;
use crate::console::session::RecordingInfo;
use crate::source::record::naming;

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

/// Where a recording goes: `name` (typed; empty for a time-stamped one) in `folder` unless it
/// is a path of its own, `~` expanded, `.mcap` added when it has no extension. The recorder
/// never overwrites what is there (a taken name gets a suffix).
pub fn resolve(folder: &str, name: &str) -> PathBuf {
    let name = match name.trim() {
        "" => naming::timestamped_name_now(),
        n => n.to_string(),
    };
    let mut path = expand_home(&name);
    if path.is_relative() {
        path = expand_home(folder.trim()).join(path);
    }
    if path.extension().is_none() {
        path.set_extension("mcap");
    }
    path
}

/// `~/x` as `$HOME/x`.
fn expand_home(p: &str) -> PathBuf {
    match (p.strip_prefix("~/"), std::env::var_os("HOME")) {
        (Some(rest), Some(h)) if !h.is_empty() => PathBuf::from(h).join(rest),
        _ => PathBuf::from(p),
    }
}

/// The recording row's fields: the name being typed (the folder is a saved setting).
#[derive(Debug, Clone, Default)]
pub struct RecordingBar {
    /// The file name typed (empty: `dive-<UTC time>.mcap`).
    pub name: String,
}

impl RecordingBar {
    /// Draws the row; returns the command the operator gave (Record, Stop).
    pub fn ui(
        &mut self,
        ui: &mut Ui,
        info: &RecordingInfo,
        settings: &mut Settings,
    ) -> Option<Command> {
        let mut command = None;
        ui.horizontal(|ui| {
            match &info.file {
                Some((path, secs, bytes)) => {
                    command = recording_row(ui, path, *secs, *bytes);
                }
                None => {
                    let l = ui.label("record to");
                    ui.add(
                        egui::TextEdit::singleline(&mut settings.recordings_dir)
                            .desired_width(170.0),
                    )
                    .labelled_by(l.id)
                    .on_hover_text("the folder recordings go to (created when needed)");
                    let l = ui.label("name");
                    ui.add(
                        egui::TextEdit::singleline(&mut self.name)
                            .desired_width(150.0)
                            .hint_text("dive-<UTC time>.mcap"),
                    )
                    .labelled_by(l.id)
                    .on_hover_text(
                        "empty: named by the time it starts; a taken name gets -2, -3 …",
                    );
                    let path = resolve(&settings.recordings_dir, &self.name);
                    if ui
                        .button("Record")
                        .on_hover_text(format!(
                            "record the dive to {} (never over an existing file)",
                            path.display()
                        ))
                        .clicked()
                    {
                        command = Some(Command::Record(Some(path)));
                    }
                }
            }
            if let (Some(asked), Some((path, ..))) = (&info.renamed_from, &info.file) {
                ui.label(
                    RichText::new(format!(
                        "{} exists: kept; recording to {}",
                        file_name(asked),
                        file_name(path)
                    ))
                    .color(Color32::from_rgb(230, 180, 60)),
                );
            }
            if info.skipped_not_kept > 0 {
                ui.label(
                    RichText::new(format!(
                        "garbage past 64 MB not kept: {} B counted",
                        info.skipped_not_kept
                    ))
                    .color(Color32::from_rgb(230, 180, 60)),
                )
                .on_hover_text(
                    "the link sends bytes that are no frames (a wrong baud rate?): the recording \
                     keeps the first 64 MB of them and counts the rest",
                );
            }
            if let Some(e) = &info.error {
                ui.label(
                    RichText::new(super::display_bar::elide(e, 80))
                        .color(ui.visuals().error_fg_color),
                )
                .on_hover_text(e);
            }
        });
        command
    }
}

/// REC, the file, how long and how big, and Stop.
fn recording_row(ui: &mut Ui, path: &Path, secs: f64, bytes: u64) -> Option<Command> {
    ui.label(
        RichText::new("REC")
            .strong()
            .color(Color32::from_rgb(230, 60, 60)),
    );
    ui.label(format!(
        "{} · {} · {}",
        file_name(path),
        duration_text(secs),
        size_text(bytes)
    ))
    .on_hover_text(path.display().to_string());
    ui.button("Stop recording")
        .clicked()
        .then_some(Command::Record(None))
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::{duration_text, resolve};
    use std::path::PathBuf;

    #[test]
    fn names_go_into_the_folder_with_an_extension() {
        assert_eq!(
            resolve("/data/rec", "pool-1"),
            PathBuf::from("/data/rec/pool-1.mcap")
        );
        assert_eq!(
            resolve("/data/rec", "/tmp/x.mcap"),
            PathBuf::from("/tmp/x.mcap")
        );
        let auto = resolve("/data/rec", " ");
        let name = auto.file_name().unwrap().to_string_lossy().into_owned();
        assert!(auto.starts_with("/data/rec"), "{auto:?}");
        assert!(
            name.starts_with("dive-") && name.ends_with(".mcap"),
            "{name}"
        );
    }

    #[test]
    fn durations_read_as_a_clock() {
        assert_eq!(duration_text(75.4), "1:15");
        assert_eq!(duration_text(3725.0), "1:02:05");
    }
}
