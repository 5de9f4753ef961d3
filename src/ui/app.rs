//! The console window: panels around the sweep view, keyboard shortcuts, persistence and
//! screenshots. It renders the [`Session`] and sends it commands; it never parses bytes or
//! fits lines.

use std::time::Instant;

use egui::{Key, Panel, Ui};

use super::frame_history::FrameHistory;
use super::screenshots::Screenshots;
use super::serve_menu::{ServeAction, ServeMenu};
use super::settings::Settings;
use super::source_bar::SourceBar;
use super::start::{AutoRun, ServeRequest, StartSource};
use super::sweep::SweepState;
use super::{
    ab_panel, change_log, display_bar, inspector, recording_bar, sonar_panel, status, sweep,
    timeline, tuning, wall_table,
};
use crate::console::exporting::ExportStatus;
use crate::console::{Command, Session};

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
    /// The source row (public so tests can read what discovery found).
    pub source_bar: SourceBar,
    params_file: tuning::ParamsFile,
    screenshots: Screenshots,
    frames: FrameHistory,
    last_frame: Option<Instant>,
    last_ping_wall: Option<Instant>,
    last_index: Option<usize>,
    auto: AutoRun,
    frame_count: u32,
    serve_menu: ServeMenu,
    export_menu: super::export_menu::ExportMenu,
    /// Undo, redo and the change log of the parameters.
    pub history: crate::console::param_history::ParamHistory,
    /// Serve every source opened (kept across opens, like the menu's fields).
    serve: Option<ServeRequest>,
    /// The note the next bookmark gets.
    bookmark_note: String,
    /// The second parameter set while comparing (A/B).
    b_params: Option<crate::engine::Params>,
    /// Change-log entries from before the open source was opened (not marked on its timeline).
    marks_from: usize,
    /// B's parameter file row and messages (A/B comparison).
    b_params_file: tuning::ParamsFile,
}

/// How long (s of dive time) an alarm stays in the banner.
const ALARM_SHOWN_S: f64 = 5.0;

impl ConsoleApp {
    /// A console with `settings`, opening `start`.
    pub fn new(settings: Settings, start: StartSource, auto: AutoRun) -> Self {
        let mut app = Self {
            source_bar: SourceBar::new(&settings.last_path),
            settings,
            session: None,
            error: None,
            sweep: SweepState::default(),
            params_file: tuning::ParamsFile {
                path: "params.toml".into(),
                ..Default::default()
            },
            screenshots: Screenshots::default(),
            frames: FrameHistory::default(),
            last_frame: None,
            last_ping_wall: None,
            last_index: None,
            auto,
            frame_count: 0,
            serve_menu: ServeMenu::default(),
            export_menu: Default::default(),
            history: Default::default(),
            serve: None,
            bookmark_note: String::new(),
            b_params: None,
            marks_from: 0,
            b_params_file: tuning::ParamsFile {
                path: "b.toml".into(),
                ..Default::default()
            },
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

    /// Where the last screenshot went (status message).
    pub fn shot_message(&self) -> Option<&str> {
        self.screenshots.message.as_deref()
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
            StartSource::Remote(url) => Session::remote(url, params),
        };
        match r {
            Ok(mut s) => {
                s.command(Command::Speed(self.settings.speed));
                if let Some(b) = &self.b_params {
                    s.command(Command::CompareWith(Some(Box::new(b.clone()))));
                }
                match start {
                    // The demo is the first thing a new operator sees: it moves from its first ping.
                    StartSource::Demo => s.command(Command::Play),
                    // A recording opens on its first full revolution, ready to be scrubbed.
                    StartSource::File(_) | StartSource::Simulator(_) => {
                        s.command(Command::StepRevolution(1))
                    }
                    StartSource::Live(..) | StartSource::Remote(_) => {}
                }
                self.error = None;
                if let Some(r) = &self.serve
                    && let Err(e) = s.serve(Some(&r.spec), r.control)
                {
                    self.error = Some(e);
                }
                self.session = Some(s);
                // The change log goes on; only the changes made on this source mark its timeline.
                self.marks_from = self.history.log.len();
                // A new source starts with a fresh view: no measurement from the last one.
                self.sweep = SweepState::default();
                self.sweep.selected_bearing = Some(45.0);
                if let StartSource::File(p) = &start {
                    self.settings.last_path = p.display().to_string();
                    let shown = self.settings.last_path.clone();
                    self.settings.remember(&shown);
                    self.source_bar.path = self.settings.last_path.clone();
                }
            }
            Err(e) => self.error = Some(e),
        }
    }

    /// Publishes every source opened from now on (and the one open) at `req`'s address; `None`
    /// stops.
    pub fn serve(&mut self, req: Option<ServeRequest>) {
        if let Some(r) = &req {
            self.serve_menu.spec = r.spec.clone();
            self.serve_menu.control = r.control;
        }
        self.serve = req.clone();
        if let Some(s) = self.session.as_mut()
            && let Err(e) = s.serve(
                req.as_ref().map(|r| r.spec.as_str()),
                req.as_ref().is_some_and(|r| r.control),
            )
        {
            self.error = Some(e);
            self.serve = None;
        }
    }

    /// Sends a command to the session.
    pub fn command(&mut self, c: Command) {
        if let Some(s) = self.session.as_mut() {
            s.command(c);
        }
    }

    /// The build time of the last frame (ms).
    pub fn last_frame_ms(&self) -> f32 {
        self.frames.stats().last_ms
    }

    /// The 95th-percentile frame build time over recent frames during playback (ms), and how
    /// many frames that covers.
    pub fn playing_frame_p95_ms(&self) -> (f32, usize) {
        self.frames.playing_p95_ms()
    }

    fn keyboard(&mut self, ui: &Ui) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let mut cmds = Vec::new();
        let mut undo = None;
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
            if i.key_pressed(Key::B) && !i.modifiers.command {
                cmds.push(Command::Bookmark(std::mem::take(&mut self.bookmark_note)));
            }
            if i.key_pressed(Key::OpenBracket) {
                cmds.push(Command::Marker(false));
            }
            if i.key_pressed(Key::CloseBracket) {
                cmds.push(Command::Marker(true));
            }
            if i.modifiers.command && i.key_pressed(Key::Z) {
                undo = Some(!shift);
            }
            if i.modifiers.command && i.key_pressed(Key::Y) {
                undo = Some(false);
            }
        });
        for c in cmds {
            self.command(c);
        }
        match undo {
            Some(true) => self.undo_params(),
            Some(false) => self.redo_params(),
            None => {}
        }
    }

    /// The newest alarm while it is fresh (raised within the last 5 s of dive time up to the
    /// ping shown), in a red strip across the window.
    fn alarm_banner(&mut self, ui: &mut Ui) {
        let Some(s) = self.session.as_ref() else {
            return;
        };
        let alarms = s.alarms();
        let now = self.shown_time();
        let Some((i, a)) = alarms
            .iter()
            .rev()
            .find(|(i, _)| Some(*i) <= s.index())
            .copied()
        else {
            return;
        };
        let t = s.time_of(i);
        if now - t > ALARM_SHOWN_S || t > now {
            return;
        }
        Panel::top("alarm banner").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.label(
                    egui::RichText::new(format!("ALARM  {t:.1} s  {a}"))
                        .strong()
                        .color(egui::Color32::from_rgb(255, 90, 70)),
                );
                ui.label(format!(
                    "({} so far; red marks on the timeline)",
                    alarms.len()
                ));
            });
        });
    }

    /// Dive time of the ping shown (s), for the change log.
    fn shown_time(&self) -> f64 {
        self.session
            .as_ref()
            .and_then(|s| s.index().map(|i| s.time_of(i)))
            .unwrap_or(0.0)
    }

    /// A parameter change the operator made: kept for undo and the change log, then applied.
    /// Carries out an A/B action: B is kept here and handed to the session.
    fn ab_action(&mut self, a: ab_panel::AbAction) {
        use ab_panel::AbAction;
        let a_params = self.settings.params.clone();
        match a {
            AbAction::Start | AbAction::CopyAToB => self.b_params = Some(a_params),
            AbAction::Stop => self.b_params = None,
            AbAction::SetB(p) => self.b_params = Some(*p),
            AbAction::Swap => {
                if let Some(b) = self.b_params.replace(a_params) {
                    self.change_params(b);
                }
            }
            AbAction::LoadB(path) => {
                let loaded = std::fs::read_to_string(&path)
                    .map_err(|e| e.to_string())
                    .and_then(|t| crate::engine::Params::from_toml(&t).map_err(|e| e.to_string()));
                match loaded {
                    Ok(p) => {
                        self.b_params = Some(p);
                        self.params_file.message = Some(Ok(format!("B loaded from {path}")));
                    }
                    Err(e) => self.params_file.message = Some(Err(format!("{path}: {e}"))),
                }
            }
        }
        let b = self.b_params.clone().map(Box::new);
        self.command(Command::CompareWith(b));
    }

    /// Hands the changes made since the source opened to the session as timeline markers, when
    /// there are new ones.
    fn send_change_marks(&mut self) {
        let Some(s) = self.session.as_mut() else {
            return;
        };
        let log = self.history.log.get(self.marks_from..).unwrap_or_default();
        if s.change_marks().len() == log.len() {
            return;
        }
        let marks = log
            .iter()
            .map(|c| (c.time_s, format!("{}: {} -> {}", c.key, c.old, c.new)))
            .collect();
        s.set_change_marks(marks);
    }

    fn change_params(&mut self, p: crate::engine::Params) {
        let t = self.shown_time();
        self.history.changed(&self.settings.params, &p, t);
        self.apply_params(p);
    }

    fn apply_params(&mut self, p: crate::engine::Params) {
        self.settings.params = p.clone();
        self.command(Command::Params(Box::new(p)));
    }

    /// Undoes the last parameter change (Ctrl+Z).
    pub fn undo_params(&mut self) {
        let t = self.shown_time();
        if let Some(p) = self.history.undo(&self.settings.params, t) {
            self.apply_params(p);
        }
    }

    /// Redoes the last undone change (Ctrl+Shift+Z, Ctrl+Y).
    pub fn redo_params(&mut self) {
        let t = self.shown_time();
        if let Some(p) = self.history.redo(&self.settings.params, t) {
            self.apply_params(p);
        }
    }

    fn top_bar(&mut self, ui: &mut Ui) {
        let live = self
            .session
            .as_ref()
            .is_some_and(|s| s.live_status().is_some());
        if self.source_bar.discovering() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        let recent = self.settings.recent.clone();
        if let Some(start) = self.source_bar.ui(ui, live, &recent) {
            self.open(start);
        }
        if let Some(info) = self.session.as_ref().and_then(Session::recording)
            && let Some(a) = recording_bar::ui(ui, &info, &self.source_bar.record_path)
            && let Some(s) = self.session.as_ref()
        {
            s.record(match a {
                recording_bar::RecordAction::Start(p) => Some(p),
                recording_bar::RecordAction::Stop => None,
            });
        }
        if live && self.source_bar.disconnect_requested() {
            // Dropping the session stops its reader, heading and engine threads (and closes
            // the recording).
            self.session = None;
        }
        let serving = self.session.as_ref().and_then(Session::serving);
        let exported = self.session.as_mut().and_then(Session::export_status);
        let can_export = self
            .session
            .as_ref()
            .is_some_and(|s| s.live_status().is_none());
        let menu = &mut self.serve_menu;
        let export_menu = &mut self.export_menu;
        let mut action = None;
        let mut export_to = None;
        let shot = display_bar::ui(
            ui,
            &mut self.settings,
            self.error.as_deref(),
            self.screenshots.message.as_deref(),
            |ui| {
                action = menu.ui(ui, serving);
                if can_export {
                    export_to = export_menu.ui(ui, exported.as_ref());
                }
            },
        );
        let history_running = self
            .session
            .as_ref()
            .and_then(Session::whole_history)
            .is_some_and(|(_, running)| running.is_some());
        if history_running || matches!(exported, Some(ExportStatus::Running(_))) {
            // Progress to show even while nothing plays.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        if let (Some(path), Some(s)) = (export_to, self.session.as_mut()) {
            self.error = s.export_walls(std::path::Path::new(&path)).err();
        }
        if shot {
            self.screenshots.request(ui.ctx());
        }
        match action {
            Some(ServeAction::Start(spec, control)) => {
                self.serve(Some(ServeRequest { spec, control }))
            }
            Some(ServeAction::Stop) => self.serve(None),
            None => {}
        }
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
            // A remote's parameters, or a change a client made: the panel shows what is used.
            if let Some(p) = s.take_params_from_source() {
                self.settings.params = p;
            }
            if s.index() != self.last_index {
                self.last_index = s.index();
                self.last_ping_wall = Some(now);
            }
            if s.playing {
                ui.ctx().request_repaint();
            }
        }
        self.send_change_marks();
        Panel::top("top").show(ui, |ui| self.top_bar(ui));
        let frames = self.frames.stats();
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
                .show(ui, |ui| {
                    timeline::show(ui, s, &mut speed, &mut self.bookmark_note)
                })
                .inner;
            self.settings.speed = speed;
            for c in cmds {
                self.command(c);
            }
        }
        self.alarm_banner(ui);
        if self.settings.show_tuning {
            let mut p = self.settings.params.clone();
            let file = &mut self.params_file;
            let b_file = &mut self.b_params_file;
            let presets = &mut self.settings.presets;
            let history = &self.history;
            let b = self.b_params.clone();
            let (changed, step, ab) = Panel::left("tuning")
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| {
                            let step = change_log::show(ui, history);
                            ui.separator();
                            let ab =
                                ab_panel::controls(ui, &p, b.as_ref(), &file.path, b_file, presets);
                            ui.separator();
                            (tuning::show(ui, &mut p, file, presets), step, ab)
                        })
                        .inner
                })
                .inner;
            if changed {
                self.change_params(p);
            }
            if let Some(a) = ab {
                self.ab_action(a);
            }
            match step {
                Some(change_log::Step::Undo) => self.undo_params(),
                Some(change_log::Step::Redo) => self.redo_params(),
                None => {}
            }
        }
        if self.settings.show_inspector
            && let Some(s) = self.session.as_ref()
        {
            let sel = self.sweep.selected_bearing;
            let change = Panel::right("inspector")
                .resizable(true)
                .default_size(360.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| {
                            let change = s.sonar().and_then(|sonar| {
                                let c = sonar_panel::show(ui, sonar, s.head_reports());
                                ui.separator();
                                c
                            });
                            wall_table::show(ui, s.snapshot(), &mut self.sweep.selected_wall);
                            ui.separator();
                            ab_panel::table(ui, s);
                            let seek = inspector::show(ui, s, sel);
                            (change, seek)
                        })
                        .inner
                })
                .inner;
            if let Some(s) = self.session.as_mut() {
                if let Some(c) = change.0 {
                    s.configure_sonar(c);
                }
                if let Some(i) = change.1 {
                    s.command(Command::Seek(i));
                }
            }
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
        if self.frame_count == 0
            && let Some((w, h)) = self.auto.window
        {
            // The size asked for wins over a size restored from an earlier session.
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::InnerSize(egui::vec2(w, h)));
        }
        self.frame_count += 1;
        if self.auto.screenshot.is_some() {
            if self.frame_count == self.auto.frames.max(3) {
                self.screenshots.request(ui.ctx());
            }
            ui.ctx().request_repaint();
        }
        let ms = start.elapsed().as_secs_f32() * 1000.0;
        let playing = self.session.as_ref().is_some_and(|s| s.playing);
        self.frames.push(ms, playing);
    }

    fn save_screenshot(&mut self) {
        let (p95, n) = self.frames.playing_p95_ms();
        let note = format!("frame build p95 {p95:.2} ms over {n} frames of playback");
        let auto = self.auto.screenshot.clone();
        if self
            .screenshots
            .save_arrived(auto.as_deref(), &self.settings.screenshot_dir, &note)
        {
            println!("{}", self.screenshots.message.as_deref().unwrap_or(""));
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
