//! The console window: panels around the sweep view, keyboard shortcuts, persistence and
//! screenshots. It renders the [`Session`] and sends it commands; it never parses bytes or
//! fits lines.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use egui::{Key, Panel, Ui};

use super::settings::Settings;
use super::status::FrameStats;
use super::sweep::SweepState;
use super::{inspector, palette, status, sweep, timeline, tuning};
use crate::console::{Command, Session};
use crate::source::sim::wire::SCENES;

/// What to open at start.
#[derive(Debug, Clone)]
pub enum StartSource {
    /// The bundled demo dive.
    Demo,
    /// A recording.
    File(PathBuf),
    /// A shipped scene in the simulator.
    Simulator(String),
    /// A live sonar: serial configuration, heading input, optional recording.
    Live(
        Box<crate::source::live::SerialConfig>,
        crate::source::live::heading::HeadingInput,
        Option<PathBuf>,
    ),
}

/// Options for automated runs (CI screenshots).
#[derive(Debug, Clone, Default)]
pub struct AutoRun {
    /// Save a screenshot here once the picture is up…
    pub screenshot: Option<PathBuf>,
    /// …after this many frames, then quit.
    pub frames: u32,
    /// Start playing at this speed.
    pub play_speed: Option<f64>,
    /// Turn every overlay on (for measuring the frame time).
    pub all_overlays: bool,
}

/// The console application.
pub struct ConsoleApp {
    /// Saved settings.
    pub settings: Settings,
    /// The open source.
    pub session: Option<Session>,
    /// Last error to show.
    pub error: Option<String>,
    /// Sweep view state.
    pub sweep: SweepState,
    path_field: String,
    scene: String,
    frame_ms: VecDeque<f32>,
    /// Frame build times while playing (the figure the README reports).
    play_frame_ms: VecDeque<f32>,
    last_frame: Option<Instant>,
    last_ping_wall: Option<Instant>,
    last_index: Option<usize>,
    auto: AutoRun,
    frames: u32,
    shot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    shot_requested: bool,
    /// Where the last screenshot went (status message).
    pub shot_message: Option<String>,
    ports: Option<(Instant, Vec<String>)>,
    params_file: tuning::ParamsFile,
    serial_port: String,
    serial_protocol: crate::source::WireProtocol,
    serial_baud: u32,
    /// Record live sessions opened from the UI to this MCAP file (empty: do not record).
    record_path: String,
}

impl ConsoleApp {
    /// A console with `settings`, opening `start`.
    pub fn new(settings: Settings, start: StartSource, auto: AutoRun) -> Self {
        let mut app = Self {
            path_field: settings.last_path.clone(),
            settings,
            session: None,
            error: None,
            sweep: SweepState::default(),
            scene: "cistern".into(),
            frame_ms: VecDeque::new(),
            play_frame_ms: VecDeque::new(),
            last_frame: None,
            last_ping_wall: None,
            last_index: None,
            auto,
            frames: 0,
            shot: Arc::new(Mutex::new(None)),
            shot_requested: false,
            shot_message: None,
            ports: None,
            params_file: tuning::ParamsFile {
                path: "params.toml".into(),
                message: None,
            },
            serial_port: String::new(),
            serial_protocol: crate::source::WireProtocol::Tritech,
            serial_baud: 115_200,
            record_path: String::new(),
        };
        if app.auto.all_overlays {
            let o = &mut app.settings.overlays;
            (o.points, o.fits, o.rejected, o.walls, o.target, o.grid) =
                (true, true, true, true, true, true);
        }
        app.open(start);
        if let (Some(s), Some(speed)) = (app.session.as_mut(), app.auto.play_speed) {
            s.command(Command::Speed(speed));
            s.command(Command::Play);
        }
        app
    }

    /// Opens a source, replacing the current one.
    pub fn open(&mut self, start: StartSource) {
        let params = self.settings.params.clone();
        let r = match &start {
            StartSource::Demo => Session::demo(params),
            StartSource::File(p) => Session::open(p, params),
            StartSource::Simulator(s) => Session::simulated(s, params),
            StartSource::Live(cfg, heading, record) => {
                Session::live((**cfg).clone(), heading, record.as_deref(), params)
            }
        };
        match r {
            Ok(mut s) => {
                s.command(Command::Speed(self.settings.speed));
                if !matches!(start, StartSource::Live(..)) {
                    s.command(Command::StepRevolution(1)); // show the first full revolution
                }
                self.session = Some(s);
                self.error = None;
                self.sweep.selected_bearing = Some(45.0);
                if let StartSource::File(p) = start {
                    self.settings.last_path = p.display().to_string();
                }
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Sends a command to the session.
    pub fn command(&mut self, c: Command) {
        if let Some(s) = self.session.as_mut() {
            s.command(c);
        }
    }

    fn frame_stats(&self) -> FrameStats {
        let mut v: Vec<f32> = self.frame_ms.iter().copied().collect();
        v.sort_by(f32::total_cmp);
        let p95 = v
            .get(((v.len() as f32 - 1.0) * 0.95).round() as usize)
            .copied()
            .unwrap_or(0.0);
        FrameStats {
            last_ms: self.frame_ms.back().copied().unwrap_or(0.0),
            p95_ms: p95,
        }
    }

    /// The 95th-percentile frame build time over recent frames during playback (ms), and how
    /// many frames that covers.
    pub fn playing_frame_p95_ms(&self) -> (f32, usize) {
        let mut v: Vec<f32> = self.play_frame_ms.iter().copied().collect();
        v.sort_by(f32::total_cmp);
        (
            v.get(((v.len() as f32 - 1.0) * 0.95).round() as usize)
                .copied()
                .unwrap_or(0.0),
            v.len(),
        )
    }

    fn keyboard(&mut self, ui: &Ui) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let mut cmds = Vec::new();
        ui.input(|i| {
            let shift = i.modifiers.shift;
            if i.key_pressed(Key::Space) {
                cmds.push(Command::TogglePlay);
            }
            if i.key_pressed(Key::ArrowRight) {
                cmds.push(if shift {
                    Command::StepRevolution(1)
                } else {
                    Command::Step(1)
                });
            }
            if i.key_pressed(Key::ArrowLeft) {
                cmds.push(if shift {
                    Command::StepRevolution(-1)
                } else {
                    Command::Step(-1)
                });
            }
            if i.key_pressed(Key::Home) {
                cmds.push(Command::Home);
            }
            if i.key_pressed(Key::End) {
                cmds.push(Command::End);
            }
        });
        for c in cmds {
            self.command(c);
        }
    }

    fn top_bar(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.strong("sonarwall");
            ui.separator();
            ui.label("file");
            ui.add(
                egui::TextEdit::singleline(&mut self.path_field)
                    .desired_width(190.0)
                    .hint_text("path to a recording"),
            );
            if ui.button("Open").clicked() {
                let p = PathBuf::from(self.path_field.trim());
                self.open(StartSource::File(p));
            }
            if ui.button("Demo").clicked() {
                self.open(StartSource::Demo);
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
                let s = self.scene.clone();
                self.open(StartSource::Simulator(s));
            }
            ui.separator();
            // Enumerating ports touches sysfs: refresh every few seconds, not every frame.
            if self
                .ports
                .as_ref()
                .is_none_or(|(t, _)| t.elapsed().as_secs_f64() > 3.0)
            {
                let names = serialport::available_ports()
                    .map(|v| v.into_iter().map(|p| p.port_name).collect())
                    .unwrap_or_default();
                self.ports = Some((Instant::now(), names));
            }
            let names: Vec<String> = self.ports.as_ref().map(|p| p.1.clone()).unwrap_or_default();
            if self.serial_port.is_empty()
                && let Some(first) = names.first()
            {
                self.serial_port = first.clone();
            }
            ui.separator();
            egui::ComboBox::from_label("port")
                .selected_text(&self.serial_port)
                .show_ui(ui, |ui| {
                    for n in &names {
                        ui.selectable_value(&mut self.serial_port, n.clone(), n);
                    }
                });
            use crate::source::WireProtocol;
            egui::ComboBox::from_label("protocol")
                .selected_text(format!("{:?}", self.serial_protocol))
                .show_ui(ui, |ui| {
                    ui.selectable_value(
                        &mut self.serial_protocol,
                        WireProtocol::Tritech,
                        "Tritech",
                    );
                    ui.selectable_value(
                        &mut self.serial_protocol,
                        WireProtocol::Ping360,
                        "Ping360",
                    );
                });
            egui::ComboBox::from_label("baud")
                .selected_text(self.serial_baud.to_string())
                .show_ui(ui, |ui| {
                    for b in [9600u32, 38_400, 57_600, 115_200, 230_400, 460_800] {
                        ui.selectable_value(&mut self.serial_baud, b, b.to_string());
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
            if ui
                .add_enabled(!self.serial_port.is_empty(), egui::Button::new("Connect"))
                .on_hover_text("open the port as a live source")
                .clicked()
            {
                let configure = (self.serial_protocol == WireProtocol::Ping360)
                    .then(crate::source::live::ScanConfig::default);
                let cfg = crate::source::live::SerialConfig {
                    port: self.serial_port.clone(),
                    baud: self.serial_baud,
                    protocol: self.serial_protocol,
                    configure,
                    options: Default::default(),
                };
                let record = (!self.record_path.trim().is_empty())
                    .then(|| PathBuf::from(self.record_path.trim()));
                self.open(StartSource::Live(
                    Box::new(cfg),
                    crate::source::live::heading::HeadingInput::None,
                    record,
                ));
            }
        });
        ui.horizontal(|ui| {
            ui.label("display:");
            egui::ComboBox::from_label("palette")
                .selected_text(self.settings.palette.name())
                .show_ui(ui, |ui| {
                    for p in palette::Palette::ALL {
                        ui.selectable_value(&mut self.settings.palette, p, p.name());
                    }
                });
            ui.add(
                egui::Slider::new(&mut self.settings.gain, 0.2..=5.0)
                    .logarithmic(true)
                    .text("gain"),
            );
            ui.add(egui::Slider::new(&mut self.settings.contrast, 0.3..=3.0).text("contrast"));
            ui.checkbox(&mut self.settings.north_up, "north up");
            if ui.button("Screenshot").clicked() {
                self.shot_requested = true;
                ui.ctx().request_screenshot({
                    let slot = self.shot.clone();
                    move |img| {
                        if let Ok(mut s) = slot.lock() {
                            *s = Some(img);
                        }
                    }
                });
            }
        });
        ui.horizontal(|ui| {
            let o = &mut self.settings.overlays;
            ui.label("overlays:");
            ui.checkbox(&mut o.points, "wall points");
            ui.checkbox(&mut o.fits, "window fits");
            ui.checkbox(&mut o.rejected, "rejected fits");
            ui.checkbox(&mut o.walls, "walls");
            ui.checkbox(&mut o.target, "target");
            ui.checkbox(&mut o.grid, "rings");
            ui.separator();
            ui.checkbox(&mut self.settings.show_tuning, "tuning");
            ui.checkbox(&mut self.settings.show_inspector, "inspector");
            if let Some(e) = &self.error {
                ui.separator();
                ui.colored_label(egui::Color32::from_rgb(255, 110, 110), e);
            }
            if let Some(m) = &self.shot_message {
                ui.separator();
                ui.label(m);
            }
        });
    }

    /// Builds one frame (eframe calls this through [`eframe::App::ui`]), with playback advanced
    /// by the wall time since the last frame.
    pub fn show(&mut self, ui: &mut Ui) {
        let now = Instant::now();
        let dt = self
            .last_frame
            .map(|t| (now - t).as_secs_f64())
            .unwrap_or(0.0);
        self.last_frame = Some(now);
        self.show_with_dt(ui, dt);
    }

    /// Builds one frame with playback advanced by `dt` seconds (tests and benchmarks).
    pub fn show_with_dt(&mut self, ui: &mut Ui, dt: f64) {
        let start = Instant::now();
        let now = start;
        self.keyboard(ui);
        if let Some(s) = self.session.as_mut() {
            s.tick(dt);
            if s.index() != self.last_index {
                self.last_index = s.index();
                self.last_ping_wall = Some(now);
            }
            if s.playing {
                ui.ctx().request_repaint();
            }
        }
        Panel::top("top").show(ui, |ui| self.top_bar(ui));
        let frames = self.frame_stats();
        let age = self
            .session
            .as_ref()
            .filter(|s| s.playing)
            .and(self.last_ping_wall)
            .map(|t| t.elapsed().as_secs_f64());
        Panel::bottom("status").show(ui, |ui| {
            status::show(ui, self.session.as_ref(), frames, age)
        });
        if let Some(s) = self.session.as_ref() {
            let mut speed = s.speed;
            let cmds = Panel::bottom("timeline")
                .show(ui, |ui| timeline::show(ui, s, &mut speed))
                .inner;
            self.settings.speed = speed;
            for c in cmds {
                self.command(c);
            }
        }
        if self.settings.show_tuning {
            let mut p = self.settings.params.clone();
            let file = &mut self.params_file;
            let changed = Panel::left("tuning")
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| tuning::show(ui, &mut p, file))
                        .inner
                })
                .inner;
            if changed {
                self.settings.params = p.clone();
                self.command(Command::Params(Box::new(p)));
            }
        }
        if self.settings.show_inspector
            && let Some(s) = self.session.as_ref()
        {
            let sel = self.sweep.selected_bearing;
            Panel::right("inspector")
                .resizable(true)
                .default_size(360.0)
                .show(ui, |ui| inspector::show(ui, s, sel));
        }
        egui::CentralPanel::default().show(ui, |ui| match self.session.as_mut() {
            Some(s) => sweep::show(ui, s, &self.settings, &mut self.sweep),
            None => {
                ui.centered_and_justified(|ui| {
                    ui.label("open a recording, the demo or the simulator")
                });
            }
        });
        self.save_screenshot();
        self.frames += 1;
        if self.auto.screenshot.is_some() && self.frames == self.auto.frames.max(3) {
            ui.ctx().request_screenshot({
                let slot = self.shot.clone();
                move |img| {
                    if let Ok(mut s) = slot.lock() {
                        *s = Some(img);
                    }
                }
            });
            self.shot_requested = true;
        }
        if self.auto.screenshot.is_some() {
            ui.ctx().request_repaint();
        }
        let ms = start.elapsed().as_secs_f32() * 1000.0;
        self.frame_ms.push_back(ms);
        while self.frame_ms.len() > 300 {
            self.frame_ms.pop_front();
        }
        if self.session.as_ref().is_some_and(|s| s.playing) {
            self.play_frame_ms.push_back(ms);
            while self.play_frame_ms.len() > 2000 {
                self.play_frame_ms.pop_front();
            }
        }
    }

    fn save_screenshot(&mut self) {
        let img = self.shot.lock().ok().and_then(|mut s| s.take());
        let Some(img) = img else { return };
        self.shot_requested = false;
        let path = match &self.auto.screenshot {
            Some(p) => p.clone(),
            None => {
                let secs = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0);
                PathBuf::from(&self.settings.screenshot_dir).join(format!("sonarwall-{secs}.png"))
            }
        };
        let (p95, n) = self.playing_frame_p95_ms();
        self.shot_message = Some(match super::save_png(&path, &img) {
            Ok(()) => format!(
                "screenshot saved: {} (frame build p95 {p95:.2} ms over {n} frames of playback)",
                path.display()
            ),
            Err(e) => format!("screenshot failed: {}: {e}", path.display()),
        });
        if self.auto.screenshot.is_some() {
            println!("{}", self.shot_message.as_deref().unwrap_or(""));
            std::process::exit(0);
        }
    }
}

impl eframe::App for ConsoleApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.settings);
    }
}
