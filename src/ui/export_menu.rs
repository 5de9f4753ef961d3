//! The Export menu: the walls of the whole recording, extracted with the parameters in force,
//! to CSV or GeoJSON (what `sonarwall export` writes), and how the last export went.

use egui::Ui;

use crate::console::exporting::ExportStatus;

/// The menu's field.
#[derive(Debug, Clone)]
pub struct ExportMenu {
    /// File to write (`.csv` or `.geojson`).
    pub path: String,
}

impl Default for ExportMenu {
    fn default() -> Self {
        Self {
            path: "walls.csv".into(),
        }
    }
}

impl ExportMenu {
    /// Draws the button and its menu; returns the file to export to when asked.
    pub fn ui(&mut self, ui: &mut Ui, status: Option<&ExportStatus>) -> Option<String> {
        let mut go = None;
        let keep_open = egui::containers::menu::MenuConfig::new()
            .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside);
        let title = match status {
            Some(ExportStatus::Running(_)) => "Exporting…",
            _ => "Export",
        };
        let (button, _) = egui::containers::menu::MenuButton::new(title)
            .config(keep_open)
            .ui(ui, |ui| {
                ui.label("walls of every scan of the recording, with the parameters in force");
                ui.horizontal(|ui| {
                    let l = ui.label("export to");
                    ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(170.0))
                        .labelled_by(l.id)
                        .on_hover_text(
                            ".csv: one row per wall segment and scan; .geojson: LineStrings in \
                             metres east/north of the sonar (README, Export)",
                        );
                });
                let running = matches!(status, Some(ExportStatus::Running(_)));
                if ui
                    .add_enabled(!running, egui::Button::new("Export walls"))
                    .clicked()
                {
                    go = Some(self.path.trim().to_string());
                }
                match status {
                    Some(ExportStatus::Running(p)) => {
                        ui.label(format!("writing {}…", p.display()));
                    }
                    Some(ExportStatus::Done(p, s)) => {
                        ui.label(format!(
                            "wrote {} scans, {} wall segments to {}",
                            s.updates,
                            s.segments,
                            p.display()
                        ));
                    }
                    Some(ExportStatus::Failed(e)) => {
                        ui.colored_label(ui.visuals().error_fg_color, e);
                    }
                    None => {}
                }
            });
        button.on_hover_text("export the walls to CSV or GeoJSON");
        go
    }
}
