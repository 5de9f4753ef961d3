//! A raw Tritech serial capture: the bytes as the head sent them, no time stamps.

use std::collections::VecDeque;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use super::{CHUNK, Format, InputError, ReadOptions, ReadStats, Recording, open_file};
use crate::protocol::tritech::{Framer, HeadData, Packet, mt};
use crate::source::{Event, SkippedBytes, WireFrame, WireProtocol};

/// Turns framed packets into pings, counting inconsistent head data; shared by every reader
/// that carries SeaNet packets.
#[derive(Debug, Clone)]
pub struct TritechPings {
    opts: ReadOptions,
    pub(crate) stats: ReadStats,
    pub(crate) offsets: Vec<u64>,
}

impl TritechPings {
    /// Spacing assumed between untimed pings (s).
    pub fn untimed_interval_s(&self) -> f64 {
        self.opts.untimed_interval_s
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
                let t = time_s.unwrap_or(self.stats.pings as f64 * self.opts.untimed_interval_s);
                self.stats.pings += 1;
                self.offsets.push(p.offset);
                let mut ping = h.to_ping(t, &self.opts.tritech);
                ping.device.frame = Some(WireFrame {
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

/// Reader of a raw SeaNet byte stream.
pub struct TritechReader {
    path: PathBuf,
    file: File,
    framer: Framer,
    conv: TritechPings,
    queue: VecDeque<Event>,
    buf: Vec<u8>,
    reported_skipped: u64,
    done: bool,
}

impl TritechReader {
    /// Opens the capture.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Ok(Self {
            path: path.to_path_buf(),
            file: open_file(path)?,
            framer: {
                let mut f = Framer::new();
                f.keep_skipped(true);
                f
            },
            conv: TritechPings::new(opts),
            queue: VecDeque::new(),
            buf: vec![0u8; CHUNK],
            reported_skipped: 0,
            done: false,
        })
    }
}

impl Iterator for TritechReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.queue.pop_front() {
                return Some(Ok(e));
            }
            let skipped = self.framer.take_skipped();
            self.reported_skipped = self.framer.stats().bytes_skipped;
            if !skipped.is_empty() {
                let t =
                    self.conv.stats.pings.saturating_sub(1) as f64 * self.conv.untimed_interval_s();
                return Some(Ok(Event::Skipped(SkippedBytes {
                    time_ns: crate::source::record::to_ns(t),
                    bytes: skipped,
                })));
            }
            if let Some(p) = self.framer.next_packet() {
                if let Some(e) = self.conv.event(&p, None) {
                    return Some(Ok(e));
                }
                continue;
            }
            if self.done {
                match self.framer.finish() {
                    Some(p) => {
                        if let Some(e) = self.conv.event(&p, None) {
                            self.queue.push_back(e);
                        }
                    }
                    // The cut packet at the end, if any, comes out as skipped bytes first.
                    None if self.framer.stats().bytes_skipped > self.reported_skipped => {}
                    None => return None,
                }
                continue;
            }
            match self.file.read(&mut self.buf) {
                Ok(0) => self.done = true,
                Ok(n) => self.framer.push(&self.buf[..n]),
                Err(e) => {
                    self.done = true;
                    let at = self.framer.stream_offset();
                    return Some(Err(InputError::at_byte(
                        &self.path,
                        at,
                        format!("read failed: {e}"),
                    )));
                }
            }
        }
    }
}

impl Recording for TritechReader {
    fn format(&self) -> Format {
        Format::Tritech
    }
    fn stats(&self) -> ReadStats {
        ReadStats {
            decode: self
                .framer
                .stats()
                .with_bad(self.conv.stats.decode.bad_messages),
            ..self.conv.stats
        }
    }
    fn ping_offsets(&self) -> &[u64] {
        &self.conv.offsets
    }
}
