//! A raw byte-stream recording (no container, no time stamps), read in chunks through a
//! protocol's framer and converter. Skipped bytes come out as events before the frame that
//! follows them, and the cut frame at the end, if any, as a last one.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::ping_stream::PingPings;
use super::tritech_raw::TritechPings;
use super::{CHUNK, Format, Input, InputError, InputStream, ReadOptions, ReadStats, Recording};
use crate::protocol::{ping, tritech};
use crate::source::{Event, SkippedBytes};

/// Framing plus conversion to events for one protocol.
pub trait StreamDecoder {
    /// The format this decodes.
    const FORMAT: Format;
    /// A decoder with these options.
    fn new(opts: &ReadOptions) -> Self;
    /// Appends bytes.
    fn push(&mut self, bytes: &[u8]);
    /// The next frame: `Some(Some(event))` a ping, `Some(None)` a frame with no event, `None`
    /// when more bytes are needed (or, when `finishing`, nothing is left).
    fn next(&mut self, finishing: bool) -> Option<Option<Event>>;
    /// Skipped bytes kept since the last call.
    fn take_skipped(&mut self) -> Vec<u8>;
    /// Time given to untimed events now (s).
    fn untimed_now(&self) -> f64;
    /// Counters.
    fn stats(&self) -> ReadStats;
    /// Byte offsets of the pings so far.
    fn offsets(&self) -> &[u64];
}

/// Raw SeaNet bytes.
pub struct TritechStream {
    framer: tritech::Framer,
    conv: TritechPings,
}

impl StreamDecoder for TritechStream {
    const FORMAT: Format = Format::Tritech;
    fn new(opts: &ReadOptions) -> Self {
        let mut framer = tritech::Framer::new();
        framer.keep_skipped(true);
        Self {
            framer,
            conv: TritechPings::new(opts),
        }
    }
    fn push(&mut self, bytes: &[u8]) {
        self.framer.push(bytes);
    }
    fn next(&mut self, finishing: bool) -> Option<Option<Event>> {
        let p = if finishing {
            self.framer.finish()
        } else {
            self.framer.next_packet()
        }?;
        Some(self.conv.event(&p, None))
    }
    fn take_skipped(&mut self) -> Vec<u8> {
        self.framer.take_skipped()
    }
    fn untimed_now(&self) -> f64 {
        self.conv.untimed_now()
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
    fn offsets(&self) -> &[u64] {
        &self.conv.offsets
    }
}

/// Raw Ping protocol bytes.
pub struct PingStream {
    framer: ping::Framer,
    conv: PingPings,
}

impl StreamDecoder for PingStream {
    const FORMAT: Format = Format::Ping;
    fn new(opts: &ReadOptions) -> Self {
        let mut framer = ping::Framer::new();
        framer.keep_skipped(true);
        Self {
            framer,
            conv: PingPings::new(opts),
        }
    }
    fn push(&mut self, bytes: &[u8]) {
        self.framer.push(bytes);
    }
    fn next(&mut self, finishing: bool) -> Option<Option<Event>> {
        let f = if finishing {
            self.framer.finish()
        } else {
            self.framer.next_frame()
        }?;
        Some(self.conv.event(&f, None, f.offset))
    }
    fn take_skipped(&mut self) -> Vec<u8> {
        self.framer.take_skipped()
    }
    fn untimed_now(&self) -> f64 {
        self.conv.untimed_now()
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
    fn offsets(&self) -> &[u64] {
        &self.conv.offsets
    }
}

/// Reader of a raw stream file.
pub struct RawStreamReader<D: StreamDecoder> {
    path: PathBuf,
    file: InputStream,
    dec: D,
    buf: Vec<u8>,
    read: u64,
    /// A decoded event held back while the skipped bytes before it are reported.
    held: Option<Event>,
    done: bool,
    finished: bool,
}

impl<D: StreamDecoder> RawStreamReader<D> {
    /// Opens the file.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Self::open_input(&Input::file(path), opts)
    }

    /// Opens an input (a file or bytes in memory).
    pub fn open_input(input: &Input, opts: &ReadOptions) -> Result<Self, InputError> {
        let path = input.path();
        Ok(Self {
            path: path.to_path_buf(),
            file: input.open()?,
            dec: D::new(opts),
            buf: vec![0u8; CHUNK],
            read: 0,
            held: None,
            done: false,
            finished: false,
        })
    }

    fn skipped_event(&mut self) -> Option<Event> {
        let bytes = self.dec.take_skipped();
        (!bytes.is_empty()).then(|| {
            Event::Skipped(SkippedBytes {
                time_ns: crate::source::record::to_ns(self.dec.untimed_now()),
                bytes,
            })
        })
    }
}

impl<D: StreamDecoder> Iterator for RawStreamReader<D> {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.held.take() {
                return Some(Ok(e));
            }
            if self.finished {
                return self.skipped_event().map(Ok);
            }
            match self.dec.next(self.done) {
                Some(ev) => {
                    // Skipped bytes precede the frame that ended them.
                    if let Some(s) = self.skipped_event() {
                        self.held = ev;
                        return Some(Ok(s));
                    }
                    if let Some(e) = ev {
                        return Some(Ok(e));
                    }
                    continue;
                }
                None if self.done => {
                    self.finished = true;
                    continue;
                }
                None => {}
            }
            match self.file.read(&mut self.buf) {
                Ok(0) => self.done = true,
                Ok(n) => {
                    self.read += n as u64;
                    self.dec.push(&self.buf[..n]);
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

impl<D: StreamDecoder> Recording for RawStreamReader<D> {
    fn format(&self) -> Format {
        D::FORMAT
    }
    fn stats(&self) -> ReadStats {
        self.dec.stats()
    }
    fn ping_offsets(&self) -> &[u64] {
        self.dec.offsets()
    }
}
