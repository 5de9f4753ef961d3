//! Keeping a head talking: what to send on connect, after each scan line and when it goes quiet.
//!
//! Tritech: mtSendVersion on connect until mtVersionData or mtAlive answers; then, with a scan
//! configuration, mtHeadCommand; then mtSendData, and another after every mtHeadData. Ping360: a
//! 2601 transducer command per step across the configured sector (or the full circle).

use crate::protocol::ping::{self, AutoSweep, AutoTransmit, Transducer};
use crate::protocol::tritech::{self, HeadCommand, Packet, mt};

/// A scan configuration to apply (`--configure`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanConfig {
    /// Range (m).
    pub range_m: f64,
    /// Bins per ping.
    pub bins: u16,
    /// Receiver gain (device units).
    pub gain: u8,
    /// Step (deg).
    pub step_deg: f64,
    /// Sector as head angles (deg), or the full circle.
    pub sector_deg: Option<(f64, f64)>,
    /// 8-bit samples (Tritech; else 4-bit).
    pub eight_bit: bool,
    /// Ping360: let the head sweep by itself (2602 auto_transmit) instead of commanding each
    /// step with 2601 transducer.
    pub auto_transmit: bool,
    /// Ping360 transmit frequency (kHz, 500–1000; Tritech heads ignore it).
    pub frequency_khz: u16,
    /// Ping360: transmissions asked for a second at most. A head (or a fake, or a bridge that
    /// answers from a cache) that replies at once is not driven faster than this: the engine,
    /// the recording and the link get the rate a real dive has.
    pub max_pings_per_s: f64,
}

impl ScanConfig {
    /// The gain as `protocol`'s head takes it: a Micron's 0–255 as asked, a Ping360's gain
    /// setting 0 (low), 1 (normal) or 2 (high), larger values meaning high. What is sent, and
    /// what a head's report is judged against.
    pub fn device_gain(&self, protocol: crate::source::WireProtocol) -> u8 {
        match protocol {
            crate::source::WireProtocol::Ping360 => self.gain.min(2),
            _ => self.gain,
        }
    }
}

impl Default for ScanConfig {
    fn default() -> Self {
        Self {
            range_m: 20.0,
            bins: 500,
            gain: 60,
            step_deg: 1.8,
            sector_deg: None,
            eight_bit: true,
            auto_transmit: false,
            frequency_khz: 750,
            max_pings_per_s: DEFAULT_MAX_PINGS_PER_S,
        }
    }
}

/// The default ceiling on commanded Ping360 transmissions (a second): above what a Ping360
/// reaches at any useful range (about 30 at 2 m), so it only stops a runaway.
pub const DEFAULT_MAX_PINGS_PER_S: f64 = 50.0;

/// Ping360 transmit frequencies accepted (kHz).
pub const PING360_FREQUENCY_KHZ: (u16, u16) = (500, 1000);

/// The mtHeadCommand for a configuration.
fn head_command(c: &ScanConfig) -> Vec<u8> {
    let to_bearing =
        |a: f64| ((a * 6400.0 / 360.0 + 3200.0).round() as i64).rem_euclid(6400) as u16;
    let sector = c.sector_deg.map(|(l, r)| (to_bearing(l), to_bearing(r)));
    let step = (c.step_deg * 6400.0 / 360.0).round().clamp(1.0, 255.0) as u8;
    HeadCommand::for_range(c.range_m, c.bins, 1500.0, step, c.gain, c.eight_bit, sector).encode()
}

/// Tritech conversation state.
#[derive(Debug, Clone)]
pub struct TritechControl {
    config: Option<ScanConfig>,
    handshaken: bool,
    start: std::time::Instant,
}

impl TritechControl {
    /// A new conversation; `config` is sent once the head has answered.
    pub fn new(config: Option<ScanConfig>) -> Self {
        Self {
            config,
            handshaken: false,
            start: std::time::Instant::now(),
        }
    }

    /// Bytes to send on connect.
    pub fn on_connect(&mut self) -> Vec<u8> {
        self.handshaken = false;
        tritech::mt_send_version()
    }

    /// Bytes to send after a packet from the head.
    pub fn on_packet(&mut self, p: &Packet) -> Vec<u8> {
        match p.msg_type() {
            mt::VERSION_DATA | mt::ALIVE if !self.handshaken => {
                self.handshaken = true;
                let mut out = Vec::new();
                if let Some(c) = &self.config {
                    out.extend(head_command(c));
                }
                out.extend(tritech::mt_send_data(self.ms()));
                out
            }
            mt::HEAD_DATA => tritech::mt_send_data(self.ms()),
            _ => Vec::new(),
        }
    }

    /// The operator changed the scan: the mtHeadCommand to send now (once the head has
    /// answered; before that, the handshake sends it).
    pub fn reconfigure(&mut self, c: ScanConfig) -> Vec<u8> {
        self.config = Some(c);
        if self.handshaken {
            head_command(&c)
        } else {
            Vec::new()
        }
    }

    /// Bytes to send when the head has been quiet too long.
    pub fn on_quiet(&mut self) -> Vec<u8> {
        if self.handshaken {
            tritech::mt_send_data(self.ms())
        } else {
            tritech::mt_send_version()
        }
    }

    fn ms(&self) -> u32 {
        (self.start.elapsed().as_millis() % u128::from(u32::MAX)) as u32
    }
}

/// Gradians into (−200, 200], so a sector given as head angles compares.
fn wrap_grad(a: i32) -> i32 {
    let w = a.rem_euclid(400);
    if w > 200 { w - 400 } else { w }
}

/// Ping360 stepping state.
#[derive(Debug, Clone)]
pub struct Ping360Control {
    config: ScanConfig,
    angle: i32,
    dir: i32,
    /// When the last 2601 transducer command went out.
    last_transmit: Option<std::time::Instant>,
    /// A transducer command is out and its profile has not come.
    awaiting: bool,
    /// Transducer commands whose profile never came (asked again after a quiet second): the
    /// replies lost on the way, a dropped datagram or a head that missed the command.
    pub unanswered: u64,
    /// Profiles that came when none was asked for (a bridge that duplicates datagrams): kept
    /// as pings, but they ask for nothing more, so requests never multiply.
    pub unasked: u64,
}

impl Ping360Control {
    /// Steps across the configured sector.
    pub fn new(config: ScanConfig) -> Self {
        let start = config
            .sector_deg
            .map(|s| (s.0 / 0.9).round() as i32)
            .unwrap_or(0);
        Self {
            config,
            angle: start,
            dir: 1,
            last_transmit: None,
            awaiting: false,
            unanswered: 0,
            unasked: 0,
        }
    }

    /// How long to wait before sending the transmission just asked for, so that the head is
    /// asked at most [`ScanConfig::max_pings_per_s`] times a second; the caller sends it after
    /// the wait and calls [`Ping360Control::transmitted`].
    pub fn wait_before_transmit(&self, now: std::time::Instant) -> std::time::Duration {
        let rate = self.config.max_pings_per_s;
        let (Some(last), true) = (self.last_transmit, rate.is_finite() && rate > 0.0) else {
            return std::time::Duration::ZERO;
        };
        let interval = std::time::Duration::from_secs_f64(1.0 / rate);
        (last + interval).saturating_duration_since(now)
    }

    /// A transmission went out at `now`.
    pub fn transmitted(&mut self, now: std::time::Instant) {
        self.last_transmit = Some(now);
    }

    fn step(&self) -> i32 {
        ((self.config.step_deg / 0.9).round() as i32).max(1)
    }

    fn frequency(&self) -> u16 {
        self.config
            .frequency_khz
            .clamp(PING360_FREQUENCY_KHZ.0, PING360_FREQUENCY_KHZ.1)
    }

    /// The operator changed the scan: the next transmission uses it (from the current angle,
    /// brought into a new sector); an automatic sweep is restarted with it at once.
    pub fn reconfigure(&mut self, c: ScanConfig) -> Vec<u8> {
        self.config = c;
        if let Some((lo, hi)) = c.sector_deg {
            let (lo, hi) = ((lo / 0.9).round() as i32, (hi / 0.9).round() as i32);
            let a = wrap_grad(self.angle);
            self.angle = a.clamp(lo, hi);
        }
        if c.auto_transmit {
            self.auto_transmit()
        } else {
            Vec::new()
        }
    }

    /// Samples and sample period for the configured range.
    fn sampling(&self) -> (u16, u16) {
        let c = self.config;
        let samples = c.bins.clamp(200, 1200);
        let period = (2.0 * c.range_m / 1500.0 / f64::from(samples) / 25e-9)
            .round()
            .clamp(80.0, 40000.0) as u16;
        (samples, period)
    }

    fn auto_transmit(&self) -> Vec<u8> {
        let c = self.config;
        let (samples, period) = self.sampling();
        let grad = |a: f64| ((a / 0.9).round() as i32).rem_euclid(400) as u16;
        let (start, stop) = c
            .sector_deg
            .map(|(l, r)| (grad(l), grad(r)))
            .unwrap_or((0, 399));
        AutoTransmit {
            mode: 1,
            gain_setting: c.device_gain(crate::source::WireProtocol::Ping360),
            transmit_duration: 20,
            sample_period: period,
            transmit_frequency: self.frequency(),
            number_of_samples: samples,
            sweep: AutoSweep {
                start_angle: start,
                stop_angle: stop,
                num_steps: self.step().clamp(1, 255) as u8,
                delay: 0,
            },
        }
        .encode(0, 2)
    }

    fn transducer(&self) -> Vec<u8> {
        let c = self.config;
        let (samples, period) = self.sampling();
        Transducer {
            mode: 1,
            gain_setting: c.device_gain(crate::source::WireProtocol::Ping360),
            angle: self.angle.rem_euclid(400) as u16,
            transmit_duration: 20,
            sample_period: period,
            transmit_frequency: self.frequency(),
            number_of_samples: samples,
            transmit: 1,
        }
        .encode(0, 2)
    }

    /// Bytes to send on connect: requests for device_information and protocol_version (as
    /// Ping Viewer asks), then the first transmission or the auto-transmit command.
    pub fn on_connect(&mut self) -> Vec<u8> {
        let mut out = ping::general_request(ping::id::DEVICE_INFORMATION, 0, 2);
        out.extend(ping::general_request(ping::id::PROTOCOL_VERSION, 0, 2));
        out.extend(if self.config.auto_transmit {
            self.auto_transmit()
        } else {
            self.awaiting = true;
            self.transducer()
        });
        out
    }

    /// After a profile: move to the next angle and transmit (auto-transmit needs nothing).
    pub fn on_frame(&mut self, f: &ping::Frame) -> Vec<u8> {
        if f.id != ping::id::DEVICE_DATA || self.config.auto_transmit {
            return Vec::new();
        }
        // Only the profile at the angle asked answers the command out; any other (a copy of
        // the last one, a stray) is counted and asks for nothing.
        let asked = self.angle.rem_euclid(400) as u16;
        let answers = matches!(ping::DeviceData::decode(f), Ok(Some(d)) if d.angle == asked);
        if !self.awaiting || !answers {
            self.unasked += 1;
            return Vec::new();
        }
        let s = self.step();
        match self.config.sector_deg {
            None => self.angle = (self.angle + s).rem_euclid(400),
            Some((lo, hi)) => {
                let (lo, hi) = ((lo / 0.9).round() as i32, (hi / 0.9).round() as i32);
                let next = self.angle + self.dir * s;
                if next > hi || next < lo {
                    self.dir = -self.dir;
                }
                self.angle += self.dir * s;
            }
        }
        self.transducer()
    }

    /// Quiet too long: transmit again at the same angle (or restart the automatic sweep); a
    /// command still awaiting its profile counts as unanswered.
    pub fn on_quiet(&mut self) -> Vec<u8> {
        if self.config.auto_transmit {
            self.auto_transmit()
        } else {
            self.unanswered += u64::from(self.awaiting);
            self.awaiting = true;
            self.transducer()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::wire::{Ping360Ping, TritechPing};

    fn packet(bytes: Vec<u8>) -> Packet {
        let mut f = tritech::Framer::new();
        f.push(&bytes);
        f.next_packet().expect("packet")
    }

    #[test]
    fn tritech_handshake_then_one_send_data_per_scan_line() {
        let mut c = TritechControl::new(Some(ScanConfig::default()));
        assert_eq!(c.on_connect(), tritech::mt_send_version());
        let alive = tritech::Alive {
            head_time_ms: 1,
            motor_position: 3200,
            head_info: 0x40,
        }
        .encode();
        let reply = c.on_packet(&packet(alive));
        assert_eq!(reply.len(), 82 + 18, "mtHeadCommand then mtSendData");
        let head = crate::protocol::tritech::HeadData::from_ping(
            &crate::source::Ping {
                time_s: 0.0,
                head_angle_deg: 0.0,
                bin_length_m: 0.05,
                intensities: vec![1; 10],
                device: Default::default(),
            },
            1500.0,
        );
        let r = c.on_packet(&packet(head.encode()));
        assert_eq!(r.len(), 18);
        assert_eq!(r[10], mt::SEND_DATA);
    }

    #[test]
    fn a_tritech_change_sends_a_head_command_once_the_head_has_answered() {
        let mut c = TritechControl::new(None);
        let _ = c.on_connect();
        let wider = ScanConfig {
            range_m: 35.0,
            ..ScanConfig::default()
        };
        assert!(c.reconfigure(wider).is_empty(), "not before the handshake");
        let alive = tritech::Alive {
            head_time_ms: 1,
            motor_position: 3200,
            head_info: 0x40,
        }
        .encode();
        // The handshake now sends the configuration asked for.
        let hs = c.on_packet(&packet(alive));
        let hc = HeadCommand::decode(&packet(hs[..82].to_vec())).expect("mtHeadCommand");
        assert_eq!(hc.range_scale, 350);
        let r = c.reconfigure(ScanConfig {
            range_m: 12.5,
            gain: 90,
            ..wider
        });
        let hc = HeadCommand::decode(&packet(r)).expect("mtHeadCommand");
        assert_eq!((hc.range_scale, hc.gain), (125, 90));
    }

    #[test]
    fn a_ping360_change_takes_effect_at_the_next_transmission() {
        let mut c = Ping360Control::new(ScanConfig::default());
        let _ = c.on_connect();
        assert!(
            c.reconfigure(ScanConfig {
                range_m: 5.0,
                frequency_khz: 900,
                sector_deg: Some((-45.0, 45.0)),
                ..ScanConfig::default()
            })
            .is_empty()
        );
        let mut f = ping::Framer::new();
        f.push(&c.on_quiet());
        let fr = f.next_frame().expect("a transducer command");
        let t = ping::Transducer::decode(&fr).expect("2601");
        assert_eq!(t.transmit_frequency, 900);
        let (samples, period) = (f64::from(t.number_of_samples), f64::from(t.sample_period));
        let range = samples * period * 25e-9 * 1500.0 / 2.0;
        assert!((range - 5.0).abs() < 0.05, "{range} m");
        assert!(c.angle >= -50 && c.angle <= 50, "{} gradians", c.angle);
    }

    #[test]
    fn a_ping360_is_asked_no_faster_than_its_ceiling() {
        let t0 = std::time::Instant::now();
        let ms = std::time::Duration::from_millis;
        let mut c = Ping360Control::new(ScanConfig {
            max_pings_per_s: 20.0,
            ..ScanConfig::default()
        });
        assert_eq!(c.wait_before_transmit(t0), ms(0), "the first goes at once");
        c.transmitted(t0);
        assert_eq!(c.wait_before_transmit(t0 + ms(10)), ms(40));
        assert_eq!(c.wait_before_transmit(t0 + ms(60)), ms(0));
        let mut free = Ping360Control::new(ScanConfig {
            max_pings_per_s: f64::INFINITY,
            ..ScanConfig::default()
        });
        free.transmitted(t0);
        assert_eq!(free.wait_before_transmit(t0), ms(0));
    }

    #[test]
    fn ping360_bounces_across_its_sector() {
        let cfg = ScanConfig {
            sector_deg: Some((-9.0, 9.0)),
            step_deg: 4.5,
            ..ScanConfig::default()
        };
        let mut c = Ping360Control::new(cfg);
        let _ = c.on_connect();
        let angles: Vec<i32> = (0..8)
            .map(|_| {
                let _ = c.on_frame(&profile_at(c.angle));
                c.angle
            })
            .collect();
        assert_eq!(angles, vec![-5, 0, 5, 10, 5, 0, -5, -10]);
    }

    /// A device_data frame at `grad` gradians, as the head answers a transducer command.
    fn profile_at(grad: i32) -> ping::Frame {
        let dd = crate::protocol::ping::DeviceData::from_ping(
            &crate::source::Ping {
                time_s: 0.0,
                head_angle_deg: f64::from(grad.rem_euclid(400)) * 0.9,
                bin_length_m: 0.01,
                intensities: vec![1; 10],
                device: Default::default(),
            },
            1500.0,
        )
        .encode();
        let mut f = ping::Framer::new();
        f.push(&dd);
        f.next_frame().expect("frame")
    }

    #[test]
    fn a_profile_sent_twice_asks_once_and_a_lost_one_is_counted() {
        let mut c = Ping360Control::new(ScanConfig::default());
        let _ = c.on_connect();
        let first = c.angle;
        // Each command answered twice (a bridge that duplicates datagrams): one request per
        // command, never two, so requests cannot multiply while the reader drains the socket.
        let mut requests = 0;
        for _ in 0..10 {
            let answer = profile_at(c.angle);
            requests += usize::from(!c.on_frame(&answer).is_empty());
            requests += usize::from(!c.on_frame(&answer).is_empty());
        }
        assert_eq!((requests, c.unasked), (10, 10));
        assert_eq!(c.angle, first + 10 * c.step());
        // A reply that never comes: the command is asked again and counted as unanswered.
        let _ = c.on_quiet();
        let _ = c.on_quiet();
        assert_eq!(c.unanswered, 2);
        let _ = c.on_frame(&profile_at(c.angle));
        let _ = c.on_quiet();
        assert_eq!(c.unanswered, 3, "the new command had no answer either");
    }
}
