//! The source row of the top bar: a recording by path, the demo, the simulator on a shipped
//! scene, or a live head on a serial port (listed or typed), a `udp://` or `tcp://` address
//! (typed, or found by Ping360 discovery), with a heading input typed as on the command line.
//! It owns only what the operator is typing or choosing; the app opens what it returns.

use std::path::{Path, PathBuf};
use std::time::Instant;

use egui::Ui;

use super::start::StartSource;
use crate::source::WireProtocol;
use crate::source::live::discovery::{DEFAULT_DISCOVERY, DISCOVERY_WAIT, FoundPing360, discover};
use crate::source::live::serial::{PortInfo, ports};
use crate::source::live::{ScanConfig, SerialConfig, heading::HeadingInput};
use crate::source::sim::wire::SCENES;

/// Ports are listed from sysfs at most this often (s), not every frame.
const PORT_REFRESH_S: f64 = 3.0;

/// What the source row is being filled in with.
pub struct SourceBar {
    /// Path of a recording to open.
    pub path: String,
    /// A navigation log to open it with (CSV; empty: none, or the recording's own `/nav`).
    pub nav: String,
    /// The recording the navigation log was opened with: it belongs to that one, and is not
    /// applied to another (`None`: typed since, for the next file opened).
    nav_file: Option<PathBuf>,
    scene: String,
    ports: Option<(Instant, Vec<PortInfo>)>,
    /// The port or address as typed.
    pub port: String,
    protocol: WireProtocol,
    baud: u32,
    disconnect: bool,
    /// The heading input as typed (`none`, `fixed:DEG`, `udp://…`, `mavlink:udpout:…`).
    pub heading: String,
    /// Where the discovery datagram goes.
    pub discover_addr: String,
    /// A discovery under way (it waits for replies off the UI thread).
    discovering: Option<crossbeam_channel::Receiver<Result<Vec<FoundPing360>, String>>>,
    /// Ping360s found by the last discovery.
    pub found: Vec<FoundPing360>,
    /// What the last discovery gave, in words.
    discover_note: String,
    /// The file picker behind Browse….
    picker: super::file_picker::FilePicker,
}

impl SourceBar {
    /// A bar with the last recording's path filled in.
    pub fn new(last_path: &str) -> Self {
        Self {
            path: last_path.to_string(),
            nav: String::new(),
            nav_file: None,
            scene: "cistern".into(),
            ports: None,
            port: String::new(),
            protocol: WireProtocol::Tritech,
            baud: crate::source::live::serial::DEFAULT_BAUD,
            disconnect: false,
            heading: "none".into(),
            discover_addr: DEFAULT_DISCOVERY.into(),
            discovering: None,
            found: Vec::new(),
            discover_note: String::new(),
            picker: Default::default(),
        }
    }

    /// True while a discovery waits for replies (the UI asks for repaints meanwhile).
    pub fn discovering(&self) -> bool {
        self.discovering.is_some()
    }

    /// Takes a finished discovery's result.
    fn poll_discovery(&mut self) {
        let Some(rx) = &self.discovering else { return };
        let Ok(r) = rx.try_recv() else { return };
        self.discovering = None;
        match r {
            Ok(found) => {
                self.discover_note = format!(
                    "{} Ping360 answered at {}",
                    found.len(),
                    self.discover_addr.trim()
                );
                if let Some(first) = found.first()
                    && self.port.is_empty()
                {
                    self.port = first.source();
                }
                self.found = found;
            }
            Err(e) => self.discover_note = e,
        }
    }

    /// Starts a discovery at the typed address.
    fn start_discovery(&mut self) {
        let addr = self.discover_addr.trim().to_string();
        let (tx, rx) = crossbeam_channel::bounded(1);
        self.discover_note = format!("asking {addr} …");
        std::thread::spawn(move || {
            let _ = tx.send(discover(&addr, DISCOVERY_WAIT));
        });
        self.discovering = Some(rx);
    }

    /// The navigation log to open `file` with: the one typed, when it was typed for this file
    /// or since the last file was opened. A log given for another recording is never carried
    /// over to this one: the field is cleared (its times would pair the wrong fixes).
    pub fn nav_for(&mut self, file: &Path) -> Option<PathBuf> {
        let t = self.nav.trim();
        if t.is_empty() {
            return None;
        }
        match &self.nav_file {
            Some(f) if f != file => {
                self.nav.clear();
                self.nav_file = None;
                None
            }
            _ => {
                self.nav_file = Some(file.to_path_buf());
                Some(PathBuf::from(t))
            }
        }
    }

    /// Fills the row with the live link that was opened: its port, protocol, baud and heading
    /// input (a console started with `live --sonar …` shows that link, not a default).
    pub fn shows_link(&mut self, l: &crate::console::LiveStart) {
        self.port = l.serial.port.clone();
        self.protocol = l.serial.protocol;
        self.baud = l.serial.baud;
        self.heading = l.heading.to_string();
    }

    /// True once after the operator pressed Disconnect.
    pub fn disconnect_requested(&mut self) -> bool {
        std::mem::take(&mut self.disconnect)
    }

    /// Draws the row (with Disconnect while a live source is open); returns the source to open
    /// when the operator asked for one.
    pub fn ui(&mut self, ui: &mut Ui, live_open: bool, recent: &[String]) -> Option<StartSource> {
        let mut open = None;
        if let Some(p) = self.picker.show(ui.ctx()) {
            self.path = p.display().to_string();
            open = Some(StartSource::File(p));
        }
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
            ui.horizontal(|ui| {
                let l = ui.label("nav").on_hover_text(
                    "a navigation log (time,north_m,east_m CSV) to open the file with",
                );
                let typed = ui
                    .add(
                        egui::TextEdit::singleline(&mut self.nav)
                            .desired_width(90.0)
                            .hint_text("nav.csv"),
                    )
                    .labelled_by(l.id)
                    .changed();
                if typed {
                    self.nav_file = None;
                }
            });
            if ui.button("Open").clicked() || enter {
                open = Some(StartSource::File(PathBuf::from(self.path.trim())));
            }
            if ui
                .add_enabled(!self.picker.is_open(), egui::Button::new("Browse…"))
                .on_hover_text("pick a recording in a file window")
                .clicked()
            {
                self.picker.open(&self.path);
            }
            ui.add_enabled_ui(!recent.is_empty(), |ui| {
                ui.menu_button("Recent", |ui| {
                    for r in recent {
                        let name = Path::new(r)
                            .file_name()
                            .map(|n| n.to_string_lossy().into_owned())
                            .unwrap_or_else(|| r.clone());
                        if ui.button(name).on_hover_text(r).clicked() {
                            self.path = r.clone();
                            open = Some(StartSource::File(PathBuf::from(r)));
                            ui.close();
                        }
                    }
                })
                .response
                .on_disabled_hover_text("no recording opened yet");
            });
            if ui.button("Demo").clicked() {
                open = Some(StartSource::Demo);
            }
            ui.horizontal(|ui| {
                let l = ui.label("scene");
                egui::ComboBox::from_id_salt("scene")
                    .selected_text(&self.scene)
                    .show_ui(ui, |ui| {
                        for (n, _) in SCENES {
                            ui.selectable_value(&mut self.scene, n.to_string(), n);
                        }
                    })
                    .response
                    .labelled_by(l.id);
            });
            if ui
                .button("Simulate")
                .on_hover_text("run the simulator on the chosen scene")
                .clicked()
            {
                open = Some(StartSource::Simulator(self.scene.clone()));
            }
        });
        // The live row of its own: its labels and controls wrap together, never apart.
        ui.horizontal_wrapped(|ui| {
            ui.label("live:");
            if let Some(live) = self.serial_ui(ui, live_open) {
                open = Some(live);
            }
        });
        open
    }

    /// The Discover menu: sends the Ping360 discovery datagram when asked and lists the replies.
    fn discover_menu(&mut self, ui: &mut Ui) {
        // The menu stays open while the replies come in (closed by a click outside or "use").
        let keep_open = egui::containers::menu::MenuConfig::new()
            .close_behavior(egui::PopupCloseBehavior::CloseOnClickOutside);
        let (discover_button, _) = egui::containers::menu::MenuButton::new("Discover")
            .config(keep_open)
            .ui(ui, |ui| {
                ui.label("send the Ping360 discovery datagram to");
                let l = ui.label("discover at");
                ui.add(egui::TextEdit::singleline(&mut self.discover_addr).desired_width(160.0))
                    .labelled_by(l.id)
                    .on_hover_text("the boat network's broadcast address, or one sonar's");
                if ui
                    .add_enabled(self.discovering.is_none(), egui::Button::new("Send"))
                    .clicked()
                {
                    self.start_discovery();
                }
                if !self.discover_note.is_empty() {
                    ui.label(&self.discover_note);
                }
                for f in &self.found {
                    if ui.button(format!("use {}", f.source())).clicked() {
                        self.port = f.source();
                        ui.close();
                    }
                }
            });
        discover_button
            .on_hover_text("find Ethernet Ping360s (sends one datagram, only when asked)");
    }

    fn serial_ui(&mut self, ui: &mut Ui, live_open: bool) -> Option<StartSource> {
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
        self.poll_discovery();
        ui.horizontal(|ui| {
            let l = ui.label("port");
            ui.add(
                egui::TextEdit::singleline(&mut self.port)
                    .desired_width(110.0)
                    .hint_text("/dev/ttyUSB0"),
            )
            .labelled_by(l.id)
            .on_hover_text(
                "any serial device path (e.g. a /dev/serial/by-id/… link), udp://HOST:PORT \
                 (a Ping360 behind BlueOS: udp://192.168.2.2:9092), tcp://HOST:PORT (a serial \
                 device server) or ws://HOST:PORT (watch another sonarwall's --serve)",
            );
        });
        ui.horizontal(|ui| {
            let l = ui.label("listed");
            egui::ComboBox::from_id_salt("listed")
                .selected_text(format!("{} found", listed.len() + self.found.len()))
                .width(64.0)
                .show_ui(ui, |ui| {
                    for p in &listed {
                        let r = ui.selectable_value(&mut self.port, p.name.clone(), &p.name);
                        if let Some(u) = &p.usb {
                            r.on_hover_text(u);
                        }
                    }
                    for f in &self.found {
                        ui.selectable_value(&mut self.port, f.source(), f.source())
                            .on_hover_text(f.to_string());
                    }
                })
                .response
                .labelled_by(l.id);
        });
        self.discover_menu(ui);
        ui.horizontal(|ui| {
            let l = ui.label("protocol");
            egui::ComboBox::from_id_salt("protocol")
                .selected_text(self.protocol.name())
                .show_ui(ui, |ui| {
                    for p in [WireProtocol::Tritech, WireProtocol::Ping360] {
                        ui.selectable_value(&mut self.protocol, p, p.name());
                    }
                })
                .response
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let l = ui.label("baud");
            egui::ComboBox::from_id_salt("baud")
                .selected_text(self.baud.to_string())
                .show_ui(ui, |ui| {
                    let default = crate::source::live::serial::DEFAULT_BAUD;
                    for b in [9600u32, 38_400, 57_600, default, 230_400, 460_800] {
                        ui.selectable_value(&mut self.baud, b, b.to_string());
                    }
                })
                .response
                .labelled_by(l.id);
        });
        ui.horizontal(|ui| {
            let l = ui.label("heading");
            ui.add(
                egui::TextEdit::singleline(&mut self.heading)
                    .desired_width(100.0)
                    .hint_text("none"),
            )
            .labelled_by(l.id)
            .on_hover_text(
                "none, fixed:DEG, udp://HOST:PORT (NMEA), serial:PATH:BAUD (NMEA), \
                 mavlink:udpout:HOST:PORT (BlueOS: mavlink:udpout:192.168.2.2:14660) or \
                 mavlink:udpin:HOST:PORT",
            );
        });
        let heading = match self.heading.trim() {
            "" => Ok(HeadingInput::None),
            s => HeadingInput::parse(s),
        };
        let port = self.port.trim().to_string();
        let connect = ui
            .add_enabled(
                !port.is_empty() && heading.is_ok(),
                egui::Button::new("Connect"),
            )
            .on_hover_text("open the port or address as a live source")
            .on_disabled_hover_text(match &heading {
                Err(e) => format!("bad heading: {e}"),
                Ok(_) => "type a port or an address first".into(),
            })
            .clicked();
        if live_open
            && ui
                .button("Disconnect")
                .on_hover_text("close the live source (its recording is finished)")
                .clicked()
        {
            self.disconnect = true;
        }
        // Last on the row, so it moves nothing when it comes and goes.
        if let Err(e) = &heading {
            ui.label(egui::RichText::new("bad heading").color(ui.visuals().error_fg_color))
                .on_hover_text(e);
        }
        connect.then(|| {
            if port.starts_with("ws://") {
                return StartSource::Remote(port);
            }
            let configure = (self.protocol == WireProtocol::Ping360).then(ScanConfig::default);
            let cfg = SerialConfig {
                port,
                baud: self.baud,
                protocol: self.protocol,
                configure,
                options: Default::default(),
            };
            // Connect never records: recording is asked for on the recording row, to a file
            // that is never one already there.
            StartSource::Live(Box::new(crate::console::LiveStart::new(
                cfg,
                heading.unwrap_or(HeadingInput::None),
            )))
        })
    }
}
