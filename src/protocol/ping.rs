//! The Blue Robotics Ping protocol (Ping360): `'B' 'R'`, u16 payload length, u16 message id,
//! u8 source, u8 destination, payload, u16 checksum = sum of every earlier byte. All integers
//! little-endian.

use super::DecodeStats;
use super::stream_buf::StreamBuf;

/// Message ids.
pub mod id {
    /// Acknowledged.
    pub const ACK: u16 = 1;
    /// Not acknowledged.
    pub const NACK: u16 = 2;
    /// Text from the device.
    pub const ASCII_TEXT: u16 = 3;
    /// Device type and firmware.
    pub const DEVICE_INFORMATION: u16 = 4;
    /// Protocol version.
    pub const PROTOCOL_VERSION: u16 = 5;
    /// Ask the device to send a message.
    pub const GENERAL_REQUEST: u16 = 6;
    /// One Ping360 profile.
    pub const DEVICE_DATA: u16 = 2300;
    /// One profile while auto-transmitting.
    pub const AUTO_DEVICE_DATA: u16 = 2301;
    /// Transmit once at an angle.
    pub const TRANSDUCER: u16 = 2601;
    /// Sweep by itself between two angles.
    pub const AUTO_TRANSMIT: u16 = 2602;
}

/// Longest payload accepted (Ping360 profiles hold at most 1200 samples; room to spare).
pub const MAX_PAYLOAD: usize = 8192;

/// Gradians per circle on the Ping360.
pub const GRADIANS: f64 = 400.0;

/// One framed message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Byte offset of the `'B'` in the stream.
    pub offset: u64,
    /// Message id.
    pub id: u16,
    /// Source device id.
    pub src: u8,
    /// Destination device id.
    pub dst: u8,
    /// The whole message, `'B'` to checksum.
    pub bytes: Vec<u8>,
}

impl Frame {
    /// The payload.
    pub fn payload(&self) -> &[u8] {
        &self.bytes[8..self.bytes.len() - 2]
    }
}

/// Frames any payload.
pub fn encode(id: u16, src: u8, dst: u8, payload: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(payload.len() + 10);
    b.extend_from_slice(b"BR");
    b.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    b.extend_from_slice(&id.to_le_bytes());
    b.extend_from_slice(&[src, dst]);
    b.extend_from_slice(payload);
    let sum = b.iter().fold(0u16, |s, &x| s.wrapping_add(u16::from(x)));
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

/// Incremental Ping protocol framer.
#[derive(Debug, Clone, Default)]
pub struct Framer {
    buf: StreamBuf,
    frames: u64,
    checksum_errors: u64,
}

enum Check {
    Valid(usize),
    NeedMore,
    Invalid,
    BadChecksum,
}

impl Framer {
    /// An empty framer.
    pub fn new() -> Self {
        Self::default()
    }

    /// What has been framed and skipped so far.
    pub fn stats(&self) -> DecodeStats {
        DecodeStats {
            frames: self.frames,
            bytes_skipped: self.buf.skipped,
            checksum_errors: self.checksum_errors,
            ..DecodeStats::default()
        }
    }

    /// Restarts at stream offset `offset` with nothing buffered.
    pub fn reset_at(&mut self, offset: u64) {
        self.buf.reset_at(offset);
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.push(bytes);
    }

    /// Keep the bytes skipped from now on, for [`Self::take_skipped`].
    pub fn keep_skipped(&mut self, on: bool) {
        self.buf.keep_skipped = on;
    }

    /// Skipped bytes kept since the last call.
    pub fn take_skipped(&mut self) -> Vec<u8> {
        self.buf.take_skipped()
    }

    /// The next complete message with a valid checksum.
    pub fn next_frame(&mut self) -> Option<Frame> {
        loop {
            let rest = self.buf.rest();
            let Some(at) = rest.windows(2).position(|w| w == b"BR") else {
                // Keep a trailing 'B': it may start the next message.
                let keep = usize::from(rest.last() == Some(&b'B'));
                let n = rest.len() - keep;
                self.buf.skip(n);
                return None;
            };
            self.buf.skip(at);
            match self.check() {
                Check::Valid(n) => {
                    let (offset, bytes) = self.buf.take(n);
                    self.frames += 1;
                    return Some(Frame {
                        offset,
                        id: u16::from_le_bytes([bytes[4], bytes[5]]),
                        src: bytes[6],
                        dst: bytes[7],
                        bytes,
                    });
                }
                Check::NeedMore => return None,
                Check::BadChecksum => {
                    self.checksum_errors += 1;
                    self.buf.skip(1);
                }
                Check::Invalid => self.buf.skip(1),
            }
        }
    }

    /// End of stream: retries past false starts, then counts what is left as skipped.
    pub fn finish(&mut self) -> Option<Frame> {
        loop {
            if let Some(f) = self.next_frame() {
                return Some(f);
            }
            if self.buf.is_empty() {
                return None;
            }
            self.buf.skip(1);
        }
    }

    fn check(&self) -> Check {
        let b = self.buf.rest();
        if b.len() < 8 {
            return Check::NeedMore;
        }
        let len = u16::from_le_bytes([b[2], b[3]]) as usize;
        if len > MAX_PAYLOAD {
            return Check::Invalid;
        }
        let n = len + 10;
        if b.len() < n {
            return Check::NeedMore;
        }
        let sum = b[..n - 2]
            .iter()
            .fold(0u16, |s, &x| s.wrapping_add(u16::from(x)));
        if sum == u16::from_le_bytes([b[n - 2], b[n - 1]]) {
            Check::Valid(n)
        } else {
            Check::BadChecksum
        }
    }
}

/// A Ping360 profile (device_data 2300 or auto_device_data 2301).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceData {
    /// 2300 or 2301.
    pub id: u16,
    /// Source and destination ids.
    pub src: u8,
    /// Destination id.
    pub dst: u8,
    /// Operating mode (1).
    pub mode: u8,
    /// Gain setting 0–2.
    pub gain_setting: u8,
    /// Angle (gradians, 0 ahead, clockwise).
    pub angle: u16,
    /// Transmit duration (µs).
    pub transmit_duration: u16,
    /// Sample period (25 ns units).
    pub sample_period: u16,
    /// Transmit frequency (kHz).
    pub transmit_frequency: u16,
    /// auto_device_data only: sweep start, stop (gradians), step, delay.
    pub auto: Option<AutoSweep>,
    /// Number of samples.
    pub number_of_samples: u16,
    /// Samples 0–255.
    pub data: Vec<u8>,
}

/// The sweep fields of auto_device_data and auto_transmit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AutoSweep {
    /// First angle (gradians).
    pub start_angle: u16,
    /// Last angle (gradians).
    pub stop_angle: u16,
    /// Gradians per step.
    pub num_steps: u8,
    /// Delay between steps (ms).
    pub delay: u8,
}

/// Why a framed message could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageError {
    /// Payload shorter than the message's fixed part, or a data length past its end.
    BadLength,
}

impl DeviceData {
    /// Reads a 2300 or 2301 message; `Ok(None)` for other ids.
    pub fn decode(f: &Frame) -> Result<Option<Self>, MessageError> {
        let p = f.payload();
        let u16_at = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        let (fixed, auto) = match f.id {
            id::DEVICE_DATA => (14, false),
            id::AUTO_DEVICE_DATA => (20, true),
            _ => return Ok(None),
        };
        if p.len() < fixed {
            return Err(MessageError::BadLength);
        }
        let dlen = u16_at(fixed - 2) as usize;
        if fixed + dlen != p.len() {
            return Err(MessageError::BadLength);
        }
        Ok(Some(Self {
            id: f.id,
            src: f.src,
            dst: f.dst,
            mode: p[0],
            gain_setting: p[1],
            angle: u16_at(2),
            transmit_duration: u16_at(4),
            sample_period: u16_at(6),
            transmit_frequency: u16_at(8),
            auto: auto.then(|| AutoSweep {
                start_angle: u16_at(10),
                stop_angle: u16_at(12),
                num_steps: p[14],
                delay: p[15],
            }),
            number_of_samples: u16_at(if auto { 16 } else { 10 }),
            data: p[fixed..].to_vec(),
        }))
    }

    /// The message bytes; inverse of `decode`.
    pub fn encode(&self) -> Vec<u8> {
        let mut p = vec![self.mode, self.gain_setting];
        for v in [
            self.angle,
            self.transmit_duration,
            self.sample_period,
            self.transmit_frequency,
        ] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(a) = self.auto {
            p.extend_from_slice(&a.start_angle.to_le_bytes());
            p.extend_from_slice(&a.stop_angle.to_le_bytes());
            p.extend_from_slice(&[a.num_steps, a.delay]);
        }
        p.extend_from_slice(&self.number_of_samples.to_le_bytes());
        p.extend_from_slice(&(self.data.len() as u16).to_le_bytes());
        p.extend_from_slice(&self.data);
        encode(self.id, self.src, self.dst, &p)
    }

    /// Metres per sample: c · sample_period · 25 ns / 2.
    pub fn bin_length_m(&self, speed_of_sound: f64) -> f64 {
        speed_of_sound * f64::from(self.sample_period) * 25e-9 / 2.0
    }
}

/// The common messages the console shows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Common {
    /// ack: the acknowledged id.
    Ack(u16),
    /// nack: the refused id and the device's reason.
    Nack(u16, String),
    /// ascii_text.
    Text(String),
    /// device_information: type, revision, firmware major.minor.patch.
    DeviceInformation {
        device_type: u8,
        revision: u8,
        firmware: (u8, u8, u8),
    },
    /// protocol_version major.minor.patch.
    ProtocolVersion(u8, u8, u8),
    /// general_request: the requested id.
    GeneralRequest(u16),
}

impl Common {
    /// Reads a common message; `None` for other ids or short payloads.
    pub fn decode(f: &Frame) -> Option<Self> {
        let p = f.payload();
        let text = |b: &[u8]| {
            String::from_utf8_lossy(b)
                .trim_end_matches('\0')
                .to_string()
        };
        match f.id {
            id::ACK if p.len() >= 2 => Some(Self::Ack(u16::from_le_bytes([p[0], p[1]]))),
            id::NACK if p.len() >= 2 => {
                Some(Self::Nack(u16::from_le_bytes([p[0], p[1]]), text(&p[2..])))
            }
            id::ASCII_TEXT => Some(Self::Text(text(p))),
            id::DEVICE_INFORMATION if p.len() >= 5 => Some(Self::DeviceInformation {
                device_type: p[0],
                revision: p[1],
                firmware: (p[2], p[3], p[4]),
            }),
            id::PROTOCOL_VERSION if p.len() >= 3 => Some(Self::ProtocolVersion(p[0], p[1], p[2])),
            id::GENERAL_REQUEST if p.len() >= 2 => {
                Some(Self::GeneralRequest(u16::from_le_bytes([p[0], p[1]])))
            }
            _ => None,
        }
    }

    /// The message bytes from `src` to `dst`.
    pub fn encode(&self, src: u8, dst: u8) -> Vec<u8> {
        match self {
            Self::Ack(i) => encode(id::ACK, src, dst, &i.to_le_bytes()),
            Self::Nack(i, s) => {
                let mut p = i.to_le_bytes().to_vec();
                p.extend_from_slice(s.as_bytes());
                p.push(0);
                encode(id::NACK, src, dst, &p)
            }
            Self::Text(s) => {
                let mut p = s.as_bytes().to_vec();
                p.push(0);
                encode(id::ASCII_TEXT, src, dst, &p)
            }
            Self::DeviceInformation {
                device_type,
                revision,
                firmware,
            } => encode(
                id::DEVICE_INFORMATION,
                src,
                dst,
                &[
                    *device_type,
                    *revision,
                    firmware.0,
                    firmware.1,
                    firmware.2,
                    0,
                ],
            ),
            Self::ProtocolVersion(a, b, c) => {
                encode(id::PROTOCOL_VERSION, src, dst, &[*a, *b, *c, 0])
            }
            Self::GeneralRequest(i) => general_request(*i, src, dst),
        }
    }
}

/// general_request: asks the device to send message `requested`.
pub fn general_request(requested: u16, src: u8, dst: u8) -> Vec<u8> {
    encode(id::GENERAL_REQUEST, src, dst, &requested.to_le_bytes())
}

/// The 2601 transducer command: transmit once at `angle` (gradians) and reply with device_data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Transducer {
    /// Mode (1).
    pub mode: u8,
    /// Gain setting 0–2.
    pub gain_setting: u8,
    /// Angle (gradians).
    pub angle: u16,
    /// Transmit duration (µs).
    pub transmit_duration: u16,
    /// Sample period (25 ns units).
    pub sample_period: u16,
    /// Frequency (kHz).
    pub transmit_frequency: u16,
    /// Samples.
    pub number_of_samples: u16,
    /// 1 to transmit, 0 to only move.
    pub transmit: u8,
}

impl Transducer {
    /// The message bytes from `src` to `dst`.
    pub fn encode(&self, src: u8, dst: u8) -> Vec<u8> {
        let mut p = vec![self.mode, self.gain_setting];
        for v in [
            self.angle,
            self.transmit_duration,
            self.sample_period,
            self.transmit_frequency,
            self.number_of_samples,
        ] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        p.extend_from_slice(&[self.transmit, 0]);
        encode(id::TRANSDUCER, src, dst, &p)
    }

    /// Reads a 2601 message.
    pub fn decode(f: &Frame) -> Option<Self> {
        let p = f.payload();
        let u = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        (f.id == id::TRANSDUCER && p.len() >= 14).then(|| Self {
            mode: p[0],
            gain_setting: p[1],
            angle: u(2),
            transmit_duration: u(4),
            sample_period: u(6),
            transmit_frequency: u(8),
            number_of_samples: u(10),
            transmit: p[12],
        })
    }
}

/// The 2602 auto_transmit command: sweep by itself between two angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AutoTransmit {
    /// Mode (1).
    pub mode: u8,
    /// Gain setting 0–2.
    pub gain_setting: u8,
    /// Transmit duration (µs).
    pub transmit_duration: u16,
    /// Sample period (25 ns units).
    pub sample_period: u16,
    /// Frequency (kHz).
    pub transmit_frequency: u16,
    /// Samples.
    pub number_of_samples: u16,
    /// Sweep.
    pub sweep: AutoSweep,
}

impl AutoTransmit {
    /// The message bytes from `src` to `dst`.
    pub fn encode(&self, src: u8, dst: u8) -> Vec<u8> {
        let mut p = vec![self.mode, self.gain_setting];
        for v in [
            self.transmit_duration,
            self.sample_period,
            self.transmit_frequency,
            self.number_of_samples,
        ] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        p.extend_from_slice(&self.sweep.start_angle.to_le_bytes());
        p.extend_from_slice(&self.sweep.stop_angle.to_le_bytes());
        p.extend_from_slice(&[self.sweep.num_steps, self.sweep.delay]);
        encode(id::AUTO_TRANSMIT, src, dst, &p)
    }

    /// Reads a 2602 message.
    pub fn decode(f: &Frame) -> Option<Self> {
        let p = f.payload();
        let u = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        (f.id == id::AUTO_TRANSMIT && p.len() >= 16).then(|| Self {
            mode: p[0],
            gain_setting: p[1],
            transmit_duration: u(2),
            sample_period: u(4),
            transmit_frequency: u(6),
            number_of_samples: u(8),
            sweep: AutoSweep {
                start_angle: u(10),
                stop_angle: u(12),
                num_steps: p[14],
                delay: p[15],
            },
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn frames(bytes: &[u8], chunk: usize) -> (Vec<Frame>, DecodeStats) {
        let mut f = Framer::new();
        let mut out = Vec::new();
        for c in bytes.chunks(chunk.max(1)) {
            f.push(c);
            while let Some(x) = f.next_frame() {
                out.push(x);
            }
        }
        out.extend(f.finish());
        (out, f.stats())
    }

    /// A device_data as the tank logs' first message has it (5 samples).
    pub(crate) fn sample() -> DeviceData {
        DeviceData {
            id: id::DEVICE_DATA,
            src: 2,
            dst: 0,
            mode: 1,
            gain_setting: 0,
            angle: 201,
            transmit_duration: 11,
            sample_period: 88,
            transmit_frequency: 750,
            auto: None,
            number_of_samples: 5,
            data: vec![10, 20, 30, 40, 50],
        }
    }

    #[test]
    fn device_data_matches_the_logged_header_bytes() {
        // The first message of ../shared/data/ping360_tank_A_reencoded.pingstream starts
        // 42 52 be 04 fc 08 02 00 01 00 c9 00 0b 00 58 00 ee 02 b0 04 b0 04.
        let mut d = sample();
        d.number_of_samples = 1200;
        d.data = vec![0; 1200];
        let b = d.encode();
        assert_eq!(
            &b[..22],
            &[
                0x42, 0x52, 0xbe, 0x04, 0xfc, 0x08, 0x02, 0x00, 0x01, 0x00, 0xc9, 0x00, 0x0b, 0x00,
                0x58, 0x00, 0xee, 0x02, 0xb0, 0x04, 0xb0, 0x04
            ]
        );
        // 201 gradians = 180.9°; 1500 × 88 × 25 ns / 2 = 1.65 mm per sample.
        assert_eq!(d.angle, 201);
        assert!((d.bin_length_m(1500.0) - 0.00165).abs() < 1e-12);
    }

    #[test]
    fn round_trips_through_the_framer_in_any_chunking() {
        let mut auto = sample();
        auto.id = id::AUTO_DEVICE_DATA;
        auto.auto = Some(AutoSweep {
            start_angle: 100,
            stop_angle: 300,
            num_steps: 2,
            delay: 0,
        });
        let mut stream = b"noise".to_vec();
        for m in [
            sample().encode(),
            auto.encode(),
            Common::Text("hi".into()).encode(2, 0),
        ] {
            stream.extend_from_slice(&m);
        }
        for chunk in [1, 3, 1000] {
            let (f, st) = frames(&stream, chunk);
            assert_eq!(f.len(), 3, "chunk {chunk}");
            assert_eq!(DeviceData::decode(&f[0]), Ok(Some(sample())));
            assert_eq!(DeviceData::decode(&f[1]), Ok(Some(auto.clone())));
            assert_eq!(Common::decode(&f[2]), Some(Common::Text("hi".into())));
            assert_eq!(st.bytes_skipped, 5);
        }
    }

    #[test]
    fn a_bad_checksum_is_counted_and_the_next_message_survives() {
        let mut bad = sample().encode();
        let n = bad.len();
        bad[n - 1] ^= 0xFF;
        bad.extend_from_slice(&sample().encode());
        let (f, st) = frames(&bad, 7);
        assert_eq!(f.len(), 1);
        assert_eq!(st.checksum_errors, 1);
    }

    #[test]
    fn commands_round_trip() {
        let t = Transducer {
            mode: 1,
            gain_setting: 1,
            angle: 42,
            transmit_duration: 20,
            sample_period: 80,
            transmit_frequency: 750,
            number_of_samples: 600,
            transmit: 1,
        };
        let a = AutoTransmit {
            mode: 1,
            gain_setting: 0,
            transmit_duration: 20,
            sample_period: 80,
            transmit_frequency: 750,
            number_of_samples: 600,
            sweep: AutoSweep {
                start_angle: 0,
                stop_angle: 399,
                num_steps: 1,
                delay: 0,
            },
        };
        let (f, _) = frames(
            &[t.encode(0, 2), a.encode(0, 2), general_request(4, 0, 2)].concat(),
            5,
        );
        assert_eq!(Transducer::decode(&f[0]), Some(t));
        assert_eq!(AutoTransmit::decode(&f[1]), Some(a));
        assert_eq!(Common::decode(&f[2]), Some(Common::GeneralRequest(4)));
        assert_eq!(f[0].bytes.len(), 24);
        for c in [
            Common::Ack(2601),
            Common::Nack(2601, "busy".into()),
            Common::DeviceInformation {
                device_type: 2,
                revision: 1,
                firmware: (3, 1, 1),
            },
            Common::ProtocolVersion(1, 0, 0),
        ] {
            let (f, _) = frames(&c.encode(2, 0), 4);
            assert_eq!(Common::decode(&f[0]), Some(c));
        }
    }
}
