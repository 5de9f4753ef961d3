//! Writes MCAP recordings.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};

use super::{
    HEADING, NAV, NAV_SCHEMA, PARAMS, PING, PingJson, RAW, SKIPPED, VEHICLE, VEHICLE_SCHEMA, to_ns,
};
use crate::engine::Params;
use crate::source::{Event, Ping, WireProtocol};

/// An open recording.
pub struct Recorder<W: Write + Seek> {
    w: Writer<W>,
    raw: BTreeMap<&'static str, u16>,
    skipped: Option<u16>,
    ping: Option<u16>,
    heading: u16,
    vehicle: Option<u16>,
    nav: Option<u16>,
    params: u16,
    marker: Option<u16>,
    seq: u32,
    /// Skipped bytes written so far.
    skipped_kept: u64,
    /// Skipped bytes not written: past [`MAX_SKIPPED_KEPT`], garbage is counted, not kept.
    pub skipped_not_kept: u64,
    /// Flush the underlying file after every message (live sessions).
    pub flush_each: bool,
}

/// Most skipped bytes a recording keeps (bytes): enough to study what a damaged link sent,
/// bounded so that a head streaming garbage (a wrong baud rate: 60 MB a minute) cannot fill
/// the disk; the rest is counted ([`Recorder::skipped_not_kept`]).
pub const MAX_SKIPPED_KEPT: u64 = 64 << 20;

/// The writer's error as an I/O error, keeping the operating system's own (a full disk stays
/// `StorageFull`, not "I/O error from writing, or reading a compression stream").
fn err(e: mcap::McapError) -> std::io::Error {
    match e {
        mcap::McapError::Io(io) => io,
        other => std::io::Error::other(other.to_string()),
    }
}

impl Recorder<BufWriter<File>> {
    /// Creates a recording file.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        Self::new(BufWriter::new(File::create(path)?))
    }

    /// Creates a recording at `path`, or at the first free suffixed name when `path` exists
    /// ([`super::naming::create_unique`]): a live dive never overwrites a file. Returns where
    /// it went.
    pub fn create_unique(path: &Path) -> std::io::Result<(Self, std::path::PathBuf)> {
        let (f, at) = super::naming::create_unique(path)?;
        Ok((Self::new(BufWriter::new(f))?, at))
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// A recording on any seekable writer.
    pub fn new(w: W) -> std::io::Result<Self> {
        let opts = WriteOptions::new()
            .use_chunks(false)
            .profile("")
            .library("sonarwall");
        let mut w = Writer::with_options(w, opts).map_err(err)?;
        let none = BTreeMap::new();
        let heading = w.add_channel(0, HEADING, "json", &none).map_err(err)?;
        let params = w.add_channel(0, PARAMS, "json", &none).map_err(err)?;
        Ok(Self {
            w,
            raw: BTreeMap::new(),
            skipped: None,
            ping: None,
            heading,
            vehicle: None,
            nav: None,
            params,
            marker: None,
            seq: 0,
            skipped_kept: 0,
            skipped_not_kept: 0,
            flush_each: false,
        })
    }

    fn put(&mut self, channel_id: u16, t_s: f64, data: &[u8]) -> std::io::Result<()> {
        let t = to_ns(t_s);
        self.seq = self.seq.wrapping_add(1);
        let h = MessageHeader {
            channel_id,
            sequence: self.seq,
            log_time: t,
            publish_time: t,
        };
        self.w.write_to_known_channel(&h, data).map_err(err)?;
        if self.flush_each {
            self.w.flush().map_err(err)?;
        }
        Ok(())
    }

    /// One frame exactly as received.
    pub fn frame(&mut self, protocol: WireProtocol, t_s: f64, bytes: &[u8]) -> std::io::Result<()> {
        let name = protocol.name();
        let id = match self.raw.get(name) {
            Some(&id) => id,
            None => {
                let meta = BTreeMap::from([("protocol".to_string(), name.to_string())]);
                let id = self
                    .w
                    .add_channel(0, RAW, "application/octet-stream", &meta)
                    .map_err(err)?;
                self.raw.insert(name, id);
                id
            }
        };
        self.put(id, t_s, bytes)
    }

    /// Bytes a decoder skipped, at a receive time in nanoseconds.
    pub fn skipped_ns(&mut self, t_ns: u64, bytes: &[u8]) -> std::io::Result<()> {
        self.skipped(super::from_ns(t_ns), bytes)
    }

    /// Bytes a decoder skipped.
    pub fn skipped(&mut self, t_s: f64, bytes: &[u8]) -> std::io::Result<()> {
        let n = bytes.len() as u64;
        if self.skipped_kept + n > MAX_SKIPPED_KEPT {
            self.skipped_not_kept += n;
            return Ok(());
        }
        self.skipped_kept += n;
        let id = match self.skipped {
            Some(id) => id,
            None => {
                let id = self
                    .w
                    .add_channel(0, SKIPPED, "application/octet-stream", &BTreeMap::new())
                    .map_err(err)?;
                self.skipped = Some(id);
                id
            }
        };
        self.put(id, t_s, bytes)
    }

    /// A ping: its wire frame when it has one, else as JSON.
    pub fn ping(&mut self, p: &Ping) -> std::io::Result<()> {
        if let Some(f) = &p.device.frame {
            return self.frame(f.protocol, p.time_s, &f.bytes);
        }
        let id = match self.ping {
            Some(id) => id,
            None => {
                let id = self
                    .w
                    .add_channel(0, PING, "json", &BTreeMap::new())
                    .map_err(err)?;
                self.ping = Some(id);
                id
            }
        };
        let j = PingJson::from_ping(p);
        let data = serde_json::to_vec(&j).map_err(std::io::Error::other)?;
        self.put(id, p.time_s, &data)
    }

    /// A heading reading.
    pub fn heading(&mut self, t_s: f64, degrees: f64) -> std::io::Result<()> {
        let data = serde_json::to_vec(&serde_json::json!({ "degrees": degrees }))
            .map_err(std::io::Error::other)?;
        self.put(self.heading, t_s, &data)
    }

    /// The vehicle's attitude and depth (the `/vehicle` channel appears with the first).
    pub fn vehicle(&mut self, v: &crate::source::Vehicle) -> std::io::Result<()> {
        let id = match self.vehicle {
            Some(id) => id,
            None => {
                let id = self.json_channel(VEHICLE, "sonarwall.Vehicle", VEHICLE_SCHEMA)?;
                self.vehicle = Some(id);
                id
            }
        };
        let data = serde_json::to_vec(v).map_err(std::io::Error::other)?;
        self.put(id, v.time_s, &data)
    }

    /// A navigation fix (the `/nav` channel appears with the first).
    pub fn nav(&mut self, n: &crate::source::Nav) -> std::io::Result<()> {
        let id = match self.nav {
            Some(id) => id,
            None => {
                let id = self.json_channel(NAV, "sonarwall.Nav", NAV_SCHEMA)?;
                self.nav = Some(id);
                id
            }
        };
        let data = serde_json::to_vec(n).map_err(std::io::Error::other)?;
        self.put(id, n.time_s, &data)
    }

    /// Any event.
    pub fn event(&mut self, ev: &Event) -> std::io::Result<()> {
        match ev {
            Event::Ping(p) => self.ping(p),
            Event::Heading(h) => self.heading(h.time_s, h.degrees),
            Event::Vehicle(v) => self.vehicle(v),
            Event::Nav(n) => self.nav(n),
            Event::Skipped(s) => self.skipped_ns(s.time_ns, &s.bytes),
        }
    }

    /// The operator changed the parameters.
    pub fn params(&mut self, t_s: f64, p: &Params) -> std::io::Result<()> {
        let data = serde_json::to_vec(p).map_err(std::io::Error::other)?;
        self.put(self.params, t_s, &data)
    }

    /// A marker (a bookmark, an alarm, a source state change) on `/sonarwall/marker`; the
    /// channel is added with the first one.
    pub fn marker(&mut self, m: &super::RecordedMarker) -> std::io::Result<()> {
        let id = match self.marker {
            Some(id) => id,
            None => {
                let id =
                    self.json_channel(super::MARKER, "sonarwall.Marker", super::MARKER_SCHEMA)?;
                self.marker = Some(id);
                id
            }
        };
        let data = serde_json::to_vec(m).map_err(std::io::Error::other)?;
        self.put(id, m.time_s, &data)
    }

    /// Adds a channel with any schema and message encoding (a higher layer's protobuf views such
    /// as Foxglove's `foxglove.SceneUpdate`); returns its id for [`Recorder::json`].
    pub fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
    ) -> std::io::Result<u16> {
        let id = self
            .w
            .add_schema(schema_name, schema_encoding, schema)
            .map_err(err)?;
        self.w
            .add_channel(id, topic, message_encoding, &BTreeMap::new())
            .map_err(err)
    }

    /// Adds a JSON channel described by a JSON Schema (results a higher layer writes, such as
    /// `/extraction`); returns its id for [`Recorder::json`].
    pub fn json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
    ) -> std::io::Result<u16> {
        let id = self
            .w
            .add_schema(schema_name, "jsonschema", schema.as_bytes())
            .map_err(err)?;
        self.w
            .add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(err)
    }

    /// One message (JSON, or whatever the channel was made for) on a channel from
    /// [`Recorder::json_channel`] or [`Recorder::channel`].
    pub fn json(&mut self, channel: u16, t_s: f64, data: &[u8]) -> std::io::Result<()> {
        self.put(channel, t_s, data)
    }

    /// Writes the summary and closes the recording.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.w.finish().map_err(err)?;
        Ok(())
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn a_link_streaming_garbage_fills_a_recording_up_to_its_bound_and_counts_the_rest() {
        let mut out = std::io::Cursor::new(Vec::new());
        let mut r = Recorder::new(&mut out).expect("recorder");
        let chunk = vec![0x5Au8; 1 << 20];
        for k in 0..80 {
            r.skipped(f64::from(k), &chunk).expect("write");
        }
        r.heading(81.0, 10.0)
            .expect("a heading after the garbage is kept");
        assert_eq!(r.skipped_not_kept, 16 << 20);
        r.finish().expect("finish");
        let len = out.get_ref().len() as u64;
        assert!(
            (MAX_SKIPPED_KEPT..MAX_SKIPPED_KEPT + (1 << 20)).contains(&len),
            "{len} bytes written for 80 MB of garbage"
        );
    }

    #[test]
    fn a_full_disk_is_reported_as_the_operating_system_says_it() {
        // /dev/full takes the header into the buffer and refuses every write to the device.
        let Ok(f) = File::options().write(true).open("/dev/full") else {
            panic!("/dev/full is missing on this Linux machine");
        };
        let e = match Recorder::new(BufWriter::new(f)).and_then(|mut r| {
            r.flush_each = true;
            (0..100).try_for_each(|i| r.heading(f64::from(i), 10.0))
        }) {
            Ok(()) => panic!("a write to /dev/full succeeded"),
            Err(e) => e,
        };
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull, "{e}");
    }
}
