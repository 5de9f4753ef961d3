//! The other SeaNet messages: framing any payload, the host's commands and the head's replies.
//!
//! Command layouts follow the public SeaNet drivers: the 14-byte bodiless commands
//! (mtSendVersion, mtSendBBUser, mtReBoot) as in Voorhies' TritechMicron driver and the ROS
//! micron drivers, mtSendData's 4-byte time as in the Tritech protocol notes those drivers cite,
//! and mtHeadCommand's 82-byte layout (a V3B flag byte 0x1D, the 51-byte head parameter block
//! and the 16-byte V3B gain block) as in DFKI's Rock `sea_net` driver (`HeadConfigPacket`),
//! whose receiver checks exactly these lengths.

use super::framer::Packet;
use super::{HOST_NODE, SONAR_NODE, mt};

/// Frames a payload: `'@'`, hex length, binary length, nodes, byte count, type, sequence, node,
/// payload, LF.
pub fn encode_packet(
    tx: u8,
    rx: u8,
    byte_count: u8,
    msg_type: u8,
    sequence: u8,
    node: u8,
    payload: &[u8],
) -> Vec<u8> {
    // The packet is L + 6 bytes: 7 header bytes before the nodes, then L − 1 bytes to the LF.
    let len = 8 + payload.len();
    let mut b = Vec::with_capacity(len + 6);
    b.push(b'@');
    b.extend_from_slice(format!("{:04X}", len & 0xFFFF).as_bytes());
    b.extend_from_slice(&(len as u16).to_le_bytes());
    b.extend_from_slice(&[tx, rx, byte_count, msg_type, sequence, node]);
    b.extend_from_slice(payload);
    b.push(0x0A);
    b
}

/// A host command to the sonar node with the byte count the heads expect (L − 5).
fn command(msg_type: u8, payload: &[u8]) -> Vec<u8> {
    let count = (payload.len() + 3) as u8;
    encode_packet(
        HOST_NODE, SONAR_NODE, count, msg_type, 0x80, SONAR_NODE, payload,
    )
}

/// mtSendVersion: asks the head for mtVersionData.
pub fn mt_send_version() -> Vec<u8> {
    command(mt::SEND_VERSION, &[])
}

/// mtSendBBUser: asks the head for its user block.
pub fn mt_send_bb_user() -> Vec<u8> {
    command(mt::SEND_BB_USER, &[])
}

/// mtReBoot: restarts the head.
pub fn mt_reboot() -> Vec<u8> {
    command(mt::REBOOT, &[])
}

/// mtSendData: asks for the next scan line; carries the host's time of day in milliseconds.
pub fn mt_send_data(time_ms: u32) -> Vec<u8> {
    command(mt::SEND_DATA, &time_ms.to_le_bytes())
}

/// mtAlive, the idle head's heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Alive {
    /// Head clock (ms), bytes 14–17.
    pub head_time_ms: u32,
    /// Transducer position (1/16 gradian), bytes 18–19.
    pub motor_position: u16,
    /// HeadInf bits (byte 20): 0x40 = no parameters yet, 0x80 = parameters sent.
    pub head_info: u8,
}

impl Alive {
    /// Reads an mtAlive packet.
    pub fn decode(p: &Packet) -> Option<Self> {
        let b = &p.bytes;
        (p.msg_type() == mt::ALIVE && b.len() >= 22).then(|| Self {
            head_time_ms: u32::from_le_bytes([b[14], b[15], b[16], b[17]]),
            motor_position: u16::from_le_bytes([b[18], b[19]]),
            head_info: b[20],
        })
    }

    /// True when the head says it has not been sent parameters since power-up.
    pub fn needs_params(&self) -> bool {
        self.head_info & 0x40 != 0 && self.head_info & 0x80 == 0
    }

    /// The packet a head would send.
    pub fn encode(&self) -> Vec<u8> {
        let mut pl = vec![0x80];
        pl.extend_from_slice(&self.head_time_ms.to_le_bytes());
        pl.extend_from_slice(&self.motor_position.to_le_bytes());
        pl.push(self.head_info);
        encode_packet(
            SONAR_NODE,
            HOST_NODE,
            (pl.len() + 3) as u8,
            mt::ALIVE,
            0x80,
            SONAR_NODE,
            &pl,
        )
    }
}

/// mtVersionData, the reply to mtSendVersion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VersionData {
    /// Software version (byte 13).
    pub software: u8,
    /// Info bits (byte 14).
    pub info_bits: u8,
    /// Serial number (bytes 15–16).
    pub serial: u16,
    /// Program length (bytes 17–20).
    pub program_length: u32,
    /// Program checksum (bytes 21–22).
    pub checksum: u16,
    /// Node id (byte 23).
    pub node_id: u8,
}

impl VersionData {
    /// Reads an mtVersionData packet.
    pub fn decode(p: &Packet) -> Option<Self> {
        let b = &p.bytes;
        (p.msg_type() == mt::VERSION_DATA && b.len() >= 25).then(|| Self {
            software: b[13],
            info_bits: b[14],
            serial: u16::from_le_bytes([b[15], b[16]]),
            program_length: u32::from_le_bytes([b[17], b[18], b[19], b[20]]),
            checksum: u16::from_le_bytes([b[21], b[22]]),
            node_id: b[23],
        })
    }

    /// The packet a head would send.
    pub fn encode(&self) -> Vec<u8> {
        let mut pl = vec![self.software, self.info_bits];
        pl.extend_from_slice(&self.serial.to_le_bytes());
        pl.extend_from_slice(&self.program_length.to_le_bytes());
        pl.extend_from_slice(&self.checksum.to_le_bytes());
        pl.push(self.node_id);
        encode_packet(
            SONAR_NODE,
            HOST_NODE,
            (pl.len() + 3) as u8,
            mt::VERSION_DATA,
            0x80,
            SONAR_NODE,
            &pl,
        )
    }
}

/// mtBBUserData, the reply to mtSendBBUser: the head's user block (baud rates, system
/// settings). Its layout varies with firmware, so the block is kept whole; the console shows its
/// length and the recorder stores it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BbUserData {
    /// The block (bytes 13 up to the terminator).
    pub block: Vec<u8>,
}

impl BbUserData {
    /// Reads an mtBBUserData packet.
    pub fn decode(p: &Packet) -> Option<Self> {
        (p.msg_type() == mt::BB_USER_DATA).then(|| Self {
            block: p.payload().to_vec(),
        })
    }

    /// The packet a head would send.
    pub fn encode(&self) -> Vec<u8> {
        encode_packet(
            SONAR_NODE,
            HOST_NODE,
            (self.block.len() + 3).min(255) as u8,
            mt::BB_USER_DATA,
            0x80,
            SONAR_NODE,
            &self.block,
        )
    }
}

/// mtHeadCommand: the scan configuration (range, gain, step, sector, resolution).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeadCommand {
    /// HdCtrl bits, see [`super::hd_ctrl`].
    pub hd_ctrl: u16,
    /// Head type (2 = imaging sonar).
    pub head_type: u8,
    /// Range × 10 (m).
    pub range_scale: u16,
    /// Left sector limit (1/16 gradian).
    pub left_lim: u16,
    /// Right sector limit (1/16 gradian).
    pub right_lim: u16,
    /// AD span.
    pub ad_span: u8,
    /// AD low.
    pub ad_low: u8,
    /// Initial gain, both channels (0–210 on most heads).
    pub gain: u8,
    /// Motor step delay.
    pub motor_time: u8,
    /// Step per ping (1/16 gradian).
    pub step: u8,
    /// Sample interval (640 ns units).
    pub ad_interval: u16,
    /// Bins per ping.
    pub n_bins: u16,
}

impl HeadCommand {
    /// A configuration for `range_m` with `bins` bins, sampled so the bins span the range at
    /// speed of sound `c`, 8- or 4-bit, with the given step and sector (None = continuous).
    pub fn for_range(
        range_m: f64,
        bins: u16,
        c: f64,
        step: u8,
        gain: u8,
        eight_bit: bool,
        sector: Option<(u16, u16)>,
    ) -> Self {
        let bins = bins.max(1);
        let interval = (2.0 * range_m / c / f64::from(bins) / 640e-9)
            .round()
            .clamp(1.0, 65535.0) as u16;
        let mut ctrl = super::hd_ctrl::SCANRIGHT | 0x0100 | 0x0200 | 0x2000; // raw, has motor, reply ASL
        if eight_bit {
            ctrl |= super::hd_ctrl::ADC8ON;
        }
        let (left, right) = match sector {
            Some(s) => s,
            None => {
                ctrl |= super::hd_ctrl::CONT;
                (0, 6399)
            }
        };
        Self {
            hd_ctrl: ctrl,
            head_type: 2,
            range_scale: (range_m * 10.0).round().clamp(0.0, 16383.0) as u16,
            left_lim: left,
            right_lim: right,
            ad_span: 81,
            ad_low: 8,
            gain,
            motor_time: 25,
            step,
            ad_interval: interval,
            n_bins: bins,
        }
    }

    /// The 82-byte packet.
    pub fn encode(&self) -> Vec<u8> {
        let mut pl = vec![0x1D];
        pl.extend_from_slice(&self.hd_ctrl.to_le_bytes());
        pl.push(self.head_type);
        for f in [77_846_282u32, 162_403_450, 138_915_348, 223_472_517] {
            pl.extend_from_slice(&f.to_le_bytes()); // TX/RX frequencies of channels 1 and 2
        }
        pl.extend_from_slice(&30u16.to_le_bytes()); // pulse length
        pl.extend_from_slice(&self.range_scale.to_le_bytes());
        pl.extend_from_slice(&self.left_lim.to_le_bytes());
        pl.extend_from_slice(&self.right_lim.to_le_bytes());
        pl.extend_from_slice(&[self.ad_span, self.ad_low, self.gain, self.gain]);
        pl.extend_from_slice(&[0, 0, 0, 0]); // slopes, channels 1 and 2
        pl.extend_from_slice(&[self.motor_time, self.step]);
        pl.extend_from_slice(&self.ad_interval.to_le_bytes());
        pl.extend_from_slice(&self.n_bins.to_le_bytes());
        pl.extend_from_slice(&1000u16.to_le_bytes()); // max AD buffer
        pl.extend_from_slice(&100u16.to_le_bytes()); // lockout
        pl.extend_from_slice(&1600u16.to_le_bytes()); // minor axis direction
        pl.extend_from_slice(&[1, 0]); // major axis pan, ctl2
        pl.extend_from_slice(&0u16.to_le_bytes()); // scanZ
        // V3B block: AD span/low and gain per channel, ADC set points, slopes and slope delays.
        pl.extend_from_slice(&[
            self.ad_span,
            self.ad_span,
            self.ad_low,
            self.ad_low,
            self.gain,
            self.gain,
            0,
            0,
        ]);
        pl.extend_from_slice(&[0; 8]);
        command(mt::HEAD_COMMAND, &pl)
    }

    /// Reads an mtHeadCommand packet (what a fake head in the tests needs).
    pub fn decode(p: &Packet) -> Option<Self> {
        let b = &p.bytes;
        if p.msg_type() != mt::HEAD_COMMAND || b.len() != 82 {
            return None;
        }
        let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
        Some(Self {
            hd_ctrl: u16_at(14),
            head_type: b[16],
            range_scale: u16_at(35),
            left_lim: u16_at(37),
            right_lim: u16_at(39),
            ad_span: b[41],
            ad_low: b[42],
            gain: b[43],
            motor_time: b[49],
            step: b[50],
            ad_interval: u16_at(51),
            n_bins: u16_at(53),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::tritech::Framer;

    fn frame(b: &[u8]) -> Packet {
        let mut f = Framer::new();
        f.push(b);
        f.next_packet().expect("packet")
    }

    #[test]
    fn commands_match_the_public_reboot_vector_and_lengths() {
        // RebootMicron in a public C driver sends exactly these 14 bytes.
        assert_eq!(
            mt_reboot(),
            vec![
                0x40, 0x30, 0x30, 0x30, 0x38, 0x08, 0x00, 0xFF, 0x02, 0x03, 0x10, 0x80, 0x02, 0x0A
            ]
        );
        assert_eq!(mt_send_version().len(), 14);
        assert_eq!(mt_send_bb_user().len(), 14);
        assert_eq!(mt_send_data(0).len(), 18);
        let hc = HeadCommand::for_range(20.0, 500, 1500.0, 32, 60, true, None).encode();
        assert_eq!(hc.len(), 82);
        for b in [mt_send_version(), mt_send_data(123_456), hc] {
            let p = frame(&b);
            assert_eq!(p.bytes, b);
        }
    }

    #[test]
    fn bb_user_data_round_trip() {
        let b = BbUserData {
            block: (0..40).collect(),
        };
        let bytes = b.encode();
        assert_eq!(BbUserData::decode(&frame(&bytes)), Some(b));
        assert_eq!(mt_send_bb_user()[10], mt::SEND_BB_USER);
    }

    #[test]
    fn head_command_round_trip() {
        let hc = HeadCommand::for_range(30.0, 600, 1500.0, 16, 80, false, Some((2400, 4000)));
        assert_eq!(HeadCommand::decode(&frame(&hc.encode())), Some(hc));
        // 30 m over 600 bins: 2 × 30 / 1500 / 600 / 640 ns = 104.2 → 104.
        assert_eq!(hc.ad_interval, 104);
        assert_eq!(hc.hd_ctrl & crate::protocol::tritech::hd_ctrl::CONT, 0);
    }

    #[test]
    fn alive_and_version_match_the_public_vectors() {
        let alive = [
            0x40, 0x30, 0x30, 0x31, 0x30, 0x10, 0x00, 0x02, 0xFF, 0x0B, 0x04, 0x80, 0x02, 0x80,
            0xAA, 0x10, 0x00, 0x00, 0x80, 0x0C, 0x5D, 0x0A,
        ];
        let a = Alive::decode(&frame(&alive)).expect("alive");
        assert_eq!(a.head_time_ms, 0x10AA);
        assert_eq!(a.motor_position, 3200);
        assert_eq!(a.head_info, 0x5D);
        assert_eq!(a.encode(), alive);
        let version = [
            0x40, 0x30, 0x30, 0x31, 0x33, 0x13, 0x00, 0x02, 0xFF, 0x0E, 0x01, 0x80, 0x02, 0x31,
            0x11, 0x0D, 0x8C, 0x83, 0xA8, 0x00, 0x00, 0x3C, 0x88, 0x02, 0x0A,
        ];
        let v = VersionData::decode(&frame(&version)).expect("version");
        assert_eq!(v.software, 0x31);
        assert_eq!(v.node_id, 0x02);
        assert_eq!(v.encode(), version);
    }
}
