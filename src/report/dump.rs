//! `dump`: one CSV row per ping, so any tool can check what a decoder saw.
//! Header `index,time_s,angle_deg,bin_length_m,n_bins,sum,max,argmax`; angle_deg is the head
//! angle in [0, 360) with 3 decimals, bin_length_m has 5, time_s is seconds since the first ping
//! with 3, argmax is the first index of the maximum.

use std::io::{self, Write};

use crate::source::Ping;
use crate::source::file::{InputError, ReadStats, Recording};

/// The CSV header line.
pub const HEADER: &str = "index,time_s,angle_deg,bin_length_m,n_bins,sum,max,argmax";

/// One row for a ping.
pub fn row(index: u64, p: &Ping, t0: f64) -> String {
    let sum: u64 = p.intensities.iter().map(|&b| u64::from(b)).sum();
    let (argmax, max) =
        p.intensities
            .iter()
            .enumerate()
            .fold(
                (0usize, 0u8),
                |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
            );
    // Format −0.0 as 0.000 and keep the angle below 360 after rounding.
    let mut angle = (p.head_angle_deg * 1000.0).round() / 1000.0;
    if angle >= 360.0 || angle == 0.0 {
        angle = if angle >= 360.0 { angle - 360.0 } else { 0.0 };
    }
    let t = p.time_s - t0;
    let t = if t.abs() < 0.0005 { 0.0 } else { t };
    format!(
        "{index},{t:.3},{angle:.3},{:.5},{},{sum},{max},{argmax}",
        p.bin_length_m,
        p.intensities.len()
    )
}

/// Why `dump` or `extract` stopped: the caller tells the user which file or which output.
#[derive(Debug)]
pub enum ReportError {
    /// The input could not be read.
    Input(InputError),
    /// The engine parameters are invalid.
    Params(crate::engine::params::ParamsError),
    /// Writing the output failed.
    Output(io::Error),
    /// A stage of the extraction failed on this input with these parameters.
    Engine(Box<crate::engine::guard::EngineFault>),
}

impl From<InputError> for ReportError {
    fn from(e: InputError) -> Self {
        Self::Input(e)
    }
}

impl From<std::convert::Infallible> for ReportError {
    fn from(e: std::convert::Infallible) -> Self {
        match e {}
    }
}

impl std::fmt::Display for ReportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Input(e) => write!(f, "{e}"),
            Self::Params(e) => write!(f, "parameters: {e}"),
            Self::Output(e) => write!(f, "output: {e}"),
            Self::Engine(e) => write!(
                f,
                "extraction failed at ping {} ({}) with these parameters:\n{}",
                e.ping,
                e.message.lines().next().unwrap_or("panic"),
                e.failed.to_toml()
            ),
        }
    }
}

impl std::error::Error for ReportError {}

/// Writes the CSV for a whole recording; returns the reader's counters.
pub fn dump_to(rec: &mut dyn Recording, out: &mut impl Write) -> Result<ReadStats, ReportError> {
    writeln!(out, "{HEADER}").map_err(ReportError::Output)?;
    let mut t0 = None;
    let mut index = 0u64;
    for ev in &mut *rec {
        match ev.map_err(ReportError::Input)? {
            crate::source::Event::Ping(p) => {
                let t = *t0.get_or_insert(p.time_s);
                writeln!(out, "{}", row(index, &p, t)).map_err(ReportError::Output)?;
                index += 1;
            }
            crate::source::Event::Heading(_)
            | crate::source::Event::Vehicle(_)
            | crate::source::Event::Nav(_)
            | crate::source::Event::Skipped(_) => {}
        }
    }
    Ok(rec.stats())
}

/// The summary `dump` and `extract` print on stderr.
pub fn summary(s: &ReadStats) -> String {
    format!(
        "pings {}, headings {}, bytes skipped {}, checksum errors {}, bad messages {}",
        s.pings,
        s.headings,
        s.decode.bytes_skipped,
        s.decode.checksum_errors,
        s.decode.bad_messages
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::DeviceMeta;

    #[test]
    fn row_format_is_exact() {
        let p = Ping {
            time_s: 12.3456,
            head_angle_deg: 359.99995,
            bin_length_m: 0.0158400,
            intensities: vec![3, 9, 9, 1],
            device: DeviceMeta::default(),
        };
        assert_eq!(row(7, &p, 10.0), "7,2.346,0.000,0.01584,4,22,9,1");
    }
}
