//! Ping Viewer `.bin` logs: a Qt QDataStream (big-endian). Header: QString "PingViewer sensor
//! log file", i32 version, QStrings hash, date, tag, OS name, OS version, i32 sensor family,
//! i32 sensor type; then records of QString time stamp ("hh:mm:ss.zzz") and QByteArray holding
//! one raw Ping protocol message. A QString is u32 byte length + UTF-16BE, 0xFFFFFFFF for null.

use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use super::ping_stream::PingPings;
use super::{Format, Input, InputError, InputStream, ReadOptions, ReadStats, Recording};
use crate::protocol::ping::Framer;
use crate::source::Event;

/// The magic string of the header.
pub const MAGIC: &str = "PingViewer sensor log file";
/// Longest string or message accepted; a longer length field is corruption.
const MAX_FIELD: u32 = 1 << 20;
/// Longest time stamp a resynchronisation takes: "hhhh:mm:ss.zzz" is 14 UTF-16 units.
const MAX_STAMP_BYTES: u32 = 64;
/// A Ping message: "BR", u16 payload length, u16 id, two address bytes, payload, u16 checksum.
const PING_OVERHEAD: u32 = 10;
/// Longest header string taken (bytes): a build hash, a date, a tag, an OS name and version
/// are a few dozen characters; a longer length is a damaged header.
const MAX_HEADER_STRING: usize = 512;

/// Header fields worth showing.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Header {
    /// Log version.
    pub version: i32,
    /// Ping Viewer build hash and date.
    pub build: (String, String),
    /// Sensor family and type (1, 2 = Ping360).
    pub sensor: (i32, i32),
}

/// Reader of a Ping Viewer log.
pub struct PingViewerReader {
    path: PathBuf,
    file: BufReader<InputStream>,
    pos: u64,
    len: u64,
    header: Header,
    conv: PingPings,
    skipped: u64,
    /// Good records read.
    records: u64,
    /// Bytes read from the input, re-reads while resynchronising included.
    bytes_read: u64,
    /// Where the search for the first record starts when the record after the header is not
    /// good: the end of the magic (or the file's start when the magic is damaged), since a
    /// damaged header field can move the header's end past records.
    first_search: u64,
    done: bool,
}

struct Cursor<'a> {
    r: &'a mut BufReader<InputStream>,
    pos: &'a mut u64,
    /// Length of the file: no field may claim more than what remains.
    len: u64,
    /// Bytes read through this cursor, added to.
    read: &'a mut u64,
}

impl Cursor<'_> {
    fn bytes(&mut self, n: usize) -> Result<Vec<u8>, String> {
        if *self.pos + n as u64 > self.len {
            return Err(format!(
                "expected {n} more bytes, found the end of the file"
            ));
        }
        let mut b = vec![0u8; n];
        self.r
            .read_exact(&mut b)
            .map_err(|_| format!("expected {n} more bytes, found the end of the file"))?;
        *self.pos += n as u64;
        *self.read += n as u64;
        Ok(b)
    }
    fn u32(&mut self) -> Result<u32, String> {
        let b = self.bytes(4)?;
        Ok(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }
    fn field_len(&mut self, what: &str) -> Result<Option<usize>, String> {
        match self.u32()? {
            0xFFFF_FFFF => Ok(None),
            n if n > MAX_FIELD => Err(format!("expected a {what} length, found {n}")),
            n => Ok(Some(n as usize)),
        }
    }
    fn string(&mut self) -> Result<String, String> {
        let Some(n) = self.field_len("string")? else {
            return Ok(String::new());
        };
        if n % 2 != 0 {
            return Err(format!("expected an even UTF-16 byte length, found {n}"));
        }
        let b = self.bytes(n)?;
        let units: Vec<u16> = b
            .chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect();
        Ok(String::from_utf16_lossy(&units))
    }
}

/// "hh:mm:ss.zzz" (hours may exceed 24) to seconds.
pub fn parse_timestamp(s: &str) -> Option<f64> {
    let mut parts = s.trim().split(':');
    let h: f64 = parts.next()?.parse().ok()?;
    let m: f64 = parts.next()?.parse().ok()?;
    let sec: f64 = parts.next()?.parse().ok()?;
    (parts.next().is_none() && h >= 0.0 && m >= 0.0 && sec >= 0.0)
        .then_some(h * 3600.0 + m * 60.0 + sec)
}

/// Seconds to "hh:mm:ss.zzz".
pub fn format_timestamp(t: f64) -> String {
    let ms = (t * 1000.0).round().max(0.0) as u64;
    format!(
        "{:02}:{:02}:{:02}.{:03}",
        ms / 3_600_000,
        ms / 60_000 % 60,
        ms / 1000 % 60,
        ms % 1000
    )
}

/// The header after the magic: version, five strings (each short: longer is damage), the
/// sensor family and type.
fn read_header(c: &mut Cursor<'_>) -> Result<Header, String> {
    let version = c.u32()? as i32;
    let mut s = Vec::new();
    for _ in 0..5 {
        let at = *c.pos;
        let n = c.u32()?;
        if n != 0xFFFF_FFFF && n as usize > MAX_HEADER_STRING {
            return Err(format!("byte {at}: a header string of {n} bytes"));
        }
        // Read again as a string: the length was only looked at.
        *c.pos -= 4;
        *c.read -= 4;
        c.r.seek_relative(-4).map_err(|e| e.to_string())?;
        s.push(c.string()?);
    }
    let family = c.u32()? as i32;
    let kind = c.u32()? as i32;
    Ok(Header {
        version,
        build: (s[0].clone(), s[1].clone()),
        sensor: (family, kind),
    })
}

impl PingViewerReader {
    /// Opens a log and reads its header.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Self::open_input(&Input::file(path), opts)
    }

    /// Opens an input (a file or bytes in memory).
    pub fn open_input(input: &Input, opts: &ReadOptions) -> Result<Self, InputError> {
        let path = input.path();
        let f = input.open()?;
        let len = input.len().unwrap_or(0);
        let mut file = BufReader::new(f);
        let mut pos = 0u64;
        let mut bytes_read = 0u64;
        let mut c = Cursor {
            r: &mut file,
            pos: &mut pos,
            len,
            read: &mut bytes_read,
        };
        // A damaged header loses nothing: the records are searched for from the end of the
        // magic, or from the start when the magic itself is damaged.
        let magic_ok = matches!(c.string(), Ok(m) if m == MAGIC);
        let magic_end = if magic_ok { *c.pos } else { 0 };
        let header = if magic_ok {
            read_header(&mut c).ok()
        } else {
            None
        };
        let header_damaged = header.is_none();
        let header = header.unwrap_or_default();
        if header_damaged {
            file.seek_relative(magic_end as i64 - pos as i64)
                .map_err(|e| InputError::at_byte(path, 0, e.to_string()))?;
            pos = magic_end;
        }
        Ok(Self {
            path: path.to_path_buf(),
            file,
            pos,
            len,
            header,
            conv: {
                let mut conv = PingPings::new(opts);
                conv.stats.decode.bad_messages += u64::from(header_damaged);
                conv
            },
            skipped: 0,
            records: 0,
            bytes_read,
            first_search: magic_end,
            done: false,
        })
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Bytes read from the input so far, counting those read again while resynchronising: a
    /// measure of the reader's work, linear in the size of the log whatever the damage.
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }
}

impl PingViewerReader {
    /// A cursor at byte `at`.
    fn cursor_at(&mut self, at: u64) -> Result<Cursor<'_>, String> {
        let delta = at as i64 - self.pos as i64;
        self.file.seek_relative(delta).map_err(|e| e.to_string())?;
        self.pos = at;
        Ok(Cursor {
            r: &mut self.file,
            pos: &mut self.pos,
            len: self.len,
            read: &mut self.bytes_read,
        })
    }

    /// The record (time stamp, message bytes) at byte `at`.
    fn record_at(&mut self, at: u64) -> Result<(String, Vec<u8>), String> {
        let mut c = self.cursor_at(at)?;
        let stamp = c.string()?;
        let n = c.field_len("message")?.unwrap_or(0);
        Ok((stamp, c.bytes(n)?))
    }

    /// The record at byte `at` if it looks like one, tested cheapest first so that a search
    /// reads a few bytes at each position, never the megabyte a foreign length claims: a short
    /// even stamp length, a time stamp, a message length that one Ping message fills, "BR" and
    /// the message's own payload length agreeing with it.
    fn plausible_record_at(&mut self, at: u64) -> Option<(String, Vec<u8>)> {
        let mut c = self.cursor_at(at).ok()?;
        let stamp_bytes = c.u32().ok()?;
        if stamp_bytes == 0 || stamp_bytes > MAX_STAMP_BYTES || stamp_bytes % 2 != 0 {
            return None;
        }
        let units = c.bytes(stamp_bytes as usize).ok()?;
        let units: Vec<u16> = units
            .chunks_exact(2)
            .map(|u| u16::from_be_bytes([u[0], u[1]]))
            .collect();
        let stamp = String::from_utf16(&units).ok()?;
        parse_timestamp(&stamp)?;
        let n = c.u32().ok()?;
        if !(PING_OVERHEAD..=PING_OVERHEAD + u32::from(u16::MAX)).contains(&n) {
            return None;
        }
        let head = c.bytes(4).ok()?;
        let payload = u32::from(u16::from_le_bytes([head[2], head[3]]));
        if &head[..2] != b"BR" || payload + PING_OVERHEAD != n {
            return None;
        }
        let rest = c.bytes(n as usize - 4).ok()?;
        Some((stamp, [head, rest].concat()))
    }

    /// A record worth taking: a time stamp and one whole, checksummed Ping message.
    fn good(stamp: &str, msg: &[u8]) -> bool {
        // Exactly one message, filling the record: a damaged length that makes the record
        // swallow the records after it holds a first good message too, and must not pass.
        let fills = msg.len() >= PING_OVERHEAD as usize
            && msg.starts_with(b"BR")
            && usize::from(u16::from_le_bytes([msg[2], msg[3]])) + PING_OVERHEAD as usize
                == msg.len();
        let mut f = Framer::new();
        f.push(msg);
        fills
            && parse_timestamp(stamp).is_some()
            && f.finish().is_some()
            && f.stats().checksum_errors == 0
    }

    /// After a damaged record at `from`: the next position where a good record starts (a
    /// plausible QDataStream time stamp and a valid `BR` message), the bytes before it skipped.
    /// Linear in the bytes searched: each position costs at most a few dozen bytes unless its
    /// record is whole up to the message's checksum.
    fn resync(&mut self, from: u64) -> Option<(u64, String, Vec<u8>)> {
        self.resync_from(from + 1, from)
    }

    /// [`Self::resync`] searching from `at` on, the bytes from `from` to the record found
    /// counted as skipped.
    fn resync_from(&mut self, mut at: u64, from: u64) -> Option<(u64, String, Vec<u8>)> {
        while at + 8 <= self.len {
            if let Some((stamp, msg)) = self.plausible_record_at(at)
                && Self::good(&stamp, &msg)
            {
                self.skipped += at - from;
                return Some((at, stamp, msg));
            }
            at += 1;
        }
        self.skipped += self.len - from;
        None
    }

    /// Turns a good record into an event (pings only).
    fn event(&mut self, stamp: &str, msg: &[u8], start: u64) -> Option<Event> {
        let t = parse_timestamp(stamp)?;
        let mut framer = Framer::new();
        framer.push(msg);
        let frame = framer.finish();
        let fs = framer.stats();
        self.conv.stats.decode.checksum_errors += fs.checksum_errors;
        self.skipped += fs.bytes_skipped;
        frame.and_then(|f| self.conv.event(&f, Some(t), start))
    }
}

impl Iterator for PingViewerReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            if self.pos >= self.len {
                self.done = true;
                break;
            }
            let start = self.pos;
            let (start, stamp, msg) = match self.record_at(start) {
                // Well framed (a time stamp, a whole checksummed message that fits): taken.
                // A record whose message does not check out is damage like a bad length: a
                // byte lost inside makes it claim the first byte of the next record, which the
                // search below then finds where it starts.
                Ok((stamp, msg)) if Self::good(&stamp, &msg) => (start, stamp, msg),
                other => {
                    // A damaged record (a bad length, a byte lost or added): search forward
                    // for the next good one, losing only this one. The header was valid, so
                    // this holds for the first record too; only a log with no good record at
                    // all is refused.
                    // The first record is searched for from the end of the magic: a damaged
                    // header field may have moved the header's end past good records.
                    let found = if self.records == 0 {
                        let from = self.first_search.min(start);
                        self.resync_from(from, from)
                    } else {
                        self.resync(start)
                    };
                    match found {
                        Some(r) => {
                            self.conv.stats.decode.bad_messages += 1;
                            r
                        }
                        None => {
                            self.done = true;
                            if self.records == 0 {
                                let what = match other {
                                    Err(w) => w,
                                    Ok(_) => "expected a time stamp and a Ping message".into(),
                                };
                                return Some(Err(InputError::at_byte(&self.path, start, what)));
                            }
                            break;
                        }
                    }
                }
            };
            self.records += 1;
            if let Some(e) = self.event(&stamp, &msg, start) {
                return Some(Ok(e));
            }
        }
        None
    }
}

impl Recording for PingViewerReader {
    fn format(&self) -> Format {
        Format::PingViewer
    }
    fn stats(&self) -> ReadStats {
        let mut s = self.conv.stats;
        s.decode.frames = s.pings;
        s.decode.bytes_skipped += self.skipped;
        s
    }
    fn ping_offsets(&self) -> &[u64] {
        &self.conv.offsets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_round_trip() {
        assert_eq!(parse_timestamp("00:00:02.103"), Some(2.103));
        assert_eq!(parse_timestamp("01:02:03.5"), Some(3723.5));
        assert_eq!(parse_timestamp("x"), None);
        assert_eq!(format_timestamp(3723.5), "01:02:03.500");
    }
}
