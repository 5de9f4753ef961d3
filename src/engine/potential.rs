//! Eq. 5 of the paper, the potential of every clustered line, computed fast: a uniform grid
//! skips pairs farther apart than 1.86 r (their kernel term is below 1e-6), each remaining pair is
//! evaluated once for both lines, and the kernel runs in single precision eight lanes at a time
//! with AVX2 where the processor has it. Both code paths perform the same IEEE operations in the
//! same order, so the potentials are bit-identical on every x86-64 machine. Single precision is
//! ample: a potential only ranks lines and sets the stopping point, and its relative error stays
//! near 1e-6.

/// Kernel terms below e^−13.8 = 1e-6 are skipped.
pub const KERNEL_FLOOR_EXPONENT: f64 = 13.815_510_557_964_274;

/// e^x for x ≤ 0 in single precision, to about 2e-7 relative: range reduction to 2^k · e^r with
/// |r| ≤ ln2/2 and a degree-6 Taylor polynomial in Estrin's form, branch-free. Inputs below −87
/// give e^−87 ≈ 1.6e-38.
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    let x = x.clamp(-87.0, 0.0);
    let t = x * LOG2E + MAGIC;
    let k = t - MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let r2 = r * r;
    let r4 = r2 * r2;
    let [c0, c1, c2, c3, c4, c5, c6] = POLY;
    let p = ((c0 + c1 * r) + r2 * (c2 + c3 * r)) + r4 * ((c4 + c5 * r) + r2 * c6);
    // 2^k from the integer in t's mantissa: k ≥ −126, so the exponent field stays positive.
    let bits = t.to_bits().wrapping_sub(MAGIC.to_bits().wrapping_sub(127)) << 23;
    p * f32::from_bits(bits)
}

const LOG2E: f32 = std::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// 1.5 × 2^23: adding it rounds to an integer held in the low mantissa bits.
const MAGIC: f32 = 12_582_912.0;
/// Taylor coefficients 1/i! for i = 0…6.
const POLY: [f32; 7] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
];

/// exp(−k‖a − b‖²) on the unit square with the second coordinate circular, 0 beyond the cut-off.
#[inline(always)]
pub fn kernel(ua: f32, va: f32, ub: f32, vb: f32, k: f32, cutoff2: f32) -> f32 {
    let d2 = super::cluster_space::circular_d2_of(ua - ub, va - vb);
    let e = exp_neg(-k * d2);
    if d2 < cutoff2 { e } else { 0.0 }
}

/// Fixed-point units per unit of potential: each kernel term is rounded down to a multiple of
/// 2⁻²⁴ before it is summed, so sums are exact integers that do not depend on the order of
/// summation. That is what lets [`kernel_row_fixed`] update potentials incrementally and still
/// give, bit for bit, what [`potentials`] computes from scratch.
pub const FIXED_ONE: f64 = 16_777_216.0;

/// [`FIXED_ONE`] in single precision (a power of two, so the product is exact).
const FIXED_ONE_F32: f32 = 16_777_216.0;

/// A kernel term in fixed point (at most 2²⁴).
#[inline(always)]
fn quantise(e: f32) -> i64 {
    i64::from((e * FIXED_ONE_F32) as i32)
}

/// A fixed-point potential as a number.
pub fn fixed_to_f64(p: i64) -> f64 {
    p as f64 / FIXED_ONE
}

/// Most grid cells along each axis of the unit square.
const MAX_CELLS_PER_AXIS: usize = 256;

/// Reusable buffers for the grid.
#[derive(Debug, Default, Clone)]
pub struct PotentialScratch {
    cell_of: Vec<u32>,
    order: Vec<u32>,
    cell_start: Vec<u32>,
    fill: Vec<u32>,
    /// Coordinates and potentials in cell order, padded by `PAD` far-away entries.
    su: Vec<f32>,
    sv: Vec<f32>,
    sp: Vec<i64>,
    neighbours: Vec<usize>,
}

/// Lanes per vector, and the padding every coordinate buffer carries past its last point.
const LANES: usize = 8;
const PAD: usize = LANES;

/// Value of the padding entries of a coordinate buffer: far outside the unit square.
pub const PAD_VALUE: f32 = 1e6;

/// Number of entries a buffer for `n` points needs for [`kernel_row`].
pub fn padded(n: usize) -> usize {
    n + PAD
}

/// Kernel parameters for radius r in single precision: (k = 4/r², cut-off distance²).
fn kernel_constants(radius: f64) -> (f32, f32) {
    let k = 4.0 / (radius * radius);
    (k as f32, (KERNEL_FLOOR_EXPONENT / k) as f32)
}

/// Potentials of all points (u, v) for radius r into `out`, in fixed point ([`FIXED_ONE`]):
/// Σⱼ exp(−‖xᵢ − xⱼ‖² / (r²/4)), each term rounded down to the fixed-point grid.
pub fn potentials(u: &[f64], v: &[f64], radius: f64, s: &mut PotentialScratch, out: &mut Vec<i64>) {
    let n = u.len().min(v.len());
    out.clear();
    out.resize(n, 0);
    if n == 0 {
        return;
    }
    let (k, cutoff2) = kernel_constants(radius);
    // Cells a little wider than the cut-off, so rounding to f32 never hides a neighbour; never
    // more than MAX_CELLS_PER_AXIS a side (wider cells only add pairs the cut-off then drops),
    // so a tiny radius costs no more than a coarse grid.
    let cell = (KERNEL_FLOOR_EXPONENT * radius * radius / 4.0).sqrt() * (1.0 + 1e-6);
    let umin = u[..n].iter().copied().fold(f64::INFINITY, f64::min);
    let umax = u[..n].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (umax - umin).max(0.0);
    // A radius so small that the cell rounds to 0 over a span so small that its share rounds
    // to 0 too (ρ normalised by 1e308, a radius of 1e-300) would make the cell count infinite:
    // the count is taken in floating point and capped before it becomes an integer.
    let cell_u = cell.max(span / (MAX_CELLS_PER_AXIS - 1) as f64);
    let cells = (span / cell_u).floor().min((MAX_CELLS_PER_AXIS - 1) as f64);
    let nu = if cells >= 0.0 { cells as usize + 1 } else { 1 };
    let nv = ((1.0 / cell).floor() as usize).clamp(1, MAX_CELLS_PER_AXIS);
    let cu = |x: f64| (((x - umin) / cell_u) as usize).min(nu - 1);
    let cv = |y: f64| ((y * nv as f64) as usize).min(nv - 1);
    // Counting sort by cell.
    s.cell_of.clear();
    s.cell_start.clear();
    s.cell_start.resize(nu * nv + 1, 0);
    for i in 0..n {
        let c = (cu(u[i]) * nv + cv(v[i])) as u32;
        s.cell_of.push(c);
        s.cell_start[c as usize + 1] += 1;
    }
    for c in 0..nu * nv {
        s.cell_start[c + 1] += s.cell_start[c];
    }
    s.order.clear();
    s.order.resize(n, 0);
    s.fill.clear();
    s.fill.extend_from_slice(&s.cell_start[..nu * nv]);
    for i in 0..n {
        let c = s.cell_of[i] as usize;
        s.order[s.fill[c] as usize] = i as u32;
        s.fill[c] += 1;
    }
    s.su.clear();
    s.sv.clear();
    s.su.extend(s.order.iter().map(|&i| u[i as usize] as f32));
    s.sv.extend(s.order.iter().map(|&i| v[i as usize] as f32));
    // Padding far outside the square: reads past a run's end see kernel 0.
    s.su.extend([PAD_VALUE; PAD]);
    s.sv.extend([0.0; PAD]);
    s.sp.clear();
    s.sp.resize(n + PAD, 0);
    let grid = Grid { nu, nv, k, cutoff2 };
    let mut neighbours = std::mem::take(&mut s.neighbours);
    let (cell_start, su, sv) = (&s.cell_start, &s.su, &s.sv);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe { pairs_avx2(&grid, cell_start, su, sv, &mut s.sp, &mut neighbours) };
        } else {
            pairs_scalar(&grid, cell_start, su, sv, &mut s.sp, &mut neighbours);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    pairs_scalar(&grid, cell_start, su, sv, &mut s.sp, &mut neighbours);
    s.neighbours = neighbours;
    for (pos, &i) in s.order.iter().enumerate() {
        out[i as usize] = s.sp[pos];
    }
}

/// Potentials of the first `n` single-precision points `u`, `v` pair by pair, without the grid:
/// cheaper than [`potentials`] for a few hundred points, and the same integers (every pair's
/// term is the same kernel value, and fixed-point sums do not depend on their order). `u` and
/// `v` need [`padded`]`(n)` entries, the extra ones [`PAD_VALUE`] and 0.
pub fn potentials_direct(u: &[f32], v: &[f32], n: usize, radius: f64, out: &mut Vec<i64>) {
    out.clear();
    out.resize(padded(n), 0);
    let (k, cutoff2) = kernel_constants(radius);
    for a in 0..n {
        let acc = fixed_row(k, cutoff2, u, v, u[a], v[a], a + 1, n, out, false);
        out[a] += FIXED_ONE as i64 + acc;
    }
    out.truncate(n);
}

/// Distance beyond which the kernel of radius r is exactly 0 (its cut-off), with a margin for
/// single-precision rounding: points this far apart never interact.
pub fn reach(radius: f64) -> f64 {
    (KERNEL_FLOOR_EXPONENT * radius * radius / 4.0).sqrt() * 1.01 + 1e-6
}

struct Grid {
    nu: usize,
    nv: usize,
    k: f32,
    cutoff2: f32,
}

/// Walks every cell and its higher-numbered non-empty neighbours (each unordered cell pair
/// once; the α circle is deduplicated when it has fewer than three cells) and calls `row` for
/// each line a of the cell against the run [b0, b1) of sorted lines; `row` adds to the run's
/// potentials and returns the sum for a.
#[inline(always)]
fn walk_pairs(
    g: &Grid,
    cell_start: &[u32],
    sp: &mut [i64],
    neighbours: &mut Vec<usize>,
    mut row: impl FnMut(usize, usize, usize, &mut [i64]) -> i64,
) {
    let (nu, nv) = (g.nu, g.nv);
    for iu in 0..nu {
        for iv in 0..nv {
            let c = iu * nv + iv;
            let (a0, a1) = (cell_start[c] as usize, cell_start[c + 1] as usize);
            if a0 == a1 {
                continue;
            }
            neighbours.clear();
            for ju in iu.saturating_sub(1)..=(iu + 1).min(nu - 1) {
                for dv in [nv - 1, 0, 1] {
                    let d = ju * nv + (iv + dv) % nv;
                    if d > c && cell_start[d] < cell_start[d + 1] && !neighbours.contains(&d) {
                        neighbours.push(d);
                    }
                }
            }
            for a in a0..a1 {
                // Within the cell: the line itself (e⁰ = 1) and the lines after it.
                let acc = row(a, a + 1, a1, sp);
                sp[a] += FIXED_ONE as i64 + acc;
            }
            for &d in neighbours.iter() {
                let (b0, b1) = (cell_start[d] as usize, cell_start[d + 1] as usize);
                for a in a0..a1 {
                    let acc = row(a, b0, b1, sp);
                    sp[a] += acc;
                }
            }
        }
    }
}

/// The grid walk with the scalar rows (no AVX2).
fn pairs_scalar(
    g: &Grid,
    cell_start: &[u32],
    su: &[f32],
    sv: &[f32],
    sp: &mut [i64],
    nb: &mut Vec<usize>,
) {
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sp| {
        fixed_row_scalar(g.k, g.cutoff2, su, sv, su[a], sv[a], b0, b1, sp, false)
    });
}

/// The grid walk with the vectorised rows inlined into it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pairs_avx2(
    g: &Grid,
    cell_start: &[u32],
    su: &[f32],
    sv: &[f32],
    sp: &mut [i64],
    nb: &mut Vec<usize>,
) {
    // Closures inherit the enclosing function's target features, so the call is safe here.
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sp| {
        fixed_row_avx2(g.k, g.cutoff2, su, sv, su[a], sv[a], b0, b1, sp, false)
    });
}

/// One point (ua, va) against the run [b0, b1) of `su`/`sv`: adds (or, with `subtract`,
/// removes) each kernel term in fixed point to `sp[j]` and returns their sum. The vectorised
/// path is taken where the processor has AVX2; both give the same integers.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fixed_row(
    k: f32,
    cutoff2: f32,
    su: &[f32],
    sv: &[f32],
    ua: f32,
    va: f32,
    b0: usize,
    b1: usize,
    sp: &mut [i64],
    subtract: bool,
) -> i64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            return unsafe { fixed_row_avx2(k, cutoff2, su, sv, ua, va, b0, b1, sp, subtract) };
        }
    }
    fixed_row_scalar(k, cutoff2, su, sv, ua, va, b0, b1, sp, subtract)
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn fixed_row_scalar(
    k: f32,
    cutoff2: f32,
    su: &[f32],
    sv: &[f32],
    ua: f32,
    va: f32,
    b0: usize,
    b1: usize,
    sp: &mut [i64],
    subtract: bool,
) -> i64 {
    let mut sum = 0i64;
    for j in b0..b1 {
        let q = quantise(kernel(ua, va, su[j], sv[j], k, cutoff2));
        sum += q;
        if subtract {
            sp[j] -= q;
        } else {
            sp[j] += q;
        }
    }
    sum
}

/// The kernel of (ua, va) against eight points, lanes at or past `end` masked to +0: the same
/// IEEE operations as [`kernel`], so the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn kernel8(
    c: &Consts,
    ubv: std::arch::x86_64::__m256,
    vbv: std::arch::x86_64::__m256,
    j: usize,
) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    let du = _mm256_sub_ps(c.ua, ubv);
    let dv = _mm256_andnot_ps(c.sign, _mm256_sub_ps(c.va, vbv));
    let dv = _mm256_min_ps(dv, _mm256_sub_ps(c.one, dv));
    let d2 = _mm256_add_ps(_mm256_mul_ps(du, du), _mm256_mul_ps(dv, dv));
    let x = _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(c.negk, d2), c.lo), c.hi);
    let t = _mm256_add_ps(_mm256_mul_ps(x, c.log2e), c.magic);
    let kf = _mm256_sub_ps(t, c.magic);
    let r = _mm256_sub_ps(
        _mm256_sub_ps(x, _mm256_mul_ps(kf, c.ln2hi)),
        _mm256_mul_ps(kf, c.ln2lo),
    );
    let p = &c.poly;
    let r2 = _mm256_mul_ps(r, r);
    let r4 = _mm256_mul_ps(r2, r2);
    let p01 = _mm256_add_ps(p[0], _mm256_mul_ps(p[1], r));
    let p23 = _mm256_add_ps(p[2], _mm256_mul_ps(p[3], r));
    let p45 = _mm256_add_ps(p[4], _mm256_mul_ps(p[5], r));
    let lo_part = _mm256_add_ps(p01, _mm256_mul_ps(r2, p23));
    let hi_part = _mm256_add_ps(p45, _mm256_mul_ps(r2, p[6]));
    let poly = _mm256_add_ps(lo_part, _mm256_mul_ps(r4, hi_part));
    let bits = _mm256_slli_epi32(_mm256_sub_epi32(_mm256_castps_si256(t), c.bias), 23);
    let e = _mm256_mul_ps(poly, _mm256_castsi256_ps(bits));
    let idx = _mm256_add_epi32(_mm256_set1_epi32(j as i32), c.steps);
    let in_run = _mm256_castsi256_ps(_mm256_cmpgt_epi32(c.end, idx));
    let keep = _mm256_and_ps(_mm256_cmp_ps(d2, c.cut, _CMP_LT_OQ), in_run);
    _mm256_and_ps(e, keep)
}

/// Broadcast constants of one row.
#[cfg(target_arch = "x86_64")]
struct Consts {
    ua: std::arch::x86_64::__m256,
    va: std::arch::x86_64::__m256,
    one: std::arch::x86_64::__m256,
    negk: std::arch::x86_64::__m256,
    cut: std::arch::x86_64::__m256,
    sign: std::arch::x86_64::__m256,
    lo: std::arch::x86_64::__m256,
    hi: std::arch::x86_64::__m256,
    log2e: std::arch::x86_64::__m256,
    magic: std::arch::x86_64::__m256,
    ln2hi: std::arch::x86_64::__m256,
    ln2lo: std::arch::x86_64::__m256,
    bias: std::arch::x86_64::__m256i,
    end: std::arch::x86_64::__m256i,
    steps: std::arch::x86_64::__m256i,
    poly: [std::arch::x86_64::__m256; 7],
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn consts(k: f32, cutoff2: f32, ua: f32, va: f32, b1: usize) -> Consts {
    use std::arch::x86_64::*;
    let set = _mm256_set1_ps;
    Consts {
        ua: set(ua),
        va: set(va),
        one: set(1.0),
        negk: set(-k),
        cut: set(cutoff2),
        sign: set(-0.0),
        lo: set(-87.0),
        hi: set(0.0),
        log2e: set(LOG2E),
        magic: set(MAGIC),
        ln2hi: set(LN2_HI),
        ln2lo: set(LN2_LO),
        bias: _mm256_set1_epi32(MAGIC.to_bits().wrapping_sub(127) as i32),
        end: _mm256_set1_epi32(b1 as i32),
        steps: _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        poly: POLY.map(|x| _mm256_set1_ps(x)),
    }
}

/// [`fixed_row_scalar`] eight lanes at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn fixed_row_avx2(
    k: f32,
    cutoff2: f32,
    su: &[f32],
    sv: &[f32],
    ua: f32,
    va: f32,
    b0: usize,
    b1: usize,
    sp: &mut [i64],
    subtract: bool,
) -> i64 {
    use std::arch::x86_64::*;
    // Reads and writes reach j + 7 < b1 + PAD ≤ len, guaranteed by the padding.
    assert!(
        b1 + PAD <= su.len()
            && b1 + PAD <= sv.len()
            && b1 + PAD <= sp.len()
            && b1 < i32::MAX as usize
    );
    let c = consts(k, cutoff2, ua, va, b1);
    let scale = _mm256_set1_ps(FIXED_ONE_F32);
    let mut acc_lo = _mm256_setzero_si256();
    let mut acc_hi = _mm256_setzero_si256();
    let mut j = b0;
    while j < b1 {
        // SAFETY: j + 8 ≤ b1 + 7 < len for all three slices (asserted above).
        let (ubv, vbv) = unsafe {
            (
                _mm256_loadu_ps(su.as_ptr().add(j)),
                _mm256_loadu_ps(sv.as_ptr().add(j)),
            )
        };
        let e = kernel8(&c, ubv, vbv, j);
        let q = _mm256_cvttps_epi32(_mm256_mul_ps(e, scale));
        let q_lo = _mm256_cvtepi32_epi64(_mm256_castsi256_si128(q));
        let q_hi = _mm256_cvtepi32_epi64(_mm256_extracti128_si256::<1>(q));
        acc_lo = _mm256_add_epi64(acc_lo, q_lo);
        acc_hi = _mm256_add_epi64(acc_hi, q_hi);
        // SAFETY: as above; i64 lanes j..j+8 lie inside `sp`.
        unsafe {
            let p_lo = sp.as_mut_ptr().add(j) as *mut __m256i;
            let p_hi = sp.as_mut_ptr().add(j + 4) as *mut __m256i;
            let (a, b) = (_mm256_loadu_si256(p_lo), _mm256_loadu_si256(p_hi));
            let (a, b) = if subtract {
                (_mm256_sub_epi64(a, q_lo), _mm256_sub_epi64(b, q_hi))
            } else {
                (_mm256_add_epi64(a, q_lo), _mm256_add_epi64(b, q_hi))
            };
            _mm256_storeu_si256(p_lo, a);
            _mm256_storeu_si256(p_hi, b);
        }
        j += LANES;
    }
    let mut lanes = [0i64; 8];
    // SAFETY: `lanes` holds eight i64.
    unsafe {
        _mm256_storeu_si256(lanes.as_mut_ptr() as *mut __m256i, acc_lo);
        _mm256_storeu_si256(lanes.as_mut_ptr().add(4) as *mut __m256i, acc_hi);
    }
    lanes.iter().sum()
}

/// Adds the fixed-point kernel terms of one point (ua, va) against the first `n` points to
/// `out` (or, with `subtract`, removes them) and returns their sum: how a line that joins or
/// leaves the set changes every other line's potential. `u`, `v` and `out` need
/// [`padded`]`(n)` entries, the extra ones of `u`, `v` set to [`PAD_VALUE`] and 0.
#[allow(clippy::too_many_arguments)]
pub fn kernel_row_fixed(
    ua: f32,
    va: f32,
    u: &[f32],
    v: &[f32],
    n: usize,
    radius: f64,
    out: &mut [i64],
    subtract: bool,
) -> i64 {
    let (k, cutoff2) = kernel_constants(radius);
    fixed_row(k, cutoff2, u, v, ua, va, 0, n, out, subtract)
}

/// [`kernel_row_fixed`] for several points at once (one feature check, the constants shared):
/// removes the rows of the first `leaving` points from `out`, adds those of the others, and
/// appends each row's sum to `sums`.
#[allow(clippy::too_many_arguments)]
pub fn kernel_rows_fixed(
    rows: &[(f32, f32)],
    leaving: usize,
    u: &[f32],
    v: &[f32],
    n: usize,
    radius: f64,
    out: &mut [i64],
    sums: &mut Vec<i64>,
) {
    let (k, cutoff2) = kernel_constants(radius);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe { rows_avx2(k, cutoff2, rows, leaving, u, v, n, out, sums) };
            return;
        }
    }
    for (i, &(ua, va)) in rows.iter().enumerate() {
        let subtract = i < leaving;
        sums.push(fixed_row_scalar(
            k, cutoff2, u, v, ua, va, 0, n, out, subtract,
        ));
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn rows_avx2(
    k: f32,
    cutoff2: f32,
    rows: &[(f32, f32)],
    leaving: usize,
    u: &[f32],
    v: &[f32],
    n: usize,
    out: &mut [i64],
    sums: &mut Vec<i64>,
) {
    for (i, &(ua, va)) in rows.iter().enumerate() {
        let subtract = i < leaving;
        sums.push(fixed_row_avx2(
            k, cutoff2, u, v, ua, va, 0, n, out, subtract,
        ));
    }
}

/// Kernel values of one point (ua, va) against the first `n` points: `out[j] = exp(−‖a − xⱼ‖² /
/// (r²/4))`, 0 beyond the cut-off. `u`, `v` and `out` need [`padded`]`(n)` entries, the extra
/// ones set to [`PAD_VALUE`] (u) and 0 (v); eq. 6 uses this to subtract a centre's influence.
pub fn kernel_row(ua: f32, va: f32, u: &[f32], v: &[f32], n: usize, radius: f64, out: &mut [f32]) {
    let (k, cutoff2) = kernel_constants(radius);
    out.iter_mut().for_each(|x| *x = 0.0);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe { kernel_row_avx2(k, cutoff2, u, v, ua, va, n, out) };
            return;
        }
    }
    for j in 0..n {
        out[j] = kernel(ua, va, u[j], v[j], k, cutoff2);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn kernel_row_avx2(
    k: f32,
    cutoff2: f32,
    u: &[f32],
    v: &[f32],
    ua: f32,
    va: f32,
    n: usize,
    out: &mut [f32],
) {
    use std::arch::x86_64::*;
    assert!(n + PAD <= u.len() && n + PAD <= v.len() && n + PAD <= out.len());
    assert!(n < i32::MAX as usize);
    let c = consts(k, cutoff2, ua, va, n);
    let mut j = 0;
    while j < n {
        // SAFETY: j + 8 ≤ n + 7 < len for all three slices (asserted above).
        unsafe {
            let e = kernel8(
                &c,
                _mm256_loadu_ps(u.as_ptr().add(j)),
                _mm256_loadu_ps(v.as_ptr().add(j)),
                j,
            );
            _mm256_storeu_ps(out.as_mut_ptr().add(j), e);
        }
        j += LANES;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vanishing_radius_over_a_vanishing_span_makes_a_grid_of_one_cell_not_a_crash() {
        // ρ normalised by 1e308: lines a few millimetres apart differ by a subnormal amount.
        let u = [0.0, 5e-323, 1e-323, 0.0];
        let v = [0.1, 0.1, 0.2, 0.9];
        let mut out = Vec::new();
        for radius in [1e-300, 1e-200, f64::MIN_POSITIVE] {
            potentials(&u, &v, radius, &mut PotentialScratch::default(), &mut out);
            assert_eq!(out.len(), 4, "radius {radius}");
        }
    }

    fn dist2(u: &[f64], v: &[f64], i: usize, j: usize) -> f64 {
        let du = u[i] - u[j];
        let dv = (v[i] - v[j]).abs();
        let dv = dv.min(1.0 - dv);
        du * du + dv * dv
    }

    pub(super) fn random_points(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut r = crate::engine::test_rng::uniform(seed);
        let mut u = Vec::new();
        let mut v = Vec::new();
        for i in 0..n {
            // Half spread over the square, half in two tight blobs (one across v = 0).
            let (a, b) = match i % 4 {
                0 | 1 => (r(), r()),
                2 => (0.3 + 0.01 * r(), 0.995 + 0.01 * r()),
                _ => (0.7 + 0.02 * r(), 0.5 + 0.02 * r()),
            };
            u.push(a);
            v.push(b % 1.0);
        }
        (u, v)
    }

    #[test]
    fn fast_exp_matches_std() {
        let mut x = 0.0f32;
        while x > -80.0 {
            let (a, b) = (f64::from(exp_neg(x)), f64::from(x).exp());
            assert!((a - b).abs() <= 3e-7 * b, "{x}: {a} vs {b}");
            x -= 0.0137;
        }
        assert!(exp_neg(-1000.0) < 1e-37);
        assert_eq!(exp_neg(0.0), 1.0);
    }

    #[test]
    fn grid_potentials_equal_brute_force() {
        let (u, v) = random_points(500, 3);
        let mut s = PotentialScratch::default();
        let mut out = Vec::new();
        for radius in [0.02, 0.05, 0.2, 0.9] {
            potentials(&u, &v, radius, &mut s, &mut out);
            let k = 4.0 / (radius * radius);
            for (i, &got) in out.iter().enumerate() {
                let got = fixed_to_f64(got);
                let brute: f64 = (0..u.len()).map(|j| (-k * dist2(&u, &v, i, j)).exp()).sum();
                // Only terms below 1e-6 each may be dropped, and each is rounded down by < 2⁻²⁴.
                assert!(
                    (brute - got).abs() < 1e-6 * u.len() as f64 + 1e-5 * brute,
                    "r {radius} i {i}: {brute} vs {got}"
                );
            }
        }
    }

    /// The single-precision coordinates the kernels see, padded.
    fn singles(u: &[f64], v: &[f64]) -> (Vec<f32>, Vec<f32>) {
        let mut uf: Vec<f32> = u.iter().map(|&x| x as f32).collect();
        let mut vf: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        uf.resize(padded(u.len()), PAD_VALUE);
        vf.resize(padded(v.len()), 0.0);
        (uf, vf)
    }

    #[test]
    fn the_grid_drops_only_zero_terms_and_both_code_paths_agree_exactly() {
        let (u, v) = random_points(333, 5);
        let (uf, vf) = singles(&u, &v);
        let mut s = PotentialScratch::default();
        let mut fast = Vec::new();
        for radius in [0.01, 0.05, 0.3] {
            potentials(&u, &v, radius, &mut s, &mut fast);
            let (k, cutoff2) = kernel_constants(radius);
            for i in 0..u.len() {
                // Every pair, scalar, in fixed point: the grid may skip only terms that are 0.
                let mut sink = vec![0i64; padded(u.len())];
                let brute = fixed_row_scalar(
                    k,
                    cutoff2,
                    &uf,
                    &vf,
                    uf[i],
                    vf[i],
                    0,
                    u.len(),
                    &mut sink,
                    false,
                );
                assert_eq!(brute, fast[i], "r {radius} line {i}");
                let mut out = vec![0i64; padded(u.len())];
                let row =
                    kernel_row_fixed(uf[i], vf[i], &uf, &vf, u.len(), radius, &mut out, false);
                assert_eq!(row, brute, "r {radius} line {i}: vectorised row");
                assert_eq!(out, sink, "r {radius} line {i}: vectorised terms");
            }
        }
    }

    #[test]
    fn adding_and_removing_rows_updates_potentials_exactly() {
        // Potentials of a set, then points removed and others added row by row, equal the
        // potentials of the new set computed from scratch, to the last unit.
        let (u, v) = random_points(300, 9);
        let (keep, gone) = (0..250, 250..300);
        let (nu, nv) = random_points(40, 11);
        let mut s = PotentialScratch::default();
        let mut before = Vec::new();
        potentials(&u, &v, 0.05, &mut s, &mut before);
        let mut cu: Vec<f64> = u[keep.clone()].to_vec();
        let mut cv: Vec<f64> = v[keep.clone()].to_vec();
        cu.extend(&nu);
        cv.extend(&nv);
        let (cuf, cvf) = singles(&cu, &cv);
        let (uf, vf) = singles(&u, &v);
        let n = cu.len();
        let mut p = vec![0i64; padded(n)];
        p[..250].copy_from_slice(&before[..250]);
        for r in gone {
            kernel_row_fixed(uf[r], vf[r], &cuf, &cvf, n, 0.05, &mut p, true);
        }
        let mut own = Vec::new();
        for a in 250..n {
            own.push(kernel_row_fixed(
                cuf[a], cvf[a], &cuf, &cvf, n, 0.05, &mut p, false,
            ));
        }
        p[250..n].copy_from_slice(&own);
        let mut fresh = Vec::new();
        potentials(&cu, &cv, 0.05, &mut s, &mut fresh);
        assert_eq!(&p[..n], &fresh[..]);
    }
}
