//! The source row of the top bar: a recording by path, the demo, the simulator on a shipped
//! scene, or a live head on a serial port (listed or typed). It owns only what the operator is
//! typing or choosing; the app opens what it returns.

use std::path::PathBuf;
use std::time::Instant;

use egui::Ui;

use super::start::StartSource;
use crate::source::WireProtocol;
use crate::source::live::serial::{PortInfo, ports};
use crate::source::live::{ScanConfig, SerialConfig, heading::HeadingInput};
use crate::source::sim::wire::SCENES;

/// Ports are listed from sysfs at most this often (s), not every frame.
const PORT_REFRESH_S: f64 = 3.0;

/// What the source row is being filled in with.
pub struct SourceBar {
    /// Path of a recording to open.
    pub path: String,
    scene: String,
    ports: Option<(Instant, Vec<PortInfo>)>,
    port: String,
    protocol: WireProtocol,
    baud: u32,
    /// Record live sessions opened from the bar to this MCAP file (empty: no recording).
    record_path: String,
    disconnect: bool,
}

impl SourceBar {
    /// A bar with the last recording's path filled in.
    pub fn new(last_path: &str) -> Self {
        Self {
            path: last_path.to_string(),
            scene: "cistern".into(),
            ports: None,
            port: String::new(),
            protocol: WireProtocol::Tritech,
            baud: 115_200,
            record_path: String::new(),
            disconnect: false,
        }
    }

    /// True once after the operator pressed Disconnect.
    pub fn disconnect_requested(&mut self) -> bool {
        std::mem::take(&mut self.disconnect)
    }

    /// Draws the row (with Disconnect while a live source is open); returns the source to open
    /// when the operator asked for one.
    pub fn ui(&mut self, ui: &mut Ui, live_open: bool) -> Option<StartSource> {
        let mut open = None;
        ui.horizontal_wrapped(|ui| {
            ui.strong("sonarwall");
            ui.separator();
            ui.label("file");
            let field = ui.add(
                egui::TextEdit::singleline(&mut self.path)
                    .desired_width(190.0)
                    .hint_text("path to a recording"),
            );
            let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if ui.button("Open").clicked() || enter {
                open = Some(StartSource::File(PathBuf::from(self.path.trim())));
            }
            if ui.button("Demo").clicked() {
                open = Some(StartSource::Demo);
            }
            egui::ComboBox::from_label("scene")
                .selected_text(&self.scene)
                .show_ui(ui, |ui| {
                    for (n, _) in SCENES {
                        ui.selectable_value(&mut self.scene, n.to_string(), n);
                    }
                });
            if ui
                .button("Simulate")
                .on_hover_text("run the simulator on the chosen scene")
                .clicked()
            {
                open = Some(StartSource::Simulator(self.scene.clone()));
            }
            ui.separator();
            if let Some(live) = self.serial_ui(ui) {
                open = Some(live);
            }
            if live_open
                && ui
                    .button("Disconnect")
                    .on_hover_text("close the live source (its recording is finished)")
                    .clicked()
            {
                self.disconnect = true;
            }
        });
        open
    }

    fn serial_ui(&mut self, ui: &mut Ui) -> Option<StartSource> {
        if self
            .ports
            .as_ref()
            .is_none_or(|(t, _)| t.elapsed().as_secs_f64() > PORT_REFRESH_S)
        {
            self.ports = Some((Instant::now(), ports()));
        }
        let listed: Vec<PortInfo> = self.ports.as_ref().map(|p| p.1.clone()).unwrap_or_default();
        if self.port.is_empty()
            && let Some(first) = listed.first()
        {
            self.port = first.name.clone();
        }
        let l = ui.label("port");
        ui.add(
            egui::TextEdit::singleline(&mut self.port)
                .desired_width(110.0)
                .hint_text("/dev/ttyUSB0"),
        )
        .labelled_by(l.id)
        .on_hover_text("any serial device path, e.g. a /dev/serial/by-id/… link");
        egui::ComboBox::from_label("listed")
            .selected_text(format!("{} found", listed.len()))
            .width(64.0)
            .show_ui(ui, |ui| {
                for p in &listed {
                    let r = ui.selectable_value(&mut self.port, p.name.clone(), &p.name);
                    if let Some(u) = &p.usb {
                        r.on_hover_text(u);
                    }
                }
            });
        egui::ComboBox::from_label("protocol")
            .selected_text(self.protocol.name())
            .show_ui(ui, |ui| {
                for p in [WireProtocol::Tritech, WireProtocol::Ping360] {
                    ui.selectable_value(&mut self.protocol, p, p.name());
                }
            });
        egui::ComboBox::from_label("baud")
            .selected_text(self.baud.to_string())
            .show_ui(ui, |ui| {
                for b in [9600u32, 38_400, 57_600, 115_200, 230_400, 460_800] {
                    ui.selectable_value(&mut self.baud, b, b.to_string());
                }
            });
        let l = ui.label("record");
        ui.add(
            egui::TextEdit::singleline(&mut self.record_path)
                .desired_width(90.0)
                .hint_text("dive.mcap"),
        )
        .labelled_by(l.id)
        .on_hover_text("record the live session to this MCAP file (empty: no recording)");
        let port = self.port.trim().to_string();
        let connect = ui
            .add_enabled(!port.is_empty(), egui::Button::new("Connect"))
            .on_hover_text("open the port as a live source")
            .clicked();
        connect.then(|| {
            let configure = (self.protocol == WireProtocol::Ping360).then(ScanConfig::default);
            let cfg = SerialConfig {
                port,
                baud: self.baud,
                protocol: self.protocol,
                configure,
                options: Default::default(),
            };
            let record = (!self.record_path.trim().is_empty())
                .then(|| PathBuf::from(self.record_path.trim()));
            StartSource::Live(Box::new(cfg), HeadingInput::None, record)
        })
    }
}
