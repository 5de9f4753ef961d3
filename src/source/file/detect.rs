//! Recognises a recording's format from its first bytes.

use std::io::Read;
use std::path::Path;

use super::{Format, Input, InputError, pingviewer, v4log};
use crate::protocol::{ping, tritech};

/// Bytes examined.
const SAMPLE: usize = 1 << 16;

/// The format of the file at `path`, or an error naming what was expected.
pub fn detect(path: &Path) -> Result<Format, InputError> {
    detect_input(&Input::file(path))
}

/// The format of an input (a file or bytes in memory).
pub fn detect_input(input: &Input) -> Result<Format, InputError> {
    let path = input.path();
    let mut f = input.open()?;
    let mut sample = Vec::with_capacity(SAMPLE);
    f.by_ref()
        .take(SAMPLE as u64)
        .read_to_end(&mut sample)
        .map_err(|e| InputError::at_byte(path, 0, format!("read failed: {e}")))?;
    if sample.is_empty() {
        return Err(InputError::at_byte(
            path,
            0,
            "the file is empty; expected a sonar recording",
        ));
    }
    detect_bytes(&sample, path).ok_or_else(|| {
        InputError::at_byte(
            path,
            0,
            "not a recognised recording; expected a SeaNet V4LOG, a raw Tritech or Ping360 stream, a Ping Viewer .bin, a Girona …IS.log or a UDP hub log (or give --input-format)",
        )
    })
}

/// Lines of a text sample looked at to tell a UDP hub log.
const HUB_LINES: usize = 20;
/// Pings a reader is asked for when a sample is scored.
const SCORE_PINGS: usize = 16;

/// True for a UDP hub line: `YYYY.MM.DD hh.mm.ss.mmm;ip;port;hex`.
fn hub_line(l: &str) -> bool {
    let b = l.as_bytes();
    b.len() > 24 && b[4] == b'.' && b[10] == b' ' && l.contains(';')
}

/// True when the sample's text lines are a UDP hub log's: the first line, or at least a
/// third of the first [`HUB_LINES`] (a damaged first line, garbage before the log, bytes
/// that are not UTF-8 do not hide the lines around them).
fn is_hub(sample: &[u8]) -> bool {
    let head = &sample[..sample.len().min(8192)];
    let text = String::from_utf8_lossy(head);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .take(HUB_LINES)
        .collect();
    let hub = lines.iter().filter(|l| hub_line(l)).count();
    lines.first().is_some_and(|l| hub_line(l)) || (hub >= 3 && 3 * hub >= lines.len())
}

/// How many Ping Viewer time stamps ("hh:mm:ss.zzz" in UTF-16BE: `00 3a 00 d d` where d is a
/// digit, twice a stamp) the sample holds, about.
fn utf16_stamps(sample: &[u8]) -> usize {
    sample
        .windows(4)
        .filter(|w| w[0] == 0 && w[1] == b':' && w[2] == 0 && w[3].is_ascii_digit())
        .count()
        / 2
}

/// How many pings the reader of `format` finds in the sample (at most [`SCORE_PINGS`]).
fn score(format: Format, sample: &[u8], path: &Path) -> usize {
    let input = Input::bytes(path.display().to_string(), sample.to_vec());
    let Ok(mut rec) = super::open_input(&input, Some(format), &Default::default()) else {
        return 0;
    };
    rec.as_mut()
        .take(4 * SCORE_PINGS)
        .filter(|e| matches!(e, Ok(crate::source::Event::Ping(_))))
        .take(SCORE_PINGS)
        .count()
}

/// The format a sample of a file's first bytes belongs to: by its magic or its lines when
/// they are whole, else by which reader finds the most pings in it (a damaged magic, a
/// damaged first line, garbage at the start), the richer format first among equals.
pub fn detect_bytes(sample: &[u8], path: &Path) -> Option<Format> {
    if super::mcap::is_mcap(sample) {
        return Some(Format::Mcap);
    }
    if sample.starts_with(v4log::MAGIC) {
        return Some(Format::V4log);
    }
    let pv: Vec<u8> = pingviewer::MAGIC
        .encode_utf16()
        .flat_map(|u| u.to_be_bytes())
        .collect();
    if sample.len() >= 4 + pv.len() && sample[4..4 + pv.len()] == pv[..] {
        return Some(Format::PingViewer);
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if is_hub(sample) {
        return Some(Format::UdpHub);
    }
    if name.ends_with("IS.log") || name.ends_with("is.log") {
        return Some(Format::Girona);
    }
    // Binary streams: whichever framer finds more valid frames …
    let mut tf = tritech::Framer::new();
    tf.push(sample);
    let t = std::iter::from_fn(|| tf.next_packet()).count();
    let mut pf = ping::Framer::new();
    pf.push(sample);
    let p = std::iter::from_fn(|| pf.next_frame()).count();
    // … unless a log whose magic is damaged holds as many pings: a V4LOG's records are not
    // framed packets, a Ping Viewer log's are framed messages with their times.
    // Only where they can be: a V4LOG's records hold no framed packets, so a sample that
    // frames many is a stream; a Ping Viewer log holds UTF-16 time stamps.
    let candidates = [
        (Format::V4log, t.max(p) < SCORE_PINGS),
        (Format::PingViewer, utf16_stamps(sample) >= 2),
    ];
    let logs = candidates
        .into_iter()
        .filter(|&(_, possible)| possible)
        .map(|(f, _)| (score(f, sample, path), f))
        .filter(|&(n, _)| n > 0)
        .max_by_key(|&(n, f)| (n, f == Format::PingViewer));
    let frames = match (t, p) {
        (0, 0) => None,
        (t, p) if t >= p => Some((t.min(SCORE_PINGS), Format::Tritech)),
        (_, p) => Some((p.min(SCORE_PINGS), Format::Ping)),
    };
    match (logs, frames) {
        (Some((n, f)), Some((m, _))) if n >= m => Some(f),
        (Some((n, f)), None) if n >= 2 => Some(f),
        (_, Some((_, g))) => Some(g),
        _ => None,
    }
}
