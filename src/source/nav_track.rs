//! Pairs pings with the vehicle's position. A navigation source gives fixes at 2–10 Hz, each
//! with centimetres of noise; a ping takes the position of a straight track fitted (least
//! squares) to the fixes of the last [`TRACK_WINDOW_S`], at the ping's time, so a vehicle at
//! 0.5 m/s seen at 5 Hz is not placed up to 10 cm behind itself and the noise of one fix does
//! not shift a run of wall points. Only past fixes are used, so the same fixes give the same
//! positions live and on replay. A track is believed only up to [`MAX_SPEED_M_S`] and over
//! fixes at least [`MIN_BASE_S`] apart (two talkers a millisecond apart must not make a vehicle
//! race), and never carried further than [`MAX_EXTRAPOLATION_S`] past the newest fix: after
//! that the newest fix holds (the walls keep its frame). A source that reports its velocity
//! (a DVL) is followed along it from the newest fix instead.

use std::collections::VecDeque;

use crate::source::Nav;

/// Longest time a fix is moved along the velocity (s).
pub const MAX_EXTRAPOLATION_S: f64 = 1.0;
/// Fastest believable vehicle (m/s): a small ROV does under 2 m/s.
pub const MAX_SPEED_M_S: f64 = 5.0;
/// Shortest time spanned by the fixes a track is fitted to (s).
pub const MIN_BASE_S: f64 = 0.05;
/// Fixes within this time of the newest make the track (s).
pub const TRACK_WINDOW_S: f64 = 1.0;
/// Most fixes kept for the track.
const MAX_FIXES: usize = 64;
/// A fix older than this, at a ping, makes the navigation stale (s).
pub const STALE_AFTER_S: f64 = 2.0;

/// What is known of the navigation at a ping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavState {
    /// No fix yet: the engine works as if the vehicle stood still.
    None,
    /// Fixes arriving.
    Streaming,
    /// The newest fix is older than [`STALE_AFTER_S`]: its position holds.
    Stale,
}

/// Fixes that agree with each other, refused against the track, that make the track start
/// again from them: one absurd fix (a first fix 5 km off, one 1e9 s in the future) is outvoted
/// by the consistent fixes that follow it instead of holding the position for the rest of the
/// dive.
pub const CONFIRM_FIXES: usize = 3;

/// Why fixes were refused, counted by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NavRefusals {
    /// No vehicle has this fix ([`Nav::implausible`]).
    pub implausible: u64,
    /// Older than the newest fix.
    pub back_in_time: u64,
    /// Farther from the newest fix than the fastest vehicle gets in the time between them.
    pub jump: u64,
    /// Times the track started again from a run of fixes that agreed with each other
    /// ([`CONFIRM_FIXES`]), dropping the fixes they outvoted.
    pub reanchored: u64,
}

impl NavRefusals {
    /// Fixes refused, whatever the reason.
    pub fn total(&self) -> u64 {
        self.implausible + self.back_in_time + self.jump
    }

    /// `1 refused (jump), re-anchored once`, or `None` when nothing was refused.
    pub fn describe(&self) -> Option<String> {
        if self.total() == 0 && self.reanchored == 0 {
            return None;
        }
        let reasons: Vec<String> = [
            (self.jump, "jump"),
            (self.back_in_time, "back in time"),
            (self.implausible, "implausible"),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, why)| format!("{n} {why}"))
        .collect();
        let mut s = format!("{} refused ({})", self.total(), reasons.join(", "));
        if self.reanchored > 0 {
            s.push_str(&format!(", re-anchored {}×", self.reanchored));
        }
        Some(s)
    }
}

/// The newest fixes, and the fixes refused.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NavTrack {
    /// Fixes of the last [`TRACK_WINDOW_S`], oldest first (the newest is last).
    recent: VecDeque<Nav>,
    /// The fitted track: (time, position) at its mean time and its velocity.
    track: Option<(f64, [f64; 2], [f64; 2])>,
    /// Fixes refused against the track since the last one taken, that agree with each other
    /// (each in time order and within reach of the one before), oldest first: when
    /// [`CONFIRM_FIXES`] of them agree, the track starts again from them.
    doubted: Vec<Nav>,
    /// Fixes refused, by reason.
    pub refused: NavRefusals,
}

/// True when `b` can follow `a`: not earlier, and no farther than the fastest vehicle gets in
/// the time between them (with 0.5 m of allowance for noise and a fix after a pause).
fn follows(a: &Nav, b: &Nav) -> bool {
    let d = (b.north_m - a.north_m).hypot(b.east_m - a.east_m);
    b.time_s >= a.time_s && d <= 0.5 + MAX_SPEED_M_S * (b.time_s - a.time_s)
}

impl NavTrack {
    /// Takes a fix. One no vehicle can have is refused; one that goes back in time or jumps
    /// faster than [`MAX_SPEED_M_S`] from the newest is refused and doubted: when
    /// [`CONFIRM_FIXES`] doubted fixes in a row agree with each other, they outvote the track,
    /// which starts again from them. Every refusal is counted by reason.
    pub fn update(&mut self, n: Nav) {
        if n.implausible().is_some() {
            self.refused.implausible += 1;
            return;
        }
        match self.recent.back() {
            Some(l) if n.time_s < l.time_s => self.refused.back_in_time += 1,
            Some(l) if !follows(l, &n) => self.refused.jump += 1,
            _ => {
                self.doubted.clear();
                self.take(n);
                return;
            }
        }
        if self.doubted.last().is_some_and(|d| !follows(d, &n)) {
            self.doubted.clear();
        }
        self.doubted.push(n);
        if self.doubted.len() >= CONFIRM_FIXES {
            self.refused.reanchored += 1;
            self.recent.clear();
            for d in std::mem::take(&mut self.doubted) {
                self.take(d);
            }
        }
    }

    /// Appends a fix the track accepts and fits the track again.
    fn take(&mut self, n: Nav) {
        self.recent.push_back(n);
        while self.recent.len() > MAX_FIXES
            || self
                .recent
                .front()
                .is_some_and(|f| n.time_s - f.time_s > TRACK_WINDOW_S)
        {
            self.recent.pop_front();
        }
        self.track = self.fit();
    }

    /// The straight track through the recent fixes (least squares in time), when they span at
    /// least [`MIN_BASE_S`] and give a believable speed.
    fn fit(&self) -> Option<(f64, [f64; 2], [f64; 2])> {
        let (first, last) = (self.recent.front()?, self.recent.back()?);
        if last.time_s - first.time_s < MIN_BASE_S {
            return None;
        }
        let k = self.recent.len() as f64;
        let mean = |f: fn(&Nav) -> f64| self.recent.iter().map(f).sum::<f64>() / k;
        let (t, n, e) = (mean(|f| f.time_s), mean(|f| f.north_m), mean(|f| f.east_m));
        let (mut stt, mut stn, mut ste) = (0.0, 0.0, 0.0);
        for f in &self.recent {
            let dt = f.time_s - t;
            stt += dt * dt;
            stn += dt * (f.north_m - n);
            ste += dt * (f.east_m - e);
        }
        let v = [stn / stt, ste / stt];
        (stt > 0.0 && v[0].hypot(v[1]) <= MAX_SPEED_M_S).then_some((t, [n, e], v))
    }

    /// The newest fix.
    pub fn last(&self) -> Option<&Nav> {
        self.recent.back()
    }

    /// The state at time `t_s`.
    pub fn state(&self, t_s: f64) -> NavState {
        match self.recent.back() {
            None => NavState::None,
            Some(l) if t_s - l.time_s > STALE_AFTER_S => NavState::Stale,
            Some(_) => NavState::Streaming,
        }
    }

    /// The source's own velocity at the newest fix (north, east; m/s), when it reports a
    /// believable one.
    fn reported_velocity(&self) -> Option<[f64; 2]> {
        let v = self.recent.back()?.velocity_ned?;
        (v[0].is_finite() && v[1].is_finite() && v[0].hypot(v[1]) <= MAX_SPEED_M_S)
            .then_some([v[0], v[1]])
    }

    /// The velocity the position is carried along (north, east; m/s), when one is believed.
    pub fn velocity_ne(&self) -> Option<[f64; 2]> {
        self.reported_velocity().or(self.track.map(|(_, _, v)| v))
    }

    /// The vehicle's position (north, east; m) at time `t_s`, `None` before the first fix.
    pub fn at(&self, t_s: f64) -> Option<[f64; 2]> {
        let l = self.recent.back()?;
        let dt = t_s - l.time_s;
        if dt > MAX_EXTRAPOLATION_S {
            return Some([l.north_m, l.east_m]);
        }
        let along = |p: [f64; 2], v: [f64; 2], dt: f64| [p[0] + v[0] * dt, p[1] + v[1] * dt];
        Some(match (self.reported_velocity(), self.track) {
            (Some(v), _) => along([l.north_m, l.east_m], v, dt.max(0.0)),
            (None, Some((t0, p, v))) => along(p, v, t_s - t0),
            (None, None) => [l.north_m, l.east_m],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fix(t: f64, n: f64, e: f64) -> Nav {
        Nav {
            time_s: t,
            north_m: n,
            east_m: e,
            depth_m: None,
            velocity_ned: None,
        }
    }

    #[test]
    fn a_ping_between_fixes_is_placed_along_the_track() {
        let mut t = NavTrack::default();
        assert_eq!(t.at(0.0), None);
        assert_eq!(t.state(0.0), NavState::None);
        t.update(fix(0.0, 10.0, 20.0));
        assert_eq!(t.at(0.1), Some([10.0, 20.0]), "one fix: held");
        t.update(fix(0.2, 10.1, 20.0));
        let p = t.at(0.3).expect("fix");
        assert!(
            (p[0] - 10.15).abs() < 1e-12 && (p[1] - 20.0).abs() < 1e-12,
            "{p:?}"
        );
        // Fixes with ±1 cm of alternating noise along a straight track: the track, not the
        // noise.
        let mut noisy = NavTrack::default();
        for k in 0..=10 {
            let s = k as f64 * 0.2;
            let noise = if k % 2 == 0 { 0.01 } else { -0.01 };
            noisy.update(fix(s, 0.5 * s + noise, 0.0));
        }
        let p = noisy.at(2.1).expect("fix");
        assert!((p[0] - 1.05).abs() < 0.006, "{p:?}");
        // Beyond the extrapolation limit the newest fix holds, and later it is stale.
        assert_eq!(t.at(1.5), Some([10.1, 20.0]));
        assert_eq!(t.state(1.5), NavState::Streaming);
        assert_eq!(t.state(2.3), NavState::Stale);
    }

    #[test]
    fn a_reported_velocity_is_used_before_differences() {
        let mut t = NavTrack::default();
        t.update(fix(0.0, 0.0, 0.0));
        let mut f = fix(0.2, 0.0, 0.0);
        f.velocity_ned = Some([0.0, 0.5, 0.0]);
        t.update(f);
        let p = t.at(0.4).expect("fix");
        assert!((p[1] - 0.1).abs() < 1e-12 && p[0].abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn near_simultaneous_fixes_and_jumps_do_not_make_a_velocity() {
        let mut t = NavTrack::default();
        t.update(fix(0.0, 0.0, 0.0));
        t.update(fix(0.0005, 0.01, 0.0));
        // 1 cm in 0.5 ms is 20 m/s: too short a base, so no velocity at all.
        assert_eq!(t.velocity_ne(), None);
        assert_eq!(t.at(0.5), Some([0.01, 0.0]));
        t.update(fix(0.1, 100.0, 0.0));
        assert_eq!(t.refused.jump, 1, "a 100 m jump in 0.1 s is refused");
        t.update(fix(0.0001, 0.0, 0.0));
        assert_eq!(t.refused.back_in_time, 1, "a fix back in time is refused");
        t.update(fix(0.2, f64::NAN, 0.0));
        assert_eq!((t.refused.implausible, t.refused.total()), (1, 3));
        assert_eq!(t.last().map(|l| l.north_m), Some(0.01));
    }

    /// A track at 0.2 m/s north from (0, 0), fixes every 0.2 s from `from_s`.
    fn along(t: &mut NavTrack, from_s: f64, fixes: usize) {
        for k in 0..fixes {
            let s = from_s + k as f64 * 0.2;
            t.update(fix(s, 0.2 * s, 0.0));
        }
    }

    #[test]
    fn a_first_fix_far_off_is_outvoted_by_the_fixes_that_follow() {
        let mut t = NavTrack::default();
        t.update(fix(0.0, 5000.0, 0.0));
        along(&mut t, 0.2, 10);
        assert_eq!(t.refused.jump, CONFIRM_FIXES as u64);
        assert_eq!(t.refused.reanchored, 1);
        let p = t.at(2.0).expect("a position");
        assert!((p[0] - 0.4).abs() < 1e-9 && p[1].abs() < 1e-9, "{p:?}");
        assert_eq!(
            t.refused.describe().as_deref(),
            Some("3 refused (3 jump), re-anchored 1×")
        );
    }

    #[test]
    fn one_fix_in_the_far_future_does_not_refuse_the_rest_of_the_dive() {
        let mut t = NavTrack::default();
        along(&mut t, 0.0, 5);
        t.update(fix(1e9, 0.0, 0.0));
        along(&mut t, 1.0, 20);
        assert_eq!(t.refused.back_in_time, CONFIRM_FIXES as u64);
        assert_eq!(t.last().map(|l| l.time_s), Some(1.0 + 19.0 * 0.2));
        let p = t.at(4.8).expect("a position");
        assert!((p[0] - 0.96).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn one_outlier_in_a_track_is_refused_and_the_track_goes_on() {
        let mut t = NavTrack::default();
        along(&mut t, 0.0, 5);
        t.update(fix(1.0, 5000.0, 0.0));
        along(&mut t, 1.2, 5);
        assert_eq!((t.refused.jump, t.refused.reanchored), (1, 0));
        // Outliers that do not agree with each other never re-anchor the track.
        for k in 0..10 {
            let s = 2.2 + 0.2 * k as f64;
            t.update(fix(s, if k % 2 == 0 { 900.0 } else { -900.0 }, 0.0));
        }
        assert_eq!((t.refused.jump, t.refused.reanchored), (11, 0));
        assert!((t.last().expect("fix").north_m - 0.2 * 2.0).abs() < 1e-9);
    }

    #[test]
    fn absurd_magnitudes_are_refused_before_they_can_outvote_anything() {
        let mut t = NavTrack::default();
        t.update(fix(0.0, 1e300, 0.0));
        let mut fast = fix(0.0, 0.0, 0.0);
        fast.velocity_ned = Some([1e308, 0.0, 0.0]);
        t.update(fast);
        t.update(fix(0.0, 3e38, 0.0));
        t.update(fix(f64::INFINITY, 0.0, 0.0));
        assert_eq!((t.refused.implausible, t.last()), (4, None));
        along(&mut t, 0.0, 3);
        assert_eq!(t.refused.total(), 4);
        assert_eq!(
            t.refused.describe().as_deref(),
            Some("4 refused (4 implausible)")
        );
    }
}
