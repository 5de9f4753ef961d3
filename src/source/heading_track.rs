//! Pairs pings with headings. Recordings take the latest reading before the ping (exactly
//! reproducible on replay). Live sources take the heading at the ping's receive time,
//! extrapolated along the turn seen over the last readings (a compass at 10 Hz lags a turning
//! vehicle otherwise), never further than [`MAX_EXTRAPOLATION_S`] and never across a gap in the
//! readings. The turn is measured over at least [`MIN_RATE_BASE_S`] (readings microseconds apart
//! — two talkers on one port — say nothing of a turn), and a turn faster than
//! [`MAX_YAW_RATE_DEG_S`] is not believed: the latest reading is held.

use crate::geom::{wrap180, wrap360};
use crate::source::Heading;

/// Longest extrapolation past the newest reading (s).
pub const MAX_EXTRAPOLATION_S: f64 = 0.5;
/// Readings farther apart than this are not used to estimate the turn rate (s).
const MAX_READING_GAP_S: f64 = 2.0;
/// The shortest interval a turn rate is measured over (s).
pub const MIN_RATE_BASE_S: f64 = 0.05;
/// The fastest turn believed (deg/s): a small ROV turns at 90°/s at most (a BlueROV2 flat out
/// about 80°/s); a faster "turn" is two sources disagreeing or a bad reading.
pub const MAX_YAW_RATE_DEG_S: f64 = 180.0;

/// Readings kept to measure the turn over (at 10–100 Hz, more than [`MIN_RATE_BASE_S`]).
const KEPT: usize = 16;

/// The latest heading readings.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeadingTrack {
    /// The newest readings, newest at `(head + KEPT - 1) % KEPT`.
    ring: [Option<Heading>; KEPT],
    head: usize,
    last: Option<Heading>,
    /// The newest reading at least [`MIN_RATE_BASE_S`] older than `last`.
    before: Option<Heading>,
    /// Extrapolate to the ping's time (live sources); otherwise hold the latest reading.
    pub extrapolate: bool,
}

impl HeadingTrack {
    /// Takes a reading (non-finite ones are ignored).
    pub fn update(&mut self, h: Heading) {
        if !(h.degrees.is_finite() && h.time_s.is_finite()) {
            return;
        }
        self.ring[self.head] = Some(h);
        self.head = (self.head + 1) % KEPT;
        self.last = Some(h);
        // The base: the newest kept reading far enough back to measure a turn over.
        self.before = (1..KEPT)
            .filter_map(|k| self.ring[(self.head + KEPT - 1 - k) % KEPT])
            .find(|r| h.time_s - r.time_s >= MIN_RATE_BASE_S)
            .or(self
                .before
                .filter(|b| h.time_s - b.time_s >= MIN_RATE_BASE_S));
    }

    /// Heading at time `t_s` (0 before the first reading).
    pub fn at(&self, t_s: f64) -> f64 {
        let Some(l) = self.last else { return 0.0 };
        let dt = t_s - l.time_s;
        match self.before {
            Some(b)
                if self.extrapolate
                    && dt > 0.0
                    && dt <= MAX_EXTRAPOLATION_S
                    && l.time_s - b.time_s >= MIN_RATE_BASE_S
                    && l.time_s - b.time_s <= MAX_READING_GAP_S =>
            {
                let rate = wrap180(l.degrees - b.degrees) / (l.time_s - b.time_s);
                if rate.abs() <= MAX_YAW_RATE_DEG_S {
                    wrap360(l.degrees + rate * dt)
                } else {
                    l.degrees
                }
            }
            _ => l.degrees,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_talkers_microseconds_apart_or_absurd_readings_never_make_a_turn() {
        let mut t = HeadingTrack {
            extrapolate: true,
            ..HeadingTrack::default()
        };
        // 10° and 12° 0.1 ms apart every 100 ms: whatever the ping's time, 10–12°.
        for k in 0..50 {
            let t0 = f64::from(k) * 0.1;
            t.update(Heading {
                time_s: t0,
                degrees: 10.0,
            });
            t.update(Heading {
                time_s: t0 + 1e-4,
                degrees: 12.0,
            });
            for dt in [0.0, 0.001, 0.02, 0.05, 0.09] {
                let h = t.at(t0 + 1e-4 + dt);
                assert!((9.0..=13.0).contains(&h), "at {}: {h}", t0 + dt);
            }
        }
        // A reading that swings 180° in 0.1 s: held, not extrapolated.
        let mut t = HeadingTrack {
            extrapolate: true,
            ..HeadingTrack::default()
        };
        t.update(Heading {
            time_s: 0.0,
            degrees: 0.0,
        });
        t.update(Heading {
            time_s: 0.1,
            degrees: 180.0,
        });
        assert_eq!(t.at(0.2), 180.0);
    }

    #[test]
    fn recordings_hold_the_latest_reading() {
        let mut t = HeadingTrack::default();
        t.update(Heading {
            time_s: 1.0,
            degrees: 10.0,
        });
        t.update(Heading {
            time_s: 1.1,
            degrees: 12.0,
        });
        assert_eq!(t.at(1.15), 12.0);
    }

    #[test]
    fn live_extrapolates_along_the_turn() {
        let mut t = HeadingTrack {
            extrapolate: true,
            ..HeadingTrack::default()
        };
        assert_eq!(t.at(5.0), 0.0);
        t.update(Heading {
            time_s: 1.0,
            degrees: 350.0,
        });
        assert_eq!(t.at(1.05), 350.0, "one reading: held");
        t.update(Heading {
            time_s: 1.1,
            degrees: 352.0,
        }); // 20°/s
        assert!((t.at(1.1) - 352.0).abs() < 1e-9);
        assert!((t.at(1.15) - 353.0).abs() < 1e-9);
        assert_eq!(t.at(2.0), 352.0, "beyond 0.5 s: held");
        t.update(Heading {
            time_s: 1.2,
            degrees: 359.0,
        });
        t.update(Heading {
            time_s: 1.3,
            degrees: 1.0,
        }); // across north: +2° in 0.1 s
        assert!((t.at(1.35) - 2.0).abs() < 1e-9);
        assert_eq!(
            t.at(1.0),
            1.0,
            "a ping older than the reading takes the reading"
        );
    }
}
