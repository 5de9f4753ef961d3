//! The University of Girona MSIS dataset text format. Given `…IS.log`, the reader also opens
//! `…SETUP.log` ("range bin_length step_rad") and, when present, `…MTI.log` (`unix_time roll
//! pitch yaw …`, yaw the compass heading in degrees). IS lines: `unix_time sensor_time_ms
//! head_angle_rad bin_0 … bin_N-1`, angle clockwise from forward. Lines starting with '%' are
//! comments. Pings and headings come out merged in time order.

use std::path::{Path, PathBuf};

use super::girona_bins::BinParser;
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
    /// The first line that did not parse, for the error when none does.
    first_bad_line: Option<u64>,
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
            first_bad_line: None,
        })
    }

    /// The set-up values.
    pub fn setup(&self) -> Setup {
        self.setup
    }

    fn read_ping(&mut self) -> Result<Option<Ping>, InputError> {
        loop {
            let Some((n, off)) = self.is.next_data()? else {
                // Only a log without one good line is refused; a damaged line, the first
                // included, is skipped and counted.
                if let (0, Some(first)) = (self.stats.pings, self.first_bad_line) {
                    return Err(InputError::at_line(
                        self.is.l.path(),
                        first,
                        "expected \"unix_time sensor_time_ms head_angle_rad bin_0 … bin_N-1\"",
                    ));
                }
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
                _ => {
                    self.first_bad_line.get_or_insert(n);
                    self.stats.decode.bad_messages += 1;
                }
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
