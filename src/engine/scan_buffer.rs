//! Stage 2 — the scan buffer: one slot per global bearing (section 2.2, Figure 6). A newer ping
//! at the same global bearing replaces the older one, so two looks at one piece of wall while
//! the vehicle turns land on one slot instead of being fitted twice.

use super::angle::wrap360;

/// One buffered ping: its raw profile (kept so a filter change can re-run Algorithm 1) and the
/// geometry needed to place its wall point.
#[derive(Debug, Clone, Default)]
pub struct SlotPing {
    /// Receive time (s).
    pub time_s: f64,
    /// Exact global bearing θg = ψ + θs + mount offset (deg, [0, 360)).
    pub bearing_deg: f64,
    /// Head angle θs (deg, clockwise from forward).
    pub head_angle_deg: f64,
    /// Vehicle heading ψ at the ping (deg).
    pub heading_deg: f64,
    /// Range of one bin (m).
    pub bin_length_m: f64,
    /// Raw intensities, bin 0 first.
    pub intensities: Vec<u8>,
    /// Running ping number, for tracing a point back to its ping.
    pub ping: u64,
}

/// Slots of one revolution of global bearing.
#[derive(Debug, Clone)]
pub struct ScanBuffer {
    slot_deg: f64,
    slots: Vec<SlotPing>,
    occupied: Vec<bool>,
}

/// Number of slots for a requested slot width: a whole number per circle, at least 4.
pub fn slot_count(slot_deg: f64) -> usize {
    let n = (360.0 / slot_deg).round();
    if n.is_finite() && n >= 4.0 {
        (n as usize).min(1 << 20)
    } else {
        4
    }
}

impl ScanBuffer {
    /// An empty buffer whose slots are about `slot_deg` wide (rounded to divide the circle).
    pub fn new(slot_deg: f64) -> Self {
        let n = slot_count(slot_deg);
        Self {
            slot_deg: 360.0 / n as f64,
            slots: vec![SlotPing::default(); n],
            occupied: vec![false; n],
        }
    }

    /// Exact width of one slot (deg).
    pub fn slot_deg(&self) -> f64 {
        self.slot_deg
    }

    /// Number of slots in the circle.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True when no slot holds a ping.
    pub fn is_empty(&self) -> bool {
        !self.occupied.iter().any(|&o| o)
    }

    /// The slot a global bearing falls in (slot k is centred on k × slot width).
    pub fn slot_of(&self, bearing_deg: f64) -> usize {
        let k = (wrap360(bearing_deg) / self.slot_deg).round() as usize;
        k % self.slots.len()
    }

    /// The ping held by slot `k`, if any.
    pub fn get(&self, k: usize) -> Option<&SlotPing> {
        if self.occupied.get(k).copied().unwrap_or(false) {
            self.slots.get(k)
        } else {
            None
        }
    }

    /// Stores a ping in its slot, replacing whatever was there; returns the slot index.
    /// The slot's profile buffer is reused, so steady-state operation does not allocate.
    pub fn insert(&mut self, ping: &SlotPing) -> usize {
        let k = self.slot_of(ping.bearing_deg);
        let s = &mut self.slots[k];
        s.time_s = ping.time_s;
        s.bearing_deg = wrap360(ping.bearing_deg);
        s.head_angle_deg = ping.head_angle_deg;
        s.heading_deg = ping.heading_deg;
        s.bin_length_m = ping.bin_length_m;
        s.ping = ping.ping;
        s.intensities.clear();
        s.intensities.extend_from_slice(&ping.intensities);
        self.occupied[k] = true;
        k
    }

    /// Empties every slot older than `now_s − max_age_s`; returns the slots emptied.
    pub fn expire(&mut self, now_s: f64, max_age_s: f64, emptied: &mut Vec<usize>) {
        emptied.clear();
        let oldest = now_s - max_age_s;
        for (k, (s, occ)) in self.slots.iter().zip(self.occupied.iter_mut()).enumerate() {
            if *occ && s.time_s < oldest {
                *occ = false;
                emptied.push(k);
            }
        }
    }

    /// Empties every slot.
    pub fn clear(&mut self) {
        self.occupied.iter_mut().for_each(|o| *o = false);
    }

    /// Replaces slot `k`'s profile, reusing its buffer.
    pub fn set_intensities(&mut self, k: usize, intensities: &[u8]) {
        if let Some(s) = self.slots.get_mut(k) {
            s.intensities.clear();
            s.intensities.extend_from_slice(intensities);
        }
    }

    /// The same pings re-binned into slots of a new width; where two land on one new slot the
    /// newer one is kept, as if they had arrived in time order.
    pub fn rebinned(&self, slot_deg: f64) -> Self {
        self.rebinned_with(slot_deg, |p| p.bearing_deg)
    }

    /// As [`ScanBuffer::rebinned`], with each ping's bearing recomputed (a new mount offset).
    pub fn rebinned_with(&self, slot_deg: f64, bearing: impl Fn(&SlotPing) -> f64) -> Self {
        let mut out = Self::new(slot_deg);
        let mut order: Vec<usize> = (0..self.slots.len())
            .filter(|&k| self.occupied[k])
            .collect();
        order.sort_by(|&a, &b| {
            let (sa, sb) = (&self.slots[a], &self.slots[b]);
            sa.time_s.total_cmp(&sb.time_s).then(sa.ping.cmp(&sb.ping))
        });
        for k in order {
            let mut p = self.slots[k].clone();
            p.bearing_deg = bearing(&p);
            out.insert(&p);
        }
        out
    }

    /// Occupied slot indices in ascending order.
    pub fn occupied(&self) -> impl Iterator<Item = usize> + '_ {
        self.occupied
            .iter()
            .enumerate()
            .filter(|(_, o)| **o)
            .map(|(k, _)| k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ping(time_s: f64, heading: f64, head: f64, n: u64) -> SlotPing {
        SlotPing {
            time_s,
            bearing_deg: heading + head,
            head_angle_deg: head,
            heading_deg: heading,
            bin_length_m: 0.1,
            intensities: vec![n as u8; 4],
            ping: n,
        }
    }

    #[test]
    fn slot_width_divides_the_circle() {
        assert_eq!(ScanBuffer::new(1.8).len(), 200);
        assert_eq!(ScanBuffer::new(0.05625).len(), 6400);
        let b = ScanBuffer::new(7.0); // 51.43 → 51 slots
        assert_eq!(b.len(), 51);
        assert!((b.slot_deg() * 51.0 - 360.0).abs() < 1e-9);
    }

    #[test]
    fn turning_vehicle_maps_two_looks_onto_one_slot() {
        // Figure 6: heading 10°, head 80° → 90°; later heading 50°, head 40° → 90° again.
        let mut b = ScanBuffer::new(1.8);
        let k1 = b.insert(&ping(0.0, 10.0, 80.0, 1));
        let k2 = b.insert(&ping(5.0, 50.0, 40.0, 2));
        assert_eq!(k1, k2);
        assert_eq!(k1, 50);
        assert_eq!(b.occupied().count(), 1);
        assert_eq!(
            b.get(k1).map(|s| s.ping),
            Some(2),
            "the newer look replaces the older"
        );
    }

    #[test]
    fn bearings_near_north_share_slot_zero() {
        let b = ScanBuffer::new(1.8);
        assert_eq!(b.slot_of(359.5), 0);
        assert_eq!(b.slot_of(0.4), 0);
        assert_eq!(b.slot_of(-0.4), 0);
        assert_eq!(b.slot_of(1.0), 1);
    }

    #[test]
    fn old_points_expire() {
        let mut b = ScanBuffer::new(1.8);
        b.insert(&ping(0.0, 0.0, 10.0, 1));
        b.insert(&ping(8.0, 0.0, 20.0, 2));
        let mut emptied = Vec::new();
        b.expire(12.0, 5.0, &mut emptied);
        assert_eq!(emptied, vec![b.slot_of(10.0)]);
        assert_eq!(b.occupied().collect::<Vec<_>>(), vec![b.slot_of(20.0)]);
    }

    #[test]
    fn rebinning_keeps_the_newest_ping_per_slot() {
        let mut b = ScanBuffer::new(0.9);
        b.insert(&ping(2.0, 0.0, 90.0, 2));
        b.insert(&ping(1.0, 0.0, 90.9, 1));
        let r = b.rebinned(3.6);
        assert_eq!(r.len(), 100);
        let k = r.slot_of(90.0);
        assert_eq!(r.get(k).map(|s| s.ping), Some(2));
        assert_eq!(r.occupied().count(), 1);
    }
}
