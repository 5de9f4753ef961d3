//! Lines of a text log read in bounded memory: a line longer than [`MAX_LINE`] bytes or not
//! valid UTF-8 is skipped and counted (its bytes too), and reading goes on with the next line,
//! so one damaged byte or a runaway line loses that line and nothing else.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::{InputError, InputStream};

/// Longest line kept (bytes). A sonar line of 8192 bins as text is about 40 kB.
pub const MAX_LINE: usize = 1 << 20;

/// Bytes read from the file at a time: log lines run to kilobytes, and fewer reads cost less.
const READ_BUFFER: usize = 64 * 1024;

/// A text log, line by line.
pub struct TextLines {
    path: PathBuf,
    r: BufReader<InputStream>,
    line_no: u64,
    byte: u64,
    line: String,
    /// Lines skipped (too long or not UTF-8).
    pub skipped_lines: u64,
    /// Bytes of the skipped lines.
    pub skipped_bytes: u64,
    /// Keep a line that is not UTF-8, its bad bytes as U+FFFD, for a reader that can salvage
    /// the rest of it ([`TextLines::lossy`]).
    lossy: bool,
}

impl TextLines {
    /// Lines of an open input named `path` in messages.
    pub fn new(path: &Path, r: InputStream) -> Self {
        Self {
            path: path.to_path_buf(),
            r: BufReader::with_capacity(READ_BUFFER, r),
            line_no: 0,
            byte: 0,
            line: String::new(),
            skipped_lines: 0,
            skipped_bytes: 0,
            lossy: false,
        }
    }

    /// Lines that are not UTF-8 are kept with their bad bytes as U+FFFD rather than skipped, for
    /// logs whose fields can be read one by one (the reader counts the damage it finds).
    pub fn lossy(mut self) -> Self {
        self.lossy = true;
        self
    }

    /// The next readable line, its newline included: (1-based line number, byte offset of its
    /// start); its text is [`TextLines::line`] until the next call. `None` at the end.
    pub fn next_line(&mut self) -> Result<Option<(u64, u64)>, InputError> {
        let mut buf = std::mem::take(&mut self.line).into_bytes();
        loop {
            buf.clear();
            let start = self.byte;
            let (n, whole) = self.read_capped(&mut buf)?;
            if n == 0 {
                self.line = String::from_utf8(buf).unwrap_or_default();
                return Ok(None);
            }
            self.line_no += 1;
            self.byte += n as u64;
            if !whole {
                self.skip(n);
                continue;
            }
            match String::from_utf8(buf) {
                Ok(s) => {
                    self.line = s;
                    return Ok(Some((self.line_no, start)));
                }
                Err(e) if self.lossy => {
                    self.line = String::from_utf8_lossy(e.as_bytes()).into_owned();
                    return Ok(Some((self.line_no, start)));
                }
                Err(e) => {
                    buf = e.into_bytes();
                    self.skip(n);
                }
            }
        }
    }

    /// The name errors give.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The line [`TextLines::next_line`] returned.
    pub fn line(&self) -> &str {
        &self.line
    }

    fn skip(&mut self, n: usize) {
        self.skipped_lines += 1;
        self.skipped_bytes += n as u64;
    }

    /// Reads up to and including the next newline, keeping at most [`MAX_LINE`] bytes in `buf`;
    /// returns the bytes consumed and whether the whole line fitted.
    fn read_capped(&mut self, buf: &mut Vec<u8>) -> Result<(usize, bool), InputError> {
        let mut consumed = 0usize;
        let mut whole = true;
        loop {
            let chunk = match self.r.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    return Err(InputError::at_line(
                        &self.path,
                        self.line_no + 1,
                        format!("read failed: {e}"),
                    ));
                }
            };
            if chunk.is_empty() {
                return Ok((consumed, whole));
            }
            let (take, done) = match find_newline(chunk) {
                Some(i) => (i + 1, true),
                None => (chunk.len(), false),
            };
            if whole && buf.len() + take <= MAX_LINE {
                buf.extend_from_slice(&chunk[..take]);
            } else {
                whole = false;
                buf.clear();
            }
            self.r.consume(take);
            consumed += take;
            if done {
                return Ok((consumed, whole));
            }
        }
    }
}

/// Position of the first b'\n' in `b`, eight bytes at a time (lines of logs run to kilobytes).
fn find_newline(b: &[u8]) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    const NEWLINES: u64 = ONES * b'\n' as u64;
    let mut chunks = b.chunks_exact(8);
    let mut at = 0;
    for c in &mut chunks {
        let w = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) ^ NEWLINES;
        // Zero bytes of w (newlines) set their high bit here; bytes before the first are exact.
        let zero = w.wrapping_sub(ONES) & !w & HIGH;
        if zero != 0 {
            return Some(at + (zero.trailing_zeros() / 8) as usize);
        }
        at += 8;
    }
    chunks
        .remainder()
        .iter()
        .position(|&x| x == b'\n')
        .map(|i| at + i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::input::Input;

    fn lines(bytes: Vec<u8>) -> (Vec<(u64, u64, String)>, u64, u64) {
        let input = Input::bytes("t.log", bytes);
        let mut l = TextLines::new(input.path(), input.open().expect("open"));
        let mut out = Vec::new();
        while let Some((n, at)) = l.next_line().expect("read") {
            out.push((n, at, l.line().to_string()));
        }
        (out, l.skipped_lines, l.skipped_bytes)
    }

    #[test]
    fn a_bad_byte_or_a_runaway_line_loses_that_line_only() {
        let mut b = b"one\n".to_vec();
        b.extend_from_slice(b"t\xffo\n");
        b.extend(std::iter::repeat_n(b'x', MAX_LINE + 10));
        b.push(b'\n');
        b.extend_from_slice(b"four\nfive");
        let (got, skipped, bytes) = lines(b);
        let texts: Vec<&str> = got.iter().map(|g| g.2.as_str()).collect();
        assert_eq!(texts, ["one\n", "four\n", "five"]);
        assert_eq!(
            (got[1].0, got[2].0),
            (4, 5),
            "line numbers count skipped lines"
        );
        assert_eq!(got[1].1, 4 + 4 + MAX_LINE as u64 + 11, "byte offsets too");
        assert_eq!(skipped, 2);
        assert_eq!(bytes, 4 + MAX_LINE as u64 + 11);
    }

    #[test]
    fn newlines_are_found_wherever_they_are() {
        for len in 0..40 {
            for at in 0..=len {
                let mut b = vec![b'x'; len];
                if at < len {
                    b[at] = b'\n';
                    b.extend_from_slice(b"\n\n");
                }
                let expect = (at < len).then_some(at);
                assert_eq!(super::find_newline(&b), expect, "len {len} at {at}");
            }
        }
        assert_eq!(super::find_newline(&[0x8a, b'\n']), Some(1));
    }
}
