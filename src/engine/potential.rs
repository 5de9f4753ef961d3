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
    let du = ua - ub;
    let dv = (va - vb).abs();
    let dv = dv.min(1.0 - dv);
    let d2 = du * du + dv * dv;
    let e = exp_neg(-k * d2);
    if d2 < cutoff2 { e } else { 0.0 }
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
    sp: Vec<f32>,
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

/// Potentials of all points (u, v) for radius r into `out`: Σⱼ exp(−‖xᵢ − xⱼ‖² / (r²/4)).
pub fn potentials(u: &[f64], v: &[f64], radius: f64, s: &mut PotentialScratch, out: &mut Vec<f64>) {
    let n = u.len().min(v.len());
    out.clear();
    out.resize(n, 0.0);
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
    let cell_u = cell.max(span / (MAX_CELLS_PER_AXIS - 1) as f64);
    let nu = ((span / cell_u).floor() as usize + 1).min(MAX_CELLS_PER_AXIS);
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
    s.sp.resize(n + PAD, 0.0);
    let grid = Grid { nu, nv, k, cutoff2 };
    let mut neighbours = std::mem::take(&mut s.neighbours);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe {
                pairs_avx2(
                    &grid,
                    &s.cell_start,
                    &s.su,
                    &s.sv,
                    &mut s.sp,
                    &mut neighbours,
                )
            };
        } else {
            pairs_scalar(
                &grid,
                &s.cell_start,
                &s.su,
                &s.sv,
                &mut s.sp,
                &mut neighbours,
            );
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    pairs_scalar(
        &grid,
        &s.cell_start,
        &s.su,
        &s.sv,
        &mut s.sp,
        &mut neighbours,
    );
    s.neighbours = neighbours;
    for (pos, &i) in s.order.iter().enumerate() {
        out[i as usize] = f64::from(s.sp[pos]);
    }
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
    sp: &mut [f32],
    neighbours: &mut Vec<usize>,
    mut row: impl FnMut(usize, usize, usize, &mut [f32]) -> f32,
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
                sp[a] += 1.0 + acc;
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

/// Sums eight partial lanes in a fixed tree order.
#[inline(always)]
fn reduce(l: [f32; LANES]) -> f32 {
    ((l[0] + l[1]) + (l[2] + l[3])) + ((l[4] + l[5]) + (l[6] + l[7]))
}

/// One point (ua, va) against the run [b0, b1): adds each kernel value to `sp[j]` and returns
/// their sum, kept in eight partial sums by position in the run.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row_scalar(
    g: &Grid,
    su: &[f32],
    sv: &[f32],
    ua: f32,
    va: f32,
    b0: usize,
    b1: usize,
    sp: &mut [f32],
) -> f32 {
    let mut lanes = [0.0f32; LANES];
    for j in b0..b1 {
        let t = kernel(ua, va, su[j], sv[j], g.k, g.cutoff2);
        lanes[(j - b0) % LANES] += t;
        sp[j] += t;
    }
    reduce(lanes)
}

fn pairs_scalar(
    g: &Grid,
    cell_start: &[u32],
    su: &[f32],
    sv: &[f32],
    sp: &mut [f32],
    nb: &mut Vec<usize>,
) {
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sp| {
        row_scalar(g, su, sv, su[a], sv[a], b0, b1, sp)
    });
}

/// The scalar row, eight lanes at a time; lanes past the run's end are masked to +0, which
/// leaves every sum unchanged, so the result equals `row_scalar` bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn row_avx2(
    g: &Grid,
    su: &[f32],
    sv: &[f32],
    ua: f32,
    va: f32,
    b0: usize,
    b1: usize,
    sp: &mut [f32],
) -> f32 {
    use std::arch::x86_64::*;
    let set = _mm256_set1_ps;
    let (vua, vva, one, negk, cut) = (set(ua), set(va), set(1.0), set(-g.k), set(g.cutoff2));
    let sign = set(-0.0);
    let (lo, hi) = (set(-87.0), set(0.0));
    let (log2e, magic, ln2hi, ln2lo) = (set(LOG2E), set(MAGIC), set(LN2_HI), set(LN2_LO));
    let bias = _mm256_set1_epi32(MAGIC.to_bits().wrapping_sub(127) as i32);
    let end = _mm256_set1_epi32(b1 as i32);
    let steps = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let c: [__m256; 7] = POLY.map(|x| _mm256_set1_ps(x));
    let mut acc = _mm256_setzero_ps();
    let mut j = b0;
    // Reads and writes reach j + 7 < b1 + PAD ≤ len, guaranteed by the padding.
    assert!(
        b1 + PAD <= su.len()
            && b1 + PAD <= sv.len()
            && b1 + PAD <= sp.len()
            && b1 < i32::MAX as usize
    );
    while j < b1 {
        // SAFETY: j + 8 ≤ b1 + 7 < len for all three slices (asserted above).
        let (ubv, vbv, pv) = unsafe {
            (
                _mm256_loadu_ps(su.as_ptr().add(j)),
                _mm256_loadu_ps(sv.as_ptr().add(j)),
                _mm256_loadu_ps(sp.as_ptr().add(j)),
            )
        };
        let du = _mm256_sub_ps(vua, ubv);
        let dv = _mm256_andnot_ps(sign, _mm256_sub_ps(vva, vbv));
        let dv = _mm256_min_ps(dv, _mm256_sub_ps(one, dv));
        let d2 = _mm256_add_ps(_mm256_mul_ps(du, du), _mm256_mul_ps(dv, dv));
        let x = _mm256_min_ps(_mm256_max_ps(_mm256_mul_ps(negk, d2), lo), hi);
        let t = _mm256_add_ps(_mm256_mul_ps(x, log2e), magic);
        let kf = _mm256_sub_ps(t, magic);
        let r = _mm256_sub_ps(
            _mm256_sub_ps(x, _mm256_mul_ps(kf, ln2hi)),
            _mm256_mul_ps(kf, ln2lo),
        );
        let r2 = _mm256_mul_ps(r, r);
        let r4 = _mm256_mul_ps(r2, r2);
        let p01 = _mm256_add_ps(c[0], _mm256_mul_ps(c[1], r));
        let p23 = _mm256_add_ps(c[2], _mm256_mul_ps(c[3], r));
        let p45 = _mm256_add_ps(c[4], _mm256_mul_ps(c[5], r));
        let lo_part = _mm256_add_ps(p01, _mm256_mul_ps(r2, p23));
        let hi_part = _mm256_add_ps(p45, _mm256_mul_ps(r2, c[6]));
        let p = _mm256_add_ps(lo_part, _mm256_mul_ps(r4, hi_part));
        let bits = _mm256_slli_epi32(_mm256_sub_epi32(_mm256_castps_si256(t), bias), 23);
        let e = _mm256_mul_ps(p, _mm256_castsi256_ps(bits));
        let idx = _mm256_add_epi32(_mm256_set1_epi32(j as i32), steps);
        let in_run = _mm256_castsi256_ps(_mm256_cmpgt_epi32(end, idx));
        let keep = _mm256_and_ps(_mm256_cmp_ps(d2, cut, _CMP_LT_OQ), in_run);
        let e = _mm256_and_ps(e, keep);
        acc = _mm256_add_ps(acc, e);
        // SAFETY: as above.
        unsafe { _mm256_storeu_ps(sp.as_mut_ptr().add(j), _mm256_add_ps(pv, e)) };
        j += LANES;
    }
    let mut lanes = [0.0f32; LANES];
    // SAFETY: `lanes` holds eight f32.
    unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), acc) };
    reduce(lanes)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pairs_avx2(
    g: &Grid,
    cell_start: &[u32],
    su: &[f32],
    sv: &[f32],
    sp: &mut [f32],
    nb: &mut Vec<usize>,
) {
    // Closures inherit the enclosing function's target features, so the call is safe here.
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sp| {
        row_avx2(g, su, sv, su[a], sv[a], b0, b1, sp)
    });
}

/// Kernel values of one point (ua, va) against the first `n` points: `out[j] = exp(−‖a − xⱼ‖² /
/// (r²/4))`, 0 beyond the cut-off. `u`, `v` and `out` need [`padded`]`(n)` entries, the extra
/// ones set to [`PAD_VALUE`] (u) and 0 (v); eq. 6 uses this to subtract a centre's influence.
pub fn kernel_row(ua: f32, va: f32, u: &[f32], v: &[f32], n: usize, radius: f64, out: &mut [f32]) {
    let (k, cutoff2) = kernel_constants(radius);
    let g = Grid {
        nu: 1,
        nv: 1,
        k,
        cutoff2,
    };
    out.iter_mut().for_each(|x| *x = 0.0);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe { row_avx2(&g, u, v, ua, va, 0, n, out) };
            return;
        }
    }
    row_scalar(&g, u, v, ua, va, 0, n, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist2(u: &[f64], v: &[f64], i: usize, j: usize) -> f64 {
        let du = u[i] - u[j];
        let dv = (v[i] - v[j]).abs();
        let dv = dv.min(1.0 - dv);
        du * du + dv * dv
    }

    pub(super) fn random_points(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut s = seed;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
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
            for (i, got) in out.iter().enumerate() {
                let brute: f64 = (0..u.len()).map(|j| (-k * dist2(&u, &v, i, j)).exp()).sum();
                // Only terms below 1e-6 each may be dropped.
                assert!(
                    (brute - got).abs() < 1e-6 * u.len() as f64 + 1e-5 * brute,
                    "r {radius} i {i}: {brute} vs {got}"
                );
            }
        }
    }

    #[test]
    fn simd_and_scalar_paths_are_bit_identical() {
        let (u, v) = random_points(333, 5);
        let mut s = PotentialScratch::default();
        let mut fast = Vec::new();
        potentials(&u, &v, 0.05, &mut s, &mut fast);
        // Recompute with the scalar walker on the same sorted data.
        let mut sp = vec![0.0f32; s.sp.len()];
        let (k, cutoff2) = kernel_constants(0.05);
        let cell = (KERNEL_FLOOR_EXPONENT * 0.05 * 0.05 / 4.0f64).sqrt() * (1.0 + 1e-6);
        let umin = u.iter().copied().fold(f64::INFINITY, f64::min);
        let umax = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let g = Grid {
            nu: ((umax - umin) / cell).floor() as usize + 1,
            nv: (1.0 / cell).floor() as usize,
            k,
            cutoff2,
        };
        pairs_scalar(&g, &s.cell_start, &s.su, &s.sv, &mut sp, &mut Vec::new());
        for (pos, &i) in s.order.iter().enumerate() {
            assert_eq!(
                f64::from(sp[pos]).to_bits(),
                fast[i as usize].to_bits(),
                "line {i}"
            );
        }
    }
}
