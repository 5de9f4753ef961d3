//! The wall-following controller the paper's target exists for: from the target wall (ρ*, α*)
//! it makes surge, sway and yaw-rate set-points that hold the vehicle at a set distance from the
//! wall on the chosen side, parallel to it, at a set speed; it slows and stops before a wall
//! ahead; it turns at corners as the target passes to the next wall.
//!
//! **The control law** (docs/following.md has the derivation). With s = +1 for a wall on the
//! right and −1 on the left, the distance error e = ρ* − d and the angle error
//! ε = α*ᵣ − s·90° (α*ᵣ the wall normal's bearing relative to the heading; ε = 0 when the
//! vehicle runs parallel to the wall):
//! - yaw rate r = k_ψ·ε turns the vehicle parallel to the wall (a wall ahead as the next target
//!   gives ε near −90° on the right: the vehicle turns left round the corner);
//! - sway v = s·k_ρ·e + u·sin ε makes the distance close as ė = −k_ρ·e, the second term
//!   cancelling the drift that surge u makes while the vehicle is not parallel;
//! - surge u = speed × (the share of the way from the stop to the slow distance that is clear
//!   ahead and along the wall) × (1 − |ε|/60°, at least 0): full speed when parallel and clear,
//!   turning on the spot at a corner, stopping before a wall ahead.
//!
//! Every set-point is limited, and so is its rate of change. The follower is pure and
//! deterministic: the same inputs give the same commands.

use serde::{Deserialize, Serialize};

use super::clearance::{clearance_m, nearest_along, nearest_beside};
use super::local_wall::local_line;
use crate::engine::refit::Wall;
use crate::geom::wrap180;

/// Which wall to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The wall on the right (the paper's front-right quadrant).
    #[default]
    Right,
    /// The wall on the left.
    Left,
}

impl Side {
    /// +1 on the right, −1 on the left.
    pub fn sign(self) -> f64 {
        match self {
            Side::Right => 1.0,
            Side::Left => -1.0,
        }
    }

    /// The engine's target sector for this side (robot-relative degrees, min and max): the
    /// walls beside and ahead on this side, with a margin either way so a wall stays the target
    /// while the vehicle turns off parallel.
    pub fn target_sector_deg(self) -> (f64, f64) {
        match self {
            Side::Right => (-15.0, 135.0),
            Side::Left => (-135.0, 15.0),
        }
    }
}

/// The follower's settings: the set-points it aims for, its gains and its limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FollowParams {
    /// The wall to follow.
    pub side: Side,
    /// Distance to hold from the wall (m).
    pub distance_m: f64,
    /// Speed along the wall when the way is clear (m/s).
    pub speed_mps: f64,
    /// A wall ahead nearer than this stops the vehicle (m).
    pub stop_distance_m: f64,
    /// The vehicle slows from full speed here to a stop at `stop_distance_m` (m).
    pub slow_distance_m: f64,
    /// Distance gain k_ρ (1/s): the distance error closes with this rate.
    pub distance_gain: f64,
    /// Yaw gain k_ψ (deg/s per deg of angle error).
    pub yaw_gain: f64,
    /// Largest sway set-point (m/s).
    pub max_sway_mps: f64,
    /// Largest yaw-rate set-point (deg/s).
    pub max_yaw_rate_dps: f64,
    /// Largest change of surge and sway set-points (m/s²).
    pub max_accel_mps2: f64,
    /// Largest change of the yaw-rate set-point (deg/s²).
    pub max_yaw_accel_dps2: f64,
    /// A target older than this stops the vehicle (s).
    pub target_timeout_s: f64,
    /// Half the width of the corridor the vehicle needs (m).
    pub half_width_m: f64,
    /// Anything beside the vehicle nearer than this pushes it off (m).
    pub keep_out_m: f64,
    /// How far ahead the wall beside counts for the distance held (m).
    pub look_ahead_m: f64,
}

impl Default for FollowParams {
    fn default() -> Self {
        Self {
            side: Side::Right,
            distance_m: 1.0,
            speed_mps: 0.3,
            stop_distance_m: 0.8,
            slow_distance_m: 2.0,
            distance_gain: 0.4,
            yaw_gain: 0.5,
            max_sway_mps: 0.25,
            max_yaw_rate_dps: 15.0,
            max_accel_mps2: 0.2,
            max_yaw_accel_dps2: 20.0,
            target_timeout_s: 0.9,
            half_width_m: 0.35,
            keep_out_m: 0.6,
            look_ahead_m: 1.5,
        }
    }
}

impl FollowParams {
    /// Refuses settings the law cannot work with, naming the first.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("distance_m", self.distance_m),
            ("speed_mps", self.speed_mps),
            ("stop_distance_m", self.stop_distance_m),
            ("distance_gain", self.distance_gain),
            ("yaw_gain", self.yaw_gain),
            ("max_sway_mps", self.max_sway_mps),
            ("max_yaw_rate_dps", self.max_yaw_rate_dps),
            ("max_accel_mps2", self.max_accel_mps2),
            ("max_yaw_accel_dps2", self.max_yaw_accel_dps2),
            ("target_timeout_s", self.target_timeout_s),
            ("half_width_m", self.half_width_m),
            ("keep_out_m", self.keep_out_m),
            ("look_ahead_m", self.look_ahead_m),
        ];
        if let Some((k, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("follow: {k} must be a positive number, not {v}"));
        }
        if self.speed_mps > 2.0 {
            return Err(format!(
                "follow: speed_mps {} is over 2 m/s",
                self.speed_mps
            ));
        }
        if !(self.slow_distance_m.is_finite() && self.slow_distance_m > self.stop_distance_m) {
            return Err(format!(
                "follow: slow_distance_m ({}) must be beyond stop_distance_m ({})",
                self.slow_distance_m, self.stop_distance_m
            ));
        }
        Ok(())
    }
}

/// The target as the follower takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSeen {
    /// ρ* (m).
    pub rho_m: f64,
    /// α* relative to the heading (deg).
    pub alpha_robot_deg: f64,
    /// When the extraction that chose it ran (s).
    pub time_s: f64,
    /// Its wall among the input's walls, when known.
    pub wall: Option<usize>,
}

/// True when some piece of `w` runs beside the vehicle: from at least 0.3 m behind the foot of
/// the perpendicular to no more than 1 m ahead of it.
fn beside(w: &Wall, heading_deg: f64) -> bool {
    let a = (w.line.alpha_deg - heading_deg).to_radians();
    let (s, c) = heading_deg.to_radians().sin_cos();
    // Along the wall, forward-ish: a quarter turn anticlockwise from its normal.
    let along = |p: [f64; 2]| {
        let b = [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        b[0] * a.sin() - b[1] * a.cos()
    };
    let mut pieces: Vec<[[f64; 2]; 2]> =
        w.segments.iter().map(|g| [g.start_ne, g.end_ne]).collect();
    if pieces.is_empty() {
        pieces.push([w.start_ne, w.end_ne]);
    }
    pieces.iter().any(|[p, q]| {
        let (u, v) = (along(*p), along(*q));
        u.min(v) <= 1.0 && u.max(v) >= -0.3
    })
}

/// One step's inputs.
#[derive(Debug, Clone, Copy)]
pub struct FollowInput<'a> {
    /// Now (s, the clock of the target's `time_s`).
    pub time_s: f64,
    /// The newest target, when the engine has one.
    pub target: Option<TargetSeen>,
    /// The extracted walls, as the vehicle sees them now.
    pub walls: &'a [Wall],
    /// The wall points (north, east offsets from the sonar; m), walls and boulders alike.
    pub points: &'a [[f64; 2]],
    /// The heading the walls were seen with (deg).
    pub heading_deg: f64,
    /// The heading reading is current (not stale).
    pub heading_fresh: bool,
    /// The vehicle's velocity over the ground (forward, right; m/s), when known; otherwise
    /// the surge set-point stands for it.
    pub velocity_body: Option<[f64; 2]>,
}

/// Why the follower is not moving the vehicle along the wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "why", rename_all = "snake_case")]
pub enum StopReason {
    /// No target wall on the chosen side.
    NoTarget,
    /// The newest target is older than the timeout.
    TargetStale {
        /// Its age (s).
        age_s: f64,
    },
    /// The heading is stale.
    HeadingStale,
    /// A wall ahead inside the stop distance.
    WallAhead {
        /// How far (m).
        distance_m: f64,
    },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::NoTarget => write!(f, "no target wall on the chosen side"),
            StopReason::TargetStale { age_s } => write!(f, "target {age_s:.1} s old"),
            StopReason::HeadingStale => write!(f, "heading stale"),
            StopReason::WallAhead { distance_m } => write!(f, "wall ahead at {distance_m:.2} m"),
        }
    }
}

/// Velocity set-points in the vehicle's frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Command {
    /// Forward (m/s).
    pub surge_mps: f64,
    /// To the right (m/s).
    pub sway_mps: f64,
    /// Clockwise (deg/s).
    pub yaw_rate_dps: f64,
}

/// What one step decided.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FollowOutput {
    /// The set-points to send.
    pub command: Command,
    /// Why the vehicle is held, when it is.
    pub stopped: Option<StopReason>,
    /// ρ* − d (m), when there is a target.
    pub distance_error_m: Option<f64>,
    /// The angle error ε (deg), when there is a target.
    pub angle_error_deg: Option<f64>,
    /// Clear way ahead (m), when a wall lies ahead.
    pub clearance_ahead_m: Option<f64>,
}

/// The controller with what it remembers between steps: the last command (for the rate
/// limits) and the last time it ran.
#[derive(Debug, Clone)]
pub struct WallFollower {
    params: FollowParams,
    last: Command,
    last_time_s: Option<f64>,
    /// Held for a wall ahead: it stays held until the way is clear by a margin.
    held_for_wall: bool,
}

impl WallFollower {
    /// A follower at rest.
    pub fn new(params: FollowParams) -> Result<Self, String> {
        params.validate()?;
        Ok(Self {
            params,
            last: Command::default(),
            last_time_s: None,
            held_for_wall: false,
        })
    }

    /// The settings.
    pub fn params(&self) -> &FollowParams {
        &self.params
    }

    /// One step: the commands for `input`.
    pub fn step(&mut self, input: &FollowInput) -> FollowOutput {
        let dt = self
            .last_time_s
            .map_or(0.0, |t| (input.time_s - t).clamp(0.0, 0.5));
        self.last_time_s = Some(input.time_s);
        let (want, mut out) = self.desired(input);
        // A stop for stale or missing inputs is immediate: zero, not a slow ramp.
        let command = if out
            .stopped
            .is_some_and(|s| !matches!(s, StopReason::WallAhead { .. }))
        {
            Command::default()
        } else {
            self.limited(want, dt)
        };
        self.last = command;
        out.command = command;
        out
    }

    /// The set-points the law asks for, before the rate limits.
    fn desired(&mut self, input: &FollowInput) -> (Command, FollowOutput) {
        let p = self.params;
        let s = p.side.sign();
        let ahead = nearest_along(input.walls, input.heading_deg, 0.0, p.half_width_m);
        let mut out = FollowOutput {
            command: Command::default(),
            stopped: None,
            distance_error_m: None,
            angle_error_deg: None,
            clearance_ahead_m: ahead.map(|a| a.0),
        };
        if !input.heading_fresh {
            out.stopped = Some(StopReason::HeadingStale);
            return (Command::default(), out);
        }
        let Some(t) = input.target else {
            out.stopped = Some(StopReason::NoTarget);
            return (Command::default(), out);
        };
        let age = input.time_s - t.time_s;
        if age.is_nan() || age > p.target_timeout_s {
            out.stopped = Some(StopReason::TargetStale { age_s: age });
            return (Command::default(), out);
        }
        let Some(t) = self.checked_target(input, t, ahead) else {
            out.stopped = Some(StopReason::NoTarget);
            return (Command::default(), out);
        };
        let t = self.wall_here(input, t);
        // In a tunnel narrower than twice the set distance, the middle.
        let opposite = nearest_beside(input.points, input.heading_deg, -s, 0.3, 0.6);
        let set = opposite.map_or(p.distance_m, |o| p.distance_m.min((t.rho_m + o) / 2.0));
        let e = t.rho_m - set;
        let (eps, hold_distance) = self.angle_error(input, t, ahead);
        out.distance_error_m = Some(e);
        out.angle_error_deg = Some(eps);
        // Along the wall: the direction the vehicle will run once parallel.
        let along = clearance_m(input.walls, input.heading_deg, -eps, p.half_width_m);
        let clear = match (ahead.map(|a| a.0), along) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let resume_margin = 0.15;
        self.held_for_wall = clear.is_some_and(|c| {
            c < p.stop_distance_m
                + if self.held_for_wall {
                    resume_margin
                } else {
                    0.0
                }
        });
        let room = clear.map_or(1.0, |c| {
            ((c - p.stop_distance_m) / (p.slow_distance_m - p.stop_distance_m)).clamp(0.0, 1.0)
        });
        let aligned = (1.0 - eps.abs() / 60.0).max(0.0);
        let surge = if self.held_for_wall {
            out.stopped = clear.map(|c| StopReason::WallAhead { distance_m: c });
            0.0
        } else {
            p.speed_mps * room * aligned
        };
        let u = input.velocity_body.map_or(self.last.surge_mps, |v| v[0]);
        let mut sway = if hold_distance {
            s * p.distance_gain * e + u * eps.to_radians().sin()
        } else {
            0.0
        };
        // Anything nearer than the keep-out beside the vehicle (a boulder proud of the wall)
        // pushes it off, whatever the target says.
        let near = nearest_beside(input.points, input.heading_deg, s, 0.3, 0.6);
        if let Some(m) = near.filter(|m| *m < p.keep_out_m) {
            let push = -s * 2.0 * p.distance_gain * (p.keep_out_m - m) - s * p.max_sway_mps * 0.5;
            sway = if s > 0.0 {
                sway.min(push)
            } else {
                sway.max(push)
            };
        }
        if let Some(m) = opposite.filter(|m| *m < p.keep_out_m) {
            let push = s * 2.0 * p.distance_gain * (p.keep_out_m - m) + s * p.max_sway_mps * 0.5;
            sway = if s > 0.0 {
                sway.max(push)
            } else {
                sway.min(push)
            };
        }
        let yaw = p.yaw_gain * eps;
        let want = Command {
            surge_mps: surge,
            sway_mps: sway.clamp(-p.max_sway_mps, p.max_sway_mps),
            yaw_rate_dps: yaw.clamp(-p.max_yaw_rate_dps, p.max_yaw_rate_dps),
        };
        (want, out)
    }

    /// The engine's target, unless it asks for a turn of more than 45° while nothing blocks the
    /// way ahead (a boulder's face, the far side of an opening) or its wall ends behind the
    /// vehicle (the paper's rule takes the nearest line, and on a bend the line of the wall
    /// behind crosses ahead): then the nearest wall beside the vehicle within 45° of
    /// parallel, else the engine's if it is within 45° of parallel, else none (a far wall
    /// across the way at the start, before the beam has seen the wall beside).
    fn checked_target(
        &self,
        input: &FollowInput,
        t: TargetSeen,
        ahead: Option<(f64, usize)>,
    ) -> Option<TargetSeen> {
        let p = &self.params;
        let s = p.side.sign();
        let eps = |alpha_robot: f64| wrap180(alpha_robot - s * 90.0);
        let blocked = ahead.is_some_and(|a| a.0 < p.slow_distance_m);
        let target_beside = t
            .wall
            .and_then(|i| input.walls.get(i))
            .is_none_or(|w| beside(w, input.heading_deg));
        if blocked || (eps(t.alpha_robot_deg).abs() <= 45.0 && target_beside) {
            return Some(t);
        }
        input
            .walls
            .iter()
            .enumerate()
            .map(|(i, w)| {
                (
                    i,
                    w.line.rho_m,
                    wrap180(w.line.alpha_deg - input.heading_deg),
                )
            })
            .filter(|&(i, rho, a)| {
                rho > 0.0 && eps(a).abs() <= 45.0 && beside(&input.walls[i], input.heading_deg)
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, rho_m, alpha_robot_deg)| TargetSeen {
                rho_m,
                alpha_robot_deg,
                time_s: t.time_s,
                wall: Some(i),
            })
            // Else the engine's own, if it is near parallel though it does not run beside.
            .or((eps(t.alpha_robot_deg).abs() <= 45.0).then_some(t))
    }

    /// The wall where the vehicle is. A wall's line is fitted over a revolution: on a bend it
    /// is a chord, and the line of a piece behind can cross ahead. The points near the target's
    /// line beside the vehicle give the wall here; when the wall points right beside the
    /// vehicle lie more than 0.25 m off that line, the line through them instead.
    fn wall_here(&self, input: &FollowInput, t: TargetSeen) -> TargetSeen {
        let p = &self.params;
        let s = p.side.sign();
        let fit = |rho: f64, alpha: f64, band: f64| {
            local_line(
                input.points,
                input.heading_deg,
                rho,
                alpha,
                band,
                1.0,
                p.look_ahead_m,
                8,
            )
            .filter(|(_, a)| wrap180(a - alpha).abs() < 30.0)
        };
        let mut here =
            fit(t.rho_m, t.alpha_robot_deg, 0.4).map_or(t, |(rho_m, alpha_robot_deg)| TargetSeen {
                rho_m,
                alpha_robot_deg,
                ..t
            });
        let beside = nearest_beside(input.points, input.heading_deg, s, 0.3, 0.6);
        // The line's distance sideways at the vehicle (along its beam abeam).
        let abeam = (here.alpha_robot_deg - s * 90.0).to_radians().cos();
        if let Some(y) = beside
            && abeam > 0.5
            && (here.rho_m / abeam - y).abs() > 0.25
        {
            here = fit(y, s * 90.0, 0.3).map_or(
                TargetSeen {
                    rho_m: y,
                    alpha_robot_deg: s * 90.0,
                    ..here
                },
                |(rho_m, alpha_robot_deg)| TargetSeen {
                    rho_m,
                    alpha_robot_deg,
                    ..here
                },
            );
        }
        here
    }

    /// The angle error ε to steer by: the target's, turned towards the wall blocking the way
    /// as it nears (from the slow distance in to the set distance), so the vehicle starts a
    /// corner or a bend before the target passes to the next wall; in a dead end (the way
    /// ahead and the side to turn to both closed) the wall ahead is not turned to, nor is the
    /// distance to it held (the second value is false).
    fn angle_error(
        &self,
        input: &FollowInput,
        t: TargetSeen,
        ahead: Option<(f64, usize)>,
    ) -> (f64, bool) {
        let p = &self.params;
        let s = p.side.sign();
        let eps_t = wrap180(t.alpha_robot_deg - s * 90.0);
        let Some((d_ahead, i)) = ahead.filter(|a| a.0 < p.slow_distance_m) else {
            return (eps_t, true);
        };
        let open = clearance_m(input.walls, input.heading_deg, -s * 90.0, p.half_width_m);
        if open.is_some_and(|c| c < p.distance_m + p.half_width_m) {
            // A dead end: hold the heading along the tunnel.
            return if eps_t.abs() > 45.0 {
                (0.0, false)
            } else {
                (eps_t, true)
            };
        }
        let Some(w) = input.walls.get(i) else {
            return (eps_t, true);
        };
        let eps_b = wrap180(w.line.alpha_deg - input.heading_deg - s * 90.0);
        let span = (p.slow_distance_m - p.distance_m).max(1e-6);
        let k = ((p.slow_distance_m - d_ahead) / span).clamp(0.0, 1.0);
        // The blocking wall only ever turns the vehicle further away from it.
        if eps_b * s > 0.0 || eps_b.abs() < eps_t.abs() {
            return (eps_t, true);
        }
        (eps_t + k * (eps_b - eps_t), true)
    }

    /// `want` with each set-point moved from the last by no more than its rate limit allows.
    fn limited(&self, want: Command, dt: f64) -> Command {
        let p = &self.params;
        let slew = |from: f64, to: f64, rate: f64| from + (to - from).clamp(-rate * dt, rate * dt);
        Command {
            surge_mps: slew(self.last.surge_mps, want.surge_mps, p.max_accel_mps2),
            sway_mps: slew(self.last.sway_mps, want.sway_mps, p.max_accel_mps2),
            yaw_rate_dps: slew(
                self.last.yaw_rate_dps,
                want.yaw_rate_dps,
                p.max_yaw_accel_dps2,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(target: Option<TargetSeen>, time_s: f64) -> FollowInput<'static> {
        FollowInput {
            time_s,
            target,
            walls: &[],
            points: &[],
            heading_deg: 0.0,
            heading_fresh: true,
            velocity_body: None,
        }
    }

    fn target(rho_m: f64, alpha_robot_deg: f64, time_s: f64) -> Option<TargetSeen> {
        Some(TargetSeen {
            rho_m,
            alpha_robot_deg,
            time_s,
            wall: None,
        })
    }

    /// Runs the follower at 10 Hz on a fixed target for `seconds`; the last output.
    fn settle(f: &mut WallFollower, rho: f64, alpha: f64, seconds: f64) -> FollowOutput {
        let mut out = None;
        for k in 0..(seconds * 10.0) as usize {
            let t = k as f64 * 0.1;
            out = Some(f.step(&input(target(rho, alpha, t), t)));
        }
        out.expect("ran")
    }

    #[test]
    fn a_right_wall_too_far_and_turned_away_makes_the_vehicle_sway_right_and_turn_right() {
        let mut f = WallFollower::new(FollowParams::default()).expect("params");
        // The wall 1.5 m to the right, its normal 10 deg behind abeam: the vehicle's nose
        // points away from the wall.
        let o = settle(&mut f, 1.5, 100.0, 5.0);
        assert!(o.command.sway_mps > 0.1, "{o:?}");
        assert!(o.command.yaw_rate_dps > 3.0, "{o:?}");
        assert!(o.command.surge_mps > 0.1, "{o:?}");
    }

    #[test]
    fn the_left_side_mirrors_the_right() {
        let left = FollowParams {
            side: Side::Left,
            ..FollowParams::default()
        };
        let mut r = WallFollower::new(FollowParams::default()).expect("params");
        let mut l = WallFollower::new(left).expect("params");
        let a = settle(&mut r, 1.3, 80.0, 3.0).command;
        let b = settle(&mut l, 1.3, -80.0, 3.0).command;
        assert!((a.surge_mps - b.surge_mps).abs() < 1e-12);
        assert!((a.sway_mps + b.sway_mps).abs() < 1e-12 && a.sway_mps.abs() > 0.05);
        assert!((a.yaw_rate_dps + b.yaw_rate_dps).abs() < 1e-12 && a.yaw_rate_dps < -3.0);
    }

    #[test]
    fn a_wall_ahead_as_the_next_target_turns_the_vehicle_on_the_spot_towards_the_open_side() {
        let mut f = WallFollower::new(FollowParams::default()).expect("params");
        // Following the right wall (heading north), the wall ahead became the target: its
        // normal is ahead, and it lies across the way 1 m north.
        let mut ahead = Wall::on_line(1.0, 0.0, 7);
        ahead.start_ne = [1.0, -2.0];
        ahead.end_ne = [1.0, 2.0];
        let walls = [ahead];
        let mut o = None;
        for k in 0..30 {
            let t = k as f64 * 0.1;
            let mut i = input(target(1.0, 0.0, t), t);
            i.walls = &walls;
            if let Some(tg) = i.target.as_mut() {
                tg.wall = Some(0);
            }
            o = Some(f.step(&i));
        }
        let o = o.expect("ran");
        assert!(o.command.yaw_rate_dps <= -14.9, "{o:?}");
        assert!(o.command.surge_mps.abs() < 1e-9, "{o:?}");
    }

    #[test]
    fn set_points_change_no_faster_than_their_rate_limits() {
        let p = FollowParams::default();
        let mut f = WallFollower::new(p).expect("params");
        let mut last = Command::default();
        for k in 0..50 {
            let t = k as f64 * 0.1;
            let c = f.step(&input(target(3.0, 170.0, t), t)).command;
            assert!((c.surge_mps - last.surge_mps).abs() <= p.max_accel_mps2 * 0.1 + 1e-12);
            assert!((c.sway_mps - last.sway_mps).abs() <= p.max_accel_mps2 * 0.1 + 1e-12);
            assert!(
                (c.yaw_rate_dps - last.yaw_rate_dps).abs() <= p.max_yaw_accel_dps2 * 0.1 + 1e-12
            );
            assert!(c.sway_mps.abs() <= p.max_sway_mps && c.yaw_rate_dps.abs() <= 15.0);
            last = c;
        }
    }

    #[test]
    fn a_stale_or_missing_target_or_heading_stops_the_vehicle_at_once() {
        let mut f = WallFollower::new(FollowParams::default()).expect("params");
        settle(&mut f, 1.2, 90.0, 5.0);
        let o = f.step(&input(target(1.2, 90.0, 3.0), 5.0));
        assert_eq!(o.command, Command::default());
        assert!(matches!(o.stopped, Some(StopReason::TargetStale { .. })));
        settle(&mut f, 1.2, 90.0, 5.0);
        let o = f.step(&input(None, 5.1));
        assert_eq!(
            (o.command, o.stopped),
            (Command::default(), Some(StopReason::NoTarget))
        );
        let mut i = input(target(1.2, 90.0, 5.2), 5.2);
        i.heading_fresh = false;
        let o = f.step(&i);
        assert_eq!(o.stopped, Some(StopReason::HeadingStale));
        assert_eq!(o.command, Command::default());
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let p = FollowParams {
            slow_distance_m: 0.5,
            ..FollowParams::default()
        };
        let e = WallFollower::new(p).expect_err("refused");
        assert!(e.contains("slow_distance_m"), "{e}");
        let p = FollowParams {
            distance_m: f64::NAN,
            ..FollowParams::default()
        };
        assert!(
            WallFollower::new(p)
                .expect_err("nan")
                .contains("distance_m")
        );
    }
}
