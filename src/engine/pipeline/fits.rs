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
        #[cfg(debug_assertions)]
        self.check_one_window(step);
    }

    /// The window cache's invariant, checked in debug builds on one window per refresh (in
    /// turn, so that a run checks them all without costing a full refit each time): every
    /// centre's cached fit equals the window fitted afresh.
    #[cfg(debug_assertions)]
    fn check_one_window(&self, step: f64) {
        let n = self.seq.len();
        if n == 0 {
            return;
        }
        let c = (self.snapshot.pings as usize) % n;
        let sp = &self.seq[c];
        if !window_fit::is_centre(sp, window_fit::centre_stride(&self.params.fit, step)) {
            return;
        }
        let fresh = window_fit::fit_window_at(
            &self.seq,
            c,
            &self.params.fit,
            &self.params.outlier,
            step,
            &mut window_fit::FitScratch::default(),
        );
        if self.fit_cache[sp.entry] != fresh {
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
    pub(super) fn list_lines(&mut self) {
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
    pub(super) fn patch_lines(&mut self) -> bool {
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
}
