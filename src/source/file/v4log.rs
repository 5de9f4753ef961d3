//! SeaNet Pro `.V4LOG` files.
//!
//! An 80-byte header ("SeaNetV4 Log File V1" padded to 32 bytes ending 0x1A; u32 version,
//! regOffset, dataOffset, nScanLines, configOffset, extraOffset, indexOffset, checkOffset; f64
//! open and close times as Delphi TDateTime), a REGEDIT4 settings text, then records
//! `u16 record length (itself included), f64 time, packet bytes 7, 8, 10 … end−1`, then an index
//! of u32 record offsets. The packet's `'@'`, both lengths, byte 9 and LF are rebuilt.

use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::tritech_raw::TritechPings;
use super::{Format, Input, InputError, InputStream, ReadOptions, ReadStats, Recording};
use crate::protocol::tritech::{Packet, encode_packet, mt};
use crate::source::Event;

/// The magic at the start of the header.
pub const MAGIC: &[u8] = b"SeaNetV4 Log File";
/// Header length.
pub const HEADER_LEN: u64 = 80;
/// Days from the Delphi epoch (1899-12-30) to the Unix epoch.
const DELPHI_UNIX_DAYS: f64 = 25569.0;

/// Delphi TDateTime (days since 1899-12-30) to Unix seconds.
pub fn delphi_to_unix(days: f64) -> f64 {
    (days - DELPHI_UNIX_DAYS) * 86400.0
}

/// Unix seconds to Delphi TDateTime.
pub fn unix_to_delphi(secs: f64) -> f64 {
    secs / 86400.0 + DELPHI_UNIX_DAYS
}

/// The header fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Format version.
    pub version: u32,
    /// Offset of the first record.
    pub data_offset: u32,
    /// Number of scan lines.
    pub scan_lines: u32,
    /// Offset of the record index.
    pub index_offset: u32,
    /// Log opened (Unix s).
    pub opened_s: f64,
}

/// Reader of a V4LOG.
pub struct V4LogReader {
    path: PathBuf,
    file: BufReader<InputStream>,
    /// Record offsets still to read (from the index, or discovered sequentially).
    index: Option<Vec<u32>>,
    next_record: usize,
    pos: u64,
    end: u64,
    conv: TritechPings,
    skipped: u64,
    /// Where the buffered reader stands, so nearby seeks keep its buffer.
    cursor: u64,
    /// Time of the last good record (Delphi days), for judging a record found by searching.
    last_time: Option<f64>,
    /// Where the last good record started: a search for the next one starts just after it.
    last_start: Option<u64>,
    bad_records: u64,
    /// The header began with the magic (else a file without any plausible record is refused
    /// as not a V4LOG).
    magic_ok: bool,
    done: bool,
}

/// A record time (Delphi days) within a day of the last good record's (`last`), or in this
/// century when there is none.
fn plausible_day(last: Option<f64>, days: f64) -> bool {
    match last {
        Some(t) => (days - t).abs() <= 1.0,
        None => (36_526.0..73_051.0).contains(&days), // 2000–2099
    }
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

impl V4LogReader {
    /// Opens a V4LOG and reads its header and index.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, InputError> {
        Self::open_input(&Input::file(path), opts)
    }

    /// Opens an input (a file or bytes in memory).
    pub fn open_input(input: &Input, opts: &ReadOptions) -> Result<Self, InputError> {
        let path = input.path();
        let file = input.open()?;
        let len = input.len()?;
        let mut file = BufReader::new(file);
        let mut h = [0u8; HEADER_LEN as usize];
        file.read_exact(&mut h).map_err(|_| {
            InputError::at_byte(
                path,
                0,
                "expected an 80-byte SeaNetV4 log header, found a shorter file",
            )
        })?;
        // A damaged magic is a damaged header: the records are searched for (a file with no
        // plausible record at all is then refused, naming the magic it lacks).
        let magic_ok = h.starts_with(MAGIC);
        let header = Header {
            version: u32_at(&h, 32),
            data_offset: u32_at(&h, 40),
            scan_lines: u32_at(&h, 44),
            index_offset: u32_at(&h, 56),
            opened_s: delphi_to_unix(f64::from_le_bytes(h[64..72].try_into().unwrap_or([0; 8]))),
        };
        // A damaged data offset loses nothing: the records are searched for from the end of the
        // header (the first read there fails and the forward search takes over).
        let claimed = u64::from(header.data_offset);
        let header_damaged = !magic_ok || claimed < HEADER_LEN || claimed > len;
        let data = if header_damaged { HEADER_LEN } else { claimed };
        // The index, when it is where the header says and holds nScanLines offsets in the file.
        let idx_off = u64::from(header.index_offset);
        let n = u64::from(header.scan_lines);
        let index = if !header_damaged && idx_off >= data && idx_off + 4 * n <= len && n > 0 {
            let mut raw = vec![0u8; (4 * n) as usize];
            file.seek(SeekFrom::Start(idx_off))
                .and_then(|_| file.read_exact(&mut raw))
                .ok()
                .and_then(|_| {
                    let v: Vec<u32> = raw.chunks_exact(4).map(|c| u32_at(c, 0)).collect();
                    let sane = v.windows(2).all(|w| w[0] < w[1])
                        && v.iter()
                            .all(|&o| u64::from(o) >= data && u64::from(o) < idx_off);
                    sane.then_some(v)
                })
        } else {
            None
        };
        // The data end where a sane index starts; without one, at the end of the file (the
        // index, if any, is then searched through and skipped like damage).
        let end = if index.is_some() { idx_off } else { len };
        file.seek(SeekFrom::Start(data))
            .map_err(|e| InputError::at_byte(path, data, e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            index,
            next_record: 0,
            pos: data,
            end,
            conv: TritechPings::new(opts),
            skipped: 0,
            cursor: data,
            last_time: None,
            last_start: None,
            bad_records: u64::from(header_damaged),
            magic_ok,
            done: false,
        })
    }

    /// Reads the record at `pos`: (time, packet) or why not.
    fn record_at(&mut self, pos: u64) -> Result<(f64, Packet, u64), String> {
        self.record_at_if(pos, |_| true)
    }

    /// [`Self::record_at`], giving up before reading the body when its time fails `time_ok`
    /// (Delphi days): a search through damage reads ten bytes a position, not the 64 kB a
    /// foreign length field may claim.
    fn record_at_if(
        &mut self,
        pos: u64,
        time_ok: impl Fn(f64) -> bool,
    ) -> Result<(f64, Packet, u64), String> {
        if pos + 12 > self.end {
            return Err(
                "expected a record (u16 length, f64 time, packet), found the end of the data"
                    .into(),
            );
        }
        let delta = pos as i64 - self.cursor as i64;
        self.cursor = pos;
        self.file.seek_relative(delta).map_err(|e| e.to_string())?;
        let mut head = [0u8; 10];
        self.file.read_exact(&mut head).map_err(|e| e.to_string())?;
        self.cursor += 10;
        let rec_len = u64::from(u16::from_le_bytes([head[0], head[1]]));
        if rec_len < 10 + 6 || pos + rec_len > self.end {
            return Err(format!(
                "record length {rec_len} does not fit the data section"
            ));
        }
        let time = f64::from_le_bytes(head[2..10].try_into().unwrap_or([0; 8]));
        if !time_ok(time) {
            return Err("an implausible record time".into());
        }
        let mut body = vec![0u8; (rec_len - 10) as usize];
        self.file.read_exact(&mut body).map_err(|e| e.to_string())?;
        self.cursor += rec_len - 10;
        // body = packet bytes 7, 8, 10 … end−1: rebuild '@', lengths, byte 9 and LF.
        let (tx, rx, msg_type) = (body[0], body[1], body[2]);
        let rest = &body[5..]; // after type, sequence, node
        let count = if msg_type == mt::HEAD_DATA {
            0
        } else {
            (rest.len() + 3).min(255) as u8
        };
        let bytes = encode_packet(tx, rx, count, msg_type, body[3], body[4], rest);
        Ok((delphi_to_unix(time), Packet { offset: pos, bytes }, rec_len))
    }

    /// True when a record read at a searched position is believable: a Delphi time near the
    /// last good record's (or in this century when there is none) and a SeaNet message type.
    fn plausible(&self, time_days: f64, p: &Packet) -> bool {
        self.plausible_time(time_days) && p.bytes.len() > 13 && p.bytes[10] <= 0x60
    }

    /// A record time near the last good record's (see [`plausible_day`]).
    fn plausible_time(&self, time_days: f64) -> bool {
        plausible_day(self.last_time, time_days)
    }

    /// After a damaged record at `from`: the next position at or after it where a plausible
    /// record starts, the bytes in between counted as skipped; `None` when there is none.
    fn resync(&mut self, from: u64) -> Option<(f64, Packet, u64, u64)> {
        let mut pos = from;
        let last = self.last_time;
        let time_ok = move |d: f64| plausible_day(last, d);
        while pos + 12 <= self.end {
            if let Ok((t, p, len)) = self.record_at_if(pos, time_ok)
                && self.plausible(unix_to_delphi(t), &p)
            {
                self.skipped += pos.saturating_sub(from.max(self.pos));
                return Some((t, p, len, pos));
            }
            pos += 1;
        }
        self.skipped += self.end.saturating_sub(from.max(self.pos));
        None
    }
}

impl Iterator for V4LogReader {
    type Item = Result<Event, InputError>;
    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let pos = match &self.index {
                Some(ix) => match ix.get(self.next_record) {
                    Some(&o) => u64::from(o),
                    // The index is spent: records past it (a scan-line count that says too
                    // few) are read on in sequence to the end of the data.
                    None => {
                        self.index = None;
                        continue;
                    }
                },
                None => self.pos,
            };
            if self.index.is_none() && pos >= self.end {
                self.done = true;
                break;
            }
            self.next_record += 1;
            let read = match self.record_at(pos) {
                // An indexed record need not be of this century (a simulated log), but it
                // follows the last one in time: an offset that inserted bytes have shifted
                // lands inside another record.
                Ok((t, p, len))
                    if self.index.is_some()
                        && self
                            .last_time
                            .is_none_or(|l| (unix_to_delphi(t) - l).abs() <= 1.0) =>
                {
                    Ok((t, p, len, pos))
                }
                Ok((t, p, len)) if self.plausible(unix_to_delphi(t), &p) => Ok((t, p, len, pos)),
                Ok(_) => Err("an implausible record".to_string()),
                Err(what) => Err(what),
            };
            let (t, p, rec_len, at) = match read {
                Ok(r) => r,
                Err(what) => {
                    // A damaged record: the index (if any) no longer helps, since an inserted
                    // or deleted byte shifts every later record. Search forward from the end
                    // of the last good record for the next plausible one.
                    self.bad_records += 1;
                    self.index = None;
                    // The header was valid, so this holds for the first record too; only a log
                    // with no plausible record at all is refused.
                    let from = self.last_start.map_or(pos, |s| s + 1);
                    match self.resync(from) {
                        Some(r) => r,
                        None => {
                            self.done = true;
                            if self.last_time.is_none() {
                                let what = if self.magic_ok {
                                    what
                                } else {
                                    "expected \"SeaNetV4 Log File\" or SeaNet log records".into()
                                };
                                let at = if self.magic_ok { pos } else { 0 };
                                return Some(Err(InputError::at_byte(&self.path, at, what)));
                            }
                            break;
                        }
                    }
                }
            };
            self.pos = at + rec_len;
            self.last_time = Some(unix_to_delphi(t));
            self.last_start = Some(at);
            if let Some(e) = self.conv.event(&p, Some(t)) {
                return Some(Ok(e));
            }
        }
        None
    }
}

impl Recording for V4LogReader {
    fn format(&self) -> Format {
        Format::V4log
    }
    fn stats(&self) -> ReadStats {
        let mut s = self.conv.stats;
        s.decode.frames = s.pings;
        s.decode.bytes_skipped += self.skipped;
        s.decode.bad_messages += self.bad_records;
        s
    }
    fn ping_offsets(&self) -> &[u64] {
        &self.conv.offsets
    }
}
