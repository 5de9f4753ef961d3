//! A small ROV's horizontal motion for closed-loop runs (`sonarwall follow`): surge, sway and
//! yaw with rigid-body and added mass, linear and quadratic drag against the water, a current,
//! thrust limits, and the velocity loop an autopilot closes around the set-points it is given
//! (as ArduSub's GUIDED mode does with a position estimate). The coefficients are a BlueROV2's
//! (Wu, *6-DoF modelling and control of a remotely operated vehicle*, 2018); the thrust limits
//! are a third of its four horizontal T200s, so a controller asking too much is limited.

use super::Pose;
use crate::geom::wrap360;

/// Mass, drag and thrust of the simulated vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleModel {
    /// Rigid-body mass (kg).
    pub mass_kg: f64,
    /// Added mass in surge (kg).
    pub added_mass_surge_kg: f64,
    /// Added mass in sway (kg).
    pub added_mass_sway_kg: f64,
    /// Yaw inertia with its added inertia (kg m²).
    pub inertia_yaw_kgm2: f64,
    /// Linear drag in surge and sway (N per m/s).
    pub linear_drag: [f64; 2],
    /// Quadratic drag in surge and sway (N per (m/s)²).
    pub quadratic_drag: [f64; 2],
    /// Linear and quadratic yaw drag (N m per rad/s, per (rad/s)²).
    pub yaw_drag: [f64; 2],
    /// Largest force in surge and in sway (N).
    pub thrust_max_n: f64,
    /// Largest yaw torque (N m).
    pub torque_max_nm: f64,
    /// Bandwidth of the autopilot's velocity loop (1/s): how fast it closes an error.
    pub velocity_bandwidth: f64,
}

impl Default for VehicleModel {
    fn default() -> Self {
        Self {
            mass_kg: 11.5,
            added_mass_surge_kg: 5.5,
            added_mass_sway_kg: 12.7,
            inertia_yaw_kgm2: 0.16 + 0.12,
            linear_drag: [4.03, 6.22],
            quadratic_drag: [18.18, 21.66],
            yaw_drag: [0.07, 1.55],
            thrust_max_n: 30.0,
            torque_max_nm: 4.0,
            velocity_bandwidth: 2.0,
        }
    }
}

/// What the vehicle is asked to do: velocities over the ground in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct SetPoint {
    /// Forward (m/s).
    pub surge_mps: f64,
    /// To the right (m/s).
    pub sway_mps: f64,
    /// Clockwise (deg/s).
    pub yaw_rate_dps: f64,
}

/// Where the vehicle is and how it moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Position (north, east; m).
    pub ne: [f64; 2],
    /// Heading (deg, [0, 360)).
    pub heading_deg: f64,
    /// Velocity through the water in the vehicle's frame (forward, right; m/s).
    pub water_velocity: [f64; 2],
    /// Yaw rate (rad/s, clockwise).
    pub yaw_rate: f64,
    /// The velocity loop's integral (forward, right, yaw), so a current is held off.
    integral: [f64; 3],
}

impl VehicleState {
    /// At rest in the water at `pose`.
    pub fn at(pose: Pose) -> Self {
        Self {
            ne: [pose.north, pose.east],
            heading_deg: wrap360(pose.heading_deg),
            water_velocity: [0.0; 2],
            yaw_rate: 0.0,
            integral: [0.0; 3],
        }
    }

    /// The pose the sonar pings from.
    pub fn pose(&self) -> Pose {
        Pose {
            north: self.ne[0],
            east: self.ne[1],
            heading_deg: self.heading_deg,
        }
    }

    /// Velocity over the ground (north, east; m/s) in `current_ne`.
    pub fn ground_velocity_ne(&self, current_ne: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.heading_deg.to_radians().sin_cos();
        let [u, v] = self.water_velocity;
        [c * u - s * v + current_ne[0], s * u + c * v + current_ne[1]]
    }

    /// Velocity over the ground in the vehicle's frame (forward, right; m/s).
    pub fn ground_velocity_body(&self, current_ne: [f64; 2]) -> [f64; 2] {
        let [n, e] = self.ground_velocity_ne(current_ne);
        let (s, c) = self.heading_deg.to_radians().sin_cos();
        [c * n + s * e, -s * n + c * e]
    }

    /// Advances `dt_s` under `sp` in `current_ne`, in steps of at most 10 ms.
    pub fn step(&mut self, model: &VehicleModel, sp: SetPoint, current_ne: [f64; 2], dt_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return;
        }
        let n = (dt_s / 0.01).ceil().max(1.0);
        let h = dt_s / n;
        for _ in 0..n as usize {
            self.substep(model, sp, current_ne, h);
        }
    }

    fn substep(&mut self, m: &VehicleModel, sp: SetPoint, current_ne: [f64; 2], h: f64) {
        let ground = self.ground_velocity_body(current_ne);
        let want = [sp.surge_mps, sp.sway_mps, sp.yaw_rate_dps.to_radians()];
        let have = [ground[0], ground[1], self.yaw_rate];
        let inertia = [
            m.mass_kg + m.added_mass_surge_kg,
            m.mass_kg + m.added_mass_sway_kg,
            m.inertia_yaw_kgm2,
        ];
        let limit = [m.thrust_max_n, m.thrust_max_n, m.torque_max_nm];
        let bw = m.velocity_bandwidth;
        let mut force = [0.0; 3];
        for k in 0..3 {
            let e = want[k] - have[k];
            // A PI loop with the integral clamped to what the thrusters can give.
            let cap = limit[k] / (inertia[k] * bw * bw * 0.25);
            self.integral[k] = (self.integral[k] + e * h).clamp(-cap, cap);
            let f = inertia[k] * (2.0 * bw * e + bw * bw * 0.25 * self.integral[k]);
            force[k] = f.clamp(-limit[k], limit[k]);
        }
        let [u, v] = self.water_velocity;
        let drag = |lin: f64, quad: f64, x: f64| lin * x + quad * x * x.abs();
        let du = (force[0] - drag(m.linear_drag[0], m.quadratic_drag[0], u)) / inertia[0];
        let dv = (force[1] - drag(m.linear_drag[1], m.quadratic_drag[1], v)) / inertia[1];
        let r = self.yaw_rate;
        let dr = (force[2] - drag(m.yaw_drag[0], m.yaw_drag[1], r)) / inertia[2];
        // The body frame turns under the water velocity: keep it fixed in the water.
        self.water_velocity = [u + (du + r * v) * h, v + (dv - r * u) * h];
        self.yaw_rate = r + dr * h;
        let [vn, ve] = self.ground_velocity_ne(current_ne);
        self.ne = [self.ne[0] + vn * h, self.ne[1] + ve * h];
        self.heading_deg = wrap360(self.heading_deg + self.yaw_rate.to_degrees() * h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> VehicleState {
        VehicleState::at(Pose {
            north: 0.0,
            east: 0.0,
            heading_deg: 90.0,
        })
    }

    #[test]
    fn a_surge_set_point_is_reached_and_carries_the_vehicle_along_its_heading() {
        let m = VehicleModel::default();
        let mut s = start();
        let sp = SetPoint {
            surge_mps: 0.3,
            ..SetPoint::default()
        };
        for _ in 0..100 {
            s.step(&m, sp, [0.0; 2], 0.1);
        }
        let g = s.ground_velocity_body([0.0; 2]);
        assert!((g[0] - 0.3).abs() < 0.01 && g[1].abs() < 0.01, "{g:?}");
        // Heading east: about 10 s × 0.3 m/s east, less the spin-up.
        assert!(
            s.ne[0].abs() < 0.01 && s.ne[1] > 2.5 && s.ne[1] < 3.0,
            "{:?}",
            s.ne
        );
    }

    #[test]
    fn the_velocity_loop_holds_station_against_a_cross_current() {
        let m = VehicleModel::default();
        let mut s = start();
        for _ in 0..300 {
            s.step(&m, SetPoint::default(), [0.1, 0.0], 0.1);
        }
        let g = s.ground_velocity_ne([0.1, 0.0]);
        assert!(g[0].abs() < 0.005 && g[1].abs() < 0.005, "{g:?}");
        assert!(s.ne[0].abs() < 0.5, "drifted {:?}", s.ne);
    }

    #[test]
    fn thrust_limits_bound_the_speed_the_vehicle_reaches() {
        let m = VehicleModel::default();
        let mut s = start();
        let sp = SetPoint {
            surge_mps: 5.0,
            ..SetPoint::default()
        };
        for _ in 0..300 {
            s.step(&m, sp, [0.0; 2], 0.1);
        }
        // 30 N against 4.03 u + 18.18 u² balances near 1.18 m/s.
        let u = s.water_velocity[0];
        assert!(u > 1.1 && u < 1.25, "{u}");
    }

    #[test]
    fn a_yaw_rate_set_point_turns_the_vehicle_clockwise() {
        let m = VehicleModel::default();
        let mut s = start();
        let sp = SetPoint {
            yaw_rate_dps: 10.0,
            ..SetPoint::default()
        };
        for _ in 0..90 {
            s.step(&m, sp, [0.0; 2], 0.1);
        }
        // 9 s at 10 deg/s, less the spin-up: about 90 deg past east.
        assert!(
            s.heading_deg > 170.0 && s.heading_deg < 181.0,
            "{}",
            s.heading_deg
        );
    }
}
