//! NMEA 0183 heading sentences: HDT (true), HDG (magnetic with deviation and variation), HDM
//! (magnetic), THS (true heading and status), plus the `$ROV,heading,…` line some ROV hubs
//! send. Lines arrive in chunks of any size; a sentence with a checksum is accepted only when it
//! matches.

use super::DecodeStats;
use crate::geom::wrap360;

/// Largest magnitude a numeric field may have; beyond it (1e308 and the like) the sentence is
/// a bad message, not a heading that wraps to something plausible.
pub const MAX_FIELD_VALUE: f64 = 1e6;

/// The largest heading field taken (deg, either sign): a compass sends 0–360; 400 is no
/// heading, not 40°.
pub const MAX_HEADING_FIELD: f64 = 360.0;

/// A parsed heading sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingFix {
    /// Heading (deg, clockwise from north), deviation and variation applied.
    pub degrees: f64,
    /// Sentence type, e.g. "HDT".
    pub kind: &'static str,
    /// The talker ("HC" a magnetic compass, "HE" a gyro, "IN" an integrated navigator; "RO"
    /// for `$ROV` lines): two talkers on one port are two sources.
    pub talker: [u8; 2],
}

/// Why a line was not a heading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NmeaError {
    /// Not starting with '$' or '!'.
    NotASentence,
    /// `*hh` present and wrong.
    Checksum,
    /// A sentence this decoder does not use (not an error for the stream).
    Unsupported,
    /// A heading sentence whose fields do not parse.
    BadField,
}

/// XOR of the bytes between '$' and '*'.
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

/// Parses one sentence (without line ending).
pub fn parse(line: &str) -> Result<HeadingFix, NmeaError> {
    let line = line.trim();
    let body = line
        .strip_prefix('$')
        .or_else(|| line.strip_prefix('!'))
        .ok_or(NmeaError::NotASentence)?;
    let body = match body.rsplit_once('*') {
        Some((b, cs)) if !cs.is_empty() => {
            let want = u8::from_str_radix(cs.trim(), 16).map_err(|_| NmeaError::Checksum)?;
            if checksum(b) != want {
                return Err(NmeaError::Checksum);
            }
            b
        }
        Some((b, _)) => b, // "*" with no digits, as the $ROV lines have
        None => body,
    };
    let f: Vec<&str> = body.split(',').collect();
    let tag = f[0];
    let kind = if tag == "ROV" {
        "ROV"
    } else if tag.len() == 5 {
        // get(): a 5-byte tag of arbitrary bytes may split a UTF-8 character.
        match tag.get(2..).unwrap_or("") {
            "HDT" => "HDT",
            "HDG" => "HDG",
            "HDM" => "HDM",
            "THS" => "THS",
            _ => return Err(NmeaError::Unsupported),
        }
    } else {
        return Err(NmeaError::Unsupported);
    };
    let num = |i: usize| -> Result<f64, NmeaError> {
        f.get(i)
            .and_then(|s| s.trim().parse::<f64>().ok())
            .filter(|v| v.is_finite() && v.abs() <= MAX_FIELD_VALUE)
            .ok_or(NmeaError::BadField)
    };
    let signed = |v: usize, d: usize| -> Result<f64, NmeaError> {
        match (f.get(v).map(|s| s.trim()), f.get(d).map(|s| s.trim())) {
            (Some(""), _) | (None, _) => Ok(0.0),
            (Some(_), Some("W")) => Ok(-num(v)?),
            (Some(_), Some("E")) => Ok(num(v)?),
            _ => Err(NmeaError::BadField),
        }
    };
    let heading = || {
        num(1).and_then(|v| {
            if v.abs() <= MAX_HEADING_FIELD {
                Ok(v)
            } else {
                Err(NmeaError::BadField)
            }
        })
    };
    let degrees = match kind {
        "HDG" => heading()? + signed(2, 3)? + signed(4, 5)?,
        "THS" => {
            // Status V means the heading is not valid.
            if f.get(2).map(|s| s.trim()) == Some("V") {
                return Err(NmeaError::BadField);
            }
            heading()?
        }
        _ => heading()?,
    };
    let t = tag.as_bytes();
    Ok(HeadingFix {
        degrees: wrap360(degrees),
        kind,
        talker: [t[0], t[1]],
    })
}

/// Writes an HDT sentence with checksum and CR LF.
pub fn encode_hdt(degrees: f64) -> String {
    let body = format!("HEHDT,{:.1},T", wrap360(degrees));
    format!("${body}*{:02X}\r\n", checksum(&body))
}

/// Writes an HDG sentence (magnetic sensor reading, deviation and variation, east positive).
pub fn encode_hdg(sensor: f64, deviation: f64, variation: f64) -> String {
    let ew = |v: f64| if v < 0.0 { (-v, 'W') } else { (v, 'E') };
    let (d, dh) = ew(deviation);
    let (v, vh) = ew(variation);
    let body = format!("HCHDG,{:.1},{d:.1},{dh},{v:.1},{vh}", wrap360(sensor));
    format!("${body}*{:02X}\r\n", checksum(&body))
}

/// Splits a byte stream into lines and parses heading sentences, counting the rest.
#[derive(Debug, Clone, Default)]
pub struct LineDecoder {
    buf: Vec<u8>,
    stats: DecodeStats,
}

/// Longest line kept; a longer run without a line end is garbage.
const MAX_LINE: usize = 512;

impl LineDecoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Counts so far: frames are accepted headings; checksum errors are NMEA checksum failures.
    pub fn stats(&self) -> DecodeStats {
        self.stats
    }

    /// Feeds bytes; calls `out` for every heading found.
    pub fn push(&mut self, bytes: &[u8], mut out: impl FnMut(HeadingFix)) {
        for &b in bytes {
            if b == b'\n' || b == b'\r' {
                self.line(&mut out);
            } else if self.buf.len() < MAX_LINE {
                self.buf.push(b);
            } else {
                self.stats.bytes_skipped += 1;
            }
        }
    }

    /// End of stream: parses a last line without terminator.
    pub fn finish(&mut self, mut out: impl FnMut(HeadingFix)) {
        self.line(&mut out);
    }

    fn line(&mut self, out: &mut impl FnMut(HeadingFix)) {
        if self.buf.is_empty() {
            return;
        }
        let text = String::from_utf8_lossy(&self.buf).into_owned();
        // A hub may prefix a timestamp: parse from the first '$'.
        let from = text.find('$').unwrap_or(0);
        match parse(&text[from..]) {
            Ok(h) => {
                self.stats.frames += 1;
                out(h);
            }
            Err(NmeaError::Checksum) => {
                self.stats.checksum_errors += 1;
                self.stats.bytes_skipped += self.buf.len() as u64;
            }
            Err(NmeaError::Unsupported) => {}
            Err(_) => {
                self.stats.bad_messages += 1;
                self.stats.bytes_skipped += self.buf.len() as u64;
            }
        }
        self.buf.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_talker_tag_that_splits_a_utf8_character_is_an_error_not_a_panic() {
        // The decoder fuzz's saved case (tests/proptest-regressions/decoder_fuzz.txt): a
        // five-byte tag whose third byte is inside "é" made `&tag[2..]` panic.
        assert_eq!("Aéxx".len(), 5);
        assert!(parse("$Aéxx,10.0,T").is_err());
        assert!(parse("$€é,10.0").is_err());
    }

    #[test]
    fn parses_each_sentence_type() {
        assert_eq!(parse("$HEHDT,274.07,T*19").map(|h| h.degrees), Ok(274.07));
        assert_eq!(parse("$HCHDM,172.5,M*28").map(|h| h.kind), Ok("HDM"));
        // HDG: 101.1 + 2.0 E deviation − 3.1 W variation = 100.0.
        let body = "HCHDG,101.1,2.0,E,3.1,W";
        let line = format!("${body}*{:02X}", checksum(body));
        assert!((parse(&line).map(|h| h.degrees).unwrap_or(f64::NAN) - 100.0).abs() < 1e-9);
        assert!(
            (parse("$HCHDG,359.0,,,2.0,E")
                .map(|h| h.degrees)
                .unwrap_or(f64::NAN)
                - 1.0)
                .abs()
                < 1e-9
        );
        assert_eq!(parse("$INTHS,45.5,A").map(|h| h.degrees), Ok(45.5));
        assert_eq!(parse("$INTHS,45.5,V"), Err(NmeaError::BadField));
        assert_eq!(
            parse("$ROV,72.4,-1.0,-3.7,341.6,0.0,61.525816,2.209878,*").map(|h| h.degrees),
            Ok(72.4)
        );
    }

    #[test]
    fn checksums_are_enforced_when_present() {
        assert_eq!(parse("$HEHDT,274.07,T*04"), Err(NmeaError::Checksum));
        assert_eq!(parse("$HEHDT,274.07,T").map(|h| h.degrees), Ok(274.07));
        assert_eq!(parse("$GPGGA,1,2,3"), Err(NmeaError::Unsupported));
        assert_eq!(parse("$HEHDT,abc,T"), Err(NmeaError::BadField));
        assert_eq!(parse("$HCHDT,1e308,T"), Err(NmeaError::BadField));
        // A heading beyond a turn is no heading (400 is not 40°).
        assert_eq!(parse("$HCHDT,400.0,T"), Err(NmeaError::BadField));
        assert_eq!(parse("$HCHDT,999999,T"), Err(NmeaError::BadField));
        assert_eq!(parse("$HCHDG,361.0,,,,"), Err(NmeaError::BadField));
        // Each sentence names its talker.
        assert_eq!(parse("$HEHDT,12.0,T").map(|h| h.talker), Ok(*b"HE"));
        assert_eq!(parse("$HCHDT,10.0,T").map(|h| h.talker), Ok(*b"HC"));
        assert_eq!(parse("$HCHDT,-2e6,T"), Err(NmeaError::BadField));
        assert_eq!(parse("garbage"), Err(NmeaError::NotASentence));
    }

    #[test]
    fn encoders_round_trip() {
        for deg in [0.0, 12.3, 359.9] {
            let s = encode_hdt(deg);
            assert!((parse(&s).map(|h| h.degrees).unwrap_or(f64::NAN) - deg).abs() < 0.051);
        }
        let s = encode_hdg(100.0, -1.5, 2.5);
        assert!((parse(&s).map(|h| h.degrees).unwrap_or(f64::NAN) - 101.0).abs() < 1e-9);
    }

    #[test]
    fn line_decoder_handles_chunks_and_garbage() {
        let stream = format!(
            "junk\r\n{}$HEHDT,1.0,T*00\r\n2017.11.02 08.58.46.814;$ROV,72.4,*\n{}",
            encode_hdt(10.0),
            encode_hdt(20.0)
        );
        let mut d = LineDecoder::new();
        let mut got = Vec::new();
        for c in stream.as_bytes().chunks(3) {
            d.push(c, |h| got.push(h.degrees));
        }
        d.finish(|h| got.push(h.degrees));
        assert_eq!(got, vec![10.0, 72.4, 20.0]);
        assert_eq!(d.stats().checksum_errors, 1);
    }
}
