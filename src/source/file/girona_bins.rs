//! The intensities of a Girona IS line: whitespace-separated numbers, almost always plain
//! integers of one to three digits. The fast path reads such text 64 bytes at a time (with AVX2
//! where the processor has it, else the same arithmetic byte by byte); any other text goes to
//! the general path, which parses each token as a number.

/// Reads the intensities of IS lines; keeps its buffers from line to line.
#[derive(Debug, Default)]
pub struct BinParser {
    /// The text with three spaces in front and spaces after, to a whole number of blocks.
    padded: Vec<u8>,
}

/// Bytes per block of the fast path.
const BLOCK: usize = 64;

impl BinParser {
    /// Appends the whitespace-separated intensities of `text` to `out`: plain integers
    /// directly, any other number rounded and clamped to 0–255 (as `f64` parsing would give);
    /// false when a token is no number.
    pub fn parse(&mut self, text: &str, out: &mut Vec<u8>) -> bool {
        let base = out.len();
        if self.parse_plain(text.as_bytes(), out) {
            return true;
        }
        out.truncate(base);
        parse_any_bins(text, out)
    }

    /// The fast path of [`BinParser::parse`] for text of unsigned integers of at most three
    /// digits and whitespace (what the logs hold). Nothing walks the text token by token: each
    /// block of 64 bytes gives at once its digit mask, whether it holds anything else, and at
    /// every byte the value of the number ending there ([`block`]); the mask gives where tokens
    /// end, and each token costs a read of one value. Returns false (with `out` holding garbage
    /// past its old length) on any other text, for the general path.
    fn parse_plain(&mut self, b: &[u8], out: &mut Vec<u8>) -> bool {
        let n = b.len();
        // One block more than the text covers, so a token ending on its last byte is closed.
        let blocks = n / BLOCK + 1;
        self.padded.clear();
        self.padded.extend_from_slice(b"   ");
        self.padded.extend_from_slice(b);
        self.padded.resize(3 + blocks * BLOCK, b' ');
        out.reserve(n / 2 + 1);
        // `vals[1 + j]`: the value of the number ending at byte j of the block; `vals[0]`: at
        // the previous block's last byte. So a token ending just before byte j has `vals[j]`.
        let mut vals = [0u8; BLOCK + 1];
        // Whether the previous block's last byte was a digit.
        let mut carry = 0u64;
        for at in (0..blocks).map(|i| i * BLOCK) {
            vals[0] = vals[BLOCK];
            let (d, bad) = block(&self.padded, at, &mut vals[1..]);
            if bad {
                return false;
            }
            // The byte just after each token (a digit always comes before it): at most one in
            // two bytes, so at most 32 in a block.
            let mut ends = !d & ((d << 1) | carry);
            carry = d >> 63;
            let mut tokens = [0u8; BLOCK / 2];
            let mut k = 0;
            while ends != 0 {
                let j = ends.trailing_zeros() as usize;
                ends &= ends - 1;
                tokens[k & (BLOCK / 2 - 1)] = vals[j & (BLOCK - 1)];
                k += 1;
            }
            out.extend_from_slice(&tokens[..k.min(BLOCK / 2)]);
        }
        true
    }
}

/// Whitespace as `u8::is_ascii_whitespace` has it.
#[inline(always)]
fn is_space(c: u8) -> bool {
    (c == b' ') | (c == b'\t') | (c == b'\n') | (c == b'\r') | (c == 0x0c)
}

/// One block of the fast path, for the text bytes `at..at + 64` (held at `p[at + 3..]`, `p`
/// being the text with three spaces in front and spaces after): the mask of digit bytes, and
/// whether any byte is neither digit nor whitespace or is the fourth digit in a row; writes the
/// value of the number ending at each byte (0 at whitespace, clamped to 255) to `values[..64]`.
/// Thirty-two bytes at a time with AVX2 where the processor has it, else byte by byte.
#[inline(always)]
fn block(p: &[u8], at: usize, values: &mut [u8]) -> (u64, bool) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2.
        return unsafe { block_avx2(p, at, values) };
    }
    block_bytewise(p, at, values)
}

/// [`block`] byte by byte.
fn block_bytewise(p: &[u8], at: usize, values: &mut [u8]) -> (u64, bool) {
    let digit = |c: u8| c.wrapping_sub(b'0') < 10;
    let value = |c: u8| u16::from(if digit(c) { c - b'0' } else { 0 });
    let (mut mask, mut bad) = (0u64, false);
    for j in 0..BLOCK {
        let [c3, c2, c1, c0] = [p[at + j], p[at + j + 1], p[at + j + 2], p[at + j + 3]];
        let v = value(c0) + 10 * value(c1) + 100 * value(c2) * u16::from(digit(c1));
        values[j] = v.min(255) as u8;
        mask |= u64::from(digit(c0)) << j;
        bad |= !(digit(c0) | is_space(c0)) | (digit(c0) & digit(c1) & digit(c2) & digit(c3));
    }
    (mask, bad)
}

/// [`block`] thirty-two bytes at a time with AVX2 (whose unpacking and packing work within
/// 128-bit lanes, so the bytes come out in order).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn block_avx2(p: &[u8], at: usize, values: &mut [u8]) -> (u64, bool) {
    use std::arch::x86_64::*;
    const W: usize = 32;
    let src = &p[at..at + BLOCK + 3];
    let dst = &mut values[..BLOCK];
    // Loads `src[o..o + 32]`.
    let load = |o: usize| {
        let s = &src[o..o + W];
        // SAFETY: `s` holds 32 bytes; the load has no alignment requirement.
        unsafe { _mm256_loadu_si256(s.as_ptr().cast()) }
    };
    let zero = _mm256_setzero_si256();
    let (nine, ascii0) = (_mm256_set1_epi8(9), _mm256_set1_epi8(b'0' as i8));
    let (ten, hundred) = (_mm256_set1_epi16(10), _mm256_set1_epi16(100));
    let space = |x: __m256i, c: u8| _mm256_cmpeq_epi8(x, _mm256_set1_epi8(c as i8));
    let (mut mask, mut bad) = (0u64, 0i32);
    for chunk in 0..BLOCK / W {
        let o = W * chunk;
        // The byte itself and the three before it, as digit values (wrapping for non-digits)
        // and digit masks (all ones where a digit).
        let q = [load(o + 3), load(o + 2), load(o + 1), load(o)];
        let d = q.map(|x| _mm256_sub_epi8(x, ascii0));
        let is = d.map(|x| _mm256_cmpeq_epi8(_mm256_min_epu8(x, nine), x));
        let ws = _mm256_or_si256(
            _mm256_or_si256(space(q[0], b' '), space(q[0], b'\t')),
            _mm256_or_si256(
                _mm256_or_si256(space(q[0], b'\n'), space(q[0], b'\r')),
                space(q[0], 0x0c),
            ),
        );
        let neither = _mm256_cmpeq_epi8(_mm256_or_si256(is[0], ws), zero);
        let four = _mm256_and_si256(
            _mm256_and_si256(is[0], is[1]),
            _mm256_and_si256(is[2], is[3]),
        );
        bad |= _mm256_movemask_epi8(_mm256_or_si256(neither, four));
        mask |= u64::from(_mm256_movemask_epi8(is[0]) as u32) << o;
        let a0 = _mm256_and_si256(d[0], is[0]);
        let a1 = _mm256_and_si256(d[1], is[1]);
        let a2 = _mm256_and_si256(_mm256_and_si256(d[2], is[2]), is[1]);
        let widen = |lo: bool, x: __m256i| {
            if lo {
                _mm256_unpacklo_epi8(x, zero)
            } else {
                _mm256_unpackhi_epi8(x, zero)
            }
        };
        let value = |lo: bool| {
            _mm256_add_epi16(
                _mm256_add_epi16(widen(lo, a0), _mm256_mullo_epi16(widen(lo, a1), ten)),
                _mm256_mullo_epi16(widen(lo, a2), hundred),
            )
        };
        // At most 999, so packing with unsigned saturation clamps to 255.
        let v = _mm256_packus_epi16(value(true), value(false));
        let out = &mut dst[o..o + W];
        // SAFETY: `out` holds 32 bytes; the store has no alignment requirement.
        unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), v) };
    }
    (mask, bad != 0)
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

    /// A small deterministic generator for the randomised cases.
    fn rng(mut seed: u64) -> impl FnMut(u64) -> u64 {
        move |m: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % m
        }
    }

    #[test]
    fn the_fast_path_reads_plain_bins_as_the_general_one_does() {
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
        // Every mix of tokens of one to three digits and runs of whitespace, at lengths that
        // put token ends on every position of a block, with one parser reused throughout.
        let mut rnd = rng(12345);
        let mut parser = BinParser::default();
        for _ in 0..500 {
            let mut text = String::new();
            for _ in 0..rnd(60) {
                for _ in 0..1 + rnd(2) * rnd(3) {
                    text.push([' ', '\t', '\r'][rnd(3) as usize]);
                }
                text.push_str(&rnd(1000).to_string());
            }
            let (mut fast, mut general) = (Vec::new(), Vec::new());
            assert!(parser.parse_plain(text.as_bytes(), &mut fast), "{text:?}");
            assert!(parse_any_bins(&text, &mut general), "{text:?}");
            assert_eq!(fast, general, "{text:?}");
        }
    }

    #[test]
    fn a_block_gives_what_reading_it_byte_by_byte_gives() {
        // Random bytes drawn mostly from digits and whitespace, with every other byte now and
        // then: masks, verdicts and values must agree wherever they fall.
        let mut rnd = rng(777);
        let alphabet = b"0123456789     \t\r\n\x0c";
        for _ in 0..2000 {
            let mut p = b"   ".to_vec();
            for _ in 0..BLOCK {
                let c = if rnd(40) == 0 {
                    rnd(256) as u8
                } else {
                    alphabet[rnd(alphabet.len() as u64) as usize]
                };
                p.push(c);
            }
            p.extend_from_slice(&[b' '; 3]);
            let (mut a, mut b) = (vec![0u8; BLOCK], vec![0u8; BLOCK]);
            assert_eq!(block(&p, 0, &mut a), block_bytewise(&p, 0, &mut b), "{p:?}");
            assert_eq!(a, b, "{p:?}");
        }
    }
}
