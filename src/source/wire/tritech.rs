//! Tritech mtHeadData ↔ [`Ping`]: how a scan line's device fields become a ping (mounting, speed
//! of sound, nibble order) and back, for the readers, the simulator and the format writers.

use crate::geom::wrap360;
use crate::protocol::tritech::{
    HOST_NODE, HeadData, NibbleOrder, SONAR_NODE, STEPS_PER_CIRCLE, hd_ctrl,
};
use crate::source::{DeviceMeta, Ping};

/// How the head sits on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct HeadGeometry {
    /// Added to the head angle (deg, clockwise).
    pub offset_deg: f64,
    /// The head turns the other way round relative to the vehicle (mounted reversed).
    pub reversed: bool,
}

impl HeadGeometry {
    /// Applies mirroring then the offset to a raw clockwise head angle.
    pub fn apply(&self, angle_deg: f64) -> f64 {
        let a = if self.reversed { -angle_deg } else { angle_deg };
        wrap360(a + self.offset_deg)
    }
}

/// Everything needed to turn device fields into a ping.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PingOptions {
    /// Speed of sound (m/s).
    pub speed_of_sound: f64,
    /// 4-bit nibble order.
    pub nibbles: NibbleOrder,
    /// Mounting.
    pub geometry: HeadGeometry,
}

impl Default for PingOptions {
    fn default() -> Self {
        Self {
            speed_of_sound: 1500.0,
            nibbles: NibbleOrder::HighFirst,
            geometry: HeadGeometry::default(),
        }
    }
}

/// A bearing in 1/16 gradian as a clockwise head angle on the vehicle: the device's angle
/// (mirrored when the head reports itself inverted), then the mounting applied.
pub fn head_angle_of(h: &HeadData, bearing: u16, g: &HeadGeometry) -> f64 {
    g.apply(h.device_angle_of(bearing))
}

/// Conversions between an mtHeadData and a [`Ping`].
pub trait TritechPing: Sized {
    /// The ping this scan line describes, received at `time_s`.
    fn to_ping(&self, time_s: f64, o: &PingOptions) -> Ping;
    /// The scan line that carries `ping` (the inverse of [`TritechPing::to_ping`] for 8-bit data
    /// with default geometry): used by the simulator and the format writers.
    fn from_ping(ping: &Ping, speed_of_sound: f64) -> Self;
}

impl TritechPing for HeadData {
    fn to_ping(&self, time_s: f64, o: &PingOptions) -> Ping {
        let continuous = self.hd_ctrl & hd_ctrl::CONT != 0;
        let sector = (!continuous).then(|| {
            (
                head_angle_of(self, self.left_lim, &o.geometry),
                head_angle_of(self, self.right_lim, &o.geometry),
            )
        });
        Ping {
            time_s,
            head_angle_deg: head_angle_of(self, self.bearing, &o.geometry),
            bin_length_m: self.bin_length_m(o.speed_of_sound),
            intensities: self.intensities(o.nibbles),
            device: DeviceMeta {
                raw_bearing: Some(u32::from(self.bearing)),
                step_deg: (self.step > 0).then(|| f64::from(self.step) * 360.0 / STEPS_PER_CIRCLE),
                range_m: Some(self.range_m()),
                gain: Some(f64::from(self.gain)),
                sector_deg: sector,
                frame: None,
            },
        }
    }

    fn from_ping(ping: &Ping, speed_of_sound: f64) -> Self {
        let ad_interval = (ping.bin_length_m * 2.0 / speed_of_sound / 640e-9)
            .round()
            .clamp(1.0, 65535.0) as u16;
        let bearing = ((ping.head_angle_deg * STEPS_PER_CIRCLE / 360.0 + 3200.0).round() as i64)
            .rem_euclid(6400) as u16;
        let step = ping
            .device
            .step_deg
            .map(|s| (s * STEPS_PER_CIRCLE / 360.0).round().clamp(1.0, 255.0) as u8);
        let range = ping
            .device
            .range_m
            .unwrap_or(ping.bin_length_m * ping.intensities.len() as f64);
        let (left, right, cont) = match ping.device.sector_deg {
            Some((l, r)) => {
                let to = |a: f64| {
                    ((a * STEPS_PER_CIRCLE / 360.0 + 3200.0).round() as i64).rem_euclid(6400) as u16
                };
                (to(l), to(r), 0)
            }
            None => (0, 6399, hd_ctrl::CONT),
        };
        Self {
            tx_node: SONAR_NODE,
            rx_node: HOST_NODE,
            sequence: 0x80,
            node: SONAR_NODE,
            device_type: 0x11,
            head_status: 0x10,
            sweep_code: 0,
            hd_ctrl: hd_ctrl::ADC8ON | hd_ctrl::SCANRIGHT | cont | 0x2300,
            range_scale: (range * 10.0).round().clamp(0.0, 16383.0) as u16,
            txn: 0,
            gain: ping
                .device
                .gain
                .map(|g| g.round().clamp(0.0, 255.0) as u8)
                .unwrap_or(0x40),
            slope: 0x7D,
            ad_span: 0x50,
            ad_low: 0x08,
            heading_offset: 0,
            ad_interval,
            left_lim: left,
            right_lim: right,
            step: step.unwrap_or(32),
            bearing,
            data: ping.intensities.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::tritech::head_data::tests::{VOORHIES, bytes, packet};

    #[test]
    fn invert_and_mounting_mirror_the_angle() {
        let p = packet(bytes(VOORHIES));
        let mut h = HeadData::decode(&p).expect("head data");
        h.hd_ctrl |= hd_ctrl::INVERT;
        assert!((head_angle_of(&h, h.bearing, &HeadGeometry::default()) - 28.8).abs() < 1e-9);
        let g = HeadGeometry {
            offset_deg: 10.0,
            reversed: true,
        };
        assert!((head_angle_of(&h, h.bearing, &g) - 341.2).abs() < 1e-9);
    }

    #[test]
    fn ping_round_trip() {
        let ping = Ping {
            time_s: 1.0,
            head_angle_deg: 45.0,
            bin_length_m: 0.02,
            intensities: (0..200).map(|i| i as u8).collect(),
            device: DeviceMeta {
                step_deg: Some(1.8),
                range_m: Some(4.0),
                ..DeviceMeta::default()
            },
        };
        let h = HeadData::from_ping(&ping, 1500.0);
        let back = HeadData::decode(&packet(h.encode()))
            .expect("decodes")
            .to_ping(1.0, &PingOptions::default());
        assert_eq!(back.intensities, ping.intensities);
        assert!((back.head_angle_deg - 45.0).abs() < 1e-9);
        // ADInterval is an integer: 0.02 m → 42 × 0.48 mm = 0.02016 m.
        assert!((back.bin_length_m - 0.02016).abs() < 1e-9);
        assert_eq!(back.device.step_deg, Some(1.8));
    }
}
