//! Ping360 device_data ↔ [`Ping`]: angle in gradians to a head angle, sample period to bin
//! length, the auto-transmit sweep to step and sector; and back for the writers and simulator.

use crate::geom::wrap360;
use crate::protocol::ping::{DeviceData, GRADIANS, id};
use crate::source::{DeviceMeta, Ping};

/// Conversions between a Ping360 device_data and a [`Ping`].
pub trait Ping360Ping: Sized {
    /// The ping, received at `time_s`; `step_deg` is the sweep step when known.
    fn to_ping(&self, time_s: f64, speed_of_sound: f64, step_deg: Option<f64>) -> Ping;
    /// A device_data message carrying `ping` (sample period rounded to 25 ns units).
    fn from_ping(ping: &Ping, speed_of_sound: f64) -> Self;
}

impl Ping360Ping for DeviceData {
    fn to_ping(&self, time_s: f64, speed_of_sound: f64, step_deg: Option<f64>) -> Ping {
        let bl = self.bin_length_m(speed_of_sound);
        let step = self
            .auto
            .map(|a| f64::from(a.num_steps) * 360.0 / GRADIANS)
            .or(step_deg);
        Ping {
            time_s,
            head_angle_deg: wrap360(f64::from(self.angle) * 360.0 / GRADIANS),
            bin_length_m: bl,
            intensities: self.data.clone(),
            device: DeviceMeta {
                raw_bearing: Some(u32::from(self.angle)),
                step_deg: step,
                range_m: Some(bl * f64::from(self.number_of_samples)),
                gain: Some(f64::from(self.gain_setting)),
                sector_deg: self.auto.and_then(|a| {
                    (a.stop_angle.wrapping_sub(a.start_angle) < 399).then(|| {
                        (
                            f64::from(a.start_angle) * 0.9,
                            f64::from(a.stop_angle) * 0.9,
                        )
                    })
                }),
                frame: None,
            },
        }
    }

    fn from_ping(ping: &Ping, speed_of_sound: f64) -> Self {
        let period = (ping.bin_length_m * 2.0 / speed_of_sound / 25e-9)
            .round()
            .clamp(1.0, 65535.0) as u16;
        let angle = ((ping.head_angle_deg / 0.9).round() as i64).rem_euclid(400) as u16;
        Self {
            id: id::DEVICE_DATA,
            src: 2,
            dst: 0,
            mode: 1,
            gain_setting: ping
                .device
                .gain
                .map(|g| g.clamp(0.0, 2.0) as u8)
                .unwrap_or(0),
            angle,
            transmit_duration: 11,
            sample_period: period,
            transmit_frequency: 750,
            auto: None,
            number_of_samples: ping.intensities.len() as u16,
            data: ping.intensities.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_logged_device_data_becomes_a_ping() {
        // The first message of ../shared/data/ping360_tank_A_reencoded.pingstream: 201 gradians,
        // sample period 88.
        let mut d = crate::protocol::ping::tests::sample();
        d.number_of_samples = 1200;
        d.data = vec![0; 1200];
        let p = d.to_ping(0.0, 1500.0, None);
        assert!((p.head_angle_deg - 180.9).abs() < 1e-9);
        // 1500 × 88 × 25 ns / 2 = 1.65 mm per sample.
        assert!((p.bin_length_m - 0.00165).abs() < 1e-12);
        let back = DeviceData::from_ping(&p, 1500.0);
        assert_eq!((back.angle, back.sample_period), (201, 88));
    }
}
