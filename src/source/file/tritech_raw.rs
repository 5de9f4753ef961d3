//! SeaNet packets to pings: shared by the raw-stream, V4LOG, hub-log, MCAP and live readers.

use super::{ReadOptions, ReadStats};
use crate::protocol::tritech::{HeadData, Packet, mt};
use crate::source::wire::TritechPing;
use crate::source::{Event, WireFrame, WireProtocol};

/// Turns framed packets into pings, counting inconsistent head data; shared by every reader
/// that carries SeaNet packets.
#[derive(Debug, Clone)]
pub struct TritechPings {
    opts: ReadOptions,
    pub(crate) stats: ReadStats,
    pub(crate) offsets: Vec<u64>,
}

impl TritechPings {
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
        }
    }

    /// The event of one packet, if it is a valid scan line; `time_s` None means "untimed".
    pub fn event(&mut self, p: &Packet, time_s: Option<f64>) -> Option<Event> {
        if p.msg_type() != mt::HEAD_DATA {
            return None;
        }
        match HeadData::decode(p) {
            Ok(h) => {
                let t = time_s.unwrap_or(self.opts.untimed_time_s(self.stats.pings));
                self.stats.pings += 1;
                self.offsets.push(p.offset);
                let mut ping = h.to_ping(t, &self.opts.tritech);
                ping.device.frame = self.opts.keep_frames.then(|| WireFrame {
                    protocol: WireProtocol::Tritech,
                    bytes: p.bytes.as_slice().into(),
                });
                Some(Event::Ping(ping))
            }
            Err(_) => {
                self.stats.decode.bad_messages += 1;
                None
            }
        }
    }
}
