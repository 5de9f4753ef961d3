//! Playback of a timeline: the cursor (which ping is shown), the console's own engine over the
//! pings up to it, the playback clock, the sweep image and the target history. A recording is
//! only this; a live source adds a live follower (`live_follower.rs`) that appends to the
//! timeline. Every ping shown goes through one update, [`Playback::shown`], whichever path took
//! it in.

use std::collections::BTreeMap;

use super::sweep_image::SweepImage;
use super::wall_ids::WallIds;
use crate::engine::alarms::{Alarm, AlarmWatch};
use crate::engine::params::AlarmParams;
use crate::engine::wall_filter;
use crate::engine::{Engine, Params, Snapshot};
use crate::source::replay::Timeline;

/// Longest target history kept for the strip chart (samples: at 20 pings/s, 40 minutes).
const HISTORY: usize = 50_000;

/// The history key of a time: whole microseconds, so a ping shown again replaces its sample.
fn history_key(t_s: f64) -> i64 {
    (t_s * 1e6).round() as i64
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

/// The target of one extraction, for the strip chart: when, what (none: no wall in the
/// sector, a gap on the chart) and with which parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSample {
    /// Time since the first ping (s).
    pub time_s: f64,
    /// ρ* (m) and α* robot-relative (deg), if a wall was in the sector.
    pub target: Option<(f64, f64)>,
    /// Which parameter set made it: [`Playback::params_generation`] at the time (the chart
    /// keeps apart what other parameters made).
    pub params: u32,
}

/// Narrowest wedge a ping paints (deg).
const MIN_PAINT_DEG: f64 = 0.05;

/// The numbers one extraction adds to the console.
#[derive(Debug, Clone, PartialEq)]
pub struct Extracted {
    /// Engine time for it (µs); per ping once [`Playback::advance`] spreads it over the pings the
    /// extraction covered.
    pub engine_us: f64,
    /// The target, as a history sample.
    pub target: Option<TargetSample>,
    /// The alarms it raised.
    pub alarms: Vec<Alarm>,
}

impl Extracted {
    /// What snapshot `s` adds; its alarms from `watch` unless the source raises its own
    /// (`watch` is `None`: a live engine thread's alarms arrive by [`Playback::add_alarms`]).
    fn of(s: &Snapshot, t0: f64, watch: Option<&mut AlarmWatch>, p: &AlarmParams) -> Self {
        Self {
            engine_us: s.timings.total.as_secs_f64() * 1e6,
            target: Some(TargetSample {
                time_s: s.time_s - t0,
                target: s.target.map(|t| (t.rho_m, t.alpha_robot_deg)),
                params: 0,
            }),
            alarms: watch.map(|w| w.update(s, p)).unwrap_or_default(),
        }
    }
}

/// Alarms kept (the oldest go first).
const ALARMS: usize = 10_000;

/// A timeline with a cursor and the engine state at it.
pub struct Playback {
    pub(super) timeline: Timeline,
    pub(super) engine: Engine,
    index: Option<usize>,
    clock: f64,
    pub(super) image: SweepImage,
    history: BTreeMap<i64, TargetSample>,
    /// Alarm state over the pings shown.
    watch: AlarmWatch,
    /// Counts the parameter changes: the history's samples carry it.
    params_generation: u32,
    /// Pings taken in since the last extraction.
    unextracted: usize,
    /// Alarms raised, by time.
    alarms: BTreeMap<i64, Alarm>,
    engine_us: f64,
    t0: f64,
    /// The engine of a second parameter set (A/B comparison), fed exactly the pings the
    /// console's engine is.
    b: Option<Engine>,
    /// The ids of the canonical run (whole-recording pass, live engine thread), which the
    /// walls shown take wherever the cursor goes.
    pub(super) ids: WallIds,
    /// The console raises alarms from what it extracts, unless the source raises them (a live
    /// engine thread: one alarm watch per dive).
    own_alarms: bool,
}

impl Playback {
    /// Playback of `timeline` with a fresh engine, before its first ping.
    pub fn new(
        timeline: Timeline,
        params: Params,
        image_range_m: Option<f64>,
    ) -> Result<Self, String> {
        let engine = Engine::new(params).map_err(|e| e.to_string())?;
        let range = image_range_m.unwrap_or_else(|| {
            timeline
                .pings
                .iter()
                .map(|p| p.bin_length_m * p.intensities.len() as f64)
                .fold(1.0, f64::max)
        });
        let t0 = timeline.pings.first().map(|p| p.time_s).unwrap_or(0.0);
        Ok(Self {
            timeline,
            engine,
            index: None,
            clock: t0,
            image: SweepImage::new(768, range),
            history: BTreeMap::new(),
            params_generation: 0,
            watch: AlarmWatch::new(),
            unextracted: 0,
            alarms: BTreeMap::new(),
            engine_us: 0.0,
            t0,
            b: None,
            ids: WallIds::new(),
            own_alarms: true,
        })
    }

    /// Compares with a second parameter set from now on (`None`: stops comparing); B's engine
    /// is brought to the scan at the cursor at once.
    pub fn set_b(&mut self, params: Option<Params>) -> Result<(), String> {
        self.b = match params {
            None => None,
            Some(p) => {
                let mut e = Engine::new(p).map_err(|e| e.to_string())?;
                if let Some(i) = self.index {
                    self.timeline.seek(&mut e, i);
                }
                Some(e)
            }
        };
        Ok(())
    }

    /// B's extraction of the scan at the cursor and its parameters, while comparing.
    pub fn b(&self) -> Option<&Engine> {
        self.b.as_ref()
    }

    /// Index of the revolution ping `i` is in.
    pub fn revolution_of(&self, i: usize) -> usize {
        self.timeline.revolution_of(i)
    }

    /// Number of pings.
    pub fn len(&self) -> usize {
        self.timeline.len()
    }

    /// True without pings.
    pub fn is_empty(&self) -> bool {
        self.timeline.is_empty()
    }

    /// Index of the ping shown.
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

    /// The ping nearest a time since the first ping (s).
    pub fn ping_at_time(&self, t_s: f64) -> usize {
        let pings = &self.timeline.pings;
        let t = self.t0 + t_s;
        let i = pings.partition_point(|p| p.time_s < t);
        match (i.checked_sub(1), pings.get(i)) {
            (Some(j), Some(p)) if t - pings[j].time_s < p.time_s - t => j,
            (Some(j), None) => j,
            _ => i,
        }
    }

    /// The pings held, with their headings and revolutions.
    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    /// The console engine's extraction at the cursor.
    pub fn snapshot(&self) -> &Snapshot {
        self.engine.snapshot()
    }

    /// Target history for the strip chart.
    pub fn history(&self) -> &BTreeMap<i64, TargetSample> {
        &self.history
    }

    /// The parameter set in force, as the history's samples name it.
    pub fn params_generation(&self) -> u32 {
        self.params_generation
    }

    /// A copy of the pings for a whole-recording pass.
    pub fn pass_input(&self) -> super::history_pass::PassInput {
        super::history_pass::PassInput {
            pings: self.timeline.pings.clone(),
            heading_at: self.timeline.heading_at.clone(),
            position_at: self.timeline.position_at.clone(),
            revolutions: self.timeline.revolutions.clone(),
        }
    }

    /// Engine time per ping, smoothed (µs).
    pub fn engine_us(&self) -> f64 {
        self.engine_us
    }

    /// Appends one event of a growing (live) timeline; returns the new ping's index.
    pub fn append(&mut self, ev: crate::source::Event) -> Option<usize> {
        self.append_paired(ev, None)
    }

    /// As [`Playback::append`], a ping with what the live engine thread paired it with.
    pub fn append_paired(
        &mut self,
        ev: crate::source::Event,
        paired: Option<crate::source::feeder::Paired>,
    ) -> Option<usize> {
        let i = self.timeline.push_paired(ev, paired);
        if self.t0 == 0.0
            && let Some(p) = self.timeline.pings.first()
        {
            self.t0 = p.time_s;
        }
        // A live head whose range changed (or was unknown): the sweep starts again at its range.
        if let Some(p) = i.and_then(|i| self.timeline.pings.get(i)) {
            let r = p.bin_length_m * p.intensities.len() as f64;
            if r > 0.0 && (r - self.image.range_m).abs() > 0.05 * self.image.range_m {
                self.image.clear(r);
            }
        }
        i
    }

    /// Plays the timeline on by `dt_s` of recording time; returns the pings taken in.
    pub fn play(&mut self, dt_s: f64) -> usize {
        if self.is_empty() {
            return 0;
        }
        self.clock += dt_s;
        let mut n = 0;
        while let Some(next) = self.next_index() {
            let t = self.timeline.pings[next].time_s;
            if t > self.clock {
                // A long gap in the recording is skipped rather than waited out.
                if t - self.clock > 2.0 {
                    self.clock = t;
                }
                break;
            }
            // Only the last ping due in this frame is shown, so only it is extracted; the ones
            // before it are taken in and painted (at 1× a frame rarely holds more than one).
            let more_due = n + 1 < 5000
                && self
                    .timeline
                    .pings
                    .get(next + 1)
                    .is_some_and(|p| p.time_s <= self.clock);
            if more_due {
                self.take_in_unextracted();
            } else {
                self.advance();
            }
            n += 1;
            if n >= 5000 {
                self.clock = t;
                break;
            }
        }
        n
    }

    fn next_index(&self) -> Option<usize> {
        Some(self.index.map_or(0, |i| i + 1)).filter(|&i| i < self.len())
    }

    /// True at the last ping.
    pub fn at_end(&self) -> bool {
        self.index.is_some() && self.index == self.len().checked_sub(1)
    }

    /// Takes the next ping into the console's engine and shows it.
    pub fn advance(&mut self) {
        let Some(i) = self.next_index() else {
            return;
        };
        let p = self.timeline.ping_in(i);
        let ap = self.engine.params().alarms.clone();
        let before = std::mem::take(&mut self.unextracted);
        let pings = match self.engine.push(&p) {
            Ok(_) => Some(before + 1),
            // A ping the engine refused still shows the pings taken in before it.
            Err(_) if before > 0 => {
                self.engine.refresh();
                Some(before)
            }
            Err(_) => None,
        };
        // The walls take the canonical run's ids before anything (alarms) reads them; the
        // engine time shown is per ping: one extraction covered them all.
        if let Some(b) = self.b.as_mut() {
            let _ = b.insert(&p);
            b.refresh();
        }
        let mut extracted = None;
        if let Some(pings) = pings {
            self.relabel(i);
            let watch = self.own_alarms.then_some(&mut self.watch);
            let mut x = Extracted::of(self.engine.snapshot(), self.t0, watch, &ap);
            x.engine_us /= pings.max(1) as f64;
            extracted = Some(x);
        }
        self.shown(i, extracted);
    }

    /// Takes the next ping in and paints it without extracting: a ping that another one after it
    /// in the same frame hides. Geometry does not depend on when extraction runs, so the next
    /// extraction shows what extracting this ping would have led to.
    fn take_in_unextracted(&mut self) {
        let Some(i) = self.next_index() else {
            return;
        };
        let p = self.timeline.ping_in(i);
        self.unextracted += usize::from(self.engine.insert(&p).is_ok());
        if let Some(b) = self.b.as_mut() {
            let _ = b.insert(&p);
        }
        self.shown(i, None);
    }

    /// What an extraction adds to the picture: for a ping the console's engine took in, or the
    /// newest ping a live engine thread extracted.
    pub fn extracted(&mut self, s: &Snapshot) -> Extracted {
        let ap = self.engine.params().alarms.clone();
        let watch = self.own_alarms.then_some(&mut self.watch);
        Extracted::of(s, self.t0, watch, &ap)
    }

    /// The source raises the alarms (a live engine thread): the console keeps those
    /// ([`Playback::add_alarms`]) and raises none of its own, paused or following.
    pub fn alarms_from_source(&mut self) {
        self.own_alarms = false;
    }

    /// Alarms the source raised itself, kept as the console's own are.
    pub fn add_alarms(&mut self, alarms: &[Alarm]) {
        self.keep_alarms(alarms);
    }

    /// Keeps alarms by time (an alarm raised again at the same time replaces itself).
    fn keep_alarms(&mut self, alarms: &[Alarm]) {
        for a in alarms {
            self.alarms.insert(history_key(a.time_s - self.t0), *a);
            while self.alarms.len() > ALARMS {
                self.alarms.pop_first();
            }
        }
    }

    /// Alarms raised so far, each with the index of the ping that raised it, oldest first;
    /// kept over seeks (an alarm raised again at the same ping replaces itself).
    pub fn alarms(&self) -> Vec<(usize, Alarm)> {
        let pings = &self.timeline.pings;
        self.alarms
            .values()
            .map(|a| {
                let i = pings.partition_point(|p| p.time_s < a.time_s);
                (i.min(pings.len().saturating_sub(1)), *a)
            })
            .collect()
    }

    /// The one per-ping update, whichever engine extracted the ping: engine time and target
    /// history (when an extraction comes with it), the ping painted into the sweep, the cursor
    /// and clock moved.
    pub fn shown(&mut self, i: usize, extracted: Option<Extracted>) {
        if let Some(x) = extracted {
            self.keep_alarms(&x.alarms);
            self.engine_us = if self.engine_us == 0.0 {
                x.engine_us
            } else {
                0.95 * self.engine_us + 0.05 * x.engine_us
            };
            // Kept by time over seeks and scrubs: what has been played anywhere stays, a ping
            // played again replaces its own sample.
            if let Some(mut t) = x.target {
                t.params = self.params_generation;
                self.history.insert(history_key(t.time_s), t);
                while self.history.len() > HISTORY {
                    self.history.pop_first();
                }
            }
        }
        let p = self.timeline.ping_in(i);
        let bearing = self.engine.bearing_of(&p);
        // Each ping paints at least one step wide (and never a hairline), so the sweep has no gaps.
        let step = self.engine.snapshot().step_deg.max(MIN_PAINT_DEG);
        let width = p.step_deg.unwrap_or(step).max(step);
        let time_s = p.time_s;
        let recentre = p
            .position_ne
            .is_some_and(|at| self.image.needs_recentre(at));
        if !recentre {
            self.image
                .paint_at(p.position_ne, bearing, width, p.bin_length_m, p.intensities);
        }
        self.index = Some(i);
        self.clock = self.clock.max(time_s);
        // Far from the raster's centre: centred on the vehicle again, the buffer repainted.
        if recentre {
            self.repaint_image();
        }
    }

    /// Puts the engine in the state continuous play reaches at ping `i` and shows it.
    pub fn seek(&mut self, i: usize) {
        if self.is_empty() {
            return;
        }
        let i = i.min(self.len() - 1);
        self.timeline.seek(&mut self.engine, i);
        self.relabel(i);
        self.unextracted = 0;
        if let Some(b) = self.b.as_mut() {
            self.timeline.seek(b, i);
        }
        self.index = Some(i);
        self.clock = self.timeline.pings[i].time_s;
        // The watch starts again from what the seek shows: a jump raises nothing by itself.
        self.watch = AlarmWatch::new();
        let ap = self.engine.params().alarms.clone();
        let _ = self.watch.update(self.engine.snapshot(), &ap);
        self.repaint_image();
    }

    /// New engine parameters: the scan at the cursor is re-extracted at once.
    pub fn set_params(&mut self, p: Params) {
        let geometry = p.buffer.mount_offset_deg != self.engine.params().buffer.mount_offset_deg;
        if self.engine.set_params(p).is_ok() {
            self.params_generation += 1;
            if let Some(i) = self.index {
                self.relabel(i);
            }
            if geometry {
                self.repaint_image();
            }
        }
    }

    /// Gives the walls extracted at ping `i` the canonical run's ids (see [`WallIds`]).
    fn relabel(&mut self, i: usize) {
        let track = &self.engine.params().track;
        if let Some(ids) = self.ids.ids_for(i, &self.engine.snapshot().walls, track) {
            self.engine.set_wall_ids(&ids);
        }
    }

    /// The canonical run said more (the whole-recording pass went on, the live engine thread
    /// extracted again): the walls at the cursor take its ids.
    pub fn relabel_shown(&mut self) {
        if let Some(i) = self.index {
            self.relabel(i);
            let ap = self.engine.params().alarms.clone();
            self.watch.renumbered(self.engine.snapshot(), &ap);
        }
    }

    /// Repaints the whole sweep from the engine's buffered pings, each from where the vehicle
    /// was (centred on where it is now when the dive has navigation).
    fn repaint_image(&mut self) {
        let range = self.image.range_m;
        let position = self
            .index
            .and_then(|i| self.timeline.position_at.get(i).copied().flatten());
        match position {
            Some(at) => self.image.recentre(at),
            None => self.image.clear(range),
        }
        let buf = self.engine.buffer();
        let width = self.engine.snapshot().step_deg;
        for s in buf.in_time_order() {
            let at = position.map(|_| s.position_ne);
            self.image
                .paint_at(at, s.bearing_deg, width, s.bin_length_m, &s.intensities);
        }
        if let Some(at) = position {
            self.image.vehicle_ne = at;
        }
    }

    /// Pings per second and revolution time (s) of the recording around the cursor.
    pub fn rates(&self) -> (f64, Option<f64>) {
        let Some(i) = self.index else {
            return (0.0, None);
        };
        let j = i.saturating_sub(50);
        let dt = self.time_of(i) - self.time_of(j);
        let pps = if dt > 0.0 { (i - j) as f64 / dt } else { 0.0 };
        let r = self.timeline.revolution_of(i);
        let rev = match (
            self.timeline.revolutions.get(r),
            self.timeline.revolutions.get(r.wrapping_sub(1)),
        ) {
            (Some(&a), Some(&b)) if r > 0 => Some(self.time_of(a) - self.time_of(b)),
            _ => None,
        };
        (pps, rev)
    }

    /// Index of the revolution the cursor is in, and how many there are.
    pub fn revolution(&self) -> (usize, usize) {
        (
            self.index
                .map(|i| self.timeline.revolution_of(i))
                .unwrap_or(0),
            self.timeline.revolutions.len(),
        )
    }

    /// The last ping of revolution `k` (the picture there is that whole revolution).
    fn revolution_end(&self, k: usize) -> usize {
        let revs = &self.timeline.revolutions;
        revs.get(k + 1)
            .map(|&next| next.saturating_sub(1))
            .unwrap_or(self.len().saturating_sub(1))
    }

    /// Where `n` presses of "revolution back/forward" lead: the last ping of a revolution, one
    /// revolution per press. At a revolution's end that is the n-th one from it; between two
    /// ends the first press goes to the nearer one in its direction.
    pub fn revolution_step(&self, n: i64) -> usize {
        let revs = self.timeline.revolutions.len();
        if revs == 0 || self.is_empty() {
            return 0;
        }
        let last = revs as i64 - 1;
        // The last revolution complete at the cursor (−1 before the first one ends).
        let (done, at_end) = match self.index {
            None => (-1, false),
            Some(i) => {
                let r = self.timeline.revolution_of(i);
                if i == self.revolution_end(r) {
                    (r as i64, true)
                } else {
                    (r as i64 - 1, false)
                }
            }
        };
        let target = if !at_end && n < 0 {
            done + n + 1
        } else {
            done + n
        };
        self.revolution_end(target.clamp(0, last) as usize)
    }

    /// The A-scan of the buffered ping nearest a global bearing.
    pub fn a_scan(&self, bearing_deg: f64) -> Option<AScan> {
        let buf = self.engine.buffer();
        let k = buf.nearest(bearing_deg)?;
        let s = buf.get(k)?;
        Some(self.trace(s.ping, s.bearing_deg, s.bin_length_m, &s.intensities))
    }

    /// The A-scan of the newest ping at a global bearing, searched in the timeline (while a live
    /// engine thread, not the console's engine, holds the scan).
    pub fn a_scan_newest(&self, bearing_deg: f64) -> Option<AScan> {
        let last = self.len().checked_sub(1)?;
        // The newest ping within half a step of that global bearing.
        let half = 0.5 * self.engine.step_deg();
        let i = (last.saturating_sub(20_000)..=last).rev().find(|&i| {
            let b = self.engine.bearing_of(&self.timeline.ping_in(i));
            crate::geom::bearing_diff(b, bearing_deg) <= half
        })?;
        let p = self.timeline.ping_in(i);
        Some(self.trace(
            i as u64,
            self.engine.bearing_of(&p),
            p.bin_length_m,
            p.intensities,
        ))
    }

    fn trace(&self, ping: u64, bearing_deg: f64, bin_length_m: f64, intensities: &[u8]) -> AScan {
        let mut threshold = Vec::new();
        let hit = wall_filter::detect_with_trace(
            intensities,
            bin_length_m,
            &self.engine.params().filter,
            &mut threshold,
        );
        AScan {
            ping,
            bearing_deg,
            bin_length_m,
            intensities: intensities.to_vec(),
            threshold,
            wall_bin: hit.map(|h| h.bin),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::sim::{EchoModel, Scene, Simulator};

    fn pool_timeline() -> Timeline {
        let mut scene = Scene::rectangular_pool();
        scene.duration_s = 30.0;
        let mut t = Timeline::live();
        for ev in Simulator::new(scene, EchoModel::default(), 3) {
            t.push(ev);
        }
        t
    }

    #[test]
    fn a_frame_holding_many_pings_extracts_once_and_shows_what_extracting_each_gives() {
        let mut fast = Playback::new(pool_timeline(), Params::default(), None).unwrap();
        let mut each = Playback::new(pool_timeline(), Params::default(), None).unwrap();
        // 0.25 s of recording a frame: several pings each time.
        let mut frames = 0;
        while !fast.at_end() {
            fast.play(0.25);
            frames += 1;
            let i = fast.index().unwrap();
            while each.index() != Some(i) {
                each.advance();
            }
            let (a, b) = (fast.snapshot(), each.snapshot());
            assert_eq!(a.points.len(), b.points.len(), "ping {i}");
            assert_eq!(a.walls.len(), b.walls.len(), "ping {i}");
            for (wa, wb) in a.walls.iter().zip(&b.walls) {
                assert_eq!(wa.line, wb.line, "ping {i}");
                assert_eq!(wa.members, wb.members, "ping {i}");
            }
            let target = |s: &Snapshot| s.target.map(|t| (t.rho_m, t.alpha_robot_deg));
            assert_eq!(target(a), target(b), "ping {i}");
            assert_eq!(fast.image.pixels, each.image.pixels, "ping {i}: the sweep");
        }
        let pings = fast.len();
        assert!(frames * 3 < pings, "{frames} frames for {pings} pings");
        // One target sample per extraction: per frame, not per ping.
        assert!(fast.history().len() <= frames, "{}", fast.history().len());
        assert!(each.history().len() > frames, "{}", each.history().len());
    }
}
