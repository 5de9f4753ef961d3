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
    /// The stream has ended (`finish`): nothing more will come.
    ending: bool,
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
            ending: false,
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
            match self.check_at(0) {
                // A whole valid packet starting inside the span this header claims: the header
                // is a stray (a false one, or a packet cut short), not the start of a packet
                // that swallows the ones after it.
                Check::Valid(n) => match self.inner_packet(n) {
                    Inner::Packet(k) => self.buf.skip(k),
                    // A packet may be starting inside: wait for it to show (at the end of the
                    // stream, the packet is taken).
                    Inner::Pending if !self.ending => return None,
                    Inner::Pending | Inner::None => {
                        let (offset, bytes) = self.buf.take(n);
                        self.frames += 1;
                        return Some(Packet { offset, bytes });
                    }
                },
                Check::NeedMore => match self.inner_packet(self.buf.rest().len()) {
                    Inner::Packet(k) => self.buf.skip(k),
                    Inner::Pending | Inner::None => return None,
                },
                Check::Invalid => self.buf.skip(1),
            }
        }
    }

    /// End of stream: whatever is still buffered (a cut packet) is counted as skipped.
    pub fn finish(&mut self) -> Option<Packet> {
        // No more bytes come: a packet that waited for a possible one inside it is taken, and a
        // false start may hide a real packet behind it: retry from every later '@'.
        self.ending = true;
        let p = loop {
            if let Some(p) = self.next_packet() {
                break Some(p);
            }
            if self.buf.is_empty() {
                break None;
            }
            self.buf.skip(1);
        };
        self.ending = false;
        p
    }

    /// Whether a packet starts inside the first `span` buffered bytes (after the first): a
    /// whole valid one, one that may be (a consistent header still arriving), or none.
    fn inner_packet(&self, span: usize) -> Inner {
        let b = self.buf.rest();
        let span = span.min(b.len());
        let mut pending = false;
        for k in (1..span).filter(|&k| b[k] == b'@') {
            match self.check_at(k) {
                Check::Valid(_) => return Inner::Packet(k),
                Check::NeedMore => pending = true,
                Check::Invalid => {}
            }
        }
        if pending { Inner::Pending } else { Inner::None }
    }

    /// Whether a packet starts at buffered byte `at` and how long it is; `NeedMore` only while
    /// every byte there so far is consistent with a header (hex digits, the binary length
    /// matching them, a length in range).
    fn check_at(&self, at: usize) -> Check {
        let b = &self.buf.rest()[at..];
        let mut hex = 0usize;
        for &c in b.iter().take(5).skip(1) {
            let d = match c {
                b'0'..=b'9' => c - b'0',
                b'A'..=b'F' => c - b'A' + 10,
                b'a'..=b'f' => c - b'a' + 10,
                _ => return Check::Invalid,
            };
            hex = hex * 16 + d as usize;
        }
        if b.len() < 5 {
            return Check::NeedMore;
        }
        if hex < MIN_LEN || hex > self.max_len {
            return Check::Invalid;
        }
        let le = (hex as u16).to_le_bytes();
        if b.get(5).is_some_and(|&x| x != le[0]) || b.get(6).is_some_and(|&x| x != le[1]) {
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

/// What lies inside a packet's claimed span.
enum Inner {
    /// A whole valid packet starts here.
    Packet(usize),
    /// A header still arriving may start a packet there.
    Pending,
    /// No packet starts there.
    None,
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

    /// A well-formed packet of length field `len`: bytes 7–12 a header, then payload bytes of
    /// every value (LF and '@' among them, as intensities are), then the terminator.
    fn packet(len: usize, seed: u8) -> Vec<u8> {
        let mut p = vec![b'@'];
        p.extend(format!("{len:04X}").bytes());
        p.extend((len as u16).to_le_bytes());
        p.extend([0x02, 0xFF, 0x0B, 0x02, 0x80, 0x02]);
        p.extend((0..len - 8).map(|k| (k as u8).wrapping_mul(37).wrapping_add(seed)));
        p.push(0x0A);
        assert_eq!(p.len(), len + 6);
        p
    }

    #[test]
    fn a_stray_header_claiming_a_long_length_swallows_nothing() {
        // 40 packets, each after a 14-byte stray "@1F40" header whose binary length matches.
        let mut stray = vec![b'@', b'1', b'F', b'4', b'0', 0x40, 0x1F];
        stray.extend([0x02, 0xFF, 0x0B, 0x02, 0x80, 0x02, 0x11]);
        let mut stream = Vec::new();
        let p = packet(300, 0x33);
        for _ in 0..40 {
            stream.extend(&stray);
            stream.extend(&p);
        }
        let mut f = Framer::new();
        f.push(&stream);
        let mut got: Vec<Packet> = std::iter::from_fn(|| f.next_packet()).collect();
        got.extend(f.finish());
        assert_eq!(got.len(), 40, "every packet kept");
        assert!(got.iter().all(|g| g.bytes == p), "none spliced");
        assert_eq!(f.stats().bytes_skipped, 40 * 14, "the strays, counted");
        // Live, the framer does not wait for the 8006 bytes the first stray claims.
        let mut f = Framer::new();
        f.push(&stray);
        f.push(&p);
        assert_eq!(f.next_packet().map(|g| g.bytes), Some(p.clone()));
    }

    #[test]
    fn a_packet_cut_short_before_each_whole_one_is_never_spliced_with_it() {
        let whole = packet(500, 0x21);
        let mut stream = Vec::new();
        for k in 0..400 {
            // Cut after 13 to 412 bytes: its claimed end lands anywhere in the next packet.
            stream.extend(&whole[..13 + k % 400]);
            stream.extend(&whole);
        }
        let mut f = Framer::new();
        // Fed in reads of 64 bytes, as from a serial port.
        let mut got = Vec::new();
        for chunk in stream.chunks(64) {
            f.push(chunk);
            got.extend(std::iter::from_fn(|| f.next_packet()));
        }
        got.extend(f.finish());
        assert_eq!(got.len(), 400);
        assert!(got.iter().all(|g| g.bytes == whole), "a spliced packet");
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
