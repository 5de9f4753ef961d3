//! Recorded inputs: every format a user is likely to hold, detected by content, read as a stream
//! of [`Event`]s without loading the file whole, with a byte-offset index of every ping.

pub mod detect;
pub mod girona;
pub mod ping_stream;
pub mod pingviewer;
pub mod raw_stream;
pub mod tritech_raw;
pub mod udphub;
pub mod v4log;
pub mod write;

use std::fmt;
use std::path::{Path, PathBuf};

pub use detect::detect;

use crate::protocol::DecodeStats;
use crate::source::Event;
use crate::source::wire::PingOptions;

/// A recording format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Format {
    /// SeaNet Pro `.V4LOG`.
    V4log,
    /// Raw Tritech SeaNet serial bytes.
    Tritech,
    /// Raw Ping protocol bytes (Ping360).
    Ping,
    /// Ping Viewer `.bin` log.
    PingViewer,
    /// University of Girona MSIS dataset (`…IS.log` with `…SETUP.log` and `…MTI.log`).
    Girona,
    /// A serial-to-UDP hub log, `time;ip;port;hex bytes` per line.
    UdpHub,
    /// An MCAP recording (sonarwall's own, or unchunked/uncompressed from other tools).
    Mcap,
}

impl Format {
    /// The name used on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::V4log => "v4log",
            Self::Tritech => "tritech",
            Self::Ping => "ping",
            Self::PingViewer => "ping-viewer",
            Self::Girona => "girona",
            Self::UdpHub => "udphub",
            Self::Mcap => "mcap",
        }
    }
}

/// Where in a file something went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// Byte offset from the start of the file.
    Byte(u64),
    /// 1-based line number.
    Line(u64),
    /// The file as a whole (it could not be opened).
    File,
}

/// An input that cannot be read: names the file, the place and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The file.
    pub path: PathBuf,
    /// Where.
    pub at: Location,
    /// What was expected or went wrong.
    pub what: String,
}

impl InputError {
    /// An error at a byte offset.
    pub fn at_byte(path: &Path, offset: u64, what: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            at: Location::Byte(offset),
            what: what.into(),
        }
    }
    /// An error on a line.
    pub fn at_line(path: &Path, line: u64, what: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            at: Location::Line(line),
            what: what.into(),
        }
    }
    /// An error about the whole file.
    pub fn file(path: &Path, what: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            at: Location::File,
            what: what.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Location::Byte(n) => write!(f, "{}: byte {n}: {}", self.path.display(), self.what),
            Location::Line(n) => write!(f, "{}: line {n}: {}", self.path.display(), self.what),
            Location::File => write!(f, "{}: {}", self.path.display(), self.what),
        }
    }
}

impl std::error::Error for InputError {}

/// How to turn device fields into pings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOptions {
    /// Tritech conversion: speed of sound, nibble order, mounting.
    pub tritech: PingOptions,
    /// Time between pings in formats that carry no time stamps (raw serial streams) (s).
    pub untimed_interval_s: f64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            tritech: PingOptions::default(),
            untimed_interval_s: 0.1,
        }
    }
}

impl ReadOptions {
    /// Time given to the `n`-th (from 0) ping of a stream without time stamps: the one rule
    /// every converter applies, so the same bytes get the same times whichever reader decodes
    /// them (s).
    pub fn untimed_time_s(&self, n: u64) -> f64 {
        n as f64 * self.untimed_interval_s
    }
}

/// What a reader has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadStats {
    /// Pings produced.
    pub pings: u64,
    /// Headings produced.
    pub headings: u64,
    /// Framing counters: frames, bytes skipped, checksum errors, inconsistent messages.
    pub decode: DecodeStats,
}

/// A recording being read: a stream of events that ends at the end of the file.
pub trait Recording: Iterator<Item = Result<Event, InputError>> {
    /// Its format.
    fn format(&self) -> Format;
    /// Counters so far.
    fn stats(&self) -> ReadStats;
    /// Byte offset of every ping read so far, in order (the seek index).
    fn ping_offsets(&self) -> &[u64];
}

/// Opens a recording, detecting its format from its content unless `format` is given.
pub fn open(
    path: &Path,
    format: Option<Format>,
    opts: &ReadOptions,
) -> Result<Box<dyn Recording>, InputError> {
    let format = match format {
        Some(f) => f,
        None => detect(path)?,
    };
    Ok(match format {
        Format::V4log => Box::new(v4log::V4LogReader::open(path, opts)?),
        Format::Tritech => {
            Box::new(raw_stream::RawStreamReader::<raw_stream::TritechStream>::open(path, opts)?)
        }
        Format::Ping => Box::new(raw_stream::RawStreamReader::<raw_stream::PingStream>::open(
            path, opts,
        )?),
        Format::PingViewer => Box::new(pingviewer::PingViewerReader::open(path, opts)?),
        Format::Girona => Box::new(girona::GironaReader::open(path)?),
        Format::UdpHub => Box::new(udphub::UdpHubReader::open(path, opts)?),
        Format::Mcap => Box::new(crate::source::record::McapReader::open(path, opts)?),
    })
}

/// Opens a file for reading with the error every reader reports.
fn open_file(path: &Path) -> Result<std::fs::File, InputError> {
    std::fs::File::open(path).map_err(|e| InputError::file(path, format!("cannot open: {e}")))
}

/// Chunk size for streaming reads.
const CHUNK: usize = 1 << 16;
