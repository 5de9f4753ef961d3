//! The `Engine`: takes pings one at a time, keeps the scan buffer, and runs the stages into a
//! `Snapshot`. Deterministic: the same pings and parameters give the same snapshot (timings
//! aside), whatever happened before a `reset`. Geometry (points, fits, clusters, walls, target
//! with `switch_margin_m = 0`) depends only on the buffered pings and the parameters, so
//! extracting once per scan gives what extracting after every ping gives at that ping; wall ids
//! depend on which extractions ran (they are matched from one extraction to the next).

use std::time::{Duration, Instant};

use super::clustering::{self, ClusterScratch};
use super::line_fit::{Line, PolarPoint};
use super::merge;
use super::params::{Params, ParamsError};
use super::refit::{self, RefitScratch, SegmentRule};
use super::scan_buffer::{self, Coverage, Look, ScanBuffer};
use super::snapshot::{Snapshot, StageTimings, WallPoint};
use super::target;
use super::track::WallTracker;
use super::wall_filter::{self, WallHit};
use super::window_fit::{self, FitScratch, SeqPoint, WindowFit};
use crate::geom::{global_bearing, wrap180, wrap360};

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
    }

    /// Its global bearing under a mounting offset (deg, [0, 360)).
    pub fn bearing_deg(&self, mount_offset_deg: f64) -> f64 {
        global_bearing(self.heading_deg, self.head_angle_deg, mount_offset_deg)
    }
}

/// Why a ping was not taken in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PingRejected {
    /// Time, angle, heading or bin length is not a finite number (or bin length ≤ 0).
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

/// The wall-extraction pipeline with its scan buffer.
#[derive(Debug, Clone)]
pub struct Engine {
    params: Params,
    buffer: ScanBuffer,
    /// The step the last ping reported.
    reported_step: Option<f64>,
    /// The step the last two head angles suggest.
    estimated_step: Option<f64>,
    last_head: Option<f64>,
    /// The step the cached fits were computed with.
    fitted_step: f64,
    /// Algorithm 1's result and the wall point, per buffer entry.
    hits: Vec<Option<(WallHit, PolarPoint)>>,
    /// Bearings where a wall point appeared or vanished since the last refresh.
    changed: Vec<f64>,
    all_dirty: bool,
    /// Window fit per centre entry, valid except near `changed`.
    fit_cache: Vec<Option<WindowFit>>,
    /// Per centre entry, the bearings its window looked at (`window_fit::examined_arc`), as
    /// the arc's start and clockwise length; a change outside them leaves the cached fit
    /// valid. `None`: any change may affect it.
    fit_arc: Vec<Option<(f64, f64)>>,
    /// Per centre entry, a number new each time its window is fitted: a window with the same
    /// number holds the same points as when it was fitted (a change in its examined arc refits
    /// it), so clusters of the same windows refit the same points.
    fit_gen: Vec<u64>,
    next_gen: u64,
    /// Generation of each snapshot fit.
    fit_gens: Vec<u64>,
    /// Buffer entry of each snapshot fit's centre.
    fit_entries: Vec<usize>,
    key: Vec<u64>,
    seq: Vec<SeqPoint>,
    /// Sequence position of each snapshot fit's centre.
    fit_pos: Vec<usize>,
    /// Per buffer entry, where its fit stood in the snapshot's list when the list was last
    /// built (valid while `fit_entries` there names the entry).
    fit_k: Vec<usize>,
    /// Entries refitted by the latest refresh.
    refitted: Vec<usize>,
    /// An upper bound of every window's examined arc (deg), exact after each pass over all
    /// windows: a window can see a changed bearing only if its centre lies this close to it.
    max_arc_deg: f64,
    /// No window has an open arc (`None`: it looked at nearly the whole sequence).
    arcs_closed: bool,
    /// True when the latest collection of points left every point where it was (a ping
    /// replaced entries in place), so the fit list keeps its order; `moved` names the entries.
    in_place: bool,
    moved: Vec<usize>,
    /// The fits rewritten in place by the latest refresh, with whether each was accepted
    /// before; valid when `fits_patched` (else the fit list was built afresh).
    fit_patches: Vec<(usize, bool)>,
    fits_patched: bool,
    removed: Vec<(usize, f64)>,
    tracker: WallTracker,
    /// Filter time spent since the last refresh.
    pending_filter: Duration,
    snapshot: Snapshot,
    fit_scratch: FitScratch,
    cluster_scratch: ClusterScratch,
    refit_scratch: RefitScratch,
    accepted: Vec<usize>,
    lines: Vec<Line>,
    labels: Vec<Option<usize>>,
    union: Vec<usize>,
    /// Sequence position of each buffer entry in the latest refresh (`usize::MAX`: no point).
    pos_of: Vec<usize>,
    /// Entries inserted, removed or given another wall point since the last refresh: the
    /// points of all others are as that refresh collected them.
    touched: Vec<usize>,
    /// Sequence positions to drop, scratch of [`Engine::collect_points`].
    drop_at: Vec<usize>,
    /// Refits of the previous refresh by the exact points they used, so a cluster over the very
    /// same points is not refitted again (exact: the refit depends on nothing else).
    refit_cache: Vec<CachedRefit>,
}

/// One cluster refit kept for the next refresh.
#[derive(Debug, Clone)]
struct CachedRefit {
    /// Generations of the cluster's windows, in fit order: the same windows unrefitted hold the
    /// same points, so their union refits to the same wall.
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
            reported_step: None,
            estimated_step: None,
            last_head: None,
            fitted_step: step,
            hits: Vec::new(),
            changed: Vec::new(),
            all_dirty: true,
            fit_cache: Vec::new(),
            fit_arc: Vec::new(),
            fit_gen: Vec::new(),
            next_gen: 0,
            fit_gens: Vec::new(),
            fit_entries: Vec::new(),
            key: Vec::new(),
            seq: Vec::new(),
            fit_pos: Vec::new(),
            fit_k: Vec::new(),
            refitted: Vec::new(),
            max_arc_deg: 360.0,
            arcs_closed: false,
            in_place: false,
            moved: Vec::new(),
            fit_patches: Vec::new(),
            fits_patched: false,
            removed: Vec::new(),
            tracker: WallTracker::new(),
            pending_filter: Duration::ZERO,
            snapshot,
            fit_scratch: FitScratch::default(),
            cluster_scratch: ClusterScratch::default(),
            refit_scratch: RefitScratch::default(),
            accepted: Vec::new(),
            lines: Vec::new(),
            labels: Vec::new(),
            union: Vec::new(),
            pos_of: Vec::new(),
            touched: Vec::new(),
            drop_at: Vec::new(),
            refit_cache: Vec::new(),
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

    /// The scan buffer, for views that show raw profiles (the A-scan inspector).
    pub fn buffer(&self) -> &ScanBuffer {
        &self.buffer
    }

    /// The wall points of the latest refresh in bearing order, as windows saw them (with the
    /// beam's advance per ping), for checking the incremental fits against a full refit.
    pub fn point_sequence(&self) -> &[SeqPoint] {
        &self.seq
    }

    /// The nominal step between pings in force (deg): the parameter, else what the sonar
    /// reports, else what its head angles show, else the fallback.
    pub fn step_deg(&self) -> f64 {
        let b = &self.params.buffer;
        b.step_deg
            .or(self.reported_step)
            .or(self.estimated_step)
            .unwrap_or(b.fallback_step_deg)
    }

    /// The global bearing of a ping under the current mount offset (deg, [0, 360)).
    pub fn bearing_of(&self, ping: &PingIn) -> f64 {
        ping.bearing_deg(self.params.buffer.mount_offset_deg)
    }

    /// Forgets every ping and every wall id, as after a seek or a new source.
    pub fn reset(&mut self) {
        self.buffer.clear();
        self.reported_step = None;
        self.estimated_step = None;
        self.last_head = None;
        self.hits.clear();
        self.fit_cache.clear();
        self.fit_arc.clear();
        self.changed.clear();
        self.touched.clear();
        self.all_dirty = true;
        self.refit_cache.clear();
        self.tracker.reset();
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
        if let Some(s) = ping.step_deg.and_then(valid_step) {
            self.reported_step = Some(s);
        }
        if let Some(prev) = self.last_head
            && let Some(s) = step_from_heads(prev, ping.head_angle_deg)
        {
            self.estimated_step = Some(s);
        }
        self.last_head = Some(ping.head_angle_deg);
        let step = self.step_deg();
        let look = Look {
            time_s: ping.time_s,
            bearing_deg: self.bearing_of(ping),
            head_angle_deg: ping.head_angle_deg,
            heading_deg: ping.heading_deg,
            bin_length_m: ping.bin_length_m,
            ping: self.snapshot.pings,
        };
        let mut removed = std::mem::take(&mut self.removed);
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
        self.removed = removed;
        self.size_entry_state();
        match hit {
            Some(hit) => self.set_hit(id, hit),
            None => {
                let t0 = Instant::now();
                self.refilter(id);
                self.pending_filter += t0.elapsed();
            }
        }
        self.snapshot.pings += 1;
        self.snapshot.time_s = ping.time_s;
        self.snapshot.heading_deg = ping.heading_deg;
        self.snapshot.head_angle_deg = ping.head_angle_deg;
        Ok(())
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
                if added % 16 == 0 && cov.complete() {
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
        let refilter = params.filter != self.params.filter;
        let regeometry = params.buffer != self.params.buffer;
        self.params = params;
        let t0 = Instant::now();
        if regeometry {
            self.rebuild();
        } else if refilter {
            self.refilter_all();
        }
        self.all_dirty = true;
        self.refit_cache.clear();
        self.pending_filter += t0.elapsed();
        Ok(self.refresh())
    }

    /// Re-runs every stage from the buffered raw profiles: what a filter change costs.
    pub fn reprocess(&mut self) -> &Snapshot {
        let t0 = Instant::now();
        self.refilter_all();
        self.all_dirty = true;
        self.refit_cache.clear();
        self.pending_filter += t0.elapsed();
        self.refresh()
    }

    /// Per-entry state sized to the buffer's ids.
    fn size_entry_state(&mut self) {
        let n = self.buffer.capacity();
        if self.hits.len() < n {
            self.hits.resize(n, None);
            self.fit_cache.resize(n, None);
            self.fit_arc.resize(n, None);
            self.fit_gen.resize(n, 0);
        }
    }

    /// An entry left the buffer.
    fn forget(&mut self, id: usize) {
        if let Some(Some((_, pt))) = self.hits.get(id) {
            self.changed.push(wrap360(pt.bearing_rad.to_degrees()));
            self.touched.push(id);
        }
        if let Some(h) = self.hits.get_mut(id) {
            *h = None;
        }
        if let Some(f) = self.fit_cache.get_mut(id) {
            *f = None;
        }
        if let Some(a) = self.fit_arc.get_mut(id) {
            *a = None;
        }
    }

    /// New buffer geometry (mount offset or step): re-inserts the buffered pings in time order.
    fn rebuild(&mut self) {
        let old = std::mem::take(&mut self.buffer);
        let offset = self.params.buffer.mount_offset_deg;
        let pings = self.snapshot.pings;
        self.hits.clear();
        self.fit_cache.clear();
        self.fit_arc.clear();
        self.changed.clear();
        let step = self.step_deg();
        let mut removed = Vec::new();
        for p in old.in_time_order() {
            let look = Look {
                time_s: p.time_s,
                bearing_deg: global_bearing(p.heading_deg, p.head_angle_deg, offset),
                head_angle_deg: p.head_angle_deg,
                heading_deg: p.heading_deg,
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
        let new = hit
            .zip(self.buffer.get(k))
            .map(|(h, s)| (h, PolarPoint::from_range_bearing(h.range_m, s.bearing_deg)));
        let Some(slot) = self.hits.get_mut(k) else {
            return;
        };
        if *slot != new {
            if let Some((_, p)) = slot.as_ref().or(new.as_ref()) {
                self.changed.push(wrap360(p.bearing_rad.to_degrees()));
            }
            *slot = new;
            self.touched.push(k);
        }
    }

    /// The wall points in bearing order, as windows see them: the previous refresh's with the
    /// touched entries taken out and put back where they now belong, or all afresh after a
    /// parameter change or when many changed. Either way the same sequence.
    fn collect_points(&mut self) {
        let cap = self.buffer.capacity();
        self.in_place = false;
        let incremental = !self.all_dirty
            && self.pos_of.len() == cap
            && self.touched.len() <= self.seq.len() / 8 + 4;
        if incremental {
            self.update_points();
        } else {
            self.rebuild_points();
        }
        self.touched.clear();
        self.snapshot.buffered = self.buffer.len();
    }

    /// The sequence point and wall point of a buffer entry, if it has a wall point.
    fn point_of(&self, id: usize) -> Option<(SeqPoint, WallPoint)> {
        let (Some(Some((h, pt))), Some(s)) = (self.hits.get(id), self.buffer.get(id)) else {
            return None;
        };
        let seq = SeqPoint {
            entry: id,
            bearing_deg: s.bearing_deg,
            spacing_deg: s.spacing_deg,
            ping: s.ping,
            point: *pt,
        };
        let wall = WallPoint {
            entry: id,
            bearing_deg: s.bearing_deg,
            range_m: h.range_m,
            north: pt.north,
            east: pt.east,
            bin: h.bin,
            intensity: h.intensity,
            time_s: s.time_s,
            ping: s.ping,
        };
        Some((seq, wall))
    }

    /// Every point afresh, in the buffer's bearing order.
    fn rebuild_points(&mut self) {
        self.snapshot.points.clear();
        self.seq.clear();
        self.pos_of.clear();
        self.pos_of.resize(self.buffer.capacity(), usize::MAX);
        for i in 0..self.buffer.ordered().len() {
            let id = self.buffer.ordered()[i];
            if let Some((sp, wp)) = self.point_of(id) {
                self.pos_of[id] = self.seq.len();
                self.seq.push(sp);
                self.snapshot.points.push(wp);
            }
        }
    }

    /// The touched entries out of the sequence, then back in at their place by (bearing, entry),
    /// the buffer's own order.
    fn update_points(&mut self) {
        self.drop_at.clear();
        let mut touched = std::mem::take(&mut self.touched);
        touched.sort_unstable();
        touched.dedup();
        if touched.iter().all(|&id| self.pos_of[id] != usize::MAX)
            && let Some(in_place) = self.move_points(&touched)
        {
            self.in_place = in_place;
            self.moved.clear();
            self.moved.extend_from_slice(&touched);
            self.touched = touched;
            return;
        }
        for &id in &touched {
            if self.pos_of[id] != usize::MAX {
                self.drop_at.push(self.pos_of[id]);
            }
        }
        self.drop_at.sort_unstable();
        for &at in self.drop_at.iter().rev() {
            self.seq.remove(at);
            self.snapshot.points.remove(at);
        }
        for &id in &touched {
            let Some((sp, wp)) = self.point_of(id) else {
                continue;
            };
            let key = (sp.bearing_deg, id);
            let at = self.seq.partition_point(|q| (q.bearing_deg, q.entry) < key);
            self.seq.insert(at, sp);
            self.snapshot.points.insert(at, wp);
        }
        self.touched = touched;
        self.pos_of.fill(usize::MAX);
        for (i, sp) in self.seq.iter().enumerate() {
            self.pos_of[sp.entry] = i;
        }
    }

    /// The common case of [`Self::update_points`]: every touched entry was in the sequence and
    /// still has a point (a ping replaced an entry that keeps its id). Each moves to its new
    /// place by rotating only the points between the old and the new place, instead of two
    /// shifts of everything after them. `None`, with nothing changed, when an entry lost its
    /// point; else whether every point kept its place.
    fn move_points(&mut self, touched: &[usize]) -> Option<bool> {
        if touched.iter().any(|&id| self.point_of(id).is_none()) {
            return None;
        }
        let mut in_place = true;
        for &id in touched {
            let Some((sp, wp)) = self.point_of(id) else {
                continue;
            };
            let old = self.pos_of[id];
            let key = (sp.bearing_deg, id);
            // The old point still stands at `old`, in order, so the predicate is monotone;
            // without it the place is one less when it came before.
            let p = self.seq.partition_point(|q| (q.bearing_deg, q.entry) < key);
            let at = if p > old { p - 1 } else { p };
            let (lo, hi) = (old.min(at), old.max(at));
            in_place &= at == old;
            if at < old {
                self.seq[lo..=hi].rotate_right(1);
                self.snapshot.points[lo..=hi].rotate_right(1);
            } else if at > old {
                self.seq[lo..=hi].rotate_left(1);
                self.snapshot.points[lo..=hi].rotate_left(1);
            }
            self.seq[at] = sp;
            self.snapshot.points[at] = wp;
            for i in lo..=hi {
                self.pos_of[self.seq[i].entry] = i;
            }
        }
        Some(in_place)
    }

    /// Refits the windows that a change of points since the last refresh can have reached (all
    /// after a parameter or step change): a window is refitted when a changed bearing lies in
    /// the arc it looked at to find its extent ([`window_fit::examined_arc`]); a change outside
    /// that arc cannot alter what it found, so this equals a full refit.
    fn update_fits(&mut self) {
        let step = self.step_deg();
        if step != self.fitted_step {
            self.all_dirty = true;
            self.fitted_step = step;
        }
        let reach = window_fit::reach_deg(&self.params.fit) + 1e-6;
        let all = self.all_dirty || 2.0 * reach * self.changed.len() as f64 >= 360.0;
        self.refit_dirty(all, step);
        self.fits_patched = !all && self.in_place && self.patch_fit_list();
        if !self.fits_patched {
            self.list_fits();
        }
        self.changed.clear();
        self.all_dirty = false;
    }

    /// Refits every window a change can have reached (all of them when `all`), noting which.
    /// When every arc is closed and shorter than a half circle, only the centres within
    /// `max_arc_deg` of a changed bearing are looked at; else every centre, which also makes
    /// the bound exact again.
    fn refit_dirty(&mut self, all: bool, step: f64) {
        let stride = window_fit::centre_stride(&self.params.fit, step);
        self.refitted.clear();
        let n = self.seq.len();
        if !all && self.arcs_closed && self.max_arc_deg < 180.0 {
            let first_new = self.next_gen;
            // A hair wider than the bound, for the rounding of the bearings' differences.
            let s = self.max_arc_deg + 1e-6;
            for i in 0..self.changed.len() {
                let x = self.changed[i];
                let from = |b: f64| self.seq.partition_point(|q| q.bearing_deg < b);
                let to = |b: f64| self.seq.partition_point(|q| q.bearing_deg <= b);
                let ranges = if x - s < 0.0 {
                    [from(x - s + 360.0)..n, 0..to(x + s)]
                } else if x + s >= 360.0 {
                    [from(x - s)..n, 0..to(x + s - 360.0)]
                } else {
                    [from(x - s)..to(x + s), 0..0]
                };
                for c in ranges.into_iter().flatten() {
                    let sp = &self.seq[c];
                    // A window refitted for an earlier changed bearing is up to date.
                    if window_fit::is_centre(sp, stride)
                        && self.fit_gen[sp.entry] <= first_new
                        && self.is_dirty(sp.entry)
                    {
                        self.refit_window(c, step);
                    }
                }
            }
            return;
        }
        let (mut max_arc, mut closed) = (0.0f64, true);
        for c in 0..n {
            let sp = &self.seq[c];
            let entry = sp.entry;
            if !window_fit::is_centre(sp, stride) {
                // Never a window here; an entry that was a centre under other settings is
                // cleared by the full refit those settings caused.
                if all {
                    self.fit_cache[entry] = None;
                    self.fit_arc[entry] = None;
                }
                continue;
            }
            if all || self.is_dirty(entry) {
                self.refit_window(c, step);
            }
            match self.fit_arc[entry] {
                Some((_, span)) => max_arc = max_arc.max(span),
                None => closed = false,
            }
        }
        self.max_arc_deg = max_arc;
        self.arcs_closed = closed;
    }

    /// Whether a changed bearing lies in the arc the entry's window examined.
    fn is_dirty(&self, entry: usize) -> bool {
        match self.fit_arc[entry] {
            None => true,
            Some((from, span)) => self.changed.iter().any(|&x| wrap360(x - from) <= span),
        }
    }

    /// Fits the window centred at sequence position `c` afresh, with a new generation, and
    /// widens the arc bound to its arc.
    fn refit_window(&mut self, c: usize, step: f64) {
        let p = &self.params;
        let entry = self.seq[c].entry;
        let extent = window_fit::window_extent(&self.seq, c, &p.fit, step);
        let arc = window_fit::examined_arc(&self.seq, c, extent)
            .map(|(from, to)| (from, wrap360(to - from) + 1e-9));
        match arc {
            Some((_, span)) => self.max_arc_deg = self.max_arc_deg.max(span),
            None => self.arcs_closed = false,
        }
        self.fit_arc[entry] = arc;
        self.next_gen += 1;
        self.fit_gen[entry] = self.next_gen;
        self.fit_cache[entry] = window_fit::fit_window_with_extent(
            &self.seq,
            c,
            extent,
            &p.fit,
            &p.outlier,
            &mut self.fit_scratch,
        );
        self.refitted.push(entry);
    }

    /// Where an entry's fit stands in the snapshot's list, if it is listed.
    fn listed_at(&self, entry: usize) -> Option<usize> {
        let k = *self.fit_k.get(entry)?;
        (self.fit_entries.get(k) == Some(&entry)).then_some(k)
    }

    /// Rewrites the refitted windows' fits where they stand in the snapshot's list, when the
    /// list keeps its order and members: every point kept its place and every moved or
    /// refitted entry has a fit exactly when it was listed. `false`, with nothing changed,
    /// otherwise.
    fn patch_fit_list(&mut self) -> bool {
        let consistent = |e: &usize| self.listed_at(*e).is_some() == self.fit_cache[*e].is_some();
        if !self.moved.iter().all(consistent) || !self.refitted.iter().all(consistent) {
            return false;
        }
        self.fit_patches.clear();
        for &e in &self.refitted {
            let (Some(k), Some(f)) = (self.listed_at(e), &self.fit_cache[e]) else {
                continue;
            };
            self.fit_patches
                .push((k, self.snapshot.fits[k].rejected.is_none()));
            self.snapshot.fits[k] = *f;
            self.fit_gens[k] = self.fit_gen[e];
        }
        true
    }

    /// The snapshot's fits listed afresh, in sequence order. Fits are rewritten only where the
    /// entry or its fit (its generation) differs from the previous list: a ping usually
    /// replaces one entry by one that takes its id, so nearly every fit stays where it was.
    fn list_fits(&mut self) {
        let cap = self.fit_cache.len();
        if self.fit_k.len() < cap {
            self.fit_k.resize(cap, usize::MAX);
        }
        let kept = (self.snapshot.fits.len())
            .min(self.fit_entries.len())
            .min(self.fit_gens.len());
        let mut k = 0;
        self.fit_pos.clear();
        for c in 0..self.seq.len() {
            let entry = self.seq[c].entry;
            let Some(f) = &self.fit_cache[entry] else {
                continue;
            };
            let generation = self.fit_gen[entry];
            let snap = &mut self.snapshot;
            if k < kept {
                if self.fit_entries[k] != entry || self.fit_gens[k] != generation {
                    snap.fits[k] = *f;
                    self.fit_entries[k] = entry;
                    self.fit_gens[k] = generation;
                }
            } else {
                snap.fits.truncate(k);
                self.fit_entries.truncate(k);
                self.fit_gens.truncate(k);
                snap.fits.push(*f);
                self.fit_entries.push(entry);
                self.fit_gens.push(generation);
            }
            self.fit_k[entry] = k;
            self.fit_pos.push(c);
            k += 1;
        }
        self.snapshot.fits.truncate(k);
        self.fit_entries.truncate(k);
        self.fit_gens.truncate(k);
    }

    /// The accepted fits and their lines, afresh.
    fn list_lines(&mut self) {
        self.accepted.clear();
        self.lines.clear();
        for (i, f) in self.snapshot.fits.iter().enumerate() {
            if f.rejected.is_none() {
                self.accepted.push(i);
                self.lines.push(f.line);
            }
        }
    }

    /// The lines of fits rewritten in place, when none of them changed its verdict (so the
    /// accepted list stays as it was); `false` otherwise, and the caller lists them afresh.
    fn patch_lines(&mut self) -> bool {
        let fits = &self.snapshot.fits;
        if !self.fits_patched
            || self.lines.len() != self.accepted.len()
            || !(self.fit_patches.iter()).all(|&(k, was)| fits[k].rejected.is_none() == was)
        {
            return false;
        }
        for &(k, accepted) in &self.fit_patches {
            if accepted {
                let Ok(j) = self.accepted.binary_search(&k) else {
                    return false;
                };
                self.lines[j] = fits[k].line;
            }
        }
        true
    }

    /// Stages 3–7 over the current wall points.
    pub fn refresh(&mut self) -> &Snapshot {
        let t0 = Instant::now();
        let filter = std::mem::take(&mut self.pending_filter);
        self.collect_points();

        let t1 = Instant::now();
        self.update_fits();
        self.snapshot.step_deg = self.fitted_step;

        let t2 = Instant::now();
        if !self.patch_lines() {
            self.list_lines();
        }
        let p = &self.params;
        let snap = &mut self.snapshot;
        clustering::cluster(
            &self.lines,
            &p.cluster,
            &mut self.cluster_scratch,
            &mut snap.clusters,
            &mut self.labels,
        );
        // Re-index clusters from accepted lines to fits.
        snap.fit_cluster.clear();
        snap.fit_cluster.resize(snap.fits.len(), None);
        for (line_idx, label) in self.labels.iter().enumerate() {
            snap.fit_cluster[self.accepted[line_idx]] = *label;
        }
        for c in &mut snap.clusters {
            c.center = self.accepted[c.center];
            for m in &mut c.members {
                *m = self.accepted[*m];
            }
        }

        let t3 = Instant::now();
        snap.walls.clear();
        let rule = SegmentRule {
            step_deg: self.fitted_step,
            gap_factor: p.fit.gap_factor,
            min_gap_deg: p.fit.window_deg / 2.0,
        };
        let n = self.seq.len();
        let mut previous = std::mem::take(&mut self.refit_cache);
        for (ci, c) in snap.clusters.iter().enumerate() {
            if c.members.len() < p.cluster.min_members {
                continue;
            }
            self.key.clear();
            self.key.extend(c.members.iter().map(|&m| self.fit_gens[m]));
            let seq = &self.seq;
            let (wall, key) = match previous.iter().position(|e| e.key == self.key) {
                Some(i) => {
                    let cached = previous.swap_remove(i);
                    let wall = cached.wall.clone().map(|mut w| {
                        for m in &mut w.members {
                            *m = self.pos_of[*m];
                        }
                        w.cluster = ci;
                        w
                    });
                    self.refit_cache.push(cached);
                    (wall, None)
                }
                None => {
                    let fits = &snap.fits;
                    let fit_pos = &self.fit_pos;
                    refit::union_of_windows(
                        c.members.iter().map(|&m| (fit_pos[m], &fits[m])),
                        n,
                        &mut self.refit_scratch,
                        &mut self.union,
                    );
                    let wall = refit::refit_points(
                        seq,
                        &self.union,
                        p.fit.method,
                        &p.refit,
                        &rule,
                        ci,
                        &mut self.refit_scratch,
                    );
                    (wall, Some(self.key.clone()))
                }
            };
            if let Some(key) = key {
                let as_entries = wall.clone().map(|mut w| {
                    for m in &mut w.members {
                        *m = seq[*m].entry;
                    }
                    w
                });
                self.refit_cache.push(CachedRefit {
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
            &self.seq,
            p.fit.method,
            &p.refit,
            &rule,
            &p.merge,
            &mut self.refit_scratch,
            &mut self.union,
        );
        let min_span = p.refit.min_span_deg;
        snap.walls.retain(|w| refit::span_deg(w) >= min_span);
        merge::drop_explained(&mut snap.walls, &self.seq, &p.merge, p.fit.window_deg / 2.0);
        self.tracker.assign(&mut snap.walls, snap.time_s, &p.track);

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
        &self.snapshot
    }
}
