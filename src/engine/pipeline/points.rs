//! The engine's wall points in bearing order, kept from one refresh to the next: only the
//! entries a ping touched leave and rejoin the sequence.

use super::Engine;
use crate::engine::snapshot::WallPoint;
use crate::engine::window_fit::SeqPoint;

impl Engine {
    /// The wall points in bearing order, as windows see them: the previous refresh's with the
    /// touched entries taken out and put back where they now belong, or all afresh after a
    /// parameter change or when many changed. Either way the same sequence.
    pub(super) fn collect_points(&mut self) {
        let cap = self.buffer.capacity();
        self.points.in_place = false;
        let incremental = !self.fits.all_dirty
            && self.points.pos_of.len() == cap
            && self.points.touched.len() <= self.points.seq.len() / 8 + 4;
        if incremental {
            self.update_points();
        } else {
            self.rebuild_points();
        }
        self.points.touched.clear();
        self.snapshot.buffered = self.buffer.len();
    }

    /// The sequence point and wall point of a buffer entry, if it has a wall point.
    fn point_of(&self, id: usize) -> Option<(SeqPoint, WallPoint)> {
        let (Some(Some(e)), Some(s)) = (self.points.hits.get(id), self.buffer.get(id)) else {
            return None;
        };
        let (h, pt) = (&e.hit, &e.point);
        let seq = SeqPoint {
            entry: id,
            bearing_deg: s.bearing_deg,
            spacing_deg: s.spacing_deg,
            ping: s.ping,
            point: *pt,
            from_ne: e.from_ne,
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
        self.points.seq.clear();
        self.points.pos_of.clear();
        self.points
            .pos_of
            .resize(self.buffer.capacity(), usize::MAX);
        for i in 0..self.buffer.ordered().len() {
            let id = self.buffer.ordered()[i];
            if let Some((sp, wp)) = self.point_of(id) {
                self.points.pos_of[id] = self.points.seq.len();
                self.points.seq.push(sp);
                self.snapshot.points.push(wp);
            }
        }
    }

    /// The touched entries out of the sequence, then back in at their place by (bearing, entry),
    /// the buffer's own order.
    fn update_points(&mut self) {
        self.points.drop_at.clear();
        let mut touched = std::mem::take(&mut self.points.touched);
        touched.sort_unstable();
        touched.dedup();
        if touched
            .iter()
            .all(|&id| self.points.pos_of[id] != usize::MAX)
            && let Some(in_place) = self.move_points(&touched)
        {
            self.points.in_place = in_place;
            self.points.moved.clear();
            self.points.moved.extend_from_slice(&touched);
            self.points.touched = touched;
            return;
        }
        for &id in &touched {
            if self.points.pos_of[id] != usize::MAX {
                self.points.drop_at.push(self.points.pos_of[id]);
            }
        }
        self.points.drop_at.sort_unstable();
        for &at in self.points.drop_at.iter().rev() {
            self.points.seq.remove(at);
            self.snapshot.points.remove(at);
        }
        for &id in &touched {
            let Some((sp, wp)) = self.point_of(id) else {
                continue;
            };
            let at = self.place_of(&sp);
            self.points.seq.insert(at, sp);
            self.snapshot.points.insert(at, wp);
        }
        self.points.touched = touched;
        self.points.pos_of.fill(usize::MAX);
        for (i, sp) in self.points.seq.iter().enumerate() {
            self.points.pos_of[sp.entry] = i;
        }
    }

    /// Where `sp` goes in the sequence: its place by (bearing, entry), the buffer's own order.
    fn place_of(&self, sp: &SeqPoint) -> usize {
        let key = (sp.bearing_deg, sp.entry);
        self.points
            .seq
            .partition_point(|q| (q.bearing_deg, q.entry) < key)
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
            let old = self.points.pos_of[id];
            // The old point still stands at `old`, in order, so the search holds; without it
            // the place is one less when it came before.
            let p = self.place_of(&sp);
            let at = if p > old { p - 1 } else { p };
            let (lo, hi) = (old.min(at), old.max(at));
            in_place &= at == old;
            if at < old {
                self.points.seq[lo..=hi].rotate_right(1);
                self.snapshot.points[lo..=hi].rotate_right(1);
            } else if at > old {
                self.points.seq[lo..=hi].rotate_left(1);
                self.snapshot.points[lo..=hi].rotate_left(1);
            }
            self.points.seq[at] = sp;
            self.snapshot.points[at] = wp;
            for i in lo..=hi {
                self.points.pos_of[self.points.seq[i].entry] = i;
            }
        }
        Some(in_place)
    }
}
