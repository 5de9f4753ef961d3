//! The console window: panels around the sweep view, keyboard shortcuts, persistence and
//! screenshots. It renders the [`Session`] and sends it commands; it never parses bytes or
//! fits lines.

mod bars;
mod calibrate;
mod keys;
mod panels;
mod params;

use std::time::Instant;

use egui::{Panel, Ui};

use super::frame_history::FrameHistory;
use super::screenshots::Screenshots;
use super::serve_menu::ServeMenu;
use super::settings::Settings;
use super::source_bar::SourceBar;
use super::start::{AutoRun, ServeRequest, StartSource};
use super::sweep::SweepState;
use super::{recording_bar, status, sweep, target_readout, timeline, tuning};
use crate::console::workbench::Workbench;
use crate::console::{Command, Session};

/// The console application: what it shows (the session and its panels' state), the operator's
/// set-up across sources ([`Workbench`], console state) and the window's own bookkeeping.
pub struct ConsoleApp {
    /// Saved settings.
    pub settings: Settings,
    /// The open source.
    pub session: Option<Session>,
    /// Messages floating over the sweep (they never move a control).
    pub toasts: super::toasts::Toasts,
    /// Sweep view state.
    pub sweep: SweepState,
    /// The source row (public so tests can read what discovery found).
    pub source_bar: SourceBar,
    /// The Export menu (public so tests can fill its fields).
    pub export_menu: super::export_menu::ExportMenu,
    /// The shortcut list is open (F1, ?).
    pub show_shortcuts: bool,
    /// What the engine did with the wall point picked, for this frame (the sweep highlights it,
    /// the inspector tells it).
    pub story: Option<crate::console::explain::PointStory>,
    /// The pool calibration section's fields.
    pub calibration_panel: super::calibration_panel::CalibrationPanel,
    /// The parameters' history, B's set, the calibration and the serving request.
    pub work: Workbench,
    clock: FrameClock,
    rows: Rows,
}

/// The window's own bookkeeping: frame times, the frame counter, the automated run and the
/// screenshots it takes.
struct FrameClock {
    frames: FrameHistory,
    last_frame: Option<Instant>,
    last_ping_wall: Option<Instant>,
    last_index: Option<usize>,
    frame_count: u32,
    auto: AutoRun,
    screenshots: Screenshots,
}

/// What the rows and windows hold while the operator types or looks (fields, open tabs, the
/// map's zoom).
#[derive(Default)]
struct Rows {
    params_file: tuning::ParamsFile,
    /// B's parameter file row and messages (A/B comparison).
    b_params_file: tuning::ParamsFile,
    serve_menu: ServeMenu,
    /// The recording row of a live source: the folder and the name being typed.
    recording_bar: recording_bar::RecordingBar,
    /// The controller output row of a live source: the address being typed.
    controller_panel: super::controller_panel::ControllerPanel,
    /// The Follow panel of a live drive: an Engage waiting for its confirmation.
    follow_panel: super::follow_panel::FollowPanel,
    /// The tab the compact layout's one side panel shows.
    side_tab: panels::SideTab,
    /// Zoom and pan of the Map window.
    map_view: super::map_view::MapView,
    /// The note the next bookmark gets.
    bookmark_note: String,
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
            toasts: Default::default(),
            sweep: SweepState::default(),
            export_menu: Default::default(),
            show_shortcuts: false,
            story: None,
            calibration_panel: Default::default(),
            work: Workbench::default(),
            clock: FrameClock {
                frames: FrameHistory::default(),
                last_frame: None,
                last_ping_wall: None,
                last_index: None,
                frame_count: 0,
                auto,
                screenshots: Screenshots::default(),
            },
            rows: Rows {
                params_file: tuning::ParamsFile {
                    path: "params.toml".into(),
                    ..Default::default()
                },
                b_params_file: tuning::ParamsFile {
                    path: "b.toml".into(),
                    ..Default::default()
                },
                ..Default::default()
            },
        };
        if let Some(m) = app.clock.auto.motion {
            app.settings.params.motion.source = m;
        }
        if let Some(n) = &app.clock.auto.nav {
            app.source_bar.nav = n.display().to_string();
        }
        if app.clock.auto.show_map {
            app.settings.show_map = true;
        }
        app.calibration_panel.open_at_start = app.clock.auto.show_calibration;
        if app.clock.auto.all_overlays {
            let o = &mut app.settings.overlays;
            (o.points, o.fits, o.rejected, o.walls, o.target, o.grid) =
                (true, true, true, true, true, true);
        }
        app.open(start);
        if let (Some(s), Some(speed)) = (app.session.as_mut(), app.clock.auto.play_speed) {
            s.command(Command::Speed(speed));
            s.command(Command::Play);
        }
        app
    }

    /// Where the last screenshot went (status message).
    pub fn shot_message(&self) -> Option<&str> {
        self.clock.screenshots.message.as_deref()
    }

    /// The last error shown (opening a source, serving, a parameter file), kept after its
    /// message faded; `None` once a source opened without one.
    pub fn error(&self) -> Option<&str> {
        self.toasts.last_error()
    }

    /// Opens a source, replacing the current one.
    pub fn open(&mut self, start: StartSource) {
        let params = self.settings.params.clone();
        // A live link is closed before another is opened: the new one may need the same port
        // or local address (Connect again after changing a setting). Its recording is closed
        // whole, and its server goes on with the new link.
        let mut server = None;
        if matches!(start, StartSource::Live(_))
            && let Some(old) = self.session.as_mut().filter(|s| s.is_live())
        {
            server = old.take_serving();
            let name = old.info.name.clone();
            self.session = None;
            self.toasts
                .info(format!("disconnected from {name} to connect again"));
        }
        let r = match &start {
            StartSource::Demo => Session::demo(params),
            StartSource::File(p) => {
                let nav = self.source_bar.nav_for(p);
                Session::open_with_nav(p, nav.as_deref(), params)
            }
            StartSource::Simulator(s) => Session::simulated(s, params),
            StartSource::Live(l) => Session::live(l, params),
            StartSource::Remote(url) => Session::remote(url, params),
        };
        match r {
            Ok(mut s) => {
                s.command(Command::Speed(self.settings.speed));
                if let Some(b) = &self.work.b_params {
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
                self.toasts.forget_error();
                self.work.opened += 1;
                // A refusal was about the last source's session.
                self.rows.params_file.refused = None;
                self.rows.b_params_file.refused = None;
                // The server goes on with the new source: the same port, the same clients
                // (the old source is closed first, so nothing else holds its port).
                let server =
                    server.or_else(|| self.session.as_mut().and_then(Session::take_serving));
                self.session = None;
                match (server, &self.work.serve) {
                    (Some(sv), _) => s.adopt_serving(sv),
                    (None, Some(r)) => {
                        s.command(Command::Serve(Some((r.spec.clone(), r.control))));
                        if let Some(e) = s.take_error() {
                            self.toasts.error(e);
                        }
                    }
                    (None, None) => {}
                }
                self.work.calibration = self.calibration_for(&s);
                self.session = Some(s);
                // The change log goes on; only the changes made on this source mark its timeline.
                self.work.marks_from = self.work.history.log.len();
                // A new source starts with a fresh view: no measurement from the last one.
                self.sweep = SweepState::default();
                self.sweep.selected_bearing = Some(45.0);
                if let StartSource::File(p) = &start {
                    self.settings.last_path = p.display().to_string();
                    let shown = self.settings.last_path.clone();
                    self.settings.remember(&shown);
                    self.source_bar.path = self.settings.last_path.clone();
                }
                // The row shows the link that is open (given on the command line or typed), so
                // that Connect opens that one again.
                if let StartSource::Live(l) = &start {
                    self.source_bar.shows_link(l);
                }
            }
            Err(e) => self.toasts.error(e),
        }
    }

    /// Publishes every source opened from now on (and the one open) at `req`'s address; `None`
    /// stops.
    pub fn serve(&mut self, req: Option<ServeRequest>) {
        if let Some(r) = &req {
            self.rows.serve_menu.spec = r.spec.clone();
            self.rows.serve_menu.control = r.control;
        }
        self.work.serve = req.clone();
        if let Some(s) = self.session.as_mut() {
            s.command(Command::Serve(req.map(|r| (r.spec, r.control))));
            if let Some(e) = s.take_error() {
                self.toasts.error(e);
                self.work.serve = None;
            }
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
        self.clock.frames.stats().last_ms
    }

    /// The 95th-percentile frame build time over recent frames during playback (ms), and how
    /// many frames that covers.
    pub fn playing_frame_p95_ms(&self) -> (f32, usize) {
        self.clock.frames.playing_p95_ms()
    }

    /// Builds one frame (eframe calls this through [`eframe::App::ui`]), with playback advanced
    /// by the wall time since the last frame.
    pub fn show(&mut self, ui: &mut Ui) {
        let now = Instant::now();
        let dt = self
            .clock
            .last_frame
            .map(|t| (now - t).as_secs_f64())
            .unwrap_or(0.0);
        self.clock.last_frame = Some(now);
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
            // A parameter set that made a stage fail was replaced: the panel (and the saved
            // settings) show the set in force, and the operator is told which failed.
            let faults = s.take_faults();
            if !faults.is_empty() {
                self.settings.params = s.params().clone();
                for f in faults {
                    self.toasts.error(f);
                }
            }
            if s.index() != self.clock.last_index {
                self.clock.last_index = s.index();
                self.clock.last_ping_wall = Some(now);
            }
            if s.is_playing() {
                ui.ctx().request_repaint();
            }
        }
        self.send_change_marks();
        self.work
            .calibration
            .keep_scored(&self.settings.params, self.work.b_params.as_ref());
        self.work.calibration.poll();
        Panel::top("top").show(ui, |ui| self.top_bar(ui));
        if let Some(s) = self.session.as_ref() {
            Panel::top("target").show(ui, |ui| target_readout::show(ui, s));
        }
        let frames = self.clock.frames.stats();
        let age = self
            .session
            .as_ref()
            .filter(|s| s.is_playing())
            .and(self.clock.last_ping_wall)
            .map(|t| t.elapsed().as_secs_f64());
        Panel::bottom("status").show(ui, |ui| {
            status::show(ui, self.session.as_ref(), frames, age)
        });
        let verdicts = self.verdicts();
        if let Some(s) = self.session.as_ref() {
            let mut speed = s.speed;
            let cmds = Panel::bottom("timeline")
                .show(ui, |ui| {
                    timeline::show(ui, s, &mut speed, &mut self.rows.bookmark_note, &verdicts)
                })
                .inner;
            self.settings.speed = speed;
            for c in cmds {
                self.command(c);
            }
        }
        self.story = self.point_story();
        self.side_panels(ui);
        let (truth, preview) = self.truth_overlay();
        let story = self.story.as_ref();
        let central = egui::CentralPanel::default()
            .show(ui, |ui| match self.session.as_mut() {
                Some(s) => sweep::show(
                    ui,
                    s,
                    &self.settings,
                    &mut self.sweep,
                    story,
                    (&truth, preview),
                ),
                None => {
                    ui.centered_and_justified(|ui| {
                        ui.label("open a recording, the demo or the simulator")
                    });
                }
            })
            .response
            .rect;
        self.map_window(ui.ctx());
        self.save_screenshot();
        self.drain_messages();
        // Over the sweep, on their own layers: a message or an alarm moves no control.
        self.alarm_banner(ui.ctx(), central);
        self.toasts.show(ui.ctx(), central);
        if self.clock.frame_count == 0
            && let Some((w, h)) = self.clock.auto.window
        {
            // The size asked for wins over a size restored from an earlier session.
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::InnerSize(egui::vec2(w, h)));
        }
        self.clock.frame_count += 1;
        if self.clock.auto.screenshot.is_some() {
            if self.clock.frame_count == self.clock.auto.frames.max(3) {
                self.clock.screenshots.request(ui.ctx());
            }
            ui.ctx().request_repaint();
        }
        let ms = start.elapsed().as_secs_f32() * 1000.0;
        let playing = self.session.as_ref().is_some_and(|s| s.is_playing());
        self.clock.frames.push(ms, playing);
    }

    /// The explanation of the wall point picked in the snapshot shown (none once the point has
    /// left the scan buffer).
    fn point_story(&self) -> Option<crate::console::explain::PointStory> {
        use crate::console::explain::{explain_point, point_of_ping};
        let s = self.session.as_ref()?;
        let i = point_of_ping(s.snapshot(), self.sweep.selected_point?)?;
        explain_point(s.snapshot(), s.params(), i)
    }

    /// The outcomes panels left for the operator (a file loaded, a preset saved, a change
    /// refused, a map written), shown as messages.
    fn drain_messages(&mut self) {
        for m in [
            self.rows.params_file.message.take(),
            self.rows.b_params_file.message.take(),
        ]
        .into_iter()
        .flatten()
        {
            self.toasts.outcome(m);
        }
    }

    fn save_screenshot(&mut self) {
        let (p95, n) = self.clock.frames.playing_p95_ms();
        let note = format!("frame build p95 {p95:.2} ms over {n} frames of playback");
        let auto = self.clock.auto.screenshot.clone();
        let saved = self.clock.screenshots.save_arrived(
            auto.as_deref(),
            &self.settings.screenshot_dir,
            &note,
        );
        if let Some(m) = saved {
            if auto.is_some() {
                println!(
                    "{}",
                    self.clock.screenshots.message.as_deref().unwrap_or("")
                );
                std::process::exit(0);
            }
            self.toasts.outcome(m);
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
