//! The byte buffer every streaming decoder keeps: bytes appended in chunks of any size,
//! consumed from the front, compacted now and then, with the stream offset of each byte known.

/// Received bytes not yet consumed.
#[derive(Debug, Clone, Default)]
pub struct StreamBuf {
    buf: Vec<u8>,
    /// Index in `buf` of the first unconsumed byte.
    pos: usize,
    /// Stream offset of `buf[0]`.
    base: u64,
    /// Bytes skipped (consumed without being part of a frame).
    pub skipped: u64,
    /// Keep the skipped bytes themselves (for recordings).
    pub keep_skipped: bool,
    kept: Vec<u8>,
}

/// Skipped bytes kept between two takes, at most (older ones are only counted).
const MAX_KEPT: usize = 1 << 20;

impl StreamBuf {
    /// Appends received bytes, compacting first when over half the buffer is consumed.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.pos > 0 && self.pos >= self.buf.len() / 2 {
            self.buf.drain(..self.pos);
            self.base += self.pos as u64;
            self.pos = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// Restarts at stream offset `offset` with nothing buffered (after a seek).
    pub fn reset_at(&mut self, offset: u64) {
        self.buf.clear();
        self.pos = 0;
        self.base = offset;
    }

    /// The unconsumed bytes.
    pub fn rest(&self) -> &[u8] {
        &self.buf[self.pos..]
    }

    /// True when everything is consumed.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.buf.len()
    }

    /// Stream offset of the first unconsumed byte.
    pub fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// Stream offset of the next byte `push` will receive.
    pub fn end_offset(&self) -> u64 {
        self.base + self.buf.len() as u64
    }

    /// Consumes `n` bytes that belong to no frame.
    pub fn skip(&mut self, n: usize) {
        let n = n.min(self.buf.len() - self.pos);
        if self.keep_skipped && self.kept.len() + n <= MAX_KEPT {
            self.kept
                .extend_from_slice(&self.buf[self.pos..self.pos + n]);
        }
        self.pos += n;
        self.skipped += n as u64;
    }

    /// The skipped bytes kept since the last call.
    pub fn take_skipped(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.kept)
    }

    /// Consumes `n` bytes of a frame: (stream offset, bytes).
    pub fn take(&mut self, n: usize) -> (u64, Vec<u8>) {
        let n = n.min(self.buf.len() - self.pos);
        let out = (self.offset(), self.buf[self.pos..self.pos + n].to_vec());
        self.pos += n;
        out
    }
}
