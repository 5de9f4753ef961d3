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

/// The format a sample of a file's first bytes belongs to.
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
    // Text with a few damaged bytes is still text (its reader skips the lines they are on): a
    // sample is text when at most 1 % of it (and at least a handful) is not UTF-8. A sample may
    // also end inside a multi-byte character.
    let head = &sample[..sample.len().min(4096)];
    let lossy = String::from_utf8_lossy(head);
    let bad = lossy
        .chars()
        .filter(|&c| c == char::REPLACEMENT_CHARACTER)
        .count();
    let text = (bad <= (head.len() / 100).max(4)).then_some(lossy.as_ref());
    if let Some(t) = text {
        let first = t.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        if first.len() > 24
            && first.as_bytes()[4] == b'.'
            && first.as_bytes()[10] == b' '
            && first.contains(';')
        {
            return Some(Format::UdpHub);
        }
        if name.ends_with("IS.log") || name.ends_with("is.log") {
            return Some(Format::Girona);
        }
    }
    // Binary streams: whichever framer finds more valid frames.
    let mut tf = tritech::Framer::new();
    tf.push(sample);
    let t = std::iter::from_fn(|| tf.next_packet()).count();
    let mut pf = ping::Framer::new();
    pf.push(sample);
    let p = std::iter::from_fn(|| pf.next_frame()).count();
    match (t, p) {
        (0, 0) => None,
        (t, p) if t >= p => Some(Format::Tritech),
        _ => Some(Format::Ping),
    }
}
