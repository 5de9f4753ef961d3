//! The file picker behind "Browse…": an egui window over [`FileBrowser`] (no GTK or other system
//! library, so a fresh machine still builds with the README's two commands), starting in the
//! folder of the file in the box. Click selects, double-click enters a folder or opens a file.

use std::path::{Path, PathBuf};

use crate::console::file_browser::{FileBrowser, size_text};

/// The picker, when shown.
#[derive(Default)]
pub struct FilePicker {
    browser: Option<FileBrowser>,
    /// The folder as typed.
    typed: String,
}

impl FilePicker {
    /// Shows the picker in the folder of `last` (the current folder when it has none).
    pub fn open(&mut self, last: &str) {
        let dir = Path::new(last)
            .parent()
            .filter(|p| p.is_dir())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let b = FileBrowser::new(&dir);
        self.typed = b.dir.display().to_string();
        self.browser = Some(b);
    }

    /// True while shown.
    pub fn is_open(&self) -> bool {
        self.browser.is_some()
    }

    /// Draws the picker; returns the file chosen, once.
    pub fn show(&mut self, ctx: &egui::Context) -> Option<PathBuf> {
        let b = self.browser.as_mut()?;
        let mut chosen = None;
        let mut close = false;
        let mut open = true;
        egui::Window::new("Open a recording")
            .open(&mut open)
            .collapsible(false)
            .default_size([560.0, 380.0])
            .show(ctx, |ui| {
                ui.horizontal(|ui| {
                    if ui.button("Up").on_hover_text("the parent folder").clicked() {
                        b.up();
                        self.typed = b.dir.display().to_string();
                    }
                    let l = ui.label("folder");
                    let r = ui
                        .add(egui::TextEdit::singleline(&mut self.typed).desired_width(360.0))
                        .labelled_by(l.id);
                    if r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                        b.go(Path::new(self.typed.trim()));
                        self.typed = b.dir.display().to_string();
                    }
                    if ui.checkbox(&mut b.show_hidden, "hidden").changed() {
                        b.refresh();
                    }
                });
                if let Some(e) = &b.error {
                    ui.colored_label(ui.visuals().error_fg_color, e);
                }
                ui.separator();
                let mut activate = None;
                egui::ScrollArea::vertical()
                    .max_height(280.0)
                    .auto_shrink([false, false])
                    .show(ui, |ui| {
                        for (i, e) in b.entries.iter().enumerate() {
                            let text = if e.is_dir {
                                format!("{}/", e.name)
                            } else {
                                format!("{}    {}", e.name, size_text(e.bytes))
                            };
                            let r = ui.selectable_label(b.selected == Some(i), text);
                            if r.double_clicked() {
                                activate = Some(i);
                            } else if r.clicked() {
                                b.selected = Some(i);
                            }
                        }
                        if b.entries.is_empty() {
                            ui.label("(empty folder)");
                        }
                    });
                if let Some(i) = activate {
                    chosen = b.activate(i);
                    self.typed = b.dir.display().to_string();
                }
                ui.separator();
                ui.horizontal(|ui| {
                    let file = b.selected_file();
                    if ui
                        .add_enabled(file.is_some(), egui::Button::new("Open selected"))
                        .clicked()
                    {
                        chosen = file;
                    }
                    if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            });
        if chosen.is_some() || close || !open {
            self.browser = None;
        }
        chosen
    }
}
