//! The `Engine`: takes pings one at a time, keeps the scan buffer, and runs the stages into a
//! `Snapshot`. Deterministic: the same pings and parameters give the same snapshot (timings
//! aside), whatever happened before a `reset`. Geometry (points, fits, clusters, walls, target
//! with `switch_margin_m = 0`) depends only on the buffered pings and the parameters, so
//! extracting once per scan gives what extracting after every ping gives at that ping; wall ids
//! depend on which extractions ran (they are matched from one extraction to the next).

use std::time::Instant;

use super::clustering;
use super::ground_frame::{self, GroundFrame};
use super::line_fit::{Line, PolarPoint};
use super::merge;
use super::params::{Params, ParamsError};
use super::refit::{self, RefitScratch, SegmentRule};
use super::scan_buffer::{self, Coverage, Look, ScanBuffer};
use super::snapshot::{Snapshot, StageTimings};
use super::target;
use super::wall_filter::{self, WallHit};
use super::window_fit::{SeqPoint, WindowFit};
use crate::geom::{global_bearing, wrap180};

mod fits;
mod guarded;
mod motion_track;
mod owners;
mod points;

use owners::{FitCache, IdTracking, MotionTrack, PointStore, RefitCache, Scratch, StepEstimate};

/// One ping as the engine needs it; sources convert their device messages into this.
#[derive(Debug, Clone, Copy)]
pub struct PingIn<'a> {
    /// Receive time (s, any epoch, increasing).
    pub time_s: f64,
    /// Head angle θs (deg, clockwise from the vehicle's forward axis).
    pub head_angle_deg: f64,
    /// Vehicle heading ψ (deg, compass, clockwise from north).
    pub heading_deg: f64,
    /// Range of one bin (m); bin k is at k × bin_length.
    pub bin_length_m: f64,
    /// Intensities 0–255, bin 0 first.
    pub intensities: &'a [u8],
    /// The sonar's step between pings, when it reports one (deg).
    pub step_deg: Option<f64>,
    /// The vehicle's position in a ground-fixed frame (north, east; m), when a navigation
    /// source gives one: wall points are then kept where they are on the ground
    /// ([`super::ground_frame`]). `None`: the latest known position (none: the vehicle stands
    /// still, as the paper assumes).
    pub position_ne: Option<[f64; 2]>,
}

impl PingIn<'_> {
    /// True when the engine takes this ping in: time, angles and bin length are finite numbers
    /// and the bin length is positive (else [`PingRejected::NotFinite`]).
    pub fn is_valid(&self) -> bool {
        self.time_s.is_finite()
            && self.head_angle_deg.is_finite()
            && self.heading_deg.is_finite()
            && self.bin_length_m.is_finite()
            && self.bin_length_m > 0.0
            && self
                .position_ne
                .is_none_or(|p| p[0].is_finite() && p[1].is_finite())
    }

    /// Its global bearing under a mounting offset (deg, [0, 360)).
    pub fn bearing_deg(&self, mount_offset_deg: f64) -> f64 {
        global_bearing(self.heading_deg, self.head_angle_deg, mount_offset_deg)
    }
}

/// Why a ping was not taken in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PingRejected {
    /// Time, angle, heading, position or bin length is not a finite number (or bin length ≤ 0).
    NotFinite,
}

/// A usable step: finite, positive, at most 90°.
fn valid_step(s: f64) -> Option<f64> {
    (s.is_finite() && s > 0.0 && s <= 90.0).then_some(s)
}

/// The step a head angle change suggests (deg), when it looks like one step.
fn step_from_heads(prev: f64, next: f64) -> Option<f64> {
    let d = wrap180(next - prev).abs();
    (d > 1e-6 && d <= 10.0).then_some(d)
}

/// The wall-extraction pipeline with its scan buffer, made of owners (`owners.rs`), each with
/// its invariant: the step estimate, the wall points, the window fits, the refits, the wall ids,
/// the motion from the sweep and the stages' scratch, beside the parameters, the buffer, the
/// snapshot and the guard.
#[derive(Debug, Clone)]
pub struct Engine {
    params: Params,
    buffer: ScanBuffer,
    step: StepEstimate,
    points: PointStore,
    fits: FitCache,
    refits: RefitCache,
    ids: IdTracking,
    motion: MotionTrack,
    scratch: Scratch,
    snapshot: Snapshot,
    /// The set to go back to when a stage fails, and the faults not yet taken.
    guard: super::guard::Guard,
}

/// A buffer entry's wall: Algorithm 1's hit, its point about the anchor, and the ping's global
/// bearing (where windows look for it, which is not the point's bearing about the anchor when
/// the vehicle has moved).
#[derive(Debug, Clone, Copy, PartialEq)]
struct EntryHit {
    hit: WallHit,
    point: PolarPoint,
    bearing_deg: f64,
    /// Where the vehicle was at the ping, relative to the anchor (m).
    from_ne: [f64; 2],
}

impl EntryHit {
    /// Algorithm 1's `hit` on the buffered ping `s`, placed about `anchor`.
    fn placed(hit: WallHit, s: &scan_buffer::BufferedPing, anchor: [f64; 2]) -> Self {
        let from_ne = [s.position_ne[0] - anchor[0], s.position_ne[1] - anchor[1]];
        Self {
            hit,
            point: ground_frame::place(hit.range_m, s.bearing_deg, from_ne),
            bearing_deg: s.bearing_deg,
            from_ne,
        }
    }
}

/// One cluster refit kept for the next refresh.
#[derive(Debug, Clone)]
struct CachedRefit {
    /// Generations of the cluster's windows, in fit order, then its centre's: the same windows
    /// unrefitted hold the same points, so their union refits to the same wall from the same
    /// seed.
    key: Vec<u64>,
    /// The wall, its `members` as buffer entries instead of positions.
    wall: Option<super::refit::Wall>,
}

impl Engine {
    /// An engine with an empty scan buffer.
    pub fn new(params: Params) -> Result<Self, ParamsError> {
        params.validate()?;
        let step = params
            .buffer
            .step_deg
            .unwrap_or(params.buffer.fallback_step_deg);
        let snapshot = Snapshot {
            step_deg: step,
            ..Snapshot::default()
        };
        Ok(Self {
            params,
            buffer: ScanBuffer::new(),
            step: StepEstimate::default(),
            points: PointStore::default(),
            fits: FitCache::new(step),
            refits: RefitCache::default(),
            ids: IdTracking::default(),
            motion: MotionTrack::default(),
            scratch: Scratch::default(),
            snapshot,
            guard: Default::default(),
        })
    }

    /// The parameters in force.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The latest snapshot.
    pub fn snapshot(&self) -> &Snapshot {
        &self.snapshot
    }

    /// Gives the walls of the last extraction the ids another run of the same parameters gave
    /// them (the console numbers walls as its canonical run did, wherever it seeks); the
    /// target follows its wall. The tracker keeps its own ids for the next extraction.
    pub fn set_wall_ids(&mut self, ids: &[u64]) {
        for (w, &id) in self.snapshot.walls.iter_mut().zip(ids) {
            w.id = id;
        }
        if let Some(t) = self.snapshot.target.as_mut()
            && let Some(w) = self.snapshot.walls.get(t.wall)
        {
            t.id = w.id;
        }
    }

    /// The scan buffer, for views that show raw profiles (the A-scan inspector).
    pub fn buffer(&self) -> &ScanBuffer {
        &self.buffer
    }

    /// The wall points of the latest refresh in bearing order, as windows saw them (with the
    /// beam's advance per ping), for checking the incremental fits against a full refit.
    pub fn point_sequence(&self) -> &[SeqPoint] {
        &self.points.seq
    }

    /// The nominal step between pings in force (deg): the parameter, else what the sonar
    /// reports, else what its head angles show, else the fallback.
    pub fn step_deg(&self) -> f64 {
        let b = &self.params.buffer;
        b.step_deg
            .or(self.step.reported)
            .or(self.step.estimated)
            .unwrap_or(b.fallback_step_deg)
    }

    /// The global bearing of a ping under the current mount offset (deg, [0, 360)).
    pub fn bearing_of(&self, ping: &PingIn) -> f64 {
        ping.bearing_deg(self.params.buffer.mount_offset_deg)
    }

    /// Every window is refitted and every cluster refitted at the next refresh (the points
    /// moved about a new anchor, the parameters changed, a reset): the one way the fit and refit
    /// caches are invalidated.
    fn invalidate_fits(&mut self) {
        self.fits.invalidate();
        self.refits.clear();
    }

    /// Forgets every ping and every wall id, as after a seek or a new source.
    pub fn reset(&mut self) {
        self.buffer.clear();
        self.step.clear();
        self.points.hits.clear();
        self.points.frame = GroundFrame::default();
        self.ids.reset();
        self.motion.clear();
        self.fits.cache.clear();
        self.fits.arc.clear();
        self.points.changed.clear();
        self.points.touched.clear();
        self.invalidate_fits();
        self.snapshot = Snapshot::default();
        self.snapshot.step_deg = self.step_deg();
    }

    /// Takes in one ping and re-extracts the scan: [`Engine::insert`] then [`Engine::refresh`].
    pub fn push(&mut self, ping: &PingIn) -> Result<&Snapshot, PingRejected> {
        self.insert(ping)?;
        Ok(self.refresh())
    }

    /// Takes in one ping without re-extracting (stages 1–2): for batch extraction once per scan
    /// and for loading a scan at once after a seek.
    pub fn insert(&mut self, ping: &PingIn) -> Result<(), PingRejected> {
        self.insert_with(ping, None, None)
    }

    /// As [`Engine::insert`], with Algorithm 1 already run on this ping's profile (by a reading
    /// thread, say): the result is used when it was found with the filter settings in force,
    /// else Algorithm 1 runs again. The snapshot is the same either way.
    pub fn insert_detected(
        &mut self,
        ping: &PingIn,
        detected: &wall_filter::Detected,
    ) -> Result<(), PingRejected> {
        let hit = (detected.filter == self.params.filter).then_some(detected.hit);
        self.insert_with(ping, hit, None)
    }

    /// As [`Engine::insert_detected`], moving the profile in from `profile` instead of copying
    /// `ping.intensities` (which it does not read): afterwards `profile` holds the allocation
    /// of a profile the buffer dropped, its contents unspecified. Batch extraction uses it so
    /// that the extracting thread never touches the bytes another thread decoded.
    pub fn insert_detected_owned(
        &mut self,
        ping: &PingIn,
        profile: &mut Vec<u8>,
        detected: &wall_filter::Detected,
    ) -> Result<(), PingRejected> {
        let hit = (detected.filter == self.params.filter).then_some(detected.hit);
        self.insert_with(ping, hit, Some(profile))
    }

    fn insert_with(
        &mut self,
        ping: &PingIn,
        hit: Option<Option<WallHit>>,
        profile: Option<&mut Vec<u8>>,
    ) -> Result<(), PingRejected> {
        if !ping.is_valid() {
            return Err(PingRejected::NotFinite);
        }
        self.guarded(|e| e.insert_stages(ping, hit, profile));
        Ok(())
    }

    /// Stages 1–2 for a valid ping: the buffer, Algorithm 1 (unless `hit` gives its result).
    fn insert_stages(
        &mut self,
        ping: &PingIn,
        hit: Option<Option<WallHit>>,
        profile: Option<&mut Vec<u8>>,
    ) {
        if let Some(s) = ping.step_deg.and_then(valid_step) {
            self.step.reported = Some(s);
        }
        if let Some(prev) = self.step.last_head
            && let Some(s) = step_from_heads(prev, ping.head_angle_deg)
        {
            self.step.estimated = Some(s);
        }
        self.step.last_head = Some(ping.head_angle_deg);
        let step = self.step_deg();
        let given = self.track_position(ping.time_s, ping.position_ne);
        let position_ne = self.points.frame.position_of(given);
        if given.is_some() || self.points.frame.position.is_some() {
            self.points.frame.position = Some(position_ne);
        }
        let look = Look {
            time_s: ping.time_s,
            bearing_deg: self.bearing_of(ping),
            head_angle_deg: ping.head_angle_deg,
            heading_deg: ping.heading_deg,
            position_ne,
            bin_length_m: ping.bin_length_m,
            ping: self.snapshot.pings,
        };
        let mut removed = std::mem::take(&mut self.points.removed);
        removed.clear();
        let id = match profile {
            Some(v) => self.buffer.insert_swap(&look, v, step, &mut removed),
            None => self
                .buffer
                .insert(&look, ping.intensities, step, &mut removed),
        };
        if let Some(age) = self.params.buffer.max_age_s {
            self.buffer.expire(ping.time_s, age, &mut removed);
        }
        for &(r, _) in &removed {
            self.forget(r);
        }
        self.points.removed = removed;
        self.size_entry_state();
        match hit {
            Some(hit) => self.set_hit(id, hit),
            None => {
                let t0 = Instant::now();
                self.refilter(id);
                self.points.filter_time += t0.elapsed();
            }
        }
        self.record_echo(id, ping.time_s);
        self.snapshot.pings += 1;
        self.snapshot.time_s = ping.time_s;
        self.snapshot.heading_deg = ping.heading_deg;
        self.snapshot.head_angle_deg = ping.head_angle_deg;
        self.snapshot.bearing_deg = look.bearing_deg;
        // The motion is solved at fixed pings, whatever the extraction cadence, so extracting
        // once per scan and after every ping agree.
        if self.motion_solve_due() {
            self.extract_stages();
            self.update_motion();
        }
    }

    /// Where a replay must start so that replaying pings `start..=last` leaves the buffer as
    /// continuous play leaves it after `last` (the seek path): far enough back that the arcs
    /// the later pings swept cover the whole circle, or the oldest ping still within
    /// `buffer.max_age_s`, or 0. `ping(j)` gives ping j.
    pub fn replay_start<'a>(&self, last: usize, ping: impl Fn(usize) -> PingIn<'a>) -> usize {
        let b = &self.params.buffer;
        let step_of = |prev: &PingIn, p: &PingIn| {
            b.step_deg
                .or(p.step_deg.and_then(valid_step))
                .or(step_from_heads(prev.head_angle_deg, p.head_angle_deg))
                .unwrap_or(b.fallback_step_deg)
        };
        let t_last = ping(last).time_s;
        let mut cov = Coverage::new();
        let mut added = 0usize;
        let mut j = last;
        while j > 0 {
            let (p, q) = (ping(j - 1), ping(j));
            if b.max_age_s.is_some_and(|a| q.time_s < t_last - a) {
                return j;
            }
            let (bp, bq) = (self.bearing_of(&p), self.bearing_of(&q));
            if let Some(d) = scan_buffer::link(bp, p.time_s, bq, q.time_s, step_of(&p, &q)) {
                cov.add(bp, d);
                added += 1;
                if added.is_multiple_of(16) && cov.complete() {
                    return j - 1;
                }
            }
            j -= 1;
        }
        0
    }

    /// Rebuilds the scan from `pings` (ping number, ping) in time order and extracts once, as
    /// if `total` pings had been played: the seek path, with the pings from
    /// [`Engine::replay_start`] on.
    pub fn load_scan(&mut self, pings: &[(u64, PingIn)], total: u64) -> &Snapshot {
        self.reset();
        for (number, p) in pings {
            self.snapshot.pings = *number;
            let _ = self.insert(p);
        }
        self.snapshot.pings = total;
        self.refresh()
    }

    /// Replaces the parameters and re-extracts the buffered scan at once, re-running Algorithm 1
    /// on every buffered profile when a filter setting changed. A new mount offset re-inserts
    /// the buffered pings at their new bearings, oldest first. Wall ids carry over.
    pub fn set_params(&mut self, params: Params) -> Result<&Snapshot, ParamsError> {
        params.validate()?;
        if params != self.params {
            self.guard.previous = Some(self.params.clone());
        }
        self.guard.off = false;
        self.guarded(|e| e.apply_params(params));
        Ok(&self.snapshot)
    }

    /// [`Engine::set_params`] on a valid set.
    fn apply_params(&mut self, params: Params) {
        let refilter = params.filter != self.params.filter;
        let regeometry = params.buffer != self.params.buffer;
        let still = !params.motion.source.uses_sweep() && self.params.motion.source.uses_sweep();
        self.params = params;
        let t0 = Instant::now();
        if regeometry {
            self.rebuild();
        } else if refilter {
            self.refilter_all();
        }
        if still {
            self.stop_sweep_motion();
        } else if regeometry || refilter {
            self.rebuild_echoes();
        }
        self.invalidate_fits();
        self.points.filter_time += t0.elapsed();
        self.refresh_stages();
    }

    /// Re-runs every stage from the buffered raw profiles: what a filter change costs.
    pub fn reprocess(&mut self) -> &Snapshot {
        let t0 = Instant::now();
        self.refilter_all();
        self.invalidate_fits();
        self.points.filter_time += t0.elapsed();
        self.refresh()
    }

    /// Per-entry state sized to the buffer's ids.
    fn size_entry_state(&mut self) {
        let n = self.buffer.capacity();
        if self.points.hits.len() < n {
            self.points.hits.resize(n, None);
            self.fits.cache.resize(n, None);
            self.fits.arc.resize(n, None);
            self.fits.generation.resize(n, 0);
        }
    }

    /// An entry left the buffer.
    fn forget(&mut self, id: usize) {
        if let Some(Some(h)) = self.points.hits.get(id) {
            self.points.changed.push(h.bearing_deg);
            self.points.touched.push(id);
        }
        if let Some(h) = self.points.hits.get_mut(id) {
            *h = None;
        }
        if let Some(f) = self.fits.cache.get_mut(id) {
            *f = None;
        }
        if let Some(a) = self.fits.arc.get_mut(id) {
            *a = None;
        }
    }

    /// New buffer geometry (mount offset or step): re-inserts the buffered pings in time order.
    fn rebuild(&mut self) {
        let old = std::mem::take(&mut self.buffer);
        let offset = self.params.buffer.mount_offset_deg;
        let pings = self.snapshot.pings;
        self.points.hits.clear();
        self.fits.cache.clear();
        self.fits.arc.clear();
        self.points.changed.clear();
        let step = self.step_deg();
        let mut removed = Vec::new();
        for p in old.in_time_order() {
            let look = Look {
                time_s: p.time_s,
                bearing_deg: global_bearing(p.heading_deg, p.head_angle_deg, offset),
                head_angle_deg: p.head_angle_deg,
                heading_deg: p.heading_deg,
                position_ne: p.position_ne,
                bin_length_m: p.bin_length_m,
                ping: p.ping,
            };
            removed.clear();
            self.buffer
                .insert(&look, &p.intensities, step, &mut removed);
            for &(r, _) in &removed {
                self.forget(r);
            }
            self.size_entry_state();
        }
        self.snapshot.pings = pings;
        self.refilter_all();
    }

    fn refilter_all(&mut self) {
        self.size_entry_state();
        for k in 0..self.buffer.capacity() {
            self.refilter(k);
        }
    }

    /// Algorithm 1 on entry k's profile; records where the wall point changed.
    fn refilter(&mut self, k: usize) {
        let hit = self
            .buffer
            .get(k)
            .and_then(|s| wall_filter::detect(&s.intensities, s.bin_length_m, &self.params.filter));
        self.set_hit(k, hit);
    }

    /// Entry k's wall bin (or none), placed at the bearing the buffer keeps for it; records
    /// where the wall point changed.
    fn set_hit(&mut self, k: usize, hit: Option<WallHit>) {
        let anchor = self.points.frame.anchor;
        let new = hit
            .zip(self.buffer.get(k))
            .map(|(h, s)| EntryHit::placed(h, s, anchor));
        let Some(slot) = self.points.hits.get_mut(k) else {
            return;
        };
        if *slot != new {
            if let Some(h) = slot.as_ref().or(new.as_ref()) {
                self.points.changed.push(h.bearing_deg);
            }
            *slot = new;
            self.points.touched.push(k);
        }
    }

    /// Moves the anchor to the grid cell of the vehicle's latest position; when it moved, every
    /// wall point is placed afresh about it (a full re-extraction, as after a filter change)
    /// and the tracker's walls are kept as the vehicle sees them.
    fn follow_vehicle(&mut self) {
        let Some(position) = self.points.frame.position else {
            return;
        };
        let anchor = GroundFrame::anchor_for(position);
        if anchor == self.points.frame.anchor {
            return;
        }
        self.points.frame.anchor = anchor;
        for k in 0..self.points.hits.len() {
            let Some(s) = self.buffer.get(k) else {
                continue;
            };
            if let Some(Some(h)) = self.points.hits.get_mut(k) {
                *h = EntryHit::placed(h.hit, s, anchor);
            }
        }
        self.invalidate_fits();
    }

    /// The walls, refitted about the anchor, as the vehicle sees them now, each with its age;
    /// the tracker's walls moved with the vehicle first, so ids follow the walls, not the
    /// vehicle.
    fn present_walls(&mut self) {
        let snap = &mut self.snapshot;
        for w in &mut snap.walls {
            let newest = w
                .members
                .iter()
                .filter_map(|&m| snap.points.get(m))
                .map(|p| p.time_s)
                .fold(f64::NEG_INFINITY, f64::max);
            w.age_s = if newest.is_finite() {
                (snap.time_s - newest).max(0.0)
            } else {
                0.0
            };
        }
        let origin = self.points.frame.origin_from_vehicle();
        if origin != [0.0; 2] {
            for w in &mut snap.walls {
                ground_frame::shift_wall(w, origin, &self.points.seq);
            }
        }
        let position = self.points.frame.position.unwrap_or([0.0; 2]);
        let moved = [self.ids.at[0] - position[0], self.ids.at[1] - position[1]];
        if moved != [0.0; 2] {
            self.ids.tracker.shift(moved);
        }
        self.ids.at = position;
        snap.position_ne = self.points.frame.position;
        snap.origin_ne = origin;
    }

    /// Stages 3–7 over the current wall points, with the motion from the sweep as the last
    /// solve left it (unguarded: [`Engine::refresh`] catches a failure).
    fn refresh_stages(&mut self) -> &Snapshot {
        self.extract_stages();
        self.snapshot.motion_source = self.motion.source;
        self.snapshot.motion = self.motion.estimate;
        &self.snapshot
    }

    /// Stages 3–7 over the current wall points.
    fn extract_stages(&mut self) {
        let t0 = Instant::now();
        let filter = std::mem::take(&mut self.points.filter_time);
        self.follow_vehicle();
        self.collect_points();

        let t1 = Instant::now();
        self.update_fits();
        self.snapshot.step_deg = self.fits.step;

        let t2 = Instant::now();
        if !self.patch_lines() {
            self.list_lines();
        }
        let p = &self.params;
        let snap = &mut self.snapshot;
        clustering::cluster(
            &self.fits.lines,
            &p.cluster,
            &mut self.scratch.cluster,
            &mut snap.clusters,
            &mut self.scratch.labels,
        );
        // Re-index clusters from accepted lines to fits.
        snap.fit_cluster.clear();
        snap.fit_cluster.resize(snap.fits.len(), None);
        for (line_idx, label) in self.scratch.labels.iter().enumerate() {
            snap.fit_cluster[self.fits.accepted[line_idx]] = *label;
        }
        for c in &mut snap.clusters {
            c.center = self.fits.accepted[c.center];
            for m in &mut c.members {
                *m = self.fits.accepted[*m];
            }
        }

        let t3 = Instant::now();
        snap.walls.clear();
        let rule = SegmentRule {
            step_deg: self.fits.step,
            gap_factor: p.fit.gap_factor,
            min_gap_deg: p.fit.window_deg / 2.0,
        };
        let n = self.points.seq.len();
        let mut previous = std::mem::take(&mut self.refits.entries);
        for (ci, c) in snap.clusters.iter().enumerate() {
            if c.members.len() < p.cluster.min_members {
                continue;
            }
            self.refits.key.clear();
            self.refits
                .key
                .extend(c.members.iter().map(|&m| self.fits.gens[m]));
            // The centre seeds the trimming, so it is part of what the refit depends on.
            self.refits.key.push(self.fits.gens[c.center]);
            let seq = &self.points.seq;
            let fits = &snap.fits;
            let mut refit_fresh = || {
                fresh_refit(
                    seq,
                    c.members.iter().map(|&m| (self.fits.pos[m], &fits[m])),
                    n,
                    (ci, &c.center_line),
                    p,
                    &rule,
                    &mut self.scratch.refit,
                    &mut self.scratch.union,
                )
            };
            let (wall, key) = match previous.iter().position(|e| e.key == self.refits.key) {
                Some(i) => {
                    let cached = previous.swap_remove(i);
                    let wall = cached.wall.clone().map(|mut w| {
                        for m in &mut w.members {
                            *m = self.points.pos_of[*m];
                        }
                        w.cluster = ci;
                        w
                    });
                    // The cache's invariant: the same windows (the key) refit to the same wall.
                    #[cfg(debug_assertions)]
                    if wall != refit_fresh() {
                        guarded::invariant_broken(format!(
                            "refit cache: cluster {ci} differs from its refit"
                        ));
                    }
                    self.refits.entries.push(cached);
                    (wall, None)
                }
                None => (refit_fresh(), Some(self.refits.key.clone())),
            };
            if let Some(key) = key {
                let as_entries = wall.clone().map(|mut w| {
                    for m in &mut w.members {
                        *m = seq[*m].entry;
                    }
                    w
                });
                self.refits.entries.push(CachedRefit {
                    key,
                    wall: as_entries,
                });
            }
            if let Some(w) = wall {
                snap.walls.push(w);
            }
        }
        merge::merge_walls(
            &mut snap.walls,
            &self.points.seq,
            p.fit.method,
            &p.refit,
            &rule,
            &p.merge,
            &mut self.scratch.refit,
            &mut self.scratch.union,
        );
        let min_span = p.refit.min_span_deg;
        let min_length = p.refit.min_length_m;
        snap.walls
            .retain(|w| refit::span_deg(w) >= min_span && refit::length_m(w) >= min_length);
        merge::drop_explained(
            &mut snap.walls,
            &self.points.seq,
            &p.merge,
            p.fit.window_deg / 2.0,
        );
        self.present_walls();
        let (p, snap) = (&self.params, &mut self.snapshot);
        self.ids
            .tracker
            .assign(&mut snap.walls, snap.time_s, &p.track);

        let t4 = Instant::now();
        let previous = snap.target.map(|t| t.id);
        snap.target = target::select(&snap.walls, snap.heading_deg, &p.target, previous);
        let t5 = Instant::now();
        snap.timings = StageTimings {
            filter,
            fits: t2 - t1,
            clustering: t3 - t2,
            refit: t4 - t3,
            target: t5 - t4,
            total: filter + (t5 - t0),
        };
    }
}

/// The refit of one cluster from scratch: the union of its windows' points (`members`: each
/// window's sequence position and fit), refitted with the centre line `(cluster, centre)` as
/// the trimming's seed.
#[allow(clippy::too_many_arguments)]
fn fresh_refit<'a>(
    seq: &[SeqPoint],
    members: impl Iterator<Item = (usize, &'a WindowFit)>,
    n: usize,
    (cluster, centre): (usize, &Line),
    p: &Params,
    rule: &SegmentRule,
    scratch: &mut RefitScratch,
    union: &mut Vec<usize>,
) -> Option<super::refit::Wall> {
    refit::union_of_windows(members, n, scratch, union);
    refit::refit_points(
        seq,
        union,
        p.fit.method,
        &p.refit,
        rule,
        cluster,
        Some(centre),
        scratch,
    )
}
