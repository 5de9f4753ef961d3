//! The `Engine`: takes pings one at a time, keeps the scan buffer, and runs stages 1–7 into a
//! `Snapshot`. Deterministic: the same pings and parameters give the same snapshot (timings
//! aside), whatever happened before a `reset`.

use std::time::{Duration, Instant};

use super::angle::wrap360;
use super::clustering::{self, ClusterScratch};
use super::line_fit::{Line, PolarPoint};
use super::params::{Params, ParamsError};
use super::refit::{self, RefitScratch};
use super::scan_buffer::{ScanBuffer, SlotPing};
use super::snapshot::{Snapshot, StageTimings, WallPoint};
use super::target;
use super::wall_filter::{self, WallHit};
use super::window_fit::{self, FitScratch, WindowFit};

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

/// Why a ping was not taken in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PingRejected {
    /// Time, angle, heading or bin length is not a finite number (or bin length ≤ 0).
    NotFinite,
}

/// The wall-extraction pipeline with its scan buffer.
#[derive(Debug, Clone)]
pub struct Engine {
    params: Params,
    /// Slot width the buffer was built for, before rounding to divide the circle.
    requested_slot_deg: f64,
    sonar_step_deg: Option<f64>,
    buffer: ScanBuffer,
    hits: Vec<Option<WallHit>>,
    slot_points: Vec<Option<PolarPoint>>,
    /// Window fit per centre slot, valid except where `dirty` says a point nearby changed.
    fit_cache: Vec<Option<WindowFit>>,
    dirty: Vec<bool>,
    /// Slots whose wall point changed before the latest refresh (the last `dirty`).
    touched: Vec<bool>,
    all_dirty: bool,
    /// Walls of the latest refresh with the member fits they were refitted from.
    refit_cache: Vec<(Vec<WindowFit>, super::refit::Wall)>,
    /// Filter time spent since the last refresh.
    pending_filter: Duration,
    snapshot: Snapshot,
    fit_scratch: FitScratch,
    cluster_scratch: ClusterScratch,
    refit_scratch: RefitScratch,
    accepted: Vec<usize>,
    lines: Vec<Line>,
    labels: Vec<Option<usize>>,
    emptied: Vec<usize>,
}

impl Engine {
    /// An engine with an empty scan buffer.
    pub fn new(params: Params) -> Result<Self, ParamsError> {
        params.validate()?;
        let slot = params
            .buffer
            .slot_deg
            .unwrap_or(params.buffer.fallback_slot_deg);
        let mut e = Self {
            params,
            requested_slot_deg: slot,
            sonar_step_deg: None,
            buffer: ScanBuffer::new(slot),
            hits: Vec::new(),
            slot_points: Vec::new(),
            fit_cache: Vec::new(),
            dirty: Vec::new(),
            touched: Vec::new(),
            all_dirty: true,
            refit_cache: Vec::new(),
            pending_filter: Duration::ZERO,
            snapshot: Snapshot::default(),
            fit_scratch: FitScratch::default(),
            cluster_scratch: ClusterScratch::default(),
            refit_scratch: RefitScratch::default(),
            accepted: Vec::new(),
            lines: Vec::new(),
            labels: Vec::new(),
            emptied: Vec::new(),
        };
        e.size_slot_state();
        Ok(e)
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

    /// Forgets every ping, as after a seek or a new source.
    pub fn reset(&mut self) {
        self.buffer.clear();
        self.sonar_step_deg = None;
        let slot = self
            .params
            .buffer
            .slot_deg
            .unwrap_or(self.params.buffer.fallback_slot_deg);
        if slot != self.requested_slot_deg {
            self.buffer = ScanBuffer::new(slot);
            self.requested_slot_deg = slot;
        }
        self.snapshot = Snapshot::default();
        self.size_slot_state();
    }

    /// Takes in one ping and re-extracts the scan: [`Engine::insert`] then [`Engine::refresh`].
    pub fn push(&mut self, ping: &PingIn) -> Result<&Snapshot, PingRejected> {
        self.insert(ping)?;
        Ok(self.refresh())
    }

    /// Takes in one ping without re-extracting: for loading a revolution at once after a seek,
    /// where only the last ping's snapshot matters. Runs stages 1–2.
    pub fn insert(&mut self, ping: &PingIn) -> Result<(), PingRejected> {
        let t0 = Instant::now();
        let finite = ping.time_s.is_finite()
            && ping.head_angle_deg.is_finite()
            && ping.heading_deg.is_finite()
            && ping.bin_length_m.is_finite()
            && ping.bin_length_m > 0.0;
        if !finite {
            return Err(PingRejected::NotFinite);
        }
        if let Some(step) = ping
            .step_deg
            .filter(|s| s.is_finite() && *s > 0.0 && *s <= 90.0)
        {
            self.sonar_step_deg = Some(step);
        }
        let wanted = self.wanted_slot_deg();
        if wanted != self.requested_slot_deg {
            self.rebuild(wanted);
        }
        let b = &self.params.buffer;
        let meta = SlotPing {
            time_s: ping.time_s,
            bearing_deg: wrap360(ping.heading_deg + ping.head_angle_deg + b.mount_offset_deg),
            head_angle_deg: ping.head_angle_deg,
            heading_deg: ping.heading_deg,
            bin_length_m: ping.bin_length_m,
            intensities: Vec::new(),
            ping: self.snapshot.pings,
        };
        let k = self.buffer.insert(&meta);
        self.buffer.set_intensities(k, ping.intensities);
        self.refilter_slot(k);
        if let Some(age) = self.params.buffer.max_age_s {
            let mut emptied = std::mem::take(&mut self.emptied);
            self.buffer.expire(ping.time_s, age, &mut emptied);
            for &e in &emptied {
                self.refilter_slot(e);
            }
            self.emptied = emptied;
        }
        self.snapshot.pings += 1;
        self.snapshot.time_s = ping.time_s;
        self.snapshot.heading_deg = ping.heading_deg;
        self.snapshot.head_angle_deg = ping.head_angle_deg;
        self.pending_filter += t0.elapsed();
        Ok(())
    }

    /// The slot `ping` would land in if inserted now (the slot width it would bring included).
    pub fn slot_for(&self, ping: &PingIn) -> usize {
        let b = &self.params.buffer;
        let step = ping
            .step_deg
            .filter(|s| s.is_finite() && *s > 0.0 && *s <= 90.0)
            .or(self.sonar_step_deg);
        let width = b.slot_deg.or(step).unwrap_or(b.fallback_slot_deg);
        let n = super::scan_buffer::slot_count(width);
        let w = 360.0 / n as f64;
        let bearing = wrap360(ping.heading_deg + ping.head_angle_deg + b.mount_offset_deg);
        ((bearing / w).round() as usize) % n
    }

    /// Rebuilds the scan from scratch out of `pings` (ping number, ping) in time order and
    /// extracts once, as if `total` pings had been played: the seek path. Given the pings that
    /// won each slot, the result equals playing every ping.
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
    /// on every buffered profile when a filter or geometry setting changed. A new slot width or
    /// mount offset re-bins the buffered pings; a ping that a newer one had already displaced
    /// from its slot is not recovered, so the result can differ from a fresh run until the head
    /// has swept once more.
    pub fn set_params(&mut self, params: Params) -> Result<&Snapshot, ParamsError> {
        params.validate()?;
        let refilter = params.filter != self.params.filter;
        let regeometry = params.buffer.mount_offset_deg != self.params.buffer.mount_offset_deg;
        let refit = params.fit != self.params.fit || params.outlier != self.params.outlier;
        self.params = params;
        let t0 = Instant::now();
        let wanted = self.wanted_slot_deg();
        if wanted != self.requested_slot_deg || regeometry {
            self.rebuild(wanted);
        } else if refilter {
            self.refilter_all();
        }
        self.all_dirty |= refit;
        self.refit_cache.clear();
        self.pending_filter += t0.elapsed();
        Ok(self.refresh())
    }

    /// Re-runs every stage from the buffered raw profiles: what a filter change costs.
    pub fn reprocess(&mut self) -> &Snapshot {
        let t0 = Instant::now();
        self.refilter_all();
        self.all_dirty = true;
        self.pending_filter += t0.elapsed();
        self.refresh()
    }

    fn wanted_slot_deg(&self) -> f64 {
        let b = &self.params.buffer;
        b.slot_deg
            .or(self.sonar_step_deg)
            .unwrap_or(b.fallback_slot_deg)
    }

    /// Per-slot state sized to the buffer, all empty and due for fitting.
    fn size_slot_state(&mut self) {
        let n = self.buffer.len();
        self.hits = vec![None; n];
        self.slot_points = vec![None; n];
        self.fit_cache = vec![None; n];
        self.dirty = vec![false; n];
        self.touched = vec![true; n];
        self.all_dirty = true;
        self.refit_cache.clear();
        self.snapshot.slot_deg = self.buffer.slot_deg();
        self.snapshot.n_slots = n;
    }

    /// New slot width or mount offset: re-bins every ping at its recomputed bearing.
    fn rebuild(&mut self, slot_deg: f64) {
        let offset = self.params.buffer.mount_offset_deg;
        self.buffer = self.buffer.rebinned_with(slot_deg, |p| {
            wrap360(p.heading_deg + p.head_angle_deg + offset)
        });
        self.requested_slot_deg = slot_deg;
        self.size_slot_state();
        self.refilter_all();
    }

    fn refilter_all(&mut self) {
        for k in 0..self.buffer.len() {
            self.refilter_slot(k);
        }
    }

    /// Algorithm 1 on slot k's profile; marks the slot dirty when its wall point changed.
    fn refilter_slot(&mut self, k: usize) {
        let (hit, point) = match self.buffer.get(k) {
            Some(s) => {
                let hit = wall_filter::detect(&s.intensities, s.bin_length_m, &self.params.filter);
                (
                    hit,
                    hit.map(|h| PolarPoint::from_range_bearing(h.range_m, s.bearing_deg)),
                )
            }
            None => (None, None),
        };
        self.hits[k] = hit;
        if self.slot_points[k] != point {
            self.slot_points[k] = point;
            self.dirty[k] = true;
        }
    }

    /// Refits the windows whose slots changed since the last refresh (all after a parameter
    /// change). Each window depends only on its own slots, so this equals a full refit.
    fn update_fits(&mut self) {
        let n = self.buffer.len();
        let p = &self.params;
        if self.all_dirty {
            for c in 0..n {
                self.fit_cache[c] = window_fit::fit_window_at(
                    &self.slot_points,
                    c,
                    &p.fit,
                    &p.outlier,
                    &mut self.fit_scratch,
                );
            }
        } else {
            let (left, right) = window_fit::reach(p.fit.window, n);
            for k in 0..n {
                if !self.dirty[k] {
                    continue;
                }
                // Centres whose window can reach slot k: k − right ..= k + left.
                for d in 0..=(left + right).min(n - 1) {
                    let c = (k + n - right + d) % n;
                    self.fit_cache[c] = window_fit::fit_window_at(
                        &self.slot_points,
                        c,
                        &p.fit,
                        &p.outlier,
                        &mut self.fit_scratch,
                    );
                }
            }
        }
        std::mem::swap(&mut self.dirty, &mut self.touched);
        self.dirty.iter_mut().for_each(|d| *d = false);
        self.all_dirty = false;
        self.snapshot.fits.clear();
        self.snapshot
            .fits
            .extend(self.fit_cache.iter().flatten().copied());
    }

    /// Stages 3–7 over the current wall points.
    pub fn refresh(&mut self) -> &Snapshot {
        let t0 = Instant::now();
        let filter = std::mem::take(&mut self.pending_filter);
        self.collect_points();

        let t1 = Instant::now();
        self.update_fits();

        let t2 = Instant::now();
        let p = &self.params;
        let snap = &mut self.snapshot;
        self.accepted.clear();
        self.lines.clear();
        for (i, f) in snap.fits.iter().enumerate() {
            if f.rejected.is_none() {
                self.accepted.push(i);
                self.lines.push(f.line);
            }
        }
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
        let mut cache = std::mem::take(&mut self.refit_cache);
        let mut next_cache = Vec::with_capacity(snap.clusters.len());
        for (ci, c) in snap.clusters.iter().enumerate() {
            if c.members.len() < p.cluster.min_members {
                continue;
            }
            let fits = &snap.fits;
            let members: Vec<WindowFit> = c.members.iter().map(|&m| fits[m]).collect();
            // A cluster of the very same window fits over unchanged points refits to the very
            // same wall: reuse it (exact, since the refit depends on nothing else).
            let n = self.buffer.len();
            let reused = cache.iter().position(|(m, _)| *m == members).and_then(|i| {
                let untouched = members.iter().all(|f| f.slots(n).all(|k| !self.touched[k]));
                untouched.then(|| cache.swap_remove(i).1)
            });
            let wall = match reused {
                Some(w) => Some(w),
                None => refit::refit_cluster(
                    members.iter(),
                    &self.slot_points,
                    p.fit.method,
                    &p.refit,
                    ci,
                    &mut self.refit_scratch,
                ),
            };
            if let Some(mut w) = wall {
                w.cluster = ci;
                snap.walls.push(w.clone());
                next_cache.push((members, w));
            }
        }
        self.refit_cache = next_cache;

        let t4 = Instant::now();
        snap.target = target::select(&snap.walls, snap.heading_deg, &p.target);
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

    fn collect_points(&mut self) {
        let snap = &mut self.snapshot;
        snap.points.clear();
        snap.occupied_slots = 0;
        for k in self.buffer.occupied() {
            snap.occupied_slots += 1;
            let (Some(h), Some(pt), Some(s)) =
                (self.hits[k], self.slot_points[k], self.buffer.get(k))
            else {
                continue;
            };
            snap.points.push(WallPoint {
                slot: k,
                bearing_deg: s.bearing_deg,
                range_m: h.range_m,
                north: pt.north,
                east: pt.east,
                bin: h.bin,
                intensity: h.intensity,
                time_s: s.time_s,
                ping: s.ping,
            });
        }
    }
}
