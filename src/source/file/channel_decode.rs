//! Messages of the recording channels ([`crate::source::record`]) back into events, whatever
//! carried them: the MCAP reader (channel records and message records of a file) and the remote
//! viewer (channels advertised and messages sent over the Foxglove WebSocket protocol) share it,
//! so a dive watched over the network decodes exactly as its recording replays.

use std::collections::{BTreeMap, HashMap, VecDeque};

use crate::engine::Params;
use crate::protocol::{ping, tritech};
use crate::source::file::ping_stream::PingPings;
use crate::source::file::tritech_raw::TritechPings;
use crate::source::input::{ReadOptions, ReadStats};
use crate::source::record::{
    HEADING, MARKER, NAV, PARAMS, PING, PingJson, RAW, RecordedMarker, SKIPPED, VEHICLE, from_ns,
};
use crate::source::{DeviceMeta, Event, Heading, Nav, Ping, SkippedBytes, Vehicle, WireProtocol};

/// What a channel carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Raw(WireProtocol),
    Skipped,
    Ping,
    Heading,
    Vehicle,
    Nav,
    Params,
    Marker,
    Other,
}

/// Longest marker text kept (a longer one is damage, not a note).
const MAX_MARKER_TEXT: usize = 4096;

/// Channels seen so far and the decoders behind them.
pub struct ChannelDecoder {
    channels: HashMap<u64, Kind>,
    tritech: TritechPings,
    ping360: PingPings,
    json_pings: u64,
    headings: u64,
    skipped: u64,
    params: Vec<(f64, Params)>,
    markers: Vec<RecordedMarker>,
    offsets: Vec<u64>,
    /// Events decoded and not yet taken.
    pub queue: VecDeque<Event>,
}

impl ChannelDecoder {
    /// A decoder with no channels yet.
    pub fn new(opts: &ReadOptions) -> Self {
        Self {
            channels: HashMap::new(),
            tritech: TritechPings::new(opts),
            ping360: PingPings::new(opts),
            json_pings: 0,
            headings: 0,
            skipped: 0,
            params: Vec::new(),
            markers: Vec::new(),
            offsets: Vec::new(),
            queue: VecDeque::new(),
        }
    }

    /// A channel: its id, topic and metadata (`protocol` on `/sonar/raw`). Topics this crate
    /// does not write are remembered as nothing to decode; an id already decoded keeps its
    /// meaning.
    pub fn channel(&mut self, id: u64, topic: &str, meta: &BTreeMap<String, String>) {
        let kind = match topic {
            RAW => match meta
                .get("protocol")
                .and_then(|p| WireProtocol::from_name(p))
            {
                Some(p) => Kind::Raw(p),
                None => Kind::Other,
            },
            PING => Kind::Ping,
            HEADING => Kind::Heading,
            VEHICLE => Kind::Vehicle,
            NAV => Kind::Nav,
            PARAMS => Kind::Params,
            MARKER => Kind::Marker,
            SKIPPED => Kind::Skipped,
            _ => Kind::Other,
        };
        // The first definition that names something to decode stands: the summary's copy is
        // read first, so a damaged Channel record in the data section cannot undo it.
        let known = self.channels.get(&id).is_some_and(|k| *k != Kind::Other);
        if !known {
            self.channels.insert(id, kind);
        }
    }

    /// True when channel `id` has been declared (by a Channel record).
    pub fn knows(&self, id: u64) -> bool {
        self.channels.contains_key(&id)
    }

    /// True when channel `id` carries something this decoder turns into events.
    pub fn decodes(&self, id: u64) -> bool {
        self.channels.get(&id).is_some_and(|k| *k != Kind::Other)
    }

    /// Forgets a channel.
    pub fn remove(&mut self, id: u64) {
        self.channels.remove(&id);
    }

    /// One message of channel `id` at `log_time` (ns), found at byte `offset` of its source;
    /// what it decodes to goes on [`Self::queue`], what cannot be read is counted.
    pub fn message(&mut self, id: u64, log_time: u64, data: &[u8], offset: u64) {
        let t = from_ns(log_time);
        match self.channels.get(&id).copied().unwrap_or(Kind::Other) {
            Kind::Raw(WireProtocol::Tritech) => {
                let mut f = tritech::Framer::new();
                f.push(data);
                if let Some(mut p) = f.finish() {
                    p.offset = offset;
                    if let Some(e) = self.tritech.event(&p, Some(t)) {
                        self.offsets.push(offset);
                        self.queue.push_back(e);
                    }
                } else {
                    self.tritech.stats.decode.bad_messages += 1;
                }
            }
            Kind::Raw(WireProtocol::Ping360) => {
                let mut f = ping::Framer::new();
                f.push(data);
                match f.finish() {
                    Some(fr) => {
                        if let Some(e) = self.ping360.event(&fr, Some(t), offset) {
                            self.offsets.push(offset);
                            self.queue.push_back(e);
                        }
                    }
                    None => self.ping360.stats.decode.bad_messages += 1,
                }
            }
            Kind::Ping => match serde_json::from_slice::<PingJson>(data) {
                Ok(j) => {
                    self.json_pings += 1;
                    self.offsets.push(offset);
                    self.queue.push_back(Event::Ping(Ping {
                        time_s: j.time_s,
                        head_angle_deg: j.head_angle_deg,
                        bin_length_m: j.bin_length_m,
                        intensities: j.intensities,
                        device: DeviceMeta {
                            step_deg: j.step_deg,
                            range_m: j.range_m,
                            ..DeviceMeta::default()
                        },
                    }));
                }
                Err(_) => self.skipped += data.len() as u64,
            },
            Kind::Heading => {
                let deg = serde_json::from_slice::<serde_json::Value>(data)
                    .ok()
                    .and_then(|v| v["degrees"].as_f64());
                match deg {
                    Some(d) => {
                        self.headings += 1;
                        self.queue.push_back(Event::Heading(Heading {
                            time_s: t,
                            degrees: d,
                        }));
                    }
                    None => self.skipped += data.len() as u64,
                }
            }
            Kind::Vehicle => match serde_json::from_slice::<Vehicle>(data) {
                Ok(v) => self.queue.push_back(Event::Vehicle(v)),
                Err(_) => self.skipped += data.len() as u64,
            },
            Kind::Nav => match serde_json::from_slice::<Nav>(data) {
                Ok(n) => self.queue.push_back(Event::Nav(n)),
                Err(_) => self.skipped += data.len() as u64,
            },
            Kind::Skipped => {
                self.skipped += data.len() as u64;
                self.queue.push_back(Event::Skipped(SkippedBytes {
                    time_ns: log_time,
                    bytes: data.to_vec(),
                }));
            }
            Kind::Params => match serde_json::from_slice::<Params>(data) {
                Ok(p) => self.params.push((t, p)),
                Err(_) => self.skipped += data.len() as u64,
            },
            Kind::Marker => match serde_json::from_slice::<RecordedMarker>(data) {
                Ok(m) if m.time_s.is_finite() && m.text.len() <= MAX_MARKER_TEXT => {
                    self.markers.push(m)
                }
                _ => self.skipped += data.len() as u64,
            },
            Kind::Other => {}
        }
    }

    /// Markers read so far (bookmarks, alarms, source changes made live), in recorded order.
    pub fn markers(&self) -> &[RecordedMarker] {
        &self.markers
    }

    /// Counts bytes skipped by the layer around the messages (cut or unreadable records).
    pub fn skip(&mut self, n: u64) {
        self.skipped += n;
    }

    /// Parameter changes seen so far (time, parameters).
    pub fn params(&self) -> &[(f64, Params)] {
        &self.params
    }

    /// Byte offsets of the pings decoded so far.
    pub fn ping_offsets(&self) -> &[u64] {
        &self.offsets
    }

    /// Counters; `bad_records` are records the layer around could not read.
    pub fn stats(&self, bad_records: u64) -> ReadStats {
        let (t, p) = (self.tritech.stats, self.ping360.stats);
        let mut s = ReadStats {
            pings: t.pings + p.pings + self.json_pings,
            headings: self.headings,
            ..ReadStats::default()
        };
        s.decode.frames = s.pings;
        s.decode.bad_messages = t.decode.bad_messages + p.decode.bad_messages + bad_records;
        s.decode.bytes_skipped = self.skipped;
        s
    }
}
