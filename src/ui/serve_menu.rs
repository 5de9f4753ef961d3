//! The Serve menu: publish what the console shows over the Foxglove WebSocket protocol (for
//! Foxglove or a second console in `view ws://…`), with the address, whether clients may change
//! the parameters, and how many watch.

use egui::Ui;

/// What the operator asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum ServeAction {
    /// Start serving here, with or without client control.
    Start(String, bool),
    /// Stop serving.
    Stop,
}

/// The menu's fields.
#[derive(Debug, Clone)]
pub struct ServeMenu {
    /// Address to serve at.
    pub spec: String,
    /// Let clients change the parameters.
    pub control: bool,
}

impl Default for ServeMenu {
    fn default() -> Self {
        Self {
            spec: "ws://127.0.0.1:8765".into(),
            control: false,
        }
    }
}

impl ServeMenu {
    /// Draws the button and its menu; `serving` is the address served and the client count.
    pub fn ui(&mut self, ui: &mut Ui, serving: Option<(String, usize)>) -> Option<ServeAction> {
        let mut action = None;
        let title = match &serving {
            Some((_, n)) => format!("Serving · {n} viewer{}", if *n == 1 { "" } else { "s" }),
            None => "Serve".into(),
        };
        let keep_open = egui::containers::menu::MenuConfig::new()
            .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside);
        let (button, _) = egui::containers::menu::MenuButton::new(title)
            .config(keep_open)
            .ui(ui, |ui| {
                ui.label("publish this console over the Foxglove WebSocket protocol");
                let l = ui.label("address");
                ui.add(egui::TextEdit::singleline(&mut self.spec).desired_width(170.0))
                    .labelled_by(l.id)
                    .on_hover_text(
                        "ws://127.0.0.1:PORT for this machine only; the laptop's LAN address \
                         for viewers on the boat network",
                    );
                ui.checkbox(&mut self.control, "clients may change parameters");
                match &serving {
                    Some((url, _)) => {
                        ui.label(format!("serving {url}"));
                        if ui.button("Stop serving").clicked() {
                            action = Some(ServeAction::Stop);
                        }
                    }
                    None => {
                        if ui.button("Start serving").clicked() {
                            action =
                                Some(ServeAction::Start(self.spec.trim().into(), self.control));
                        }
                    }
                }
            });
        button.on_hover_text(match &serving {
            Some((url, _)) => {
                format!("serving {url} (Foxglove: Open connection → Foxglove WebSocket)")
            }
            None => "publish the sweep, walls and target for Foxglove or a second console".into(),
        });
        action
    }
}
