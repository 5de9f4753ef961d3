//! The University of Girona MSIS dataset text format. Given `…IS.log`, the reader also opens
//! `…SETUP.log` ("range bin_length step_rad") and, when present, `…MTI.log` (`unix_time roll
//! pitch yaw …`, yaw the compass heading in degrees). IS lines: `unix_time sensor_time_ms
//! head_angle_rad bin_0 … bin_N-1`, angle clockwise from forward. Lines starting with '%' are
//! comments. Pings and headings come out merged in time order.

use std::path::{Path, PathBuf};

use super::text_lines::TextLines;
use super::{Format, Input, InputError, ReadStats, Recording};
use crate::geom::wrap360;
use crate::source::{DeviceMeta, Event, Heading, Ping};

/// The sibling files of an IS.log: (setup, mti), by replacing the trailing "IS.log".
pub fn siblings(is_path: &Path) -> Option<(PathBuf, PathBuf)> {
    let name = is_path.file_name()?.to_str()?;
    let stem = name
        .strip_suffix("IS.log")
        .or_else(|| name.strip_suffix("is.log"))?;
    let dir = is_path.parent().unwrap_or(Path::new(""));
    Some((
        dir.join(format!("{stem}SETUP.log")),
        dir.join(format!("{stem}MTI.log")),
    ))
}

struct Lines {
    l: TextLines,
}

impl Lines {
    fn open(path: &Path) -> Result<Self, InputError> {
        Ok(Self {
            l: TextLines::new(path, Input::file(path).open()?),
        })
    }

    /// The next non-comment, non-empty line: (line number, byte offset); its text is
    /// [`Lines::text`] until the next call. Unreadable lines are skipped and counted.
    fn next_data(&mut self) -> Result<Option<(u64, u64)>, InputError> {
        while let Some((n, start)) = self.l.next_line()? {
            let t = self.l.line().trim();
            if t.is_empty() || t.starts_with('%') {
                continue;
            }
            return Ok(Some((n, start)));
        }
        Ok(None)
    }

    /// The text of the line [`Lines::next_data`] returned, trimmed.
    fn text(&self) -> &str {
        self.l.line().trim()
    }

    /// (lines, bytes) skipped as unreadable.
    fn skipped(&self) -> (u64, u64) {
        (self.l.skipped_lines, self.l.skipped_bytes)
    }
}

/// Reads the intensities of IS lines; keeps its buffers from line to line.
#[derive(Debug, Default)]
struct BinParser {
    /// The text with three spaces in front.
    padded: Vec<u8>,
    /// Per byte, the value of the number ending there.
    values: Vec<u16>,
}

impl BinParser {
    /// Appends the whitespace-separated intensities of `text` to `out`: plain integers
    /// directly, any other number rounded and clamped to 0–255 (as `f64` parsing would give);
    /// false when a token is no number.
    fn parse(&mut self, text: &str, out: &mut Vec<u8>) -> bool {
        let base = out.len();
        if self.parse_plain(text.as_bytes(), out) {
            return true;
        }
        out.truncate(base);
        parse_any_bins(text, out)
    }

    /// The fast path of [`BinParser::parse`] for text of unsigned integers of at most three
    /// digits and whitespace (what the logs hold). Nothing walks the text token by token: one
    /// pass the compiler vectorises gives, at every byte, the value of the number ending there
    /// (from the byte and the two before it), a mask of digit bytes built 64 at a time gives
    /// where tokens end, and each token costs a read of one value. Returns false (with `out`
    /// holding garbage past its old length) on any other text, for the general path.
    fn parse_plain(&mut self, b: &[u8], out: &mut Vec<u8>) -> bool {
        let n = b.len();
        self.padded.clear();
        self.padded.extend_from_slice(b"   ");
        self.padded.extend_from_slice(b);
        self.values.clear();
        self.values.resize(n, 0);
        let p = &self.padded;
        let (p0, p1, p2, p3) = (&p[3..n + 3], &p[2..n + 2], &p[1..n + 1], &p[..n]);
        let digit = |c: u8| {
            let d = c.wrapping_sub(b'0');
            u16::from(if d < 10 { d } else { 0 })
        };
        let is_digit = |c: u8| u16::from(c.wrapping_sub(b'0') < 10);
        let is_space =
            |c: u8| u16::from(c == b' ' || c == b'\t' || c == b'\n' || c == b'\r' || c == 0x0c);
        // Any byte neither digit nor whitespace, or four digits in a row: not plain.
        let mut bad = 0u16;
        let values = &mut self.values[..n];
        for ((((v, &c0), &c1), &c2), &c3) in values.iter_mut().zip(p0).zip(p1).zip(p2).zip(p3) {
            *v = digit(c0) + 10 * digit(c1) + 100 * digit(c2) * is_digit(c1);
            bad |= (1 - (is_digit(c0) | is_space(c0)))
                | (is_digit(c0) & is_digit(c1) & is_digit(c2) & is_digit(c3));
        }
        if bad != 0 {
            return false;
        }
        let base = out.len();
        // At most one token per two bytes.
        out.resize(base + n / 2 + 1, 0);
        let dst = &mut out[base..];
        let mut k = 0;
        // Whether the previous block's last byte was a digit.
        let mut carry = 0u64;
        // One block more than the text covers, so a token ending on its last byte is closed.
        for block in 0..n / 64 + 1 {
            let at = block * 64;
            let d = digit_mask(b.get(at..).unwrap_or(&[]));
            // The byte just after each token.
            let mut ends = !d & ((d << 1) | carry);
            carry = d >> 63;
            while ends != 0 {
                let end = at + ends.trailing_zeros() as usize;
                ends &= ends - 1;
                let v = self.values.get(end.wrapping_sub(1)).copied().unwrap_or(0);
                dst[k] = v.min(255) as u8;
                k += 1;
            }
        }
        out.truncate(base + k);
        true
    }
}

/// Bit j set when byte j of the first 64 bytes of `b` is an ASCII digit (bytes past the end
/// count as spaces).
fn digit_mask(b: &[u8]) -> u64 {
    const ZEROS: u64 = 0x3030_3030_3030_3030;
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    const TO_HIGH_BIT: u64 = 0x7676_7676_7676_7676;
    const ONE_PER_BYTE: u64 = 0x0101_0101_0101_0101;
    // Gathers the low bit of each byte into the top byte, byte j to bit 56 + j.
    const GATHER: u64 = 0x0102_0408_1020_4080;
    let mut padded = [b' '; 64];
    let block: &[u8] = match b.get(..64) {
        Some(whole) => whole,
        None => {
            padded[..b.len()].copy_from_slice(b);
            &padded
        }
    };
    let mut mask = 0u64;
    for (w, c) in block.chunks_exact(8).enumerate() {
        // Each byte minus '0' (by xor: no borrow between bytes); a digit iff below 10.
        let x = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) ^ ZEROS;
        let non_digit = ((((x & LOW7) + TO_HIGH_BIT) | x) >> 7) & ONE_PER_BYTE;
        let bits = (non_digit.wrapping_mul(GATHER) >> 56) ^ 0xff;
        mask |= bits << (8 * w);
    }
    mask
}

/// The general path of [`BinParser::parse`]: any token `f64` parsing accepts.
fn parse_any_bins(text: &str, out: &mut Vec<u8>) -> bool {
    let b = text.as_bytes();
    let mut i = 0;
    let n = b.len();
    while i < n {
        let c = b[i];
        let d = c.wrapping_sub(b'0');
        if d < 10 {
            // A token of digits, the common case: fold it in one tight loop.
            let start = i;
            let mut v = u32::from(d);
            i += 1;
            while i < n {
                let d = b[i].wrapping_sub(b'0');
                if d >= 10 {
                    break;
                }
                v = (v * 10 + u32::from(d)).min(1 << 20);
                i += 1;
            }
            if i == n || b[i].is_ascii_whitespace() {
                out.push(v.min(255) as u8);
                continue;
            }
            i = start;
        } else if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        // Anything else (a sign, a decimal point, an exponent): the whole token as a number.
        let start = i;
        while i < n && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        match text[start..i].parse::<f64>() {
            Ok(x) => out.push(x.round().clamp(0.0, 255.0) as u8),
            Err(_) => return false,
        }
    }
    true
}

/// The set-up line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Range (m).
    pub range_m: f64,
    /// Bin length (m).
    pub bin_length_m: f64,
    /// Head step (rad).
    pub step_rad: f64,
}

/// Reads `…SETUP.log`.
pub fn read_setup(path: &Path) -> Result<Setup, InputError> {
    let mut l = Lines::open(path)?;
    let Some((n, _)) = l.next_data()? else {
        return Err(InputError::at_line(
            path,
            1,
            "expected \"range bin_length step_rad\", found an empty file",
        ));
    };
    let text = l.text().to_string();
    let v: Vec<f64> = text
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    match v.as_slice() {
        [r, b, s, ..] if *b > 0.0 && r.is_finite() && s.is_finite() => Ok(Setup {
            range_m: *r,
            bin_length_m: *b,
            step_rad: *s,
        }),
        _ => Err(InputError::at_line(
            path,
            n,
            format!(
                "expected \"range bin_length step_rad\" (bin length > 0), found \"{}\"",
                crate::source::input::quote(&text)
            ),
        )),
    }
}

/// Reader of a Girona dataset.
pub struct GironaReader {
    setup: Setup,
    is: Lines,
    mti: Option<Lines>,
    next_ping: Option<Ping>,
    next_heading: Option<Heading>,
    ping_offset: u64,
    pending_offset: u64,
    stats: ReadStats,
    offsets: Vec<u64>,
    started: bool,
    bins: BinParser,
}

impl GironaReader {
    /// Opens `…IS.log` and its siblings.
    pub fn open(is_path: &Path) -> Result<Self, InputError> {
        let (setup_path, mti_path) = siblings(is_path).ok_or_else(|| {
            InputError::file(
                is_path,
                "expected a Girona sonar file named …IS.log (with …SETUP.log beside it)",
            )
        })?;
        let setup = read_setup(&setup_path)?;
        let is = Lines::open(is_path)?;
        let mti = if mti_path.exists() {
            Some(Lines::open(&mti_path)?)
        } else {
            None
        };
        Ok(Self {
            setup,
            is,
            mti,
            next_ping: None,
            next_heading: None,
            ping_offset: 0,
            pending_offset: 0,
            stats: ReadStats::default(),
            offsets: Vec::new(),
            started: false,
            bins: BinParser::default(),
        })
    }

    /// The set-up values.
    pub fn setup(&self) -> Setup {
        self.setup
    }

    fn read_ping(&mut self) -> Result<Option<Ping>, InputError> {
        loop {
            let Some((n, off)) = self.is.next_data()? else {
                return Ok(None);
            };
            let text = self.is.text();
            let mut fields = text.splitn(4, |c: char| c.is_ascii_whitespace());
            let time = fields.next().and_then(|x| x.trim().parse::<f64>().ok());
            let _sensor_ms = fields.next();
            let angle = fields.next().and_then(|x| x.trim().parse::<f64>().ok());
            let mut b = Vec::with_capacity(text.len() / 2 + 2);
            let parsed = fields
                .next()
                .is_some_and(|rest| self.bins.parse(rest, &mut b));
            let bins: Result<Vec<u8>, ()> = if parsed { Ok(b) } else { Err(()) };
            match (time, angle, bins) {
                (Some(t), Some(a), Ok(b)) if t.is_finite() && a.is_finite() && !b.is_empty() => {
                    self.pending_offset = off;
                    return Ok(Some(Ping {
                        time_s: t,
                        head_angle_deg: wrap360(a.to_degrees()),
                        bin_length_m: self.setup.bin_length_m,
                        intensities: b,
                        device: DeviceMeta {
                            step_deg: (self.setup.step_rad > 0.0)
                                .then(|| self.setup.step_rad.to_degrees()),
                            range_m: Some(self.setup.range_m),
                            ..DeviceMeta::default()
                        },
                    }));
                }
                _ if self.stats.pings == 0 && self.stats.decode.bad_messages == 0 => {
                    return Err(InputError::at_line(
                        self.is.l.path(),
                        n,
                        "expected \"unix_time sensor_time_ms head_angle_rad bin_0 … bin_N-1\"",
                    ));
                }
                _ => self.stats.decode.bad_messages += 1,
            }
        }
    }

    fn read_heading(&mut self) -> Result<Option<Heading>, InputError> {
        let Some(m) = self.mti.as_mut() else {
            return Ok(None);
        };
        loop {
            let Some(_) = m.next_data()? else {
                return Ok(None);
            };
            let mut v = [0.0f64; 4];
            let mut read = 0;
            for (slot, x) in v.iter_mut().zip(m.text().split_whitespace()) {
                match x.parse() {
                    Ok(x) => {
                        *slot = x;
                        read += 1;
                    }
                    Err(_) => break,
                }
            }
            if let (4, [t, _roll, _pitch, yaw]) = (read, v)
                && t.is_finite()
                && yaw.is_finite()
            {
                return Ok(Some(Heading {
                    time_s: t,
                    degrees: wrap360(yaw),
                }));
            }
            self.stats.decode.bad_messages += 1;
        }
    }
}

impl Iterator for GironaReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        if !self.started {
            self.started = true;
            match (self.read_ping(), self.read_heading()) {
                (Ok(p), Ok(h)) => {
                    self.ping_offset = self.pending_offset;
                    self.next_ping = p;
                    self.next_heading = h;
                }
                (Err(e), _) | (_, Err(e)) => return Some(Err(e)),
            }
        }
        let take_heading = match (&self.next_ping, &self.next_heading) {
            (_, None) => false,
            (None, Some(_)) => true,
            (Some(p), Some(h)) => h.time_s <= p.time_s,
        };
        if take_heading {
            let h = self.next_heading.take()?;
            match self.read_heading() {
                Ok(n) => self.next_heading = n,
                Err(e) => return Some(Err(e)),
            }
            self.stats.headings += 1;
            return Some(Ok(Event::Heading(h)));
        }
        let p = self.next_ping.take()?;
        self.offsets.push(self.ping_offset);
        self.stats.pings += 1;
        match self.read_ping() {
            Ok(n) => {
                self.ping_offset = self.pending_offset;
                self.next_ping = n;
            }
            Err(e) => return Some(Err(e)),
        }
        Some(Ok(Event::Ping(p)))
    }
}

impl Recording for GironaReader {
    fn format(&self) -> Format {
        Format::Girona
    }
    fn stats(&self) -> ReadStats {
        let mut s = self.stats;
        s.decode.frames = s.pings + s.headings;
        for l in std::iter::once(&self.is).chain(self.mti.as_ref()) {
            let (lines, bytes) = l.skipped();
            s.decode.bad_messages += lines;
            s.decode.bytes_skipped += bytes;
        }
        s
    }
    fn ping_offsets(&self) -> &[u64] {
        &self.offsets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_parse_fast_and_as_numbers() {
        let mut v = Vec::new();
        assert!(BinParser::default().parse("0 12  255 300\t7.6 -3 1e2 0042", &mut v));
        assert_eq!(v, vec![0, 12, 255, 255, 8, 0, 100, 42]);
        let mut w = Vec::new();
        assert!(!BinParser::default().parse("1 2 x3", &mut w));
        let mut e = Vec::new();
        assert!(BinParser::default().parse("", &mut e) && e.is_empty());
    }

    #[test]
    fn the_branch_free_path_reads_plain_bins_as_the_general_one_does() {
        let cases = [
            "7",
            "0 1 22 255 256 999 042",
            "  3\t4\r\n5  ",
            "10 200 3 40 5 60 7 80 9",
            " ",
        ];
        for text in cases {
            let (mut fast, mut general) = (vec![9], vec![9]);
            assert!(
                BinParser::default().parse_plain(text.as_bytes(), &mut fast),
                "{text:?}"
            );
            assert!(parse_any_bins(text, &mut general), "{text:?}");
            assert_eq!(fast, general, "{text:?}");
        }
        for text in ["1 2.5", "1 -2", "1 x", "1 é", "1 0042", "1\x0b2"] {
            assert!(
                !BinParser::default().parse_plain(text.as_bytes(), &mut Vec::new()),
                "{text:?}"
            );
        }
        // Every mix of tokens of one to three digits and runs of whitespace.
        let mut seed = 12345u64;
        let mut rnd = |m: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % m
        };
        for _ in 0..500 {
            let mut text = String::new();
            for _ in 0..rnd(40) {
                for _ in 0..1 + rnd(2) * rnd(3) {
                    text.push([' ', '\t', '\r'][rnd(3) as usize]);
                }
                text.push_str(&rnd(1000).to_string());
            }
            let (mut fast, mut general) = (Vec::new(), Vec::new());
            assert!(
                BinParser::default().parse_plain(text.as_bytes(), &mut fast),
                "{text:?}"
            );
            assert!(parse_any_bins(&text, &mut general), "{text:?}");
            assert_eq!(fast, general, "{text:?}");
        }
    }
}
