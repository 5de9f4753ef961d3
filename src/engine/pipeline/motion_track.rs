//! The engine's track when the sweep is the only source of motion: pings placed along the
//! estimated velocity, the echoes the estimator keeps, and the re-track when the estimate moves
//! ([`crate::engine::motion`] solves; this file keeps the buffer on its answer).

use super::{Engine, EntryHit};
use crate::engine::motion::{self, Echo, MotionSource, WallGuess};
use crate::engine::params::MotionChoice;

/// A gap between pings longer than this forgets the motion (s): the vehicle may have done
/// anything meanwhile, so it is taken still until the walls say otherwise.
pub const MOTION_GAP_S: f64 = 5.0;

/// Solves per revolution of buffered pings: the estimate moves at most this often.
const SOLVES_PER_REVOLUTION: usize = 16;

/// A new velocity re-tracks the buffer when it moves the oldest ping by more than this (m).
const RETRACK_M: f64 = 0.01;

/// A ping's time as the track takes it: to the microsecond, so a recording and its copy (whose
/// times differ in the last bits: 0.1 + 0.1 + 0.1 against 300 000 000 ns) give the same track.
fn track_time(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

impl Engine {
    /// Where the vehicle was at `ping` when the sweep is the source of its motion: the track
    /// continued at the estimated velocity. `None` when the ping brings its own position (a
    /// navigation source: the estimator stays out) or the estimator is off.
    pub(super) fn track_position(
        &mut self,
        time_s: f64,
        given: Option<[f64; 2]>,
    ) -> Option<[f64; 2]> {
        let choice = self.params.motion.source;
        let m = &mut self.motion;
        let given = given.filter(|_| choice.uses_nav());
        if given.is_some() {
            m.source = MotionSource::Nav;
            return given;
        }
        let on_nav = choice == MotionChoice::Auto && m.source == MotionSource::Nav;
        if !choice.uses_sweep() || on_nav {
            if m.source != MotionSource::Nav {
                m.source = MotionSource::None;
            }
            return None;
        }
        m.source = MotionSource::Sweep;
        let time_s = track_time(time_s);
        let at = self.points.frame.position.unwrap_or([0.0; 2]);
        let dt = m.last_time.map_or(0.0, |t| time_s - t);
        if !(0.0..=MOTION_GAP_S).contains(&dt) {
            m.clear();
            m.source = MotionSource::Sweep;
        }
        m.last_time = Some(time_s);
        m.since_solve += 1;
        let dt = dt.clamp(0.0, MOTION_GAP_S);
        Some([at[0] + m.velocity[0] * dt, at[1] + m.velocity[1] * dt])
    }

    /// Keeps the wall echo of buffer entry `id` for the estimator.
    pub(super) fn record_echo(&mut self, id: usize, time_s: f64) {
        if self.motion.source != MotionSource::Sweep {
            return;
        }
        if let Some(Some(h)) = self.points.hits.get(id) {
            self.motion.history.push(Echo {
                time_s: track_time(time_s),
                range_m: h.hit.range_m,
                bearing_deg: h.bearing_deg,
            });
        }
    }

    /// The echoes afresh from the buffer's wall points, oldest first: after a filter change,
    /// older echoes were found with settings no longer in force.
    pub(super) fn rebuild_echoes(&mut self) {
        self.motion.history.clear();
        if self.motion.source != MotionSource::Sweep {
            return;
        }
        let mut echoes: Vec<Echo> = self
            .buffer
            .ordered()
            .iter()
            .filter_map(|&id| {
                let s = self.buffer.get(id)?;
                let h = self.points.hits.get(id)?.as_ref()?;
                Some(Echo {
                    time_s: track_time(s.time_s),
                    range_m: h.hit.range_m,
                    bearing_deg: h.bearing_deg,
                })
            })
            .collect();
        echoes.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        for e in echoes {
            self.motion.history.push(e);
        }
    }

    /// True when the sweep is the source of motion and a solve is due: every
    /// 1/[`SOLVES_PER_REVOLUTION`] of the buffered pings, while extraction is on.
    pub(super) fn motion_solve_due(&self) -> bool {
        let due = (self.buffer.len() / SOLVES_PER_REVOLUTION).max(1);
        self.motion.source == MotionSource::Sweep
            && self.motion.since_solve >= due
            && !self.guard.off
    }

    /// Solves for the velocity against the walls just extracted and re-tracks the buffer when
    /// the answer moves it (the next extraction then places every point afresh); true when it
    /// did.
    pub(super) fn update_motion(&mut self) -> bool {
        self.motion.since_solve = 0;
        let now = track_time(self.snapshot.time_s);
        let Some(span) = self.buffer.oldest_time().map(|t| now - track_time(t)) else {
            return false;
        };
        let p = self.params.motion.clone();
        self.motion
            .history
            .trim(now - p.window_revs * span.max(0.0));
        let snap = &self.snapshot;
        let walls: Vec<WallGuess> = snap
            .walls
            .iter()
            .map(|w| {
                let times = w.members.iter().filter_map(|&i| snap.points.get(i));
                let (sum, n) = times.fold((0.0, 0usize), |(s, n), q| {
                    (s + track_time(q.time_s) - now, n + 1)
                });
                WallGuess {
                    rho_m: w.line.rho_m,
                    alpha_rad: w.line.alpha_deg.to_radians(),
                    start_ne: w.start_ne,
                    end_ne: w.end_ne,
                    mean_age_s: if n > 0 { sum / n as f64 } else { 0.0 },
                }
            })
            .collect();
        let m = &mut self.motion;
        let solved = motion::estimate(&m.history, now, span, &walls, m.velocity, &p, &mut m.memory);
        let velocity = match solved {
            Some(e) => {
                m.solved_at = Some(now);
                e.velocity_ne
            }
            // No wall to go by for a whole window: still.
            None if m.solved_at.is_none_or(|t| now - t > span) => {
                m.memory = Default::default();
                [0.0; 2]
            }
            None => m.velocity,
        };
        let moved = (velocity[0] - m.velocity[0]).hypot(velocity[1] - m.velocity[1]) * span;
        let retrack = moved > RETRACK_M || (velocity == [0.0; 2] && m.velocity != [0.0; 2]);
        if retrack {
            m.velocity = velocity;
        }
        m.estimate = solved.map(|mut e| {
            e.velocity_ne = m.velocity;
            e
        });
        if retrack {
            self.retrack();
        }
        retrack
    }

    /// Puts every buffered ping on the constant-velocity track ending at the latest ping, and
    /// every wall point where that puts it.
    fn retrack(&mut self) {
        self.motion.retracks += 1;
        let now = track_time(self.snapshot.time_s);
        let at = self.points.frame.position.unwrap_or([0.0; 2]);
        let v = self.motion.velocity;
        self.buffer.retrack(|t| {
            let dt = track_time(t) - now;
            [at[0] + v[0] * dt, at[1] + v[1] * dt]
        });
        let anchor = self.points.frame.anchor;
        for k in 0..self.points.hits.len() {
            let Some(s) = self.buffer.get(k) else {
                continue;
            };
            if let Some(Some(h)) = self.points.hits.get_mut(k) {
                *h = EntryHit::placed(h.hit, s, anchor);
            }
        }
        self.invalidate_fits();
    }

    /// The sweep stops being the source of motion (the parameter went off): the buffer is
    /// put back on a still track, as the paper assumes.
    pub(super) fn stop_sweep_motion(&mut self) {
        if self.motion.source == MotionSource::Sweep {
            self.motion.velocity = [0.0; 2];
            self.retrack();
            self.motion.clear();
        }
    }

    /// Re-tracks the buffer has made since the engine started (a re-track costs a full
    /// re-extraction; benchmarks count them).
    pub fn retracks(&self) -> u64 {
        self.motion.retracks
    }
}
