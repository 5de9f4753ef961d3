//! Pairs pings with headings. Recordings take the latest reading before the ping (exactly
//! reproducible on replay). Live sources take the heading at the ping's receive time,
//! extrapolated along the turn seen between the last two readings (a compass at 10 Hz lags a
//! turning vehicle otherwise), never further than [`MAX_EXTRAPOLATION_S`] and never across a gap
//! in the readings.

use crate::geom::{wrap180, wrap360};
use crate::source::Heading;

/// Longest extrapolation past the newest reading (s).
pub const MAX_EXTRAPOLATION_S: f64 = 0.5;
/// Readings farther apart than this are not used to estimate the turn rate (s).
const MAX_READING_GAP_S: f64 = 2.0;

/// The last two heading readings.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeadingTrack {
    last: Option<Heading>,
    before: Option<Heading>,
    /// Extrapolate to the ping's time (live sources); otherwise hold the latest reading.
    pub extrapolate: bool,
}

impl HeadingTrack {
    /// Takes a reading (non-finite ones are ignored).
    pub fn update(&mut self, h: Heading) {
        if h.degrees.is_finite() && h.time_s.is_finite() {
            self.before = self.last;
            self.last = Some(h);
        }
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
                    && l.time_s - b.time_s > 0.0
                    && l.time_s - b.time_s <= MAX_READING_GAP_S =>
            {
                let rate = wrap180(l.degrees - b.degrees) / (l.time_s - b.time_s);
                wrap360(l.degrees + rate * dt)
            }
            _ => l.degrees,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
