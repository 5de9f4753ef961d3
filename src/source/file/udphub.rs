//! Logs of a serial-to-UDP hub: `time;ip;port;hex bytes` per line, time
//! "YYYY.MM.DD hh.mm.ss.mmm". Ports carrying `'@'` packets are decoded as Tritech (each packet
//! timed by the line that completed it); lines of printable text are read as NMEA-style heading
//! sentences (`$ROV,heading,…` and the standard ones).

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use super::text_lines::TextLines;
use super::tritech_raw::TritechPings;
use super::{Format, Input, InputError, ReadOptions, ReadStats, Recording};
use crate::protocol::nmea::LineDecoder;
use crate::protocol::tritech::Framer;
use crate::source::{Event, Heading, SkippedBytes};

/// "YYYY.MM.DD hh.mm.ss.mmm" to Unix seconds (UTC assumed).
pub fn parse_time(s: &str) -> Option<f64> {
    let (date, time) = s.trim().split_once(' ')?;
    let d: Vec<i64> = date
        .split('.')
        .map(|x| x.parse().ok())
        .collect::<Option<_>>()?;
    let t: Vec<&str> = time.split('.').collect();
    if d.len() != 3 || t.len() != 4 {
        return None;
    }
    let (h, m, sec, ms): (i64, i64, i64, f64) = (
        t[0].parse().ok()?,
        t[1].parse().ok()?,
        t[2].parse().ok()?,
        format!("0.{}", t[3]).parse().ok()?,
    );
    Some(days_from_civil(d[0], d[1], d[2]) as f64 * 86400.0 + (h * 3600 + m * 60 + sec) as f64 + ms)
}

/// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Reader of a hub log.
pub struct UdpHubReader {
    path: PathBuf,
    lines: TextLines,
    line_no: u64,
    /// Per port: Tritech framer (binary ports) or line decoder (text ports).
    ports: Vec<(String, Port)>,
    conv: TritechPings,
    queue: VecDeque<Event>,
    headings: u64,
    bad_lines: u64,
    /// Characters of damaged lines dropped (tokens that are not hex bytes, a bad time).
    bytes_dropped: u64,
    last_time: f64,
    /// Lines with a time, a port and bytes.
    good_lines: u64,
    done: bool,
}

/// One line's datagram: receive time, port, bytes.
type Datagram = (f64, String, Vec<u8>);

enum Port {
    Tritech(Framer),
    Text(LineDecoder),
}

impl UdpHubReader {
    /// Opens a hub log.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Self::open_input(&Input::file(path), opts)
    }

    /// Opens an input (a file or bytes in memory).
    pub fn open_input(input: &Input, opts: &ReadOptions) -> Result<Self, InputError> {
        let path = input.path();
        Ok(Self {
            path: path.to_path_buf(),
            lines: TextLines::new(path, input.open()?).lossy(),
            line_no: 0,
            ports: Vec::new(),
            conv: TritechPings::new(opts),
            queue: VecDeque::new(),
            headings: 0,
            bad_lines: 0,
            bytes_dropped: 0,
            last_time: 0.0,
            good_lines: 0,
            done: false,
        })
    }

    fn take_line(&mut self) -> Result<bool, InputError> {
        let Some((n, _)) = self.lines.next_line()? else {
            // A log whose lines are all damaged is no hub log; one damaged line (the first
            // included) is skipped and counted like any other.
            if self.good_lines == 0 {
                return Err(InputError::at_line(
                    &self.path,
                    1,
                    "expected \"YYYY.MM.DD hh.mm.ss.mmm;ip;port;hex bytes\"",
                ));
            }
            return Ok(false);
        };
        self.line_no = n;
        let Some(((t, port, bytes), damage)) = self.parse_line() else {
            self.bad_lines += 1;
            return Ok(true);
        };
        self.good_lines += 1;
        let (port, damage) = match self.damaged_port(&port) {
            Some(known) => (known, damage + 1),
            None => (port, damage),
        };
        if damage > 0 {
            self.bad_lines += 1;
            self.bytes_dropped += damage;
            // A damaged line names only a port already heard (its bytes join that stream).
            if !self.ports.iter().any(|(p, _)| *p == port) {
                return Ok(true);
            }
        }
        let idx = match self.ports.iter().position(|(p, _)| *p == port) {
            Some(i) => i,
            None => {
                let kind = if bytes.first() == Some(&b'$')
                    || bytes
                        .iter()
                        .all(|b| b.is_ascii_graphic() || b.is_ascii_whitespace())
                {
                    Port::Text(LineDecoder::new())
                } else {
                    let mut f = Framer::new();
                    f.keep_skipped(true);
                    Port::Tritech(f)
                };
                self.ports.push((port, kind));
                self.ports.len() - 1
            }
        };
        match &mut self.ports[idx].1 {
            Port::Tritech(f) => {
                f.push(&bytes);
                while let Some(p) = f.next_packet() {
                    let skipped = f.take_skipped();
                    if !skipped.is_empty() {
                        self.queue.push_back(Event::Skipped(SkippedBytes {
                            time_ns: crate::source::record::to_ns(t),
                            bytes: skipped,
                        }));
                    }
                    if let Some(e) = self.conv.event(&p, Some(t)) {
                        self.queue.push_back(e);
                    }
                }
                self.last_time = t;
            }
            Port::Text(d) => {
                let q = &mut self.queue;
                let h = &mut self.headings;
                let mut emit = |fix: crate::protocol::nmea::HeadingFix| {
                    *h += 1;
                    q.push_back(Event::Heading(Heading {
                        time_s: t,
                        degrees: fix.degrees,
                    }));
                };
                d.push(&bytes, &mut emit);
                d.finish(&mut emit); // one sentence per datagram
            }
        }
        Ok(true)
    }
}

impl UdpHubReader {
    /// The current line's (time, port, bytes) and how many of its characters were damage: a
    /// hex token that does not parse (a flipped or added byte, two tokens run together) is
    /// dropped and counted, the rest kept, so one bad byte loses at most the packet it was in;
    /// a damaged time is the previous line's. None when the line has no four fields.
    fn parse_line(&self) -> Option<(Datagram, u64)> {
        let line = self.lines.line().trim_end();
        let fields: Vec<&str> = line.splitn(4, ';').collect();
        if fields.len() != 4 {
            return None;
        }
        let mut damage = 0u64;
        let t = match parse_time(fields[0]) {
            Some(t) => t,
            None if self.last_time > 0.0 => {
                damage += fields[0].len() as u64;
                self.last_time
            }
            None => return None,
        };
        let mut bytes = Vec::with_capacity(fields[3].len() / 3 + 1);
        for h in fields[3].split_whitespace() {
            match u8::from_str_radix(h, 16) {
                Ok(b) if h.len() <= 2 => bytes.push(b),
                _ => damage += h.len() as u64,
            }
        }
        Some(((t, fields[2].to_string(), bytes), damage))
    }
}

impl UdpHubReader {
    /// The port a damaged port field stands for: one byte changed to a non-digit, added, or
    /// lost ("4\u{FFFD}02", "40\u{FFFD}02", "402" for 4002) when exactly one port heard so far
    /// is that one edit away. A new port that is a plain number is a new port.
    fn damaged_port(&self, port: &str) -> Option<String> {
        if self.ports.iter().any(|(p, _)| p == port) {
            return None;
        }
        let digits = !port.is_empty() && port.bytes().all(|b| b.is_ascii_digit());
        let mut near = self.ports.iter().map(|(p, _)| p).filter(|p| {
            let (a, b): (Vec<char>, Vec<char>) = (p.chars().collect(), port.chars().collect());
            let changed =
                a.len() == b.len() && a.iter().zip(&b).filter(|(x, y)| x != y).count() == 1;
            let dropped = |long: &[char], short: &[char]| {
                long.len() == short.len() + 1
                    && (0..long.len())
                        .any(|i| long[..i] == short[..i] && long[i + 1..] == short[i..])
            };
            ((changed || dropped(&b, &a)) && !digits) || dropped(&a, &b)
        });
        match (near.next(), near.next()) {
            (Some(p), None) => Some(p.clone()),
            _ => None,
        }
    }
}

impl Iterator for UdpHubReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(e) = self.queue.pop_front() {
                return Some(Ok(e));
            }
            if self.done {
                return None;
            }
            match self.take_line() {
                Ok(true) => {}
                Ok(false) => {
                    self.done = true;
                    for (_, p) in &mut self.ports {
                        if let Port::Tritech(f) = p {
                            while let Some(pk) = f.finish() {
                                if let Some(e) = self.conv.event(&pk, None) {
                                    self.queue.push_back(e);
                                }
                            }
                            let skipped = f.take_skipped();
                            if !skipped.is_empty() {
                                let time_ns = crate::source::record::to_ns(self.last_time);
                                self.queue.push_back(Event::Skipped(SkippedBytes {
                                    time_ns,
                                    bytes: skipped,
                                }));
                            }
                        }
                    }
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

impl Recording for UdpHubReader {
    fn format(&self) -> Format {
        Format::UdpHub
    }
    fn stats(&self) -> ReadStats {
        let mut s = self.conv.stats;
        s.headings = self.headings;
        for (_, p) in &self.ports {
            match p {
                Port::Tritech(f) => s.decode.add(&f.stats()),
                Port::Text(d) => {
                    let mut st = d.stats();
                    st.frames = 0;
                    s.decode.add(&st);
                }
            }
        }
        s.decode.bad_messages += self.bad_lines + self.lines.skipped_lines;
        s.decode.bytes_skipped += self.lines.skipped_bytes + self.bytes_dropped;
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
    fn hub_times_are_utc_seconds() {
        // 2017-11-02 08:58:46.814 UTC = 1509613126.814.
        let t = parse_time("2017.11.02 08.58.46.814").expect("time");
        assert!((t - 1_509_613_126.814).abs() < 1e-6);
        assert_eq!(parse_time("nonsense"), None);
    }
}
