//! A raw Ping protocol byte stream (Ping360), no time stamps.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use super::{CHUNK, Format, InputError, ReadOptions, ReadStats, Recording, open_file};
use crate::protocol::ping::{DeviceData, Frame, Framer};
use crate::source::{Event, SkippedBytes, WireFrame, WireProtocol};

/// Turns Ping frames into pings; shared with the Ping Viewer reader.
#[derive(Debug, Clone)]
pub struct PingPings {
    opts: ReadOptions,
    pub(crate) stats: ReadStats,
    pub(crate) offsets: Vec<u64>,
    last_angle: Option<u16>,
}

impl PingPings {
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
            last_angle: None,
        }
    }

    /// The event of one frame, if it is a profile; `time_s` None means "untimed". The step is
    /// taken from the change of angle since the previous profile.
    pub fn event(&mut self, f: &Frame, time_s: Option<f64>, offset: u64) -> Option<Event> {
        match DeviceData::decode(f) {
            Ok(Some(d)) => {
                let t = time_s.unwrap_or(self.stats.pings as f64 * self.opts.untimed_interval_s);
                let step = self.last_angle.and_then(|a| {
                    let d = (i32::from(d.angle) - i32::from(a)).rem_euclid(400);
                    let d = d.min(400 - d);
                    (d > 0).then(|| f64::from(d) * 0.9)
                });
                self.last_angle = Some(d.angle);
                self.stats.pings += 1;
                self.offsets.push(offset);
                let mut ping = d.to_ping(t, self.opts.tritech.speed_of_sound, step);
                ping.device.frame = Some(WireFrame {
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

/// Reader of a raw Ping stream.
pub struct PingReader {
    path: PathBuf,
    file: File,
    framer: Framer,
    conv: PingPings,
    buf: Vec<u8>,
    read: u64,
    pending: Option<Frame>,
    done: bool,
}

impl PingReader {
    /// Opens the stream.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Ok(Self {
            path: path.to_path_buf(),
            file: open_file(path)?,
            framer: {
                let mut f = Framer::new();
                f.keep_skipped(true);
                f
            },
            conv: PingPings::new(opts),
            buf: vec![0u8; CHUNK],
            read: 0,
            pending: None,
            done: false,
        })
    }
}

impl Iterator for PingReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let frame = if let Some(f) = self.pending.take() {
                Some(f)
            } else if self.done {
                self.framer.finish()
            } else {
                self.framer.next_frame()
            };
            // Skipped bytes come out before the frame that followed them.
            let skipped = self.framer.take_skipped();
            if !skipped.is_empty() {
                self.pending = frame;
                let t =
                    self.conv.stats.pings.saturating_sub(1) as f64 * self.conv.untimed_interval_s();
                return Some(Ok(Event::Skipped(SkippedBytes {
                    time_ns: crate::source::record::to_ns(t),
                    bytes: skipped,
                })));
            }
            let frame = frame.or_else(|| self.pending.take());
            if let Some(f) = frame {
                if let Some(e) = self.conv.event(&f, None, f.offset) {
                    return Some(Ok(e));
                }
                continue;
            }
            if self.done {
                return None;
            }
            match self.file.read(&mut self.buf) {
                Ok(0) => self.done = true,
                Ok(n) => {
                    self.read += n as u64;
                    self.framer.push(&self.buf[..n]);
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(InputError::at_byte(
                        &self.path,
                        self.read,
                        format!("read failed: {e}"),
                    )));
                }
            }
        }
    }
}

impl Recording for PingReader {
    fn format(&self) -> Format {
        Format::Ping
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
