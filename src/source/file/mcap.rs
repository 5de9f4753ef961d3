//! Replays MCAP recordings (the channels of [`crate::source::record`]) as events. Unchunked files (what sonarwall writes) are streamed
//! record by record and stop cleanly at a cut; uncompressed chunks from other tools are read
//! record by record too. No length read from the file is allocated before it is checked against
//! what remains of the file.

use std::collections::BTreeMap;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use crate::engine::Params;
use crate::source::Event;
use crate::source::file::channel_decode::ChannelDecoder;
use crate::source::input::{
    Format, Input, InputError, InputStream, ReadOptions, ReadStats, Recording,
};
use crate::source::record::MAGIC;

/// True when `sample` starts like an MCAP file.
pub fn is_mcap(sample: &[u8]) -> bool {
    sample.starts_with(MAGIC)
}

/// Longest record accepted; a longer length field is corruption.
const MAX_RECORD: u64 = 1 << 28;

/// Bytes read ahead while looking for the next record after damage, read again first.
struct Rewound {
    ahead: Vec<u8>,
    at: usize,
    inner: BufReader<InputStream>,
}

impl Read for Rewound {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.at < self.ahead.len() {
            let n = buf.len().min(self.ahead.len() - self.at);
            buf[..n].copy_from_slice(&self.ahead[self.at..self.at + n]);
            self.at += n;
            if self.at == self.ahead.len() {
                self.ahead = Vec::new();
                self.at = 0;
            }
            return Ok(n);
        }
        self.inner.read(buf)
    }
}

/// The record opcodes of MCAP (Header 0x01 … DataEnd 0x0F).
const OPCODES: std::ops::RangeInclusive<u8> = 0x01..=0x0F;

/// Whether a record starts at a place.
enum Start {
    /// It does, and the next one after it (or the end).
    Yes,
    /// It does not.
    No,
    /// More bytes are needed to tell.
    NeedMore,
}

/// How much is read ahead at a time while looking for the next record (bytes).
const RESYNC_WINDOW: usize = 1 << 20;

/// Reader of an MCAP recording.
pub struct McapReader {
    path: PathBuf,
    r: Option<Rewound>,
    pos: u64,
    /// Length of the input: no record may claim more than what remains of it.
    total: u64,
    channels: ChannelDecoder,
    /// Chunks that could not be read (compressed, or a bad header).
    bad_records: u64,
    done: bool,
}

impl McapReader {
    /// Opens a recording.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Self::open_input(&Input::file(path), opts)
    }

    /// Opens an input (a file or bytes in memory).
    pub fn open_input(input: &Input, opts: &ReadOptions) -> Result<Self, InputError> {
        let path = input.path();
        let mut r = BufReader::new(input.open()?);
        let mut magic = [0u8; 8];
        let mut got = 0;
        while got < 8 {
            match r.read(&mut magic[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) => return Err(InputError::at_byte(path, got as u64, e.to_string())),
            }
        }
        if magic[..got] != MAGIC[..got] {
            return Err(InputError::at_byte(
                path,
                0,
                "expected the MCAP magic \\x89MCAP0\\r\\n",
            ));
        }
        let mut me = Self {
            path: path.to_path_buf(),
            r: Some(Rewound {
                ahead: Vec::new(),
                at: 0,
                inner: r,
            }),
            pos: got as u64,
            total: input.len()?,
            channels: ChannelDecoder::new(opts),
            bad_records: 0,
            done: got < 8, // a file cut inside (or before) its magic holds no messages
        };
        if me.done {
            me.channels.skip(got as u64);
        }
        Ok(me)
    }

    /// Parameter changes seen so far (time, parameters).
    pub fn params(&self) -> &[(f64, Params)] {
        self.channels.params()
    }

    /// Reads one record: Ok(None) at a clean or cut end. A length is checked against what
    /// remains of the input before anything is allocated; a cut record's bytes count as skipped.
    /// A record that cannot be one (an opcode MCAP does not have, a length the rest of the file
    /// cannot hold) is damage: the bytes up to the next record that checks out are skipped and
    /// counted, and reading goes on from there (one deleted byte must not lose the dive).
    fn record(&mut self) -> Result<Option<(u8, Vec<u8>, u64)>, InputError> {
        loop {
            let Some(r) = self.r.as_mut() else {
                return Ok(None);
            };
            let start = self.pos;
            let left = self.total.saturating_sub(start);
            let mut head = [0u8; 9];
            if left < 9 || r.read_exact(&mut head).is_err() {
                self.channels.skip(left);
                return Ok(None);
            }
            let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0; 8]));
            if !OPCODES.contains(&head[0]) || len > left - 9 || len > MAX_RECORD {
                if self.resync(start, head)? {
                    continue;
                }
                // Nothing further checks out: a cut at the end, everything before it replayed.
                self.channels.skip(left);
                return Ok(None);
            }
            let mut body = vec![0u8; len as usize];
            if r.read_exact(&mut body).is_err() {
                self.channels.skip(left);
                return Ok(None);
            }
            self.pos += 9 + len;
            return Ok(Some((head[0], body, start)));
        }
    }

    /// After damage at `start` (`head` its nine bytes, already read): reads ahead for the next
    /// place a record starts that checks out — an MCAP opcode, a length the file can hold, a
    /// message on a declared channel, and another record right after it (or the end) — skips
    /// to it and counts what was skipped. False when none is found before the end.
    fn resync(&mut self, start: u64, head: [u8; 9]) -> Result<bool, InputError> {
        let mut window = head[1..].to_vec();
        let from = start + 1;
        let mut scanned = 0usize;
        loop {
            let before = window.len();
            let want = (window.len() + RESYNC_WINDOW).min((self.total - from) as usize);
            window.resize(want, 0);
            let mut got = before;
            if let Some(r) = self.r.as_mut() {
                while got < want {
                    match r.read(&mut window[got..]) {
                        Ok(0) => break,
                        Ok(n) => got += n,
                        Err(e) => {
                            return Err(InputError::at_byte(
                                &self.path,
                                from + got as u64,
                                e.to_string(),
                            ));
                        }
                    }
                }
            }
            window.truncate(got);
            let at_end = got == before || from + got as u64 >= self.total;
            let mut i = scanned;
            while i + 9 <= window.len() {
                match self.record_starts(&window, i, from, at_end) {
                    Start::Yes => {
                        self.channels.skip(1 + i as u64);
                        self.pos = from + i as u64;
                        let rest = window.split_off(i);
                        if let Some(r) = self.r.as_mut() {
                            let mut ahead = rest;
                            if r.at < r.ahead.len() {
                                ahead.extend_from_slice(&r.ahead[r.at..]);
                            }
                            r.ahead = ahead;
                            r.at = 0;
                        }
                        return Ok(true);
                    }
                    Start::No => i += 1,
                    Start::NeedMore => break,
                }
            }
            scanned = i;
            if at_end {
                return Ok(false);
            }
        }
    }

    /// Whether a record that checks out starts at `w[i]` (stream offset `from + i`); `at_end`:
    /// nothing follows `w`. It checks out when it and the two records after it (or as many as
    /// there are before the end) each have an MCAP opcode and a length the file can hold, and a
    /// message names a declared channel: a chance byte pattern rarely passes three times.
    fn record_starts(&self, w: &[u8], i: usize, from: u64, at_end: bool) -> Start {
        let mut k = i;
        for _ in 0..3 {
            let Some(h) = w.get(k..k + 9) else {
                return if at_end { Start::No } else { Start::NeedMore };
            };
            let len = u64::from_le_bytes(h[1..9].try_into().unwrap_or([0xFF; 8]));
            let room = self.total.saturating_sub(from + k as u64 + 9);
            if !OPCODES.contains(&h[0]) || len > room || len > MAX_RECORD {
                return Start::No;
            }
            if h[0] == 0x05 {
                let Some(b) = w.get(k + 9..k + 11) else {
                    return if at_end { Start::No } else { Start::NeedMore };
                };
                if len < 22
                    || !self
                        .channels
                        .knows(u64::from(u16::from_le_bytes([b[0], b[1]])))
                {
                    return Start::No;
                }
            }
            let next = k as u64 + 9 + len;
            if from + next == self.total {
                return Start::Yes;
            }
            let Ok(next) = usize::try_from(next) else {
                return Start::No;
            };
            k = next;
        }
        Start::Yes
    }

    /// Handles one record (top level or inside a chunk) that starts at byte `start`.
    fn dispatch(&mut self, op: u8, body: &[u8], start: u64) {
        match op {
            0x04 => self.channel(body),
            0x05 if body.len() >= 22 => {
                let ch = u16::from_le_bytes([body[0], body[1]]);
                let log = u64::from_le_bytes(body[6..14].try_into().unwrap_or([0; 8]));
                self.message(ch, log, &body[22..], start);
            }
            _ => {}
        }
    }

    /// An uncompressed chunk: its records, each checked against the chunk's bounds. A
    /// compressed chunk (zstd, lz4: no decoder is built in) is skipped and counted.
    fn chunk(&mut self, body: &[u8], start: u64) {
        let mut f = Fields(body);
        let header = (f.u64(), f.u64(), f.u64(), f.u32(), f.string(), f.u64());
        let (Some(_), Some(_), Some(_), Some(_), Some(compression), Some(n)) = header else {
            self.bad_records += 1;
            self.channels.skip(9 + body.len() as u64);
            return;
        };
        let records_at = start + 9 + (body.len() - f.0.len()) as u64;
        let records = match usize::try_from(n).ok().and_then(|n| f.take(n)) {
            Some(r) if compression.is_empty() => r,
            _ => {
                self.bad_records += 1;
                self.channels.skip(9 + body.len() as u64);
                return;
            }
        };
        let mut pos = 0usize;
        while records.len() - pos >= 9 {
            let op = records[pos];
            let len = u64::from_le_bytes(records[pos + 1..pos + 9].try_into().unwrap_or([0; 8]));
            let Some(end) = usize::try_from(len)
                .ok()
                .and_then(|l| (pos + 9).checked_add(l))
                .filter(|&e| e <= records.len())
            else {
                break;
            };
            self.dispatch(op, &records[pos + 9..end], records_at + pos as u64);
            pos = end;
        }
        self.channels.skip((records.len() - pos) as u64);
    }

    fn channel(&mut self, b: &[u8]) {
        let mut c = Fields(b);
        let (Some(id), Some(_schema), Some(topic), Some(_enc)) =
            (c.u16(), c.u16(), c.string(), c.string())
        else {
            return;
        };
        let mut meta = BTreeMap::new();
        if let Some(map_len) = c.u32() {
            let mut m = Fields(c.take(map_len as usize).unwrap_or(&[]));
            while let (Some(k), Some(v)) = (m.string(), m.string()) {
                meta.insert(k, v);
            }
        }
        self.channels.channel(u64::from(id), &topic, &meta);
    }

    fn message(&mut self, channel: u16, log_time: u64, data: &[u8], offset: u64) {
        self.channels
            .message(u64::from(channel), log_time, data, offset);
    }
}

struct Fields<'a>(&'a [u8]);

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if self.0.len() < n {
            return None;
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Some(a)
    }
    fn u16(&mut self) -> Option<u16> {
        self.take(2).map(|b| u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .and_then(|b| b.try_into().ok())
            .map(u64::from_le_bytes)
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        self.take(n)
            .map(|b| String::from_utf8_lossy(b).into_owned())
    }
}

impl Iterator for McapReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.channels.queue.pop_front() {
                return Some(Ok(e));
            }
            if self.done {
                return None;
            }
            match self.record() {
                Ok(Some((op, body, start))) => match op {
                    0x06 => self.chunk(&body, start),
                    0x0F | 0x02 => self.done = true, // data end, footer
                    _ => self.dispatch(op, &body, start),
                },
                Ok(None) => self.done = true,
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

impl Recording for McapReader {
    fn format(&self) -> Format {
        Format::Mcap
    }
    fn stats(&self) -> ReadStats {
        self.channels.stats(self.bad_records)
    }
    fn ping_offsets(&self) -> &[u64] {
        self.channels.ping_offsets()
    }
    fn markers(&self) -> &[crate::source::event::RecordedMarker] {
        self.channels.markers()
    }
    fn recorded_params(&self) -> &[(f64, Params)] {
        self.channels.params()
    }
}
