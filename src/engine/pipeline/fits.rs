//! The engine's window fits kept from one refresh to the next: only the windows a change can
//! reach are refitted, and the snapshot's fit list and the clustered lines are patched where
//! they stand when nothing moved.

use super::Engine;
use crate::engine::window_fit;
use crate::geom::wrap360;

impl Engine {
    /// Refits the windows that a change of points since the last refresh can have reached (all
    /// after a parameter or step change): a window is refitted when a changed bearing lies in
    /// the arc it looked at to find its extent ([`window_fit::examined_arc`]); a change outside
    /// that arc cannot alter what it found, so this equals a full refit.
    pub(super) fn update_fits(&mut self) {
        let step = self.step_deg();
        if step != self.fits.step {
            self.fits.invalidate();
            self.fits.step = step;
        }
        let reach = window_fit::reach_deg(&self.params.fit) + 1e-6;
        let all = self.fits.all_dirty || 2.0 * reach * self.points.changed.len() as f64 >= 360.0;
        self.refit_dirty(all, step);
        self.fits.patched = !all && self.points.in_place && self.patch_fit_list();
        if !self.fits.patched {
            self.list_fits();
        }
        self.points.changed.clear();
        self.fits.all_dirty = false;
        #[cfg(debug_assertions)]
        self.check_one_window(step);
    }

    /// The window cache's invariant, checked in debug builds on one window per refresh (in
    /// turn, so that a run checks them all without costing a full refit each time): every
    /// centre's cached fit equals the window fitted afresh.
    #[cfg(debug_assertions)]
    fn check_one_window(&self, step: f64) {
        let n = self.points.seq.len();
        if n == 0 {
            return;
        }
        let c = (self.snapshot.pings as usize) % n;
        let sp = &self.points.seq[c];
        if !window_fit::is_centre(sp, window_fit::centre_stride(&self.params.fit, step)) {
            return;
        }
        let fresh = window_fit::fit_window_at(
            &self.points.seq,
            c,
            &self.params.fit,
            &self.params.outlier,
            step,
            &mut window_fit::FitScratch::default(),
        );
        if self.fits.cache[sp.entry] != fresh {
            super::guarded::invariant_broken(format!(
                "window cache: the window at {c} (entry {}) differs from its fit afresh",
                sp.entry
            ));
        }
    }

    /// Refits every window a change can have reached (all of them when `all`), noting which.
    /// When every arc is closed and shorter than a half circle, only the centres within
    /// `max_arc_deg` of a changed bearing are looked at; else every centre, which also makes
    /// the bound exact again.
    fn refit_dirty(&mut self, all: bool, step: f64) {
        let stride = window_fit::centre_stride(&self.params.fit, step);
        self.fits.refitted.clear();
        let n = self.points.seq.len();
        if !all && self.fits.arcs_closed && self.fits.max_arc_deg < 180.0 {
            let first_new = self.fits.next_generation;
            // A hair wider than the bound, for the rounding of the bearings' differences.
            let s = self.fits.max_arc_deg + 1e-6;
            for i in 0..self.points.changed.len() {
                let x = self.points.changed[i];
                let from = |b: f64| self.points.seq.partition_point(|q| q.bearing_deg < b);
                let to = |b: f64| self.points.seq.partition_point(|q| q.bearing_deg <= b);
                let ranges = if x - s < 0.0 {
                    [from(x - s + 360.0)..n, 0..to(x + s)]
                } else if x + s >= 360.0 {
                    [from(x - s)..n, 0..to(x + s - 360.0)]
                } else {
                    [from(x - s)..to(x + s), 0..0]
                };
                for c in ranges.into_iter().flatten() {
                    let sp = &self.points.seq[c];
                    // A window refitted for an earlier changed bearing is up to date.
                    if window_fit::is_centre(sp, stride)
                        && self.fits.generation[sp.entry] <= first_new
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
            let sp = &self.points.seq[c];
            let entry = sp.entry;
            if !window_fit::is_centre(sp, stride) {
                // Never a window here; an entry that was a centre under other settings is
                // cleared by the full refit those settings caused.
                if all {
                    self.fits.cache[entry] = None;
                    self.fits.arc[entry] = None;
                }
                continue;
            }
            if all || self.is_dirty(entry) {
                self.refit_window(c, step);
            }
            match self.fits.arc[entry] {
                Some((_, span)) => max_arc = max_arc.max(span),
                None => closed = false,
            }
        }
        self.fits.max_arc_deg = max_arc;
        self.fits.arcs_closed = closed;
    }

    /// Whether a changed bearing lies in the arc the entry's window examined.
    fn is_dirty(&self, entry: usize) -> bool {
        match self.fits.arc[entry] {
            None => true,
            Some((from, span)) => self
                .points
                .changed
                .iter()
                .any(|&x| wrap360(x - from) <= span),
        }
    }

    /// Fits the window centred at sequence position `c` afresh, with a new generation, and
    /// widens the arc bound to its arc.
    fn refit_window(&mut self, c: usize, step: f64) {
        let p = &self.params;
        let entry = self.points.seq[c].entry;
        let extent = window_fit::window_extent(&self.points.seq, c, &p.fit, step);
        let arc = window_fit::examined_arc(&self.points.seq, c, extent)
            .map(|(from, to)| (from, wrap360(to - from) + 1e-9));
        match arc {
            Some((_, span)) => self.fits.max_arc_deg = self.fits.max_arc_deg.max(span),
            None => self.fits.arcs_closed = false,
        }
        self.fits.arc[entry] = arc;
        self.fits.next_generation += 1;
        self.fits.generation[entry] = self.fits.next_generation;
        self.fits.cache[entry] = window_fit::fit_window_with_extent(
            &self.points.seq,
            c,
            extent,
            &p.fit,
            &p.outlier,
            &mut self.scratch.fit,
        );
        self.fits.refitted.push(entry);
    }

    /// Where an entry's fit stands in the snapshot's list, if it is listed.
    fn listed_at(&self, entry: usize) -> Option<usize> {
        let k = *self.fits.k.get(entry)?;
        (self.fits.entries.get(k) == Some(&entry)).then_some(k)
    }

    /// Rewrites the refitted windows' fits where they stand in the snapshot's list, when the
    /// list keeps its order and members: every point kept its place and every moved or
    /// refitted entry has a fit exactly when it was listed. `false`, with nothing changed,
    /// otherwise.
    fn patch_fit_list(&mut self) -> bool {
        let consistent = |e: &usize| self.listed_at(*e).is_some() == self.fits.cache[*e].is_some();
        if !self.points.moved.iter().all(consistent) || !self.fits.refitted.iter().all(consistent) {
            return false;
        }
        self.fits.patches.clear();
        for &e in &self.fits.refitted {
            let (Some(k), Some(f)) = (self.listed_at(e), &self.fits.cache[e]) else {
                continue;
            };
            self.fits
                .patches
                .push((k, self.snapshot.fits[k].rejected.is_none()));
            self.snapshot.fits[k] = *f;
            self.fits.gens[k] = self.fits.generation[e];
        }
        true
    }

    /// The snapshot's fits listed afresh, in sequence order. Fits are rewritten only where the
    /// entry or its fit (its generation) differs from the previous list: a ping usually
    /// replaces one entry by one that takes its id, so nearly every fit stays where it was.
    fn list_fits(&mut self) {
        let cap = self.fits.cache.len();
        if self.fits.k.len() < cap {
            self.fits.k.resize(cap, usize::MAX);
        }
        let kept = (self.snapshot.fits.len())
            .min(self.fits.entries.len())
            .min(self.fits.gens.len());
        let mut k = 0;
        self.fits.pos.clear();
        for c in 0..self.points.seq.len() {
            let entry = self.points.seq[c].entry;
            let Some(f) = &self.fits.cache[entry] else {
                continue;
            };
            let generation = self.fits.generation[entry];
            let snap = &mut self.snapshot;
            if k < kept {
                if self.fits.entries[k] != entry || self.fits.gens[k] != generation {
                    snap.fits[k] = *f;
                    self.fits.entries[k] = entry;
                    self.fits.gens[k] = generation;
                }
            } else {
                snap.fits.truncate(k);
                self.fits.entries.truncate(k);
                self.fits.gens.truncate(k);
                snap.fits.push(*f);
                self.fits.entries.push(entry);
                self.fits.gens.push(generation);
            }
            self.fits.k[entry] = k;
            self.fits.pos.push(c);
            k += 1;
        }
        self.snapshot.fits.truncate(k);
        self.fits.entries.truncate(k);
        self.fits.gens.truncate(k);
    }

    /// The accepted fits and their lines, afresh.
    pub(super) fn list_lines(&mut self) {
        self.fits.accepted.clear();
        self.fits.lines.clear();
        for (i, f) in self.snapshot.fits.iter().enumerate() {
            if f.rejected.is_none() {
                self.fits.accepted.push(i);
                self.fits.lines.push(f.line);
            }
        }
    }

    /// The lines of fits rewritten in place, when none of them changed its verdict (so the
    /// accepted list stays as it was); `false` otherwise, and the caller lists them afresh.
    pub(super) fn patch_lines(&mut self) -> bool {
        let fits = &self.snapshot.fits;
        if !self.fits.patched
            || self.fits.lines.len() != self.fits.accepted.len()
            || !(self.fits.patches.iter()).all(|&(k, was)| fits[k].rejected.is_none() == was)
        {
            return false;
        }
        for &(k, accepted) in &self.fits.patches {
            if accepted {
                let Ok(j) = self.fits.accepted.binary_search(&k) else {
                    return false;
                };
                self.fits.lines[j] = fits[k].line;
            }
        }
        true
    }
}
