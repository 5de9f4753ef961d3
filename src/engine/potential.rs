//! Eq. 5 of the paper, the potential of every clustered line, computed fast: a uniform grid
//! skips pairs farther apart than 1.86 r (their kernel term is below 1e-6), each remaining pair is
//! evaluated once for both lines, and the kernel runs four lanes at a time with AVX2 where the
//! processor has it. Both code paths perform the same IEEE operations in the same order, so the
//! potentials are bit-identical on every x86-64 machine.

/// Kernel terms below e^−13.8 = 1e-6 are skipped.
pub const KERNEL_FLOOR_EXPONENT: f64 = 13.815_510_557_964_274;

/// e^x for x ≤ 0, to about 1e-8 relative: range reduction to 2^k · e^r with |r| ≤ ln2/2 and a
/// degree-7 Taylor polynomial in Estrin's form (short dependency chains), branch-free. Inputs
/// below −700 give ≈ 0.
#[inline(always)]
pub fn exp_neg(x: f64) -> f64 {
    let x = x.clamp(-700.0, 0.0);
    let t = x * LOG2E + MAGIC;
    let k = t - MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let r2 = r * r;
    let r4 = r2 * r2;
    let [c0, c1, c2, c3, c4, c5, c6, c7] = POLY;
    let p = ((c0 + c1 * r) + r2 * (c2 + c3 * r)) + r4 * ((c4 + c5 * r) + r2 * (c6 + c7 * r));
    // 2^k from the integer in t's mantissa: k ≥ −1010, so the exponent field stays positive.
    let bits = t.to_bits().wrapping_sub(MAGIC.to_bits().wrapping_sub(1023)) << 52;
    p * f64::from_bits(bits)
}

const LOG2E: f64 = std::f64::consts::LOG2_E;
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 × 2^52: adding it rounds to an integer held in the low mantissa bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;
/// Taylor coefficients 1/i! for i = 0…7.
const POLY: [f64; 8] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
];

/// exp(−k‖a − b‖²) on the unit square with the second coordinate circular, 0 beyond the cut-off.
#[inline(always)]
pub fn kernel(ua: f64, va: f64, ub: f64, vb: f64, k: f64, cutoff2: f64) -> f64 {
    let du = ua - ub;
    let dv = (va - vb).abs();
    let dv = dv.min(1.0 - dv);
    let d2 = du * du + dv * dv;
    let e = exp_neg(-k * d2);
    if d2 < cutoff2 { e } else { 0.0 }
}

/// Reusable buffers for the grid.
#[derive(Debug, Default, Clone)]
pub struct PotentialScratch {
    cell_of: Vec<u32>,
    order: Vec<u32>,
    cell_start: Vec<u32>,
    fill: Vec<u32>,
    /// Coordinates and potentials in cell order, padded by `PAD` far-away entries.
    su: Vec<f64>,
    sv: Vec<f64>,
    sp: Vec<f64>,
    neighbours: Vec<usize>,
}

const PAD: usize = 4;

/// Potentials of all points (u, v) for radius r into `out`: Σⱼ exp(−‖xᵢ − xⱼ‖² / (r²/4)).
pub fn potentials(u: &[f64], v: &[f64], radius: f64, s: &mut PotentialScratch, out: &mut Vec<f64>) {
    let n = u.len().min(v.len());
    out.clear();
    out.resize(n, 0.0);
    if n == 0 {
        return;
    }
    let k = 4.0 / (radius * radius);
    let cutoff2 = KERNEL_FLOOR_EXPONENT / k;
    let cell = cutoff2.sqrt();
    let umin = u[..n].iter().copied().fold(f64::INFINITY, f64::min);
    let umax = u[..n].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let nu = (((umax - umin) / cell).floor() as usize + 1).min(4096);
    let nv = ((1.0 / cell).floor() as usize).clamp(1, 4096);
    let cu = |x: f64| (((x - umin) / cell) as usize).min(nu - 1);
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
    s.su.extend(s.order.iter().map(|&i| u[i as usize]));
    s.sv.extend(s.order.iter().map(|&i| v[i as usize]));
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
        out[i as usize] = s.sp[pos];
    }
}

struct Grid {
    nu: usize,
    nv: usize,
    k: f64,
    cutoff2: f64,
}

/// Walks every cell and its higher-numbered neighbours (each unordered cell pair once; the
/// α circle is deduplicated when it has fewer than three cells) and calls `row` for each line a
/// of the cell against the run [b0, b1) of sorted lines; `row` adds to the run's potentials and
/// returns the sum for a; with `scatter` false it only returns the sum.
#[inline(always)]
fn walk_pairs(
    g: &Grid,
    cell_start: &[u32],
    sp: &mut [f64],
    neighbours: &mut Vec<usize>,
    mut row: impl FnMut(usize, usize, usize, bool, &mut [f64]) -> f64,
) {
    let (nu, nv) = (g.nu, g.nv);
    for iu in 0..nu {
        for iv in 0..nv {
            let c = iu * nv + iv;
            let (a0, a1) = (cell_start[c] as usize, cell_start[c + 1] as usize);
            if a0 == a1 {
                continue;
            }
            // Non-empty neighbour cells only: an empty run would cost a call for nothing.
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
                let acc = row(a, a + 1, a1, true, sp);
                sp[a] += 1.0 + acc;
            }
            for &d in neighbours.iter() {
                let (b0, b1) = (cell_start[d] as usize, cell_start[d + 1] as usize);
                for a in a0..a1 {
                    let acc = row(a, b0, b1, true, sp);
                    sp[a] += acc;
                }
            }
        }
    }
}

/// One line against a run, four partial sums by position in the run.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_scalar(
    g: &Grid,
    su: &[f64],
    sv: &[f64],
    ua: f64,
    va: f64,
    b0: usize,
    b1: usize,
    scatter: bool,
    sp: &mut [f64],
) -> f64 {
    let mut lanes = [0.0f64; 4];
    for j in b0..b1 {
        let t = kernel(ua, va, su[j], sv[j], g.k, g.cutoff2);
        lanes[(j - b0) % 4] += t;
        if scatter {
            sp[j] += t;
        }
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

fn pairs_scalar(
    g: &Grid,
    cell_start: &[u32],
    su: &[f64],
    sv: &[f64],
    sp: &mut [f64],
    nb: &mut Vec<usize>,
) {
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sc, sp| {
        row_scalar(g, su, sv, su[a], sv[a], b0, b1, sc, sp)
    });
}

/// The scalar row, four lanes at a time; lanes past the run's end are masked to +0, which
/// leaves every sum unchanged, so the result equals `row_scalar` bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(clippy::too_many_arguments)]
fn row_avx2(
    g: &Grid,
    su: &[f64],
    sv: &[f64],
    ua: f64,
    va: f64,
    b0: usize,
    b1: usize,
    scatter: bool,
    sp: &mut [f64],
) -> f64 {
    use std::arch::x86_64::*;
    let set = _mm256_set1_pd;
    let (vua, vva, one, negk, cut) = (set(ua), set(va), set(1.0), set(-g.k), set(g.cutoff2));
    let sign = set(-0.0);
    let (lo, hi) = (set(-700.0), set(0.0));
    let (log2e, magic, ln2hi, ln2lo) = (set(LOG2E), set(MAGIC), set(LN2_HI), set(LN2_LO));
    let bias = _mm256_set1_epi64x(MAGIC.to_bits().wrapping_sub(1023) as i64);
    let end = set(b1 as f64);
    let steps = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
    let mut acc = _mm256_setzero_pd();
    let mut j = b0;
    // Reads and writes up to j + 3 < b1 + PAD ≤ len, guaranteed by the padding.
    assert!(b1 + PAD <= su.len() && b1 + PAD <= sv.len() && b1 + PAD <= sp.len());
    while j < b1 {
        // SAFETY: j + 4 ≤ b1 + 3 < len for all three slices (asserted above).
        let (ubv, vbv) = unsafe {
            (
                _mm256_loadu_pd(su.as_ptr().add(j)),
                _mm256_loadu_pd(sv.as_ptr().add(j)),
            )
        };
        let du = _mm256_sub_pd(vua, ubv);
        let dv = _mm256_andnot_pd(sign, _mm256_sub_pd(vva, vbv));
        let dv = _mm256_min_pd(dv, _mm256_sub_pd(one, dv));
        let d2 = _mm256_add_pd(_mm256_mul_pd(du, du), _mm256_mul_pd(dv, dv));
        let x = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(negk, d2), lo), hi);
        let t = _mm256_add_pd(_mm256_mul_pd(x, log2e), magic);
        let kf = _mm256_sub_pd(t, magic);
        let r = _mm256_sub_pd(
            _mm256_sub_pd(x, _mm256_mul_pd(kf, ln2hi)),
            _mm256_mul_pd(kf, ln2lo),
        );
        let (add, mul) = (|a, b| _mm256_add_pd(a, b), |a, b| _mm256_mul_pd(a, b));
        let r2 = mul(r, r);
        let r4 = mul(r2, r2);
        let c = |i: usize| set(POLY[i]);
        let p = add(
            add(add(c(0), mul(c(1), r)), mul(r2, add(c(2), mul(c(3), r)))),
            mul(
                r4,
                add(add(c(4), mul(c(5), r)), mul(r2, add(c(6), mul(c(7), r)))),
            ),
        );
        let bits = _mm256_slli_epi64(_mm256_sub_epi64(_mm256_castpd_si256(t), bias), 52);
        let e = _mm256_mul_pd(p, _mm256_castsi256_pd(bits));
        let idx = _mm256_add_pd(set(j as f64), steps);
        let keep = _mm256_and_pd(
            _mm256_cmp_pd(d2, cut, _CMP_LT_OQ),
            _mm256_cmp_pd(idx, end, _CMP_LT_OQ),
        );
        let e = _mm256_and_pd(e, keep);
        acc = _mm256_add_pd(acc, e);
        if scatter {
            // SAFETY: as above.
            unsafe {
                let pv = _mm256_loadu_pd(sp.as_ptr().add(j));
                _mm256_storeu_pd(sp.as_mut_ptr().add(j), _mm256_add_pd(pv, e))
            };
        }
        j += 4;
    }
    let mut lanes = [0.0f64; 4];
    // SAFETY: `lanes` holds four f64.
    unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), acc) };
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pairs_avx2(
    g: &Grid,
    cell_start: &[u32],
    su: &[f64],
    sv: &[f64],
    sp: &mut [f64],
    nb: &mut Vec<usize>,
) {
    // Closures inherit the enclosing function's target features, so the call is safe here.
    walk_pairs(g, cell_start, sp, nb, |a, b0, b1, sc, sp| {
        row_avx2(g, su, sv, su[a], sv[a], b0, b1, sc, sp)
    });
}

/// Kernel values of one point (ua, va) against all points: `out[j] = exp(−‖a − xⱼ‖²/(r²/4))`, 0
/// beyond the cut-off. `u`, `v` and `out` need `PAD` entries beyond the `n` points (see
/// [`padded`]); eq. 6 uses this to subtract a centre's influence.
pub fn kernel_row(ua: f64, va: f64, u: &[f64], v: &[f64], n: usize, radius: f64, out: &mut [f64]) {
    let k = 4.0 / (radius * radius);
    let g = Grid {
        nu: 1,
        nv: 1,
        k,
        cutoff2: KERNEL_FLOOR_EXPONENT / k,
    };
    out.iter_mut().for_each(|x| *x = 0.0);
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 was detected at run time just above.
            unsafe { row_avx2(&g, u, v, ua, va, 0, n, true, out) };
            return;
        }
    }
    row_scalar(&g, u, v, ua, va, 0, n, true, out);
}

/// Number of entries a buffer for `n` points needs for [`kernel_row`].
pub fn padded(n: usize) -> usize {
    n + PAD
}

/// Value of the padding entries of a coordinate buffer: far outside the unit square.
pub const PAD_VALUE: f64 = 1e6;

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
        let mut x = 0.0;
        while x > -50.0 {
            let (a, b) = (exp_neg(x), x.exp());
            assert!((a - b).abs() <= 1e-8 * b, "{x}: {a} vs {b}");
            x -= 0.0137;
        }
        assert!(exp_neg(-1000.0) < 1e-300);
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
                    (brute - got).abs() < 1e-6 * u.len() as f64 + 1e-9 * brute,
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
        let mut sp = vec![0.0; s.sp.len()];
        let k = 4.0 / (0.05f64 * 0.05);
        let cutoff2 = KERNEL_FLOOR_EXPONENT / k;
        let cell = cutoff2.sqrt();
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
            assert_eq!(sp[pos].to_bits(), fast[i as usize].to_bits(), "line {i}");
        }
    }
}
