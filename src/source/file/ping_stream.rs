//! Ping protocol frames (Ping360) to pings: shared by the raw-stream, Ping Viewer, MCAP and
//! live readers.

use super::{ReadOptions, ReadStats};
use crate::protocol::ping::{DeviceData, Frame};
use crate::source::wire::Ping360Ping;
use crate::source::{Event, WireFrame, WireProtocol};

/// Turns Ping frames into pings; shared with the Ping Viewer reader.
#[derive(Debug, Clone)]
pub struct PingPings {
    opts: ReadOptions,
    pub(crate) stats: ReadStats,
    pub(crate) offsets: Vec<u64>,
    last_angle: Option<u16>,
}

impl PingPings {
    /// Time of the latest untimed ping (0 before the first) (s).
    pub fn untimed_now(&self) -> f64 {
        self.opts.untimed_time_s(self.stats.pings.saturating_sub(1))
    }

    /// A converter with the given options.
    pub fn new(opts: &ReadOptions) -> Self {
        Self {
            opts: *opts,
            stats: ReadStats::default(),
            offsets: Vec::new(),
            last_angle: None,
        }
    }

    /// The event of one frame, if it is a profile; `time_s` None means "untimed". The step is
    /// taken from the change of angle since the previous profile.
    pub fn event(&mut self, f: &Frame, time_s: Option<f64>, offset: u64) -> Option<Event> {
        match DeviceData::decode(f) {
            Ok(Some(d)) if !is_profile(&d) => {
                self.stats.decode.bad_messages += 1;
                None
            }
            Ok(Some(d)) => {
                let t = time_s.unwrap_or(self.opts.untimed_time_s(self.stats.pings));
                let step = self.last_angle.and_then(|a| {
                    let d = (i32::from(d.angle) - i32::from(a)).rem_euclid(400);
                    let d = d.min(400 - d);
                    (d > 0).then(|| f64::from(d) * 0.9)
                });
                self.last_angle = Some(d.angle);
                self.stats.pings += 1;
                self.offsets.push(offset);
                let mut ping = d.to_ping(t, self.opts.tritech.speed_of_sound, step);
                ping.device.frame = self.opts.keep_frames.then(|| WireFrame {
                    protocol: WireProtocol::Ping360,
                    bytes: f.bytes.as_slice().into(),
                });
                Some(Event::Ping(ping))
            }
            Ok(None) => None,
            Err(_) => {
                self.stats.decode.bad_messages += 1;
                None
            }
        }
    }
}

/// A device_data that can be a profile: an angle within the 400 gradians, a sample period, and
/// as many samples as it says. Any other is a bad message, counted, never a ping (a bearing
/// wrapped from 401 gradians, or bins of no length, would put walls where none are).
fn is_profile(d: &DeviceData) -> bool {
    d.angle < 400
        && d.sample_period > 0
        && !d.data.is_empty()
        && usize::from(d.number_of_samples) == d.data.len()
}
