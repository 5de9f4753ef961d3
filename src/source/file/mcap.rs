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

impl Rewound {
    /// Gives back `bytes`, just read: the next reads return them again (cheaply when they came
    /// from the bytes already read ahead).
    fn unread(&mut self, bytes: Vec<u8>) {
        let n = bytes.len();
        if n == 0 {
            return;
        }
        if self.at >= n && self.ahead.get(self.at - n..self.at) == Some(&bytes[..]) {
            self.at -= n;
            return;
        }
        let mut back = bytes;
        back.extend_from_slice(self.ahead.get(self.at..).unwrap_or(&[]));
        self.ahead = back;
        self.at = 0;
    }
}

impl Read for Rewound {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.at < self.ahead.len() {
            let n = buf.len().min(self.ahead.len() - self.at);
            buf[..n].copy_from_slice(&self.ahead[self.at..self.at + n]);
            self.at += n;
            return Ok(n);
        }
        self.inner.read(buf)
    }
}

/// The record opcodes of MCAP (Header 0x01 … DataEnd 0x0F).
const OPCODES: std::ops::RangeInclusive<u8> = 0x01..=0x0F;

/// The records a data section holds (Header, Footer, Schema, Channel, Message, Chunk, Message
/// Index, Attachment, Metadata, Data End); the index, statistics and offset records belong to
/// the summary, so one met in the data section is damage.
fn in_data_section(op: u8) -> bool {
    matches!(op, 0x01..=0x07 | 0x09 | 0x0C | 0x0F)
}

/// Whether a record of opcode `op` and body length `len` may start at byte `start` of a file
/// of `total` bytes: the Header only right after the leading magic, the Footer only right
/// before the trailing one (damage elsewhere can read as either, and a false Header claiming
/// 600 kB would swallow every record inside it).
fn fits_place(op: u8, start: u64, len: u64, total: u64) -> bool {
    match op {
        0x01 => start == 8,
        0x02 => start + 9 + len + 8 == total,
        _ => true,
    }
}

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
        } else {
            // The summary's copies of the Channel records first: a damaged one in the data
            // section then loses nothing.
            for body in summary_channels(input, me.total) {
                me.channel(&body);
            }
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
            if !in_data_section(head[0])
                || len > left - 9
                || len > MAX_RECORD
                || !fits_place(head[0], start, len, self.total)
            {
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
            let next = self.peek_header();
            if !self.record_checks_out(&head, &body, start, &next) {
                // A false record (a byte added shifts the next header onto the last byte of a
                // message, which can read as an index record claiming 70 kB): give its bytes
                // back and search from the byte after its start.
                if let Some(r) = self.r.as_mut() {
                    let mut back = body;
                    back.extend_from_slice(&next);
                    r.unread(back);
                }
                if self.resync(start, head)? {
                    continue;
                }
                self.channels.skip(left);
                return Ok(None);
            }
            if let Some(r) = self.r.as_mut() {
                r.unread(next);
            }
            self.pos += 9 + len;
            return Ok(Some((head[0], body, start)));
        }
    }

    /// Up to nine bytes after the current place (the next record's header), read ahead; the
    /// caller gives them back.
    fn peek_header(&mut self) -> Vec<u8> {
        let mut next = [0u8; 9];
        let mut got = 0;
        if let Some(r) = self.r.as_mut() {
            while got < 9 {
                match r.read(&mut next[got..]) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => got += n,
                }
            }
        }
        next[..got].to_vec()
    }

    /// Whether a record read whole (header `head`, `body`, starting at byte `start`, `next` the
    /// bytes after it) is one: a message names a declared channel, and a record not followed
    /// by a record header that fits the file (nor by the end, nor being the data section's
    /// end) must not hide the start of a chain of records inside the span it claims — a changed
    /// length byte makes a message claim 65 kB, an added byte makes a message's last byte read
    /// as an index record claiming 70 kB, and either would swallow the records inside. A record
    /// right before damage, with nothing inside it, is kept.
    fn record_checks_out(&self, head: &[u8; 9], body: &[u8], start: u64, next: &[u8]) -> bool {
        let op = head[0];
        if op == 0x05
            && !(body.len() >= 22
                && self
                    .channels
                    .knows(u64::from(u16::from_le_bytes([body[0], body[1]]))))
        {
            return false;
        }
        if (op == 0x03 && !schema_fills(body)) || (op == 0x04 && !channel_fills(body)) {
            return false;
        }
        if op == 0x0F || op == 0x02 || next.len() < 9 {
            return true;
        }
        let end = start + 9 + body.len() as u64;
        let len = u64::from_le_bytes(next[1..9].try_into().unwrap_or([0xFF; 8]));
        if in_data_section(next[0])
            && len <= self.total.saturating_sub(end + 9)
            && fits_place(next[0], end, len, self.total)
        {
            return true;
        }
        let window = [&head[1..], body, next].concat();
        let from = start + 1;
        !(0..window.len().saturating_sub(8))
            .any(|i| matches!(self.record_starts(&window, i, from, false), Start::Yes))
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
            if !in_data_section(h[0])
                || len > room
                || len > MAX_RECORD
                || !fits_place(h[0], from + k as u64, len, self.total)
            {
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

/// The bodies of the Channel records in the summary section, found through the footer at the
/// end of a whole file; none when the file is cut, has no summary, or its footer or summary
/// does not check out (every length is checked against the file before it is read).
fn summary_channels(input: &Input, total: u64) -> Vec<Vec<u8>> {
    use std::io::{Seek, SeekFrom};
    // Footer record (opcode, length 20, summary start, summary offset start, CRC), then magic.
    const TAIL: u64 = 9 + 20 + 8;
    let mut out = Vec::new();
    let Ok(mut f) = input.open() else {
        return out;
    };
    let mut tail = [0u8; TAIL as usize];
    if total < TAIL + 8
        || f.seek(SeekFrom::Start(total - TAIL)).is_err()
        || f.read_exact(&mut tail).is_err()
        || tail[29..] != *MAGIC
        || tail[0] != 0x02
        || tail[1..9] != 20u64.to_le_bytes()
    {
        return out;
    }
    let summary = u64::from_le_bytes(tail[9..17].try_into().unwrap_or([0; 8]));
    let end = total - TAIL;
    // A byte lost or added before the summary moves it: look a few bytes either side of where
    // the footer says it starts for records that end exactly at the footer.
    let span = SUMMARY_SLACK + 1;
    let lo = summary.saturating_sub(span).max(8);
    if summary == 0 || lo >= end || end - lo > MAX_RECORD {
        return out;
    }
    let mut bytes = vec![0u8; (end - lo) as usize];
    if f.seek(SeekFrom::Start(lo)).is_err() || f.read_exact(&mut bytes).is_err() {
        return out;
    }
    let base = (summary - lo) as i64;
    for d in (0..=SUMMARY_SLACK as i64).flat_map(|d| [d, -d]) {
        let Ok(at) = usize::try_from(base + d) else {
            continue;
        };
        if let Some(channels) = summary_records(bytes.get(at..).unwrap_or(&[])) {
            out = channels;
            break;
        }
    }
    out
}

/// Whether a Schema body is exactly its fields: u16 id, name, encoding, u32-long data.
fn schema_fills(b: &[u8]) -> bool {
    let mut c = Fields(b);
    let whole = c.u16().is_some() && c.string().is_some() && c.string().is_some();
    whole && c.u32().is_some_and(|n| c.0.len() == n as usize)
}

/// Whether a Channel body is exactly its fields: u16 id, u16 schema id, topic, message
/// encoding, u32-long metadata map.
fn channel_fills(b: &[u8]) -> bool {
    let mut c = Fields(b);
    let whole = c.u16().is_some() && c.u16().is_some() && c.string().is_some();
    whole && c.string().is_some() && c.u32().is_some_and(|n| c.0.len() == n as usize)
}

/// How far from where the footer says the summary starts it is looked for (bytes).
const SUMMARY_SLACK: u64 = 8;

/// The Channel bodies of a run of records that fills `bytes` exactly, or None.
fn summary_records(bytes: &[u8]) -> Option<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    let mut at = 0usize;
    while at < bytes.len() {
        let head = bytes.get(at..at + 9)?;
        if !OPCODES.contains(&head[0]) {
            return None;
        }
        let len = usize::try_from(u64::from_le_bytes(head[1..9].try_into().ok()?)).ok()?;
        let body = bytes.get(at + 9..at.checked_add(9 + len)?)?;
        if head[0] == 0x04 {
            out.push(body.to_vec());
        }
        at += 9 + len;
    }
    Some(out)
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
