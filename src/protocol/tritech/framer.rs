//! Finds SeaNet packets in a byte stream, resynchronising after garbage.

use super::super::DecodeStats;
use super::super::stream_buf::StreamBuf;

/// Shortest possible packet length field: header bytes 7–12 plus the terminator.
const MIN_LEN: usize = 8;
/// Longest packet accepted by default: 1500 8-bit bins plus the mtHeadData header, with room to
/// spare. A header claiming more is treated as garbage, never allocated for.
pub const DEFAULT_MAX_LEN: usize = 8192;

/// One packet as it appeared on the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    /// Byte offset of the `'@'` in the stream.
    pub offset: u64,
    /// The whole packet, `'@'` to the terminating LF.
    pub bytes: Vec<u8>,
}

impl Packet {
    /// Transmitting node (byte 7).
    pub fn tx_node(&self) -> u8 {
        self.bytes[7]
    }
    /// Receiving node (byte 8).
    pub fn rx_node(&self) -> u8 {
        self.bytes[8]
    }
    /// Message type (byte 10).
    pub fn msg_type(&self) -> u8 {
        self.bytes[10]
    }
    /// Payload: bytes 13 up to the terminator.
    pub fn payload(&self) -> &[u8] {
        &self.bytes[13..self.bytes.len() - 1]
    }
}

/// Incremental SeaNet framer.
#[derive(Debug, Clone)]
pub struct Framer {
    buf: StreamBuf,
    max_len: usize,
    frames: u64,
}

impl Default for Framer {
    fn default() -> Self {
        Self::new()
    }
}

enum Check {
    Valid(usize),
    NeedMore,
    Invalid,
}

impl Framer {
    /// A framer accepting packets up to `DEFAULT_MAX_LEN`.
    pub fn new() -> Self {
        Self::with_max_len(DEFAULT_MAX_LEN)
    }

    /// A framer accepting packets whose length field is at most `max_len`.
    pub fn with_max_len(max_len: usize) -> Self {
        Self {
            buf: StreamBuf::default(),
            max_len: max_len.clamp(MIN_LEN, 0xFFFF),
            frames: 0,
        }
    }

    /// What has been framed and skipped so far.
    pub fn stats(&self) -> DecodeStats {
        DecodeStats {
            frames: self.frames,
            bytes_skipped: self.buf.skipped,
            ..DecodeStats::default()
        }
    }

    /// Stream offset of the next byte `push` will receive.
    pub fn stream_offset(&self) -> u64 {
        self.buf.end_offset()
    }

    /// Restarts at stream offset `offset` with nothing buffered (after a seek).
    pub fn reset_at(&mut self, offset: u64) {
        self.buf.reset_at(offset);
    }

    /// Appends received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.push(bytes);
    }

    /// Keep the bytes skipped from now on, for [`Self::take_skipped`].
    pub fn keep_skipped(&mut self, on: bool) {
        self.buf.keep_skipped = on;
    }

    /// Skipped bytes kept since the last call.
    pub fn take_skipped(&mut self) -> Vec<u8> {
        self.buf.take_skipped()
    }

    /// The next complete packet, if the buffered bytes hold one.
    pub fn next_packet(&mut self) -> Option<Packet> {
        loop {
            let Some(at) = self.buf.rest().iter().position(|&b| b == b'@') else {
                let n = self.buf.rest().len();
                self.buf.skip(n);
                return None;
            };
            self.buf.skip(at);
            match self.check() {
                Check::Valid(n) => {
                    let (offset, bytes) = self.buf.take(n);
                    self.frames += 1;
                    return Some(Packet { offset, bytes });
                }
                Check::NeedMore => return None,
                Check::Invalid => self.buf.skip(1),
            }
        }
    }

    /// End of stream: whatever is still buffered (a cut packet) is counted as skipped.
    pub fn finish(&mut self) -> Option<Packet> {
        // A false start may hide a real packet behind it: retry from every later '@'.
        loop {
            if let Some(p) = self.next_packet() {
                return Some(p);
            }
            if self.buf.is_empty() {
                return None;
            }
            self.buf.skip(1);
        }
    }

    fn check(&self) -> Check {
        let b = self.buf.rest();
        if b.len() < 7 {
            return Check::NeedMore;
        }
        let mut hex = 0usize;
        for &c in &b[1..5] {
            let d = match c {
                b'0'..=b'9' => c - b'0',
                b'A'..=b'F' => c - b'A' + 10,
                b'a'..=b'f' => c - b'a' + 10,
                _ => return Check::Invalid,
            };
            hex = hex * 16 + d as usize;
        }
        let bin = u16::from_le_bytes([b[5], b[6]]) as usize;
        if hex != bin || hex < MIN_LEN || hex > self.max_len {
            return Check::Invalid;
        }
        let n = hex + 6;
        if b.len() < n {
            return Check::NeedMore;
        }
        if b[n - 1] != 0x0A {
            Check::Invalid
        } else {
            Check::Valid(n)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// mtAlive from a public driver's test program (also in ../shared/data).
    const ALIVE: [u8; 22] = [
        0x40, 0x30, 0x30, 0x31, 0x30, 0x10, 0x00, 0x02, 0xFF, 0x0B, 0x04, 0x80, 0x02, 0x80, 0xAA,
        0x10, 0x00, 0x00, 0x80, 0x0C, 0x5D, 0x0A,
    ];

    #[test]
    fn frames_a_packet_fed_byte_by_byte() {
        let mut f = Framer::new();
        let mut got = Vec::new();
        for b in ALIVE {
            f.push(&[b]);
            got.extend(f.next_packet());
        }
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].bytes, ALIVE);
        assert_eq!(got[0].msg_type(), 4);
        assert_eq!(f.stats().bytes_skipped, 0);
    }

    #[test]
    fn garbage_and_false_starts_are_skipped_and_counted() {
        let mut stream = b"xx@zz@0010".to_vec(); // '@' with bad hex; '@0010' without binary length
        stream.extend_from_slice(&ALIVE);
        stream.extend_from_slice(&[0x40, 0x30, 0x30]); // a cut packet at the end
        let mut f = Framer::new();
        f.push(&stream);
        let mut got: Vec<Packet> = std::iter::from_fn(|| f.next_packet()).collect();
        got.extend(f.finish());
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].offset, 10);
        assert_eq!(f.stats().bytes_skipped, 10 + 3);
    }

    #[test]
    fn absurd_lengths_are_not_waited_for() {
        // '@FFFF' with matching binary length: beyond the limit, so resynchronise at once.
        let mut stream = vec![0x40, b'F', b'F', b'F', b'F', 0xFF, 0xFF];
        stream.extend_from_slice(&ALIVE);
        let mut f = Framer::new();
        f.push(&stream);
        assert_eq!(f.next_packet().map(|p| p.offset), Some(7));
    }

    #[test]
    fn a_wrong_terminator_resynchronises_inside_the_bad_packet() {
        let mut bad = ALIVE;
        bad[21] = 0x00;
        let mut stream = bad[..15].to_vec(); // cut in the middle, then a good one
        stream.extend_from_slice(&ALIVE);
        let mut f = Framer::new();
        f.push(&stream);
        let got: Vec<Packet> = std::iter::from_fn(|| f.next_packet()).collect();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].offset, 15);
    }
}
