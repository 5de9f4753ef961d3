//! One open source in the console: a recording (or a simulated dive) on a timeline, the engine
//! running over it, and the sweep image. The UI drives it with [`Command`]s and [`Session::tick`].

use std::collections::VecDeque;
use std::path::Path;

use super::sweep_image::SweepImage;
use crate::engine::wall_filter;
use crate::engine::{Engine, Params, Snapshot};
use crate::source::file::{self, ReadOptions, ReadStats};
use crate::source::replay::Timeline;
use crate::source::sim::wire::{WireSimulator, load_scene};

/// The bundled demo dive (a simulated pass through the multi-chamber cistern).
pub const DEMO_MCAP: &[u8] = include_bytes!("../../assets/demo.mcap");

/// What the operator asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Start playback.
    Play,
    /// Stop playback.
    Pause,
    /// Play ↔ pause.
    TogglePlay,
    /// Move by this many pings (negative: back).
    Step(i64),
    /// Move by this many revolutions or sweeps.
    StepRevolution(i64),
    /// Go to this ping.
    Seek(usize),
    /// First ping.
    Home,
    /// Last ping.
    End,
    /// Playback speed (× real time, 0.1–50).
    Speed(f64),
    /// New engine parameters (re-extracts the current scan at once).
    Params(Box<Params>),
}

/// What is open.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SourceInfo {
    /// File name or description.
    pub name: String,
    /// Format name.
    pub format: String,
    /// Reader counters.
    pub stats: ReadStats,
}

/// The A-scan of one ping: its profile, Algorithm 1's threshold along it and the wall bin.
#[derive(Debug, Clone, PartialEq)]
pub struct AScan {
    /// Running number of the ping.
    pub ping: u64,
    /// Global bearing (deg).
    pub bearing_deg: f64,
    /// Range of one bin (m).
    pub bin_length_m: f64,
    /// Intensities.
    pub intensities: Vec<u8>,
    /// Threshold in force at each bin.
    pub threshold: Vec<u16>,
    /// The wall bin, if any.
    pub wall_bin: Option<usize>,
}

/// One target over time: (time since start s, ρ* m, α* relative deg).
pub type TargetSample = (f64, f64, f64);

/// A live source feeding the session: its reader threads, its engine thread and the events
/// passed on from it.
pub struct LiveFeed {
    rx: crossbeam_channel::Receiver<crate::source::Event>,
    serial: crate::source::live::SerialHandle,
    _heading: Option<crate::source::live::heading::HeadingHandle>,
    dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
    engine: crate::runtime::EngineHandle,
    /// The engine thread's latest snapshot while following.
    latest: Option<std::sync::Arc<Snapshot>>,
}

/// An open recording on a timeline with its engine.
pub struct Session {
    /// What is open.
    pub info: SourceInfo,
    timeline: Timeline,
    engine: Engine,
    index: Option<usize>,
    /// Playing or paused.
    pub playing: bool,
    /// Playback speed.
    pub speed: f64,
    clock: f64,
    image: SweepImage,
    history: VecDeque<TargetSample>,
    engine_us: f64,
    t0: f64,
    live: Option<LiveFeed>,
}

/// Longest target history kept for the strip chart.
const HISTORY: usize = 4000;

impl Session {
    /// A session over an in-memory timeline.
    pub fn from_timeline(
        info: SourceInfo,
        timeline: Timeline,
        params: Params,
    ) -> Result<Self, String> {
        let engine = Engine::new(params).map_err(|e| e.to_string())?;
        let range = timeline
            .pings
            .iter()
            .map(|p| p.bin_length_m * p.intensities.len() as f64)
            .fold(1.0, f64::max);
        let t0 = timeline.pings.first().map(|p| p.time_s).unwrap_or(0.0);
        Ok(Self {
            info,
            timeline,
            engine,
            index: None,
            playing: false,
            speed: 1.0,
            clock: t0,
            image: SweepImage::new(768, range),
            history: VecDeque::new(),
            engine_us: 0.0,
            t0,
            live: None,
        })
    }

    /// A live sonar on a serial port. The engine runs on its own thread (as in `live
    /// --headless`) and the console shows its latest snapshot while following; every event is
    /// passed on to the console's timeline, so pausing, stepping and scrubbing work on the
    /// history with the console's own engine.
    pub fn live(
        cfg: crate::source::live::SerialConfig,
        heading: &crate::source::live::heading::HeadingInput,
        record: Option<&Path>,
        params: Params,
    ) -> Result<Self, String> {
        use crate::runtime::{LiveOptions, spawn_engine};
        use crate::source::live::{event_channel, heading::spawn_heading, spawn_serial};
        let (tx, rx) = event_channel(20_000);
        let (fwd_tx, fwd_rx) = event_channel(50_000);
        // Extraction lines are for headless use; the console reads snapshots.
        let (line_tx, _) = crossbeam_channel::bounded(1);
        let opts = LiveOptions {
            every: crate::report::Every::Scan,
            controller: None,
            record: record.map(Path::to_path_buf),
            forward: Some(fwd_tx),
        };
        let engine = spawn_engine(rx, params.clone(), opts, line_tx)?;
        let heading = spawn_heading(heading, tx.clone())?;
        let name = format!("live: {} ({:?})", cfg.port, cfg.protocol);
        let range = cfg.configure.map(|c| c.range_m).unwrap_or(30.0);
        let dropped = tx.dropped_counter();
        let serial = spawn_serial(cfg, tx);
        let mut timeline = Timeline::default();
        timeline.extrapolate_heading(true);
        let info = SourceInfo {
            name,
            format: "serial".into(),
            stats: ReadStats::default(),
        };
        let mut s = Self::from_timeline(info, timeline, params)?;
        s.image = SweepImage::new(768, range);
        s.live = Some(LiveFeed {
            rx: fwd_rx,
            serial,
            _heading: heading,
            dropped,
            engine,
            latest: None,
        });
        s.playing = true;
        Ok(s)
    }

    /// The live source's state and events dropped, when live.
    pub fn live_status(&self) -> Option<(crate::source::live::SourceStatus, u64)> {
        self.live.as_ref().map(|l| {
            (
                l.serial.status(),
                l.dropped.load(std::sync::atomic::Ordering::Relaxed),
            )
        })
    }

    /// True while a live source is shown as it arrives (its engine thread's snapshots).
    fn following_live(&self) -> bool {
        self.playing && self.live.as_ref().is_some_and(|l| l.latest.is_some())
    }

    /// Takes in what a live source has sent; returns the number of pings.
    fn drain_live(&mut self) -> usize {
        let Some(live) = self.live.as_mut() else {
            return 0;
        };
        let events: Vec<crate::source::Event> = live.rx.try_iter().take(20_000).collect();
        let st = live.serial.status();
        let latest = if self.playing {
            live.engine.latest.lock().ok().and_then(|l| l.clone())
        } else {
            None
        };
        live.latest = latest.clone();
        self.info.stats.pings = st.pings;
        self.info.stats.decode = st.decode;
        let mut painted = Vec::new();
        for ev in events {
            if let Some(i) = self.timeline.push(ev) {
                painted.push(i);
            }
        }
        if self.t0 == 0.0
            && let Some(p) = self.timeline.pings.first()
        {
            self.t0 = p.time_s;
        }
        if self.playing && !self.timeline.is_empty() {
            if let Some(snap) = &latest {
                let us = snap.timings.total.as_secs_f64() * 1e6;
                self.engine_us = if self.engine_us == 0.0 {
                    us
                } else {
                    0.95 * self.engine_us + 0.05 * us
                };
                if !painted.is_empty()
                    && let Some(t) = snap.target
                {
                    self.history
                        .push_back((snap.time_s - self.t0, t.rho_m, t.alpha_robot_deg));
                    while self.history.len() > HISTORY {
                        self.history.pop_front();
                    }
                }
            }
            let width = self.engine.snapshot().step_deg.max(0.05);
            for &i in &painted {
                let p = self.timeline.ping_in(i);
                let bearing = self.engine.bearing_of(&p);
                self.image.paint(
                    bearing,
                    p.step_deg.unwrap_or(width).max(width),
                    p.bin_length_m,
                    p.intensities,
                );
            }
            self.index = Some(self.timeline.len() - 1);
        }
        painted.len()
    }

    /// Opens a recording of any supported format.
    pub fn open(path: &Path, params: Params) -> Result<Self, String> {
        Self::open_input(&file::Input::file(path), params)
    }

    /// Opens a recording held in a file or in memory.
    pub fn open_input(input: &file::Input, params: Params) -> Result<Self, String> {
        let path = input.path();
        let mut rec =
            file::open_input(input, None, &ReadOptions::default()).map_err(|e| e.to_string())?;
        let format = rec.format().name().to_string();
        let timeline = Timeline::load(rec.as_mut()).map_err(|e| e.to_string())?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let info = SourceInfo {
            name,
            format,
            stats: timeline.stats,
        };
        Self::from_timeline(info, timeline, params)
    }

    /// The bundled demo dive.
    pub fn demo(params: Params) -> Result<Self, String> {
        let input = file::Input::bytes("demo.mcap", DEMO_MCAP);
        let mut s = Self::open_input(&input, params)?;
        s.info.name = "demo dive (Malta cistern, simulated)".into();
        Ok(s)
    }

    /// A simulated dive of a shipped scene (or scene file), through its wire protocol.
    pub fn simulated(scene: &str, params: Params) -> Result<Self, String> {
        let sc = load_scene(scene)?;
        let name = format!("simulator: {}", sc.name);
        let timeline = Timeline::from_events(WireSimulator::new(sc, Default::default(), 1));
        let info = SourceInfo {
            name,
            format: "simulator".into(),
            stats: timeline.stats,
        };
        Self::from_timeline(info, timeline, params)
    }

    /// Number of pings.
    pub fn len(&self) -> usize {
        self.timeline.len()
    }

    /// True without pings.
    pub fn is_empty(&self) -> bool {
        self.timeline.is_empty()
    }

    /// Index of the ping shown, if any.
    pub fn index(&self) -> Option<usize> {
        self.index
    }

    /// Time of ping `i` since the first ping (s).
    pub fn time_of(&self, i: usize) -> f64 {
        self.timeline
            .pings
            .get(i)
            .map(|p| p.time_s - self.t0)
            .unwrap_or(0.0)
    }

    /// Length of the recording (s).
    pub fn duration_s(&self) -> f64 {
        self.len()
            .checked_sub(1)
            .map(|i| self.time_of(i))
            .unwrap_or(0.0)
    }

    /// The latest extraction.
    pub fn snapshot(&self) -> &Snapshot {
        match self.live.as_ref().and_then(|l| l.latest.as_deref()) {
            Some(s) if self.playing => s,
            _ => self.engine.snapshot(),
        }
    }

    /// The parameters in force.
    pub fn params(&self) -> &Params {
        self.engine.params()
    }

    /// The sweep raster.
    pub fn image_mut(&mut self) -> &mut SweepImage {
        &mut self.image
    }

    /// Target history for the strip chart.
    pub fn history(&self) -> &VecDeque<TargetSample> {
        &self.history
    }

    /// Engine time per ping, smoothed (µs).
    pub fn engine_us(&self) -> f64 {
        self.engine_us
    }

    /// Pings per second and revolution time (s) of the recording around the current ping.
    pub fn rates(&self) -> (f64, f64) {
        let Some(i) = self.index else {
            return (0.0, 0.0);
        };
        let j = i.saturating_sub(50);
        let dt = self.time_of(i) - self.time_of(j);
        let pps = if dt > 0.0 { (i - j) as f64 / dt } else { 0.0 };
        let r = self.timeline.revolution_of(i);
        let rev = match (
            self.timeline.revolutions.get(r),
            self.timeline.revolutions.get(r.wrapping_sub(1)),
        ) {
            (Some(&a), Some(&b)) if r > 0 => self.time_of(a) - self.time_of(b),
            _ => 0.0,
        };
        (pps, rev)
    }

    /// Index of the revolution the current ping belongs to, and how many there are.
    pub fn revolution(&self) -> (usize, usize) {
        (
            self.index
                .map(|i| self.timeline.revolution_of(i))
                .unwrap_or(0),
            self.timeline.revolutions.len(),
        )
    }

    /// The A-scan of the buffered ping nearest a global bearing.
    pub fn a_scan(&self, bearing_deg: f64) -> Option<AScan> {
        if self.following_live() {
            return self.a_scan_from_timeline(bearing_deg);
        }
        let buf = self.engine.buffer();
        let k = buf.nearest(bearing_deg)?;
        let s = buf.get(k)?;
        let mut threshold = Vec::new();
        let hit = wall_filter::detect_with_trace(
            &s.intensities,
            s.bin_length_m,
            &self.engine.params().filter,
            &mut threshold,
        );
        Some(AScan {
            ping: s.ping,
            bearing_deg: s.bearing_deg,
            bin_length_m: s.bin_length_m,
            intensities: s.intensities.clone(),
            threshold,
            wall_bin: hit.map(|h| h.bin),
        })
    }

    /// The A-scan of the newest ping at a global bearing, searched in the timeline (while the
    /// engine thread, not the console's engine, holds the live scan).
    fn a_scan_from_timeline(&self, bearing_deg: f64) -> Option<AScan> {
        let last = self.len().checked_sub(1)?;
        // The newest ping within half a step of that global bearing.
        let half = 0.5 * self.engine.step_deg();
        let i = (last.saturating_sub(20_000)..=last).rev().find(|&i| {
            let b = self.engine.bearing_of(&self.timeline.ping_in(i));
            crate::geom::bearing_diff(b, bearing_deg) <= half
        })?;
        let p = self.timeline.ping_in(i);
        let mut threshold = Vec::new();
        let hit = wall_filter::detect_with_trace(
            p.intensities,
            p.bin_length_m,
            &self.engine.params().filter,
            &mut threshold,
        );
        Some(AScan {
            ping: i as u64,
            bearing_deg: self.engine.bearing_of(&p),
            bin_length_m: p.bin_length_m,
            intensities: p.intensities.to_vec(),
            threshold,
            wall_bin: hit.map(|h| h.bin),
        })
    }

    /// Carries out a command.
    pub fn command(&mut self, c: Command) {
        let last = self.len().saturating_sub(1);
        match c {
            Command::Play if self.live.is_some() => self.playing = true,
            Command::Pause if self.live.is_some() => {
                // Leave the engine thread's picture for the console's own, at the same ping.
                self.playing = false;
                if let Some(i) = self.index {
                    self.seek(i);
                }
            }
            Command::Play => {
                if self.index == Some(last) {
                    self.seek(0);
                }
                self.playing = !self.is_empty();
            }
            Command::Pause => self.playing = false,
            Command::TogglePlay => {
                let c = if self.playing {
                    Command::Pause
                } else {
                    Command::Play
                };
                self.command(c);
            }
            Command::Step(n) => {
                self.playing = false;
                let cur = self.index.map(|i| i as i64).unwrap_or(-1);
                let to = (cur + n).clamp(0, last as i64) as usize;
                if n == 1 && self.index.is_some_and(|i| i + 1 == to) {
                    self.advance();
                } else {
                    self.seek(to);
                }
            }
            Command::StepRevolution(n) => {
                self.playing = false;
                let revs = &self.timeline.revolutions;
                let r = self
                    .index
                    .map(|i| self.timeline.revolution_of(i))
                    .unwrap_or(0) as i64;
                let target = (r + n).clamp(0, revs.len() as i64 - 1) as usize;
                let to = revs.get(target).copied().unwrap_or(0);
                self.seek(to.min(last));
            }
            Command::Seek(i) => self.seek(i.min(last)),
            Command::Home => self.seek(0),
            Command::End => self.seek(last),
            Command::Speed(s) => self.speed = s.clamp(0.1, 50.0),
            Command::Params(p) => {
                if let Some(l) = &self.live {
                    let _ = l
                        .engine
                        .commands
                        .send(crate::runtime::EngineCommand::Params(p.clone()));
                }
                let geometry =
                    p.buffer.mount_offset_deg != self.engine.params().buffer.mount_offset_deg;
                if self.engine.set_params(*p).is_ok() && geometry {
                    self.repaint_image();
                }
            }
        }
    }

    /// Advances playback by `dt_s` of wall time; returns the number of pings taken in.
    pub fn tick(&mut self, dt_s: f64) -> usize {
        if self.live.is_some() {
            return self.drain_live();
        }
        if !self.playing || self.is_empty() {
            return 0;
        }
        self.clock += dt_s.clamp(0.0, 0.5) * self.speed;
        let mut n = 0;
        while let Some(next) = self
            .index
            .map(|i| i + 1)
            .or(Some(0))
            .filter(|&i| i < self.len())
        {
            let t = self.timeline.pings[next].time_s;
            if t > self.clock {
                // A long gap in the recording is skipped rather than waited out.
                if t - self.clock > 2.0 {
                    self.clock = t;
                }
                break;
            }
            self.advance();
            n += 1;
            if n >= 5000 {
                self.clock = t;
                break;
            }
        }
        if self.index == Some(self.len() - 1) {
            self.playing = false;
        }
        n
    }

    /// Takes in the next ping.
    fn advance(&mut self) {
        let i = self.index.map(|i| i + 1).unwrap_or(0);
        if i >= self.len() {
            return;
        }
        let p = self.timeline.ping_in(i);
        if let Ok(s) = self.engine.push(&p) {
            let us = s.timings.total.as_secs_f64() * 1e6;
            self.engine_us = if self.engine_us == 0.0 {
                us
            } else {
                0.95 * self.engine_us + 0.05 * us
            };
            let t = p.time_s - self.t0;
            if let Some(tg) = s.target {
                self.history.push_back((t, tg.rho_m, tg.alpha_robot_deg));
                while self.history.len() > HISTORY {
                    self.history.pop_front();
                }
            }
        }
        let bearing = self.engine.bearing_of(&p);
        let width = p
            .step_deg
            .unwrap_or(self.engine.snapshot().step_deg)
            .max(self.engine.snapshot().step_deg);
        self.image
            .paint(bearing, width, p.bin_length_m, p.intensities);
        self.index = Some(i);
        self.clock = self.clock.max(p.time_s);
    }

    fn seek(&mut self, i: usize) {
        if self.is_empty() {
            return;
        }
        self.timeline.seek(&mut self.engine, i);
        self.index = Some(i);
        self.clock = self.timeline.pings[i].time_s;
        let t = self.time_of(i);
        while self.history.back().is_some_and(|h| h.0 > t) {
            self.history.pop_back();
        }
        self.repaint_image();
    }

    /// Repaints the whole sweep from the engine's buffered pings.
    fn repaint_image(&mut self) {
        let range = self.image.range_m;
        self.image.clear(range);
        let buf = self.engine.buffer();
        let width = self.engine.snapshot().step_deg;
        for s in buf.in_time_order() {
            self.image
                .paint(s.bearing_deg, width, s.bin_length_m, &s.intensities);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_plays_steps_and_seeks() {
        let mut s = Session::demo(Params::default()).expect("demo");
        assert!(s.len() > 1000);
        s.command(Command::Play);
        s.command(Command::Speed(50.0));
        let n = s.tick(0.2); // 10 s of recording
        assert!(n > 150, "{n}");
        let i = s.index().expect("playing");
        s.command(Command::Step(1));
        assert_eq!(s.index(), Some(i + 1));
        assert!(!s.playing);
        s.command(Command::Step(-5));
        assert_eq!(s.index(), Some(i - 4));
        s.command(Command::End);
        assert_eq!(s.index(), Some(s.len() - 1));
        assert!(!s.snapshot().walls.is_empty());
        s.command(Command::StepRevolution(-1));
        assert!(s.index().is_some_and(|j| j < s.len() - 1));
        let a = s.a_scan(90.0).expect("a ping to the east");
        assert_eq!(a.intensities.len(), a.threshold.len());
    }
}
