//! mtHeadData, one scan line: decoding to a ping, and encoding back bit for bit.

use super::framer::Packet;
use super::messages::encode_packet;
use super::{STEPS_PER_CIRCLE, mt};
use crate::engine::angle::wrap360;
use crate::source::{DeviceMeta, Ping};

/// HdCtrl bits (bytes 18–19).
pub mod hd_ctrl {
    /// 8-bit data (else 4-bit, two bins a byte).
    pub const ADC8ON: u16 = 1 << 0;
    /// Continuous rotation (else sector scan).
    pub const CONT: u16 = 1 << 1;
    /// Scanning clockwise.
    pub const SCANRIGHT: u16 = 1 << 2;
    /// Head mounted upside down: bearings mirrored.
    pub const INVERT: u16 = 1 << 3;
}

/// Which nibble of a byte holds the first of its two bins in 4-bit mode. Public drivers
/// disagree; sonarwall defaults to the high nibble first (the earlier bin is the more
/// significant half, as in Tritech's SeaNet Pro exports).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NibbleOrder {
    /// High nibble is the nearer bin.
    #[default]
    HighFirst,
    /// Low nibble is the nearer bin.
    LowFirst,
}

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

/// All fields of an mtHeadData packet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeadData {
    /// Transmitting node (7).
    pub tx_node: u8,
    /// Receiving node (8).
    pub rx_node: u8,
    /// Sequence byte (11).
    pub sequence: u8,
    /// Node (12).
    pub node: u8,
    /// Device type (15).
    pub device_type: u8,
    /// Head status (16).
    pub head_status: u8,
    /// Sweep code (17).
    pub sweep_code: u8,
    /// Head control bits (18–19), see [`hd_ctrl`].
    pub hd_ctrl: u16,
    /// Range scale (20–21): metres × 10 in the low 14 bits.
    pub range_scale: u16,
    /// Transmitter number (22–25).
    pub txn: u32,
    /// Gain (26).
    pub gain: u8,
    /// Slope (27–28).
    pub slope: u16,
    /// AD span (29).
    pub ad_span: u8,
    /// AD low (30).
    pub ad_low: u8,
    /// Heading offset (31–32, 1/16 gradian).
    pub heading_offset: u16,
    /// Sample interval in units of 640 ns (33–34).
    pub ad_interval: u16,
    /// Left sector limit (35–36, 1/16 gradian).
    pub left_lim: u16,
    /// Right sector limit (37–38, 1/16 gradian).
    pub right_lim: u16,
    /// Step between pings (39, 1/16 gradian).
    pub step: u8,
    /// Bearing of this ping (40–41, 1/16 gradian; 3200 is ahead).
    pub bearing: u16,
    /// Data bytes (from 44, `dbytes` of them).
    pub data: Vec<u8>,
}

/// Why a framed mtHeadData could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeadDataError {
    /// Not message type 2.
    NotHeadData,
    /// Shorter than the 44-byte header plus terminator.
    TooShort,
    /// The data byte count (42–43) does not fit the packet.
    BadDataLength,
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}

impl HeadData {
    /// Reads an mtHeadData packet.
    pub fn decode(p: &Packet) -> Result<Self, HeadDataError> {
        let b = &p.bytes;
        if p.msg_type() != mt::HEAD_DATA {
            return Err(HeadDataError::NotHeadData);
        }
        if b.len() < 45 {
            return Err(HeadDataError::TooShort);
        }
        let dbytes = u16_at(b, 42) as usize;
        if 44 + dbytes != b.len() - 1 {
            return Err(HeadDataError::BadDataLength);
        }
        Ok(Self {
            tx_node: b[7],
            rx_node: b[8],
            sequence: b[11],
            node: b[12],
            device_type: b[15],
            head_status: b[16],
            sweep_code: b[17],
            hd_ctrl: u16_at(b, 18),
            range_scale: u16_at(b, 20),
            txn: u32::from_le_bytes([b[22], b[23], b[24], b[25]]),
            gain: b[26],
            slope: u16_at(b, 27),
            ad_span: b[29],
            ad_low: b[30],
            heading_offset: u16_at(b, 31),
            ad_interval: u16_at(b, 33),
            left_lim: u16_at(b, 35),
            right_lim: u16_at(b, 37),
            step: b[39],
            bearing: u16_at(b, 40),
            data: b[44..44 + dbytes].to_vec(),
        })
    }

    /// The packet bytes; `decode(encode(h)) == h` and, for a packet from a head,
    /// `encode(decode(p)) == p`.
    pub fn encode(&self) -> Vec<u8> {
        let mut pl = Vec::with_capacity(31 + self.data.len());
        let total = (31 + self.data.len()) as u16; // bytes 13 … end−1 counted from 15 on, see below
        pl.extend_from_slice(&total.to_le_bytes());
        pl.extend_from_slice(&[self.device_type, self.head_status, self.sweep_code]);
        pl.extend_from_slice(&self.hd_ctrl.to_le_bytes());
        pl.extend_from_slice(&self.range_scale.to_le_bytes());
        pl.extend_from_slice(&self.txn.to_le_bytes());
        pl.push(self.gain);
        pl.extend_from_slice(&self.slope.to_le_bytes());
        pl.extend_from_slice(&[self.ad_span, self.ad_low]);
        pl.extend_from_slice(&self.heading_offset.to_le_bytes());
        pl.extend_from_slice(&self.ad_interval.to_le_bytes());
        pl.extend_from_slice(&self.left_lim.to_le_bytes());
        pl.extend_from_slice(&self.right_lim.to_le_bytes());
        pl.push(self.step);
        pl.extend_from_slice(&self.bearing.to_le_bytes());
        pl.extend_from_slice(&(self.data.len() as u16).to_le_bytes());
        pl.extend_from_slice(&self.data);
        encode_packet(
            self.tx_node,
            self.rx_node,
            0,
            mt::HEAD_DATA,
            self.sequence,
            self.node,
            &pl,
        )
    }

    /// True when the head sends one byte per bin.
    pub fn eight_bit(&self) -> bool {
        self.hd_ctrl & hd_ctrl::ADC8ON != 0
    }

    /// Number of bins: dbytes in 8-bit mode, twice that in 4-bit mode.
    pub fn n_bins(&self) -> usize {
        if self.eight_bit() {
            self.data.len()
        } else {
            2 * self.data.len()
        }
    }

    /// Bin length ADInterval · 640 ns · c / 2 (m).
    pub fn bin_length_m(&self, speed_of_sound: f64) -> f64 {
        f64::from(self.ad_interval) * 640e-9 * speed_of_sound / 2.0
    }

    /// Configured range (m).
    pub fn range_m(&self) -> f64 {
        f64::from(self.range_scale & 0x3FFF) / 10.0
    }

    /// A bearing in 1/16 gradian as a clockwise head angle: (b − 3200)·360/6400, mirrored when the
    /// head reports itself inverted, then the mounting applied.
    pub fn head_angle_of(&self, bearing: u16, g: &HeadGeometry) -> f64 {
        let a = (f64::from(bearing) - 3200.0) * 360.0 / STEPS_PER_CIRCLE;
        let a = if self.hd_ctrl & hd_ctrl::INVERT != 0 {
            -a
        } else {
            a
        };
        g.apply(a)
    }

    /// Intensities 0–255, one per bin; 4-bit values are scaled by 17 so 15 maps to 255.
    pub fn intensities(&self, nibbles: NibbleOrder) -> Vec<u8> {
        if self.eight_bit() {
            return self.data.clone();
        }
        let mut v = Vec::with_capacity(2 * self.data.len());
        for &b in &self.data {
            let (hi, lo) = (b >> 4, b & 0x0F);
            let (first, second) = match nibbles {
                NibbleOrder::HighFirst => (hi, lo),
                NibbleOrder::LowFirst => (lo, hi),
            };
            v.push(first * 17);
            v.push(second * 17);
        }
        v
    }

    /// The ping this scan line describes, received at `time_s`.
    pub fn to_ping(&self, time_s: f64, o: &PingOptions) -> Ping {
        let continuous = self.hd_ctrl & hd_ctrl::CONT != 0;
        let sector = (!continuous).then(|| {
            (
                self.head_angle_of(self.left_lim, &o.geometry),
                self.head_angle_of(self.right_lim, &o.geometry),
            )
        });
        Ping {
            time_s,
            head_angle_deg: self.head_angle_of(self.bearing, &o.geometry),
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

    /// The scan line that carries `ping` (the inverse of [`HeadData::to_ping`] for 8-bit data with
    /// default geometry): used by the simulator and the format writers.
    pub fn from_ping(ping: &Ping, speed_of_sound: f64) -> Self {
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
            tx_node: super::SONAR_NODE,
            rx_node: super::HOST_NODE,
            sequence: 0x80,
            node: super::SONAR_NODE,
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
    use crate::protocol::tritech::Framer;

    /// The 90-byte mtHeadData from a public driver's test program (bins are placeholders).
    const VOORHIES: &str = "40 30 30 35 34 54 00 02 FF 00 02 80 02 4C 00 02 10 05 85 A3 3C 00 66 66 66 05 6B 7D 00 32 2C 00 00 6B 00 40 06 C0 12 10 80 0A 2D 00 01 02 03 04 05 06 07 08 09 0A 0B 0C 0D 0E 0F 10 11 12 13 14 15 16 17 18 19 1A 1B 1C 1D 1E 1F 20 21 22 23 24 25 26 27 28 29 2A 2B 2C 2D 0A";

    fn bytes(hex: &str) -> Vec<u8> {
        hex.split_whitespace()
            .map(|h| u8::from_str_radix(h, 16).expect("hex"))
            .collect()
    }

    fn packet(b: Vec<u8>) -> Packet {
        let mut f = Framer::new();
        f.push(&b);
        f.next_packet().expect("a packet")
    }

    #[test]
    fn decodes_the_public_test_vector_by_hand() {
        let p = packet(bytes(VOORHIES));
        let h = HeadData::decode(&p).expect("head data");
        assert_eq!(h.hd_ctrl, 0xA385);
        assert!(h.eight_bit());
        assert!(h.hd_ctrl & hd_ctrl::CONT == 0);
        assert_eq!(h.range_scale, 0x003C); // 6.0 m
        assert_eq!(h.range_m(), 6.0);
        assert_eq!(h.gain, 0x6B);
        assert_eq!(h.sweep_code, 0x05);
        assert_eq!(h.ad_interval, 0x006B);
        assert_eq!((h.left_lim, h.right_lim), (0x0640, 0x12C0));
        assert_eq!(h.step, 0x10);
        assert_eq!(h.bearing, 0x0A80);
        assert_eq!(h.data.len(), 45);
        assert_eq!(h.data[0], 0x01);
        // Bearing 2688: (2688 − 3200) · 360/6400 = −28.8° → 331.2°.
        assert!((h.head_angle_of(h.bearing, &HeadGeometry::default()) - 331.2).abs() < 1e-9);
        // 107 × 640 ns × 1500 / 2 = 0.05136 m.
        assert!((h.bin_length_m(1500.0) - 0.05136).abs() < 1e-12);
        assert_eq!(h.encode(), p.bytes, "re-encoding is bit for bit");
    }

    #[test]
    fn invert_and_mounting_mirror_the_angle() {
        let p = packet(bytes(VOORHIES));
        let mut h = HeadData::decode(&p).expect("head data");
        h.hd_ctrl |= hd_ctrl::INVERT;
        assert!((h.head_angle_of(h.bearing, &HeadGeometry::default()) - 28.8).abs() < 1e-9);
        let g = HeadGeometry {
            offset_deg: 10.0,
            reversed: true,
        };
        assert!((h.head_angle_of(h.bearing, &g) - 341.2).abs() < 1e-9);
    }

    #[test]
    fn four_bit_data_gives_two_bins_a_byte_in_either_order() {
        let p = packet(bytes(VOORHIES));
        let mut h = HeadData::decode(&p).expect("head data");
        h.hd_ctrl &= !hd_ctrl::ADC8ON;
        h.data = vec![0x1F, 0xA0];
        assert_eq!(h.n_bins(), 4);
        assert_eq!(h.intensities(NibbleOrder::HighFirst), vec![17, 255, 170, 0]);
        assert_eq!(h.intensities(NibbleOrder::LowFirst), vec![255, 17, 0, 170]);
    }

    #[test]
    fn a_data_length_past_the_end_is_an_error() {
        let mut b = bytes(VOORHIES);
        b[42] = 0x2E; // one more data byte than the packet holds
        assert_eq!(
            HeadData::decode(&packet(b)),
            Err(HeadDataError::BadDataLength)
        );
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
