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
        }
    }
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
                if let Some(c) = self.config {
                    let to_bearing = |a: f64| {
                        ((a * 6400.0 / 360.0 + 3200.0).round() as i64).rem_euclid(6400) as u16
                    };
                    let sector = c.sector_deg.map(|(l, r)| (to_bearing(l), to_bearing(r)));
                    let step = (c.step_deg * 6400.0 / 360.0).round().clamp(1.0, 255.0) as u8;
                    out.extend(
                        HeadCommand::for_range(
                            c.range_m,
                            c.bins,
                            1500.0,
                            step,
                            c.gain,
                            c.eight_bit,
                            sector,
                        )
                        .encode(),
                    );
                }
                out.extend(tritech::mt_send_data(self.ms()));
                out
            }
            mt::HEAD_DATA => tritech::mt_send_data(self.ms()),
            _ => Vec::new(),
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

/// Ping360 stepping state.
#[derive(Debug, Clone)]
pub struct Ping360Control {
    config: ScanConfig,
    angle: i32,
    dir: i32,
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
        }
    }

    fn step(&self) -> i32 {
        ((self.config.step_deg / 0.9).round() as i32).max(1)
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
            gain_setting: c.gain.min(2),
            transmit_duration: 20,
            sample_period: period,
            transmit_frequency: 750,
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
            gain_setting: c.gain.min(2),
            angle: self.angle.rem_euclid(400) as u16,
            transmit_duration: 20,
            sample_period: period,
            transmit_frequency: 750,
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
            self.transducer()
        });
        out
    }

    /// After a profile: move to the next angle and transmit (auto-transmit needs nothing).
    pub fn on_frame(&mut self, f: &ping::Frame) -> Vec<u8> {
        if f.id != ping::id::DEVICE_DATA || self.config.auto_transmit {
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

    /// Quiet too long: transmit again at the same angle (or restart the automatic sweep).
    pub fn on_quiet(&mut self) -> Vec<u8> {
        if self.config.auto_transmit {
            self.auto_transmit()
        } else {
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
    fn ping360_bounces_across_its_sector() {
        let cfg = ScanConfig {
            sector_deg: Some((-9.0, 9.0)),
            step_deg: 4.5,
            ..ScanConfig::default()
        };
        let mut c = Ping360Control::new(cfg);
        let _ = c.on_connect();
        let dd = crate::protocol::ping::DeviceData::from_ping(
            &crate::source::Ping {
                time_s: 0.0,
                head_angle_deg: 0.0,
                bin_length_m: 0.01,
                intensities: vec![1; 10],
                device: Default::default(),
            },
            1500.0,
        )
        .encode();
        let mut f = ping::Framer::new();
        f.push(&dd);
        let frame = f.next_frame().expect("frame");
        let angles: Vec<i32> = (0..8)
            .map(|_| {
                let _ = c.on_frame(&frame);
                c.angle
            })
            .collect();
        assert_eq!(angles, vec![-5, 0, 5, 10, 5, 0, -5, -10]);
    }
}
