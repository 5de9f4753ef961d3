//! Stage 2 — the scan buffer (section 2.2, Figure 6): every ping kept at its exact global bearing,
//! in bearing order. A newer look at (nearly) the same bearing replaces the older one, and the
//! arc the beam swept since the previous ping is cleared of older looks, so a turning vehicle's
//! second look at a wall replaces the first instead of being fitted beside it — without a grid
//! of slots that a turn would leave holes in.
//!
//! Replacement rule, for a ping at bearing b whose predecessor in time (same sweep) was at b′:
//! every older entry strictly inside the arc b′ → b (in the direction the beam moved) or within
//! `tol` of b is dropped, where `tol` is half the beam's advance per ping (at least a quarter of
//! the nominal step). Entries ahead of b wait for the next ping, which clears them in turn.

use crate::geom::wrap360;

/// One buffered ping: its raw profile (kept so a filter change can re-run Algorithm 1) and the
/// geometry needed to place its wall point.
#[derive(Debug, Clone, Default)]
pub struct BufferedPing {
    /// Receive time (s).
    pub time_s: f64,
    /// Exact global bearing θg = ψ + θs + mount offset (deg, [0, 360)).
    pub bearing_deg: f64,
    /// Head angle θs (deg, clockwise from forward).
    pub head_angle_deg: f64,
    /// Vehicle heading ψ at the ping (deg).
    pub heading_deg: f64,
    /// Vehicle position at the ping in the ground frame (north, east; m): zero without
    /// navigation.
    pub position_ne: [f64; 2],
    /// Range of one bin (m).
    pub bin_length_m: f64,
    /// Raw intensities, bin 0 first.
    pub intensities: Vec<u8>,
    /// Running ping number, for tracing a point back to its ping.
    pub ping: u64,
    /// How far the beam moved in global bearing since the ping before it in the same sweep
    /// (deg, ≥ 0); the nominal step when it starts a sweep. Gaps are judged against it.
    pub spacing_deg: f64,
}

/// The geometry of an incoming ping.
#[derive(Debug, Clone, Copy)]
pub struct Look {
    /// Receive time (s).
    pub time_s: f64,
    /// Global bearing (deg, any value; wrapped on insert).
    pub bearing_deg: f64,
    /// Head angle (deg).
    pub head_angle_deg: f64,
    /// Heading (deg).
    pub heading_deg: f64,
    /// Vehicle position in the ground frame (north, east; m).
    pub position_ne: [f64; 2],
    /// Bin length (m).
    pub bin_length_m: f64,
    /// Running ping number.
    pub ping: u64,
}

/// The previous ping, which the next one links to.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Previous {
    id: usize,
    bearing_deg: f64,
    time_s: f64,
}

/// How a profile enters the buffer.
enum Profile<'a> {
    Copy(&'a [u8]),
    Swap(&'a mut Vec<u8>),
}

/// Pings of one look around, ordered by global bearing. Entries have stable ids (indices into
/// storage), so per-entry state elsewhere survives the insertion of others.
#[derive(Debug, Clone, Default)]
pub struct ScanBuffer {
    store: Vec<BufferedPing>,
    live: Vec<bool>,
    free: Vec<usize>,
    /// Live ids sorted by bearing (ties by id).
    order: Vec<usize>,
    previous: Option<Previous>,
    /// Positions in `order` of the entries an insert removes.
    scratch: Vec<usize>,
    /// Where the last insert placed its entry in `order`: where searches start.
    hint: usize,
}

/// Steps [`ScanBuffer::partition_near`] walks before it falls back to a binary search.
const NEAR_STEPS: usize = 8;

/// Longest time between two pings of one sweep (s): slower than any head's ping rate, shorter
/// than a stop and restart.
const LINK_MAX_S: f64 = 2.0;

/// The largest advance (deg) at which a ping still links to its predecessor: a step of the
/// head plus whatever the vehicle turned, with room for a few dropped pings.
pub fn link_max_deg(step_deg: f64) -> f64 {
    (6.0 * step_deg).max(12.0)
}

/// Signed advance from `prev` to `next` in global bearing (deg) when the two pings belong to one
/// sweep: close enough in time and in bearing.
pub fn link(
    prev_bearing: f64,
    prev_time: f64,
    next_bearing: f64,
    next_time: f64,
    step_deg: f64,
) -> Option<f64> {
    let d = crate::geom::wrap180(next_bearing - prev_bearing);
    let dt = next_time - prev_time;
    ((0.0..=LINK_MAX_S).contains(&dt) && d.abs() <= link_max_deg(step_deg)).then_some(d)
}

/// Half-width (deg) around a new ping within which older looks are replaced.
pub fn replace_tolerance(spacing_deg: f64, step_deg: f64) -> f64 {
    0.5 * spacing_deg.max(0.25 * step_deg)
}

impl ScanBuffer {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of buffered pings.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// True when no ping is buffered.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// One past the largest id in use: the size per-entry state must have.
    pub fn capacity(&self) -> usize {
        self.store.len()
    }

    /// The ping with id `id`, if it is still buffered.
    pub fn get(&self, id: usize) -> Option<&BufferedPing> {
        if self.live.get(id).copied().unwrap_or(false) {
            self.store.get(id)
        } else {
            None
        }
    }

    /// Live ids in ascending bearing.
    pub fn ordered(&self) -> &[usize] {
        &self.order
    }

    /// The buffered ping nearest a global bearing.
    pub fn nearest(&self, bearing_deg: f64) -> Option<usize> {
        let b = wrap360(bearing_deg);
        let n = self.order.len();
        if n == 0 {
            return None;
        }
        let i = self.position(b);
        let cands = [self.order[i % n], self.order[(i + n - 1) % n]];
        cands.into_iter().min_by(|&x, &y| {
            let dx = crate::geom::bearing_diff(self.store[x].bearing_deg, b);
            let dy = crate::geom::bearing_diff(self.store[y].bearing_deg, b);
            dx.total_cmp(&dy)
        })
    }

    /// First position in `order` whose bearing is ≥ `b`.
    fn position(&self, b: f64) -> usize {
        self.partition_near(|id| self.store[id].bearing_deg < b)
    }

    /// `order.partition_point(left)` for a predicate true on a prefix of `order`, looked for
    /// first within a few steps of the last insert's position: the beam sweeps, so the next
    /// ping lands beside the last one, and a short walk beats a binary search whose branches
    /// the processor cannot predict.
    fn partition_near(&self, left: impl Fn(usize) -> bool) -> usize {
        let n = self.order.len();
        let mut i = self.hint.min(n);
        for _ in 0..NEAR_STEPS {
            if i > 0 && !left(self.order[i - 1]) {
                i -= 1;
            } else if i < n && left(self.order[i]) {
                i += 1;
            } else {
                return i;
            }
        }
        self.order.partition_point(|&id| left(id))
    }

    /// Stores a ping, replacing the older looks it supersedes (module docs); returns its id and
    /// appends the `(id, bearing)` of every entry it removed to `removed`.
    pub fn insert(
        &mut self,
        look: &Look,
        intensities: &[u8],
        step_deg: f64,
        removed: &mut Vec<(usize, f64)>,
    ) -> usize {
        self.insert_profile(look, Profile::Copy(intensities), step_deg, removed)
    }

    /// As [`ScanBuffer::insert`], moving the profile in instead of copying it: afterwards
    /// `intensities` holds the allocation of a profile the buffer no longer keeps (its contents
    /// unspecified), for the caller to reuse or free. Batch extraction hands profiles over this
    /// way, so their bytes never cross to the extracting thread's cache.
    pub fn insert_swap(
        &mut self,
        look: &Look,
        intensities: &mut Vec<u8>,
        step_deg: f64,
        removed: &mut Vec<(usize, f64)>,
    ) -> usize {
        self.insert_profile(look, Profile::Swap(intensities), step_deg, removed)
    }

    fn insert_profile(
        &mut self,
        look: &Look,
        profile: Profile,
        step_deg: f64,
        removed: &mut Vec<(usize, f64)>,
    ) -> usize {
        let b = wrap360(look.bearing_deg);
        let advance = self.previous.and_then(|p| {
            self.live[p.id]
                .then(|| link(p.bearing_deg, p.time_s, b, look.time_s, step_deg))
                .flatten()
                .map(|d| (p, d))
        });
        let spacing = advance.map(|(_, d)| d.abs()).unwrap_or(step_deg);
        let tol = replace_tolerance(spacing, step_deg);
        // Arcs to clear, as (start, length) clockwise.
        let mut arcs = [(wrap360(b - tol), 2.0 * tol), (0.0, 0.0)];
        // Where the one entry a ping usually replaces still stands in `order` (its slot is
        // reused below instead of shifting the order twice).
        let hole = if let Some((p, d)) = advance {
            arcs[1] = if d >= 0.0 {
                (p.bearing_deg, d)
            } else {
                (b, -d)
            };
            let keep = p.id;
            self.remove_in_arcs(&arcs, Some(keep), removed)
        } else {
            self.remove_in_arcs(&arcs, None, removed)
        };
        let id = match self.free.pop() {
            Some(id) => id,
            None => {
                self.store.push(BufferedPing::default());
                self.live.push(false);
                self.store.len() - 1
            }
        };
        // The new entry's place, found while the replaced one (by its old bearing) still stands.
        let pos = self.partition_near(|o| (self.store[o].bearing_deg, o) < (b, id));
        self.hint = match hole {
            Some(p) if pos > p => {
                self.order[p..pos].rotate_left(1);
                self.order[pos - 1] = id;
                pos - 1
            }
            Some(p) => {
                self.order[pos..=p].rotate_right(1);
                self.order[pos] = id;
                pos
            }
            None => {
                self.order.insert(pos, id);
                pos
            }
        };
        let s = &mut self.store[id];
        s.time_s = look.time_s;
        s.bearing_deg = b;
        s.head_angle_deg = look.head_angle_deg;
        s.heading_deg = look.heading_deg;
        s.position_ne = look.position_ne;
        s.bin_length_m = look.bin_length_m;
        s.ping = look.ping;
        s.spacing_deg = spacing;
        match profile {
            Profile::Copy(bytes) => {
                s.intensities.clear();
                s.intensities.extend_from_slice(bytes);
            }
            Profile::Swap(v) => std::mem::swap(&mut s.intensities, v),
        }
        self.live[id] = true;
        self.previous = Some(Previous {
            id,
            bearing_deg: b,
            time_s: look.time_s,
        });
        id
    }

    /// Removes every entry (but `keep`) whose bearing lies in one of the clockwise arcs, the
    /// start of each arc excluded when its length is positive. A single entry removed is left
    /// standing in `order` (its storage still holds it) and its position returned, for the
    /// caller to reuse; with more, none is.
    fn remove_in_arcs(
        &mut self,
        arcs: &[(f64, f64)],
        keep: Option<usize>,
        removed: &mut Vec<(usize, f64)>,
    ) -> Option<usize> {
        let start = removed.len();
        // Positions in `order` of what is removed (`order` is not touched until the end).
        let mut at = std::mem::take(&mut self.scratch);
        at.clear();
        let n = self.order.len();
        for &(from, len) in arcs {
            if len <= 0.0 || n == 0 {
                continue;
            }
            let len = len.min(360.0);
            let to = from + len;
            // Walk positions from the arc start, through north if the arc runs past it.
            let first = self.position(from);
            let (tail, head) = (first..n, 0..first);
            for i in tail.chain(head) {
                let id = self.order[i];
                let x = self.store[id].bearing_deg;
                let x_unwrapped = if x < from { x + 360.0 } else { x };
                if x_unwrapped > to + 1e-12 {
                    break;
                }
                let d = wrap360(x - from);
                let inside = d > 0.0 && d <= len;
                if inside && Some(id) != keep && !at.contains(&i) {
                    removed.push((id, x));
                    at.push(i);
                }
            }
        }
        for &(id, _) in &removed[start..] {
            self.live[id] = false;
            self.free.push(id);
        }
        let hole = match at.len() {
            0 => None,
            // The usual case: one entry, whose place the caller reuses.
            1 => Some(at[0]),
            // A few: removed where they are, the last first so the others stay put.
            2..=4 => {
                at.sort_unstable();
                for &i in at.iter().rev() {
                    self.order.remove(i);
                }
                None
            }
            _ => {
                let live = &self.live;
                self.order.retain(|&id| live[id]);
                None
            }
        };
        self.scratch = at;
        hole
    }

    /// Drops every entry older than `now_s − max_age_s`, appending what it removed to `removed`.
    pub fn expire(&mut self, now_s: f64, max_age_s: f64, removed: &mut Vec<(usize, f64)>) {
        let oldest = now_s - max_age_s;
        let start = removed.len();
        for &id in &self.order {
            if self.store[id].time_s < oldest {
                removed.push((id, self.store[id].bearing_deg));
            }
        }
        if removed.len() > start {
            for &(id, _) in &removed[start..] {
                self.live[id] = false;
                self.free.push(id);
            }
            let live = &self.live;
            self.order.retain(|&id| live[id]);
        }
    }

    /// Moves every buffered ping to where `track` puts the vehicle at its time: when the
    /// motion estimated from the sweep changes, the whole window follows the new track.
    pub fn retrack(&mut self, track: impl Fn(f64) -> [f64; 2]) {
        for &id in &self.order {
            let s = &mut self.store[id];
            s.position_ne = track(s.time_s);
        }
    }

    /// The time of the oldest buffered ping (s), `None` when empty.
    pub fn oldest_time(&self) -> Option<f64> {
        self.order
            .iter()
            .map(|&id| self.store[id].time_s)
            .min_by(f64::total_cmp)
    }

    /// Empties the buffer and forgets the previous ping.
    pub fn clear(&mut self) {
        self.store.clear();
        self.live.clear();
        self.free.clear();
        self.order.clear();
        self.previous = None;
    }

    /// The buffered pings in time order (ties by ping number), for replaying them elsewhere.
    pub fn in_time_order(&self) -> Vec<&BufferedPing> {
        let mut v: Vec<&BufferedPing> = self.order.iter().map(|&id| &self.store[id]).collect();
        v.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.ping.cmp(&b.ping)));
        v
    }
}

/// Accumulates, going backwards in time, the arcs that pings cleared, to find how far back a
/// replay must start for the buffer to equal continuous play (the seek path).
#[derive(Debug, Default, Clone)]
pub struct Coverage {
    arcs: Vec<(f64, f64)>,
}

impl Coverage {
    /// No arcs yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the arc a linked ping swept, from its predecessor's bearing by `advance` degrees.
    pub fn add(&mut self, prev_bearing: f64, advance: f64) {
        let (from, len) = if advance >= 0.0 {
            (wrap360(prev_bearing), advance)
        } else {
            (wrap360(prev_bearing + advance), -advance)
        };
        if from + len > 360.0 {
            self.arcs.push((from, 360.0));
            self.arcs.push((0.0, from + len - 360.0));
        } else {
            self.arcs.push((from, from + len));
        }
    }

    /// True when the arcs cover the whole circle.
    pub fn complete(&mut self) -> bool {
        self.arcs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut reach = 0.0;
        for &(a, b) in &self.arcs {
            if a > reach + 1e-9 {
                return false;
            }
            reach = f64::max(reach, b);
        }
        reach >= 360.0 - 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look(time_s: f64, heading: f64, head: f64, n: u64) -> Look {
        Look {
            time_s,
            bearing_deg: crate::geom::global_bearing(heading, head, 0.0),
            head_angle_deg: head,
            heading_deg: heading,
            position_ne: [0.0; 2],
            bin_length_m: 0.1,
            ping: n,
        }
    }

    fn bearings(b: &ScanBuffer) -> Vec<f64> {
        b.ordered()
            .iter()
            .map(|&id| b.get(id).map(|p| p.bearing_deg).unwrap_or(f64::NAN))
            .collect()
    }

    #[test]
    fn turning_vehicle_second_look_replaces_the_first() {
        // Figure 6: heading 10°, head 80° → 90°; later heading 50°, head 40° → 90° again.
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        let k1 = b.insert(&look(0.0, 10.0, 80.0, 1), &[1], 1.8, &mut rm);
        let k2 = b.insert(&look(5.0, 50.0, 40.0, 2), &[2], 1.8, &mut rm);
        assert_eq!(rm, vec![(k1, 90.0)]);
        assert_eq!(b.len(), 1);
        assert_eq!(b.get(k2).map(|s| s.ping), Some(2));
    }

    #[test]
    fn a_steady_revolution_keeps_one_entry_per_step() {
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        for i in 0..600u64 {
            b.insert(
                &look(i as f64 * 0.05, 0.0, (i % 200) as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
        }
        assert_eq!(b.len(), 200);
        let v = bearings(&b);
        for w in v.windows(2) {
            assert!((w[1] - w[0] - 1.8).abs() < 1e-9, "{w:?}");
        }
    }

    #[test]
    fn turning_with_the_head_leaves_no_stale_looks_between_new_ones() {
        // The head steps 1.8° per ping while the vehicle turns 0.45° per ping the same way: the
        // beam advances 2.25° per ping, so a grid of 1.8° slots would keep every fifth slot of
        // the previous revolution. Here the swept arcs are cleared: only the newest pings remain.
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        for i in 0..200u64 {
            b.insert(
                &look(i as f64 * 0.1, 0.0, (i % 200) as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
        }
        for i in 200..400u64 {
            let heading = (i - 200) as f64 * 0.45;
            b.insert(
                &look(i as f64 * 0.1, heading, (i % 200) as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
        }
        let recent: Vec<_> = b
            .ordered()
            .iter()
            .filter_map(|&id| b.get(id))
            .filter(|p| p.ping >= 200)
            .collect();
        // The turn swept 200 × 2.25° = 450°: more than a circle, every older look is gone.
        assert_eq!(recent.len(), b.len());
        let v = bearings(&b);
        for w in v.windows(2) {
            assert!(w[1] - w[0] <= 2.25 + 1e-9, "hole between {w:?}");
            assert!(w[1] - w[0] >= 0.45 - 1e-9, "double look at {w:?}");
        }
    }

    #[test]
    fn turning_against_the_head_keeps_the_new_sweep_dense() {
        // The vehicle turns −1.6° per ping against a 1.8° step: the beam creeps 0.2° per ping.
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        for i in 0..50u64 {
            let heading = -1.6 * i as f64;
            b.insert(
                &look(i as f64 * 0.1, heading, i as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
        }
        // Each ping replaces looks within 0.225° (a quarter step) only: all 50 stay.
        assert_eq!(b.len(), 50);
    }

    #[test]
    fn a_sector_edge_return_replaces_the_outgoing_looks() {
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        let heads = [0.0, 1.8, 3.6, 5.4, 3.6, 1.8, 0.0];
        for (i, h) in heads.iter().enumerate() {
            b.insert(&look(i as f64 * 0.1, 0.0, *h, i as u64), &[0], 1.8, &mut rm);
        }
        assert_eq!(b.len(), 4);
        let pings: Vec<u64> = b
            .ordered()
            .iter()
            .filter_map(|&id| b.get(id))
            .map(|p| p.ping)
            .collect();
        assert_eq!(pings, vec![6, 5, 4, 3]);
    }

    #[test]
    fn a_dropped_ping_leaves_a_wider_spacing_not_a_stale_look() {
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        for i in 0..10u64 {
            b.insert(
                &look(i as f64 * 0.1, 0.0, i as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
        }
        // Second pass: ping at 9.0° lost.
        for i in 10..20u64 {
            if i == 15 {
                continue;
            }
            let id = b.insert(
                &look(i as f64 * 0.1, 0.0, (i - 10) as f64 * 1.8, i),
                &[0],
                1.8,
                &mut rm,
            );
            if i == 16 {
                assert!((b.get(id).map(|p| p.spacing_deg).unwrap_or(0.0) - 3.6).abs() < 1e-9);
            }
        }
        assert_eq!(b.len(), 9);
        assert!(
            b.ordered()
                .iter()
                .filter_map(|&id| b.get(id))
                .all(|p| p.ping >= 10)
        );
    }

    #[test]
    fn old_pings_expire() {
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        b.insert(&look(0.0, 0.0, 10.0, 1), &[0], 1.8, &mut rm);
        b.insert(&look(8.0, 0.0, 20.0, 2), &[0], 1.8, &mut rm);
        rm.clear();
        b.expire(12.0, 5.0, &mut rm);
        assert_eq!(rm.len(), 1);
        assert_eq!(bearings(&b), vec![20.0]);
    }

    #[test]
    fn nearest_crosses_north() {
        let mut b = ScanBuffer::new();
        let mut rm = Vec::new();
        let a = b.insert(&look(0.0, 0.0, 359.0, 1), &[0], 1.8, &mut rm);
        let c = b.insert(&look(9.0, 0.0, 90.0, 2), &[0], 1.8, &mut rm);
        assert_eq!(b.nearest(0.5), Some(a));
        assert_eq!(b.nearest(80.0), Some(c));
    }

    #[test]
    fn coverage_of_the_circle() {
        let mut c = Coverage::new();
        for i in 0..199 {
            c.add(i as f64 * 1.8, 1.8);
        }
        assert!(!c.complete());
        c.add(358.2, 1.8);
        assert!(c.complete());
    }

    #[test]
    fn the_order_stays_sorted_and_complete_under_any_sequence_of_looks() {
        let mut rnd = crate::engine::test_rng::uniform(99);
        for case in 0..40 {
            let mut buf = ScanBuffer::new();
            let step = [0.225, 0.9, 1.8, 3.6][case % 4];
            let (mut bearing, mut t) = (rnd() * 360.0, 0.0);
            let mut removed = Vec::new();
            for k in 0..600u64 {
                // Steps forward, sometimes back (a sector scan turning), jitter, gaps.
                let dir = if (k / 97) % 2 == 0 { 1.0 } else { -1.0 };
                bearing += dir * step * (1.0 + 0.6 * (rnd() - 0.5))
                    + if rnd() < 0.02 { 20.0 } else { 0.0 };
                t += 0.05 + if rnd() < 0.01 { 3.0 } else { 0.0 };
                let look = Look {
                    time_s: t,
                    bearing_deg: bearing,
                    head_angle_deg: 0.0,
                    heading_deg: 0.0,
                    position_ne: [0.0; 2],
                    bin_length_m: 0.1,
                    ping: k,
                };
                removed.clear();
                buf.insert(&look, &[1, 2, 3], step, &mut removed);
                let keys: Vec<(f64, usize)> = buf
                    .order
                    .iter()
                    .map(|&o| (buf.store[o].bearing_deg, o))
                    .collect();
                assert!(
                    keys.windows(2).all(|w| w[0] < w[1]),
                    "case {case} ping {k}: unsorted"
                );
                let live = buf.live.iter().filter(|&&l| l).count();
                assert_eq!(live, buf.order.len(), "case {case} ping {k}");
                assert!(
                    buf.order.iter().all(|&o| buf.live[o]),
                    "case {case} ping {k}: stale id"
                );
                // The search from the last insert's place finds what a binary search finds,
                // near it and far from it.
                let near = wrap360(bearing + (rnd() - 0.5) * 4.0 * step);
                for x in [near, rnd() * 360.0, wrap360(bearing)] {
                    let want = buf.order.partition_point(|&o| buf.store[o].bearing_deg < x);
                    assert_eq!(buf.position(x), want, "case {case} ping {k}: {x}");
                }
            }
        }
    }
}
