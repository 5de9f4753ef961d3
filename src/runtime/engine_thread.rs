//! The engine on its own thread: events in, extraction lines and snapshots out.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use crossbeam_channel::{Receiver, Sender, select};

use super::controller::Controller;
use super::controller_status::ControllerStatus;
use super::recording::{LiveRecording, RecordingStatus};
use super::serve::Served;
use crate::engine::alarms::Alarm;
use crate::engine::guard::EngineFault;
use crate::engine::{Params, Snapshot};
use crate::report::extract::{Every, Extractor};
use crate::report::json::ExtractLine;
use crate::source::Event;

/// Commands to the engine thread.
#[derive(Debug, Clone)]
pub enum EngineCommand {
    /// New parameters.
    Params(Box<Params>),
    /// Start recording to this file (finishing one already running).
    StartRecording(PathBuf),
    /// Finish the recording; the dive goes on.
    StopRecording,
    /// Send the controller output here from now on (`udp://…`, `mavlink:udpout:…`); `None`
    /// closes it.
    Controller(Option<String>),
    /// Pause (true) or resume the controller output; extraction goes on.
    PauseController(bool),
    /// A marker to keep in the recording (a bookmark, an alarm, a source state change), at a
    /// dive time (s, the sources' clock).
    Marker(super::recording::Marker),
    /// The operator's command to the wall-following drive.
    Drive(super::drive::DriveCommand),
    /// Finish (flush the recording) and stop.
    Stop,
}

/// What the engine thread does besides extracting.
#[derive(Debug, Clone, Default)]
pub struct LiveOptions {
    /// When to publish a line.
    pub every: Every,
    /// Controller address (`udp://HOST:PORT`).
    pub controller: Option<String>,
    /// Record every event and extraction here (MCAP).
    pub record: Option<PathBuf>,
    /// Pass every event on here once it is extracted, each ping with the heading it was paired
    /// with (a console keeps its timeline this way, pairing nothing itself).
    pub forward: Option<ForwardSender>,
    /// Publish the dive over the Foxglove WebSocket protocol here (`ws://HOST:PORT`).
    pub serve: Option<String>,
    /// Let WebSocket clients change the parameters (`--serve-control`).
    pub serve_control: bool,
    /// Fault injection: the extraction once this many pings are in fails as a failing stage
    /// would, once (tests of the defence end to end).
    pub fail_at_ping: Option<u64>,
    /// Drive an ArduSub vehicle along the wall from the extraction (`--drive`).
    pub drive: Option<super::drive::DriveRequest>,
    /// The heading input's state, which the drive needs fresh.
    pub heading_status: Option<crate::source::live::heading_status::SharedHeadingStatus>,
}

/// An event the engine thread took in, passed on: a ping comes with the heading and position
/// the engine paired it with.
#[derive(Debug, Clone)]
pub struct Forwarded {
    /// The event.
    pub event: Event,
    /// For a ping, what it was extracted with.
    pub paired: Option<crate::source::feeder::Paired>,
}

/// Where the engine thread passes events on (never blocking it: the oldest go when full).
pub type ForwardSender = crate::source::live::DropOldestSender<Forwarded>;

/// The running engine thread.
pub struct EngineHandle {
    /// Commands.
    pub commands: Sender<EngineCommand>,
    /// Latest snapshot, for a UI to read without blocking the engine.
    pub latest: Arc<Mutex<Option<Arc<Snapshot>>>>,
    /// The port the WebSocket server listens on, when serving.
    pub serve_port: Option<u16>,
    /// The recording being written (or why the last one stopped).
    pub recording: Arc<Mutex<RecordingStatus>>,
    /// The controller output's state.
    pub controller: Arc<Mutex<ControllerStatus>>,
    /// Alarms raised since a console last took them (only with `forward`: the console shows
    /// the engine thread's alarms, the ones the controller was sent, rather than its own).
    pub alarms: Arc<Mutex<Vec<Alarm>>>,
    /// Extraction faults since a console last took them (a stage that failed, the parameters
    /// it failed with and the set now in force); the thread went on with that set.
    pub faults: Arc<Mutex<Vec<EngineFault>>>,
    /// The wall-following drive's state, when driving.
    pub drive: Option<Arc<Mutex<super::drive::DriveStatus>>>,

    thread: Option<JoinHandle<Result<(), String>>>,
}

/// How long a dropped handle waits for its thread to drain the events it had taken and finish
/// the recording (a closed console, a changed source) before leaving it to finish alone.
const DROP_WAIT: std::time::Duration = std::time::Duration::from_secs(3);

impl Drop for EngineHandle {
    fn drop(&mut self) {
        // A dropped handle (a closed console) stops the thread and waits, a bounded time, for
        // it to finish: the process may exit right after, and the recording must be whole.
        let _ = self.commands.send(EngineCommand::Stop);
        if let Some(t) = self.thread.take() {
            let deadline = std::time::Instant::now() + DROP_WAIT;
            while !t.is_finished() && std::time::Instant::now() < deadline {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            if t.is_finished() {
                let _ = t.join();
            }
        }
    }
}

impl EngineHandle {
    /// Stops the thread (after the events already queued) and waits for it.
    pub fn stop(mut self) -> Result<(), String> {
        let _ = self.commands.send(EngineCommand::Stop);
        self.thread
            .take()
            .map(|t| {
                t.join()
                    .unwrap_or_else(|_| Err("engine thread panicked".into()))
            })
            .unwrap_or(Ok(()))
    }
}

/// Starts the engine thread: reads `events`, sends lines on `lines`.
pub fn spawn_engine(
    events: Receiver<Event>,
    params: Params,
    opts: LiveOptions,
    lines: Sender<ExtractLine>,
) -> Result<EngineHandle, String> {
    let mut x = Extractor::new(params, opts.every).map_err(|e| e.to_string())?;
    x.extrapolate_heading(true);
    x.fail_at_ping(opts.fail_at_ping);
    let controller = opts
        .controller
        .as_deref()
        .map(Controller::open)
        .transpose()?;
    let controller_status = Arc::new(Mutex::new(ControllerStatus::default()));
    if let (Some(c), Ok(mut st)) = (&controller, controller_status.lock()) {
        st.set_output(Some(c.spec.clone()));
    }
    let recording_status = Arc::new(Mutex::new(RecordingStatus::default()));
    let mut recorder = LiveRecording::new(recording_status.clone());
    if let Some(p) = &opts.record {
        recorder.start(p, x.engine().params())?;
    }
    let (cmd_tx, cmd_rx) = crossbeam_channel::unbounded();
    let control = opts.serve_control.then(|| {
        let tx = cmd_tx.clone();
        let apply: super::serve::ApplyParams = Box::new(move |p: Params| {
            let _ = tx.send(EngineCommand::Params(Box::new(p)));
        });
        apply
    });
    let served = opts
        .serve
        .as_deref()
        .map(|spec| Served::start(spec, x.engine().params(), control))
        .transpose()?;
    let serve_port = served.as_ref().map(Served::port);

    let drive_status = opts
        .drive
        .as_ref()
        .map(|_| Arc::new(Mutex::new(super::drive::DriveStatus::default())));
    let drive = match (&opts.drive, &drive_status) {
        (Some(req), Some(st)) => Some(super::drive::DriveWorker::open(req, st.clone())?),
        _ => None,
    };
    let ticker = if drive.is_some() {
        crossbeam_channel::tick(std::time::Duration::from_millis(100))
    } else {
        crossbeam_channel::never()
    };
    let latest = Arc::new(Mutex::new(None));
    let raised = Arc::new(Mutex::new(Vec::new()));
    let faults = Arc::new(Mutex::new(Vec::new()));
    let mut w = Worker {
        faults: faults.clone(),
        told_nav: Default::default(),
        raised: opts.forward.as_ref().map(|_| raised.clone()),
        x,
        recorder,
        controller,
        controller_status: controller_status.clone(),
        latest: latest.clone(),
        lines,
        forward: opts.forward,
        served,
        alarms: Default::default(),
        drive,
        heading_status: opts.heading_status.clone(),
    };
    let thread = std::thread::Builder::new()
        .name("engine".into())
        .spawn(move || {
            loop {
                select! {
                    recv(events) -> ev => match ev {
                        Ok(ev) => w.handle(ev)?,
                        Err(_) => break,
                    },
                    recv(ticker) -> _ => w.tick_drive(),
                    recv(cmd_rx) -> c => match c {
                        Ok(EngineCommand::Params(p)) => {
                            let t = w.x.engine().snapshot().time_s;
                            w.recorder.params(t, &p);
                            if let Some(s) = &w.served {
                                s.params(t, &p);
                            }
                            w.x.set_params(*p);
                            w.report_faults();
                        }
                        Ok(EngineCommand::StartRecording(path)) => {
                            // A refused start is in the status for the console to show.
                            let _ = w.recorder.start(&path, w.x.engine().params());
                        }
                        Ok(EngineCommand::StopRecording) => w.recorder.stop(),
                        Ok(EngineCommand::Controller(spec)) => w.set_controller(spec),
                        Ok(EngineCommand::PauseController(on)) => {
                            if let Ok(mut st) = w.controller_status.lock() {
                                st.paused = on;
                            }
                        }
                        Ok(EngineCommand::Marker(m)) => w.recorder.marker(&m),
                        Ok(EngineCommand::Drive(c)) => {
                            if let Some(d) = w.drive.as_mut() {
                                d.command(c);
                            }
                            // An abort goes out at once, not at the next tick.
                            w.tick_drive();
                        }
                        Ok(EngineCommand::Stop) | Err(_) => {
                            // Drain what is already queued, then stop.
                            while let Ok(ev) = events.try_recv() {
                                w.handle(ev)?;
                            }
                            break;
                        }
                    },
                }
            }
            if let Some(line) = w.x.finish() {
                let _ = w.lines.send(line);
            }
            w.recorder.stop();
            Ok(())
        })
        .map_err(|e| e.to_string())?;
    Ok(EngineHandle {
        commands: cmd_tx,
        latest,
        serve_port,
        recording: recording_status,
        controller: controller_status,
        alarms: raised,
        faults,
        drive: drive_status,
        thread: Some(thread),
    })
}

struct Worker {
    x: Extractor,
    /// The recording and its result channels.
    recorder: LiveRecording,
    controller: Option<Controller>,
    controller_status: Arc<Mutex<ControllerStatus>>,
    latest: Arc<Mutex<Option<Arc<Snapshot>>>>,
    lines: Sender<ExtractLine>,
    forward: Option<ForwardSender>,
    served: Option<Served>,
    alarms: crate::engine::alarms::AlarmWatch,
    /// Alarms for the console to take (with a console attached).
    raised: Option<Arc<Mutex<Vec<Alarm>>>>,
    /// Extraction faults for the console to take.
    faults: Arc<Mutex<Vec<EngineFault>>>,
    /// The navigation refusals last told on stderr, and when.
    told_nav: (
        crate::source::nav_track::NavRefusals,
        Option<std::time::Instant>,
    ),
    /// The wall-following drive, when driving.
    drive: Option<super::drive::DriveWorker>,
    heading_status: Option<crate::source::live::heading_status::SharedHeadingStatus>,
}

/// Alarms kept for a console that does not take them (a frozen UI): the oldest go first.
const MAX_UNTAKEN_ALARMS: usize = 10_000;

impl Worker {
    /// Opens (or closes, with `None`) the controller output; a refused address is reported in
    /// the status and leaves no output.
    fn set_controller(&mut self, spec: Option<String>) {
        self.controller = None;
        let opened = spec.as_deref().map(Controller::open).transpose();
        let Ok(mut st) = self.controller_status.lock() else {
            return;
        };
        match opened {
            Ok(c) => {
                st.set_output(c.as_ref().map(|c| c.spec.clone()));
                self.controller = c;
            }
            Err(e) => st.open_failed(e),
        }
    }

    /// Sends the controller its datagram for this ping, unless the operator paused it.
    fn feed_controller(&mut self, alarms: &[crate::engine::alarms::Alarm]) {
        let Some(c) = self.controller.as_mut() else {
            return;
        };
        let Ok(mut st) = self.controller_status.lock() else {
            return;
        };
        if !st.paused {
            let r = c.send(self.x.engine().snapshot(), alarms);
            st.sent(std::time::Instant::now(), r);
        }
    }

    /// Tells of the extraction's faults: on stderr, in the recording (a marker, and the set now
    /// in force as a parameter change), to WebSocket viewers and to the console; the thread
    /// goes on with the restored set.
    fn report_faults(&mut self) {
        let faults = self.x.take_faults();
        if faults.is_empty() {
            return;
        }
        for f in &faults {
            eprintln!("sonarwall: {f}");
            self.recorder.marker(&super::recording::Marker {
                time_s: f.time_s,
                kind: crate::source::record::MarkerKind::Alarm,
                text: f.to_string(),
            });
        }
        let now = self.x.engine().params().clone();
        let t = self.x.engine().snapshot().time_s;
        self.recorder.params(t, &now);
        if let Some(s) = &self.served {
            s.params(t, &now);
        }
        if let Ok(mut v) = self.faults.lock() {
            v.extend(faults);
            let over = v.len().saturating_sub(crate::engine::guard::MAX_FAULTS);
            v.drain(..over);
        }
    }

    /// Ticks the drive on the newest snapshot; a change of its state is said on stderr and
    /// kept in the recording.
    fn tick_drive(&mut self) {
        let Some(d) = self.drive.as_mut() else {
            return;
        };
        let now = crate::source::live::now_s();
        let heading_fresh = self.heading_status.as_ref().is_some_and(|h| {
            h.lock().is_ok_and(|h| {
                matches!(
                    h.state(now),
                    crate::source::live::heading_status::HeadingState::Streaming
                )
            })
        });
        if let Some(said) = d.tick(now, self.x.engine().snapshot(), heading_fresh) {
            eprintln!("sonarwall: {said}");
            self.recorder.marker(&super::recording::Marker {
                time_s: now,
                kind: crate::source::record::MarkerKind::Drive,
                text: said,
            });
        }
    }

    /// Tells on stderr of fixes the pairing refused (at most once a second; a re-anchoring at
    /// once): the position is doubted, and the operator must know why.
    fn report_nav(&mut self) {
        let now = self.x.nav_refusals();
        let (told, at) = self.told_nav;
        if now == told
            || (now.reanchored == told.reanchored
                && at.is_some_and(|t| t.elapsed() < std::time::Duration::from_secs(1)))
        {
            return;
        }
        if let Some(line) = now.describe() {
            eprintln!("sonarwall: nav: {line}");
        }
        self.told_nav = (now, Some(std::time::Instant::now()));
    }

    fn handle(&mut self, ev: Event) -> Result<(), String> {
        self.recorder.event(&ev);
        let is_ping = matches!(ev, Event::Ping(_));
        let line = self.x.push(&ev);
        self.report_faults();
        if matches!(ev, Event::Nav(_)) {
            self.report_nav();
        }
        if let (Event::Ping(p), true, Some(b)) = (&ev, self.recorder.active(), self.x.last_beam()) {
            self.recorder.ping(p, b);
        }
        if is_ping {
            let snap = self.x.engine().snapshot();
            let alarms = self.alarms.update(snap, &self.x.engine().params().alarms);
            self.feed_controller(&alarms);
            if let Some(r) = &self.raised
                && !alarms.is_empty()
                && let Ok(mut r) = r.lock()
            {
                r.extend_from_slice(&alarms);
                let over = r.len().saturating_sub(MAX_UNTAKEN_ALARMS);
                r.drain(..over);
            }
            for a in &alarms {
                self.recorder.marker(&super::recording::Marker {
                    time_s: a.time_s,
                    kind: crate::source::record::MarkerKind::Alarm,
                    text: a.to_string(),
                });
            }
            let snap = self.x.engine().snapshot();
            let shared = Arc::new(snap.clone());
            if let Some(s) = self.served.as_ref() {
                s.event(&ev, self.x.last_beam());
                s.update(shared.clone());
            }
            if let Ok(mut l) = self.latest.lock() {
                *l = Some(shared);
            }
        }
        if let Some(line) = line {
            self.recorder.update(self.x.engine().snapshot(), &line);
            let _ = self.lines.send(line);
        }
        if !is_ping && let Some(s) = self.served.as_ref() {
            s.event(&ev, None);
        }
        if let Some(f) = &self.forward {
            let paired = if is_ping { self.x.last_paired() } else { None };
            f.send(Forwarded { event: ev, paired });
        }
        Ok(())
    }
}
