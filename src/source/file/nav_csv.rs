//! Navigation logs beside a recorded dive: CSV with a header naming at least `time`, `north_m`
//! and `east_m` (any order, other columns ignored), optionally `depth_m`. `time` is seconds since
//! the Unix epoch (UTC), the clock of Girona logs and MCAP log times; north and east are metres
//! in any ground-fixed frame (only differences are used). Rows that do not parse, or that no
//! vehicle could have ([`Nav::implausible`]), are counted and skipped like other damaged input.
//! Rows out of time order are outvoted, not trusted in the order they come: the log keeps the
//! longest run of rows in time order (the earliest rows among equals) and counts the others,
//! so one row in the far future loses that row, not every row after it. A file without the
//! required columns is refused with its name and line. [`WithNav`] merges the fixes into a recording's
//! events in time order, so every command that reads a recording can take a navigation log.

use std::io::{BufRead, Read};
use std::path::Path;

use crate::source::input::{Format, InputError, ReadStats, Recording};
use crate::source::{Event, Nav};

/// Longest line read (bytes): a navigation row is a few dozen.
const MAX_LINE: usize = 4096;

/// A navigation log read into memory (fixes are small: 48 bytes each, a day at 10 Hz is 40 MB).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NavLog {
    /// Fixes in time order.
    pub fixes: Vec<Nav>,
    /// Rows that did not parse (too few fields, not numbers, not finite).
    pub unparsable: u64,
    /// Rows outside the longest run of rows in time order (see the module's doc).
    pub out_of_order: u64,
    /// Rows no vehicle could have ([`Nav::implausible`]).
    pub implausible: u64,
}

/// Which of `times` to keep: the longest non-decreasing subsequence, and of several such the
/// one with the earliest rows (a row that breaks the order is dropped, not the rows after it).
fn in_time_order(times: &[f64]) -> Vec<bool> {
    let n = times.len();
    // longest[i]: the longest non-decreasing run starting at row i; first[l]: the latest
    // (largest) first time of a run of length l + 1 among the rows after the current one.
    let mut longest = vec![0usize; n];
    let mut first: Vec<f64> = Vec::new();
    for i in (0..n).rev() {
        let t = times[i];
        // `first` does not increase with the length: the runs that can follow t are those
        // whose first time is at least t.
        let l = first.partition_point(|&f| f >= t);
        longest[i] = l + 1;
        if l == first.len() {
            first.push(t);
        } else if first[l] < t {
            first[l] = t;
        }
    }
    let mut keep = vec![false; n];
    let mut need = longest.iter().copied().max().unwrap_or(0);
    let mut last = f64::NEG_INFINITY;
    for i in 0..n {
        if need > 0 && longest[i] == need && times[i] >= last {
            keep[i] = true;
            last = times[i];
            need -= 1;
        }
    }
    keep
}

/// Column positions of the required and optional fields.
struct Columns {
    time: usize,
    north: usize,
    east: usize,
    depth: Option<usize>,
}

fn columns(path: &Path, header: &str) -> Result<Columns, InputError> {
    let names: Vec<String> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let find = |n: &str| names.iter().position(|c| c == n);
    let need = |n: &str| {
        find(n).ok_or_else(|| {
            InputError::at_line(
                path,
                1,
                format!("header has no `{n}` column: expected time,north_m,east_m[,depth_m]"),
            )
        })
    };
    Ok(Columns {
        time: need("time")?,
        north: need("north_m")?,
        east: need("east_m")?,
        depth: find("depth_m"),
    })
}

/// One row, or `None` when it does not parse.
fn row(fields: &[&str], c: &Columns) -> Option<Nav> {
    let num = |i: usize| {
        fields
            .get(i)
            .and_then(|s| s.trim().parse::<f64>().ok())
            .filter(|x| x.is_finite())
    };
    Some(Nav {
        time_s: num(c.time)?,
        north_m: num(c.north)?,
        east_m: num(c.east)?,
        depth_m: c.depth.and_then(num),
        velocity_ned: None,
    })
}

impl NavLog {
    /// Reads a navigation CSV from any reader; `path` names it in errors.
    pub fn read(path: &Path, mut reader: impl BufRead) -> Result<Self, InputError> {
        let mut log = Self::default();
        let mut cols = None;
        let mut buf = Vec::new();
        let mut line_no = 0u64;
        loop {
            buf.clear();
            let n = reader
                .by_ref()
                .take(MAX_LINE as u64 + 1)
                .read_until(b'\n', &mut buf)
                .map_err(|e| InputError::at_line(path, line_no + 1, e.to_string()))?;
            if n == 0 {
                break;
            }
            line_no += 1;
            if buf.len() > MAX_LINE && !buf.ends_with(b"\n") {
                // A line longer than any row: skip to its end.
                let mut rest = Vec::new();
                reader
                    .read_until(b'\n', &mut rest)
                    .map_err(|e| InputError::at_line(path, line_no, e.to_string()))?;
                log.unparsable += 1;
                continue;
            }
            let text = String::from_utf8_lossy(&buf);
            let text = text.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            let Some(c) = &cols else {
                cols = Some(columns(path, text)?);
                continue;
            };
            let fields: Vec<&str> = text.split(',').collect();
            match row(&fields, c) {
                None => log.unparsable += 1,
                Some(n) if n.implausible().is_some() => log.implausible += 1,
                Some(n) => log.fixes.push(n),
            }
        }
        let times: Vec<f64> = log.fixes.iter().map(|f| f.time_s).collect();
        let keep = in_time_order(&times);
        let before = log.fixes.len();
        let mut k = 0;
        log.fixes.retain(|_| {
            k += 1;
            keep[k - 1]
        });
        log.out_of_order = (before - log.fixes.len()) as u64;
        if cols.is_none() {
            return Err(InputError::file(
                path,
                "empty: expected a header time,north_m,east_m[,depth_m]",
            ));
        }
        Ok(log)
    }

    /// Reads a navigation CSV file.
    pub fn open(path: &Path) -> Result<Self, InputError> {
        let f = std::fs::File::open(path).map_err(|e| InputError::file(path, e.to_string()))?;
        Self::read(path, std::io::BufReader::new(f))
    }

    /// A one-line account for stderr.
    pub fn summary(&self) -> String {
        let span = match (self.fixes.first(), self.fixes.last()) {
            (Some(a), Some(b)) => format!(", {:.1} s", b.time_s - a.time_s),
            _ => String::new(),
        };
        let mut s = format!(
            "navigation: {} fixes{span}, {} rows unparsable, {} out of order",
            self.fixes.len(),
            self.unparsable,
            self.out_of_order
        );
        if self.implausible > 0 {
            s.push_str(&format!(", {} implausible", self.implausible));
        }
        s
    }
}

/// A recording with a navigation log's fixes merged in: each fix comes before the first event
/// later than it.
pub struct WithNav {
    inner: Box<dyn Recording + Send>,
    fixes: std::vec::IntoIter<Nav>,
    next_fix: Option<Nav>,
    held: Option<Result<Event, InputError>>,
}

impl WithNav {
    /// Merges `log` into `inner`.
    pub fn new(inner: Box<dyn Recording + Send>, log: NavLog) -> Self {
        let mut fixes = log.fixes.into_iter();
        let next_fix = fixes.next();
        Self {
            inner,
            fixes,
            next_fix,
            held: None,
        }
    }
}

impl Iterator for WithNav {
    type Item = Result<Event, InputError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.held.is_none() {
            self.held = self.inner.next();
        }
        let due = match (&self.held, &self.next_fix) {
            (Some(Ok(ev)), Some(f)) => f.time_s <= ev.time_s(),
            // After the recording's last event the remaining fixes are of no use to a ping.
            _ => false,
        };
        if due {
            let f = self.next_fix.take();
            self.next_fix = self.fixes.next();
            return f.map(|f| Ok(Event::Nav(f)));
        }
        self.held.take()
    }
}

impl Recording for WithNav {
    fn format(&self) -> Format {
        self.inner.format()
    }
    fn stats(&self) -> ReadStats {
        self.inner.stats()
    }
    fn ping_offsets(&self) -> &[u64] {
        self.inner.ping_offsets()
    }
    fn markers(&self) -> &[crate::source::event::RecordedMarker] {
        self.inner.markers()
    }
    fn recorded_params(&self) -> &[(f64, crate::engine::Params)] {
        self.inner.recorded_params()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<NavLog, InputError> {
        NavLog::read(Path::new("nav.csv"), text.as_bytes())
    }

    #[test]
    fn columns_in_any_order_damaged_rows_counted() {
        let log = read(
            "east_m,time,speed,north_m,depth_m\n\
             2.0,100.0,0,1.0,3.5\n\
             2.1,100.2,0,1.1,\n\
             x,100.4,0,1.2,3.5\n\
             2.3,100.1,0,1.3,3.5\n\
             2.4,100.6\n\
             2.5,100.8,0,nan,1\n\
             2.6,101.0,0,1.6,3.6\n",
        )
        .expect("log");
        let t: Vec<f64> = log.fixes.iter().map(|f| f.time_s).collect();
        assert_eq!(t, [100.0, 100.2, 101.0]);
        assert_eq!(log.fixes[0].depth_m, Some(3.5));
        assert_eq!(log.fixes[1].depth_m, None);
        assert_eq!((log.fixes[2].north_m, log.fixes[2].east_m), (1.6, 2.6));
        assert_eq!((log.unparsable, log.out_of_order), (3, 1));
    }

    #[test]
    fn one_row_in_the_far_future_loses_that_row_not_the_rows_after_it() {
        let mut text = String::from("time,north_m,east_m\n");
        for k in 0..300 {
            let t = 100.0 + 0.2 * k as f64;
            text.push_str(&format!("{t},{},0\n", 0.04 * k as f64));
            if k == 40 {
                text.push_str(&format!("{},0,0\n", t + 1e9));
            }
        }
        text.push_str("500,1e300,0\n");
        let log = read(&text).expect("log");
        assert_eq!(log.fixes.len(), 300);
        assert_eq!((log.out_of_order, log.implausible), (1, 1));
        assert!(
            log.summary().ends_with("1 out of order, 1 implausible"),
            "{}",
            log.summary()
        );
        // Out of order in the middle: the row that breaks the order goes, whichever it is.
        let t = |text: &str| -> Vec<f64> {
            read(text)
                .expect("log")
                .fixes
                .iter()
                .map(|f| f.time_s)
                .collect()
        };
        assert_eq!(
            t("time,north_m,east_m\n1,0,0\n2,0,0\n9,0,0\n3,0,0\n4,0,0\n"),
            [1.0, 2.0, 3.0, 4.0]
        );
        assert_eq!(
            t("time,north_m,east_m\n1,0,0\n5,0,0\n2,0,0\n6,0,0\n"),
            [1.0, 5.0, 6.0]
        );
        assert_eq!(t("time,north_m,east_m\n9,0,0\n1,0,0\n2,0,0\n"), [1.0, 2.0]);
        assert_eq!(in_time_order(&[]), Vec::<bool>::new());
        assert_eq!(in_time_order(&[3.0, 3.0, 1.0]), [true, true, false]);
    }

    #[test]
    fn a_file_without_the_columns_is_refused_with_its_name_and_line() {
        let e = read("time,x,y\n1,2,3\n").expect_err("no north_m");
        let msg = e.to_string();
        assert!(msg.contains("nav.csv") && msg.contains("north_m"), "{msg}");
        assert!(read("").is_err());
        // A line longer than any row is skipped, not held.
        let long = format!("time,north_m,east_m\n{}\n1,2,3\n", "9".repeat(10_000));
        let log = read(&long).expect("log");
        assert_eq!((log.fixes.len(), log.unparsable), (1, 1));
    }
}
