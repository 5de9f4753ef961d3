//! Byte-level codecs: Tritech SeaNet, the Blue Robotics Ping protocol, NMEA 0183 heading and the
//! viewer's side of the Foxglove WebSocket protocol.
//! Every decoder is an incremental state machine: feed it bytes in chunks of any size, take
//! frames out, and read what it skipped. Every decoder has an encoder beside it.

pub mod foxglove_ws;
pub mod nmea;
pub mod ping;
pub mod ping360_discovery;
pub mod stream_buf;
pub mod tritech;

/// What a streaming decoder has seen, for the status bar and the `dump` summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames that passed every check.
    pub frames: u64,
    /// Bytes that belonged to no valid frame (garbage, cut packets, resynchronisation).
    pub bytes_skipped: u64,
    /// Frames whose checksum did not match (their bytes are counted as skipped too).
    pub checksum_errors: u64,
    /// Well-framed messages whose content was inconsistent (e.g. a data length past the end).
    pub bad_messages: u64,
}

impl DecodeStats {
    /// These counts with `bad` inconsistent messages added (from a stage after framing).
    pub fn with_bad(mut self, bad: u64) -> Self {
        self.bad_messages += bad;
        self
    }

    /// Adds another decoder's counts.
    pub fn add(&mut self, o: &DecodeStats) {
        self.frames += o.frames;
        self.bytes_skipped += o.bytes_skipped;
        self.checksum_errors += o.checksum_errors;
        self.bad_messages += o.bad_messages;
    }
}
