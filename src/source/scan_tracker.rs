//! Tells when the head has completed a revolution or a sector sweep, so `extract --every scan`
//! writes one line per look at the surroundings.

use crate::geom::wrap180;

/// Follows head angles ping by ping.
#[derive(Debug, Clone, Default)]
pub struct ScanTracker {
    last: Option<f64>,
    travelled: f64,
    direction: f64,
}

impl ScanTracker {
    /// A tracker that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes the next head angle; true when a revolution (360° of travel) or a sweep (the head
    /// reversed at a sector limit) has completed since the last `true`.
    pub fn update(&mut self, head_angle_deg: f64) -> bool {
        let Some(last) = self.last.replace(head_angle_deg) else {
            return false;
        };
        let d = wrap180(head_angle_deg - last);
        if d == 0.0 {
            return false;
        }
        let dir = d.signum();
        let reversed =
            self.direction != 0.0 && dir != self.direction && self.travelled > d.abs() * 1.5;
        self.direction = dir;
        if reversed {
            self.travelled = d.abs();
            return true;
        }
        self.travelled += d.abs();
        if self.travelled >= 360.0 - 1e-9 {
            self.travelled -= 360.0;
            return true;
        }
        false
    }

    /// Forgets the history, as after a seek.
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_circles_count_once_per_revolution() {
        let mut t = ScanTracker::new();
        let hits: Vec<usize> = (0..=600)
            .filter(|&i| t.update((i % 200) as f64 * 1.8))
            .collect();
        assert_eq!(hits, vec![200, 400, 600]);
    }

    #[test]
    fn sector_sweeps_count_at_each_reversal() {
        // −45° … +45° in 9° steps, back and forth.
        let mut angles = Vec::new();
        for _ in 0..3 {
            angles.extend((0..=10).map(|i| -45.0 + 9.0 * i as f64));
            angles.extend((1..10).rev().map(|i| -45.0 + 9.0 * i as f64));
        }
        let mut t = ScanTracker::new();
        let hits: Vec<usize> = angles
            .iter()
            .enumerate()
            .filter(|(_, a)| t.update(**a))
            .map(|(i, _)| i)
            .collect();
        // The head turns back after index 10, 20, 30…: the sweep ends on the first ping back.
        assert_eq!(hits, vec![11, 21, 31, 41, 51]);
    }
}
