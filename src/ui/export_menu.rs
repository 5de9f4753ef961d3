//! The Export menu: the walls of the whole recording, extracted with the parameters in force,
//! to CSV or GeoJSON (what `sonarwall export` writes), and how the last export went; and the
//! tunnel's map (what the Map window shows) to GeoJSON or PNG (`export --map`).

use egui::Ui;

use crate::console::exporting::ExportStatus;

/// The menu's fields.
#[derive(Debug, Clone)]
pub struct ExportMenu {
    /// File to write (`.csv` or `.geojson`).
    pub path: String,
    /// File the map goes to (`.geojson` or `.png`).
    pub map_path: String,
    /// How the last map export went.
    pub map_message: Option<String>,
    /// An export to a file that exists, waiting for the operator's Overwrite or Cancel.
    pub confirm: Option<ExportRequest>,
}

impl Default for ExportMenu {
    fn default() -> Self {
        Self {
            path: "walls.csv".into(),
            map_path: "map.png".into(),
            map_message: None,
            confirm: None,
        }
    }
}

/// What the operator asked the menu for.
#[derive(Debug, Clone, PartialEq)]
pub enum ExportRequest {
    /// The walls of every scan, to this file.
    Walls(String),
    /// The tunnel's map, to this file.
    Map(String),
}

impl ExportRequest {
    /// The file it writes.
    pub fn path(&self) -> &str {
        match self {
            Self::Walls(p) | Self::Map(p) => p,
        }
    }
}

/// `path` made absolute (messages name the file wherever the console was started).
pub fn absolute(path: &str) -> String {
    std::path::absolute(path.trim())
        .map(|p| p.display().to_string())
        .unwrap_or_else(|_| path.trim().to_string())
}

/// Writes the tunnel's map to `path`: GeoJSON, or a PNG picture (the same as `export --map`).
pub fn write_map(map: &crate::report::tunnel_map::TunnelMap, path: &str) -> Result<String, String> {
    let p = std::path::Path::new(path);
    let png = p
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if png {
        let img = super::map_png::render(map, 1200).ok_or("no walls on the map yet")?;
        super::save_png(p, &img).map_err(|e| format!("{path}: {e}"))?;
    } else {
        let f = std::fs::File::create(p).map_err(|e| format!("{path}: {e}"))?;
        let mut w = std::io::BufWriter::new(f);
        map.write_geojson(&mut w)
            .and_then(|()| std::io::Write::flush(&mut w))
            .map_err(|e| format!("{path}: {e}"))?;
    }
    Ok(format!(
        "wrote {} map segments to {path}",
        map.segments.len()
    ))
}

impl ExportMenu {
    /// Draws the button and its menu; returns what to export when asked.
    pub fn ui(&mut self, ui: &mut Ui, status: Option<&ExportStatus>) -> Option<ExportRequest> {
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
                    go = Some(ExportRequest::Walls(absolute(&self.path)));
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
                ui.separator();
                ui.label("the tunnel's map along the dive (the Map window's)");
                ui.horizontal(|ui| {
                    let l = ui.label("map to");
                    ui.add(egui::TextEdit::singleline(&mut self.map_path).desired_width(170.0))
                        .labelled_by(l.id)
                        .on_hover_text(
                            ".png: a picture north up; .geojson: the segments and the track",
                        );
                });
                if ui.button("Export map").clicked() {
                    go = Some(ExportRequest::Map(absolute(&self.map_path)));
                }
                if let Some(m) = &self.map_message {
                    ui.label(m);
                }
                if let Some(c) = self.confirm.clone() {
                    ui.separator();
                    ui.colored_label(
                        egui::Color32::from_rgb(230, 180, 60),
                        format!("{} exists", c.path()),
                    );
                    ui.horizontal(|ui| {
                        if ui.button("Overwrite").clicked() {
                            self.confirm = None;
                            go = Some(c);
                        } else if ui.button("Cancel").clicked() {
                            self.confirm = None;
                        }
                    });
                    return;
                }
                // A file that exists is never written over without the operator's word.
                if let Some(req) = go.take_if(|r| std::path::Path::new(r.path()).exists()) {
                    self.confirm = Some(req);
                }
            });
        button.on_hover_text("export the walls to CSV or GeoJSON, the map to PNG or GeoJSON");
        go
    }
}
