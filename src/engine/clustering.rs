//! Stage 5 — subtractive clustering of the accepted window lines (section 6, Algorithm 3, after
//! Chiu). Each line (ρ, α) becomes a point of the unit square: ρ scaled into [0, 1] and α as
//! α/360° on a circle, so lines whose normals point either side of north stay together.
//!
//! Potentials are sums of exp(−‖xᵢ − xⱼ‖² / (r²/4)) (eq. 5), computed by [`super::potential`].

use super::cluster_groups::GroupScratch;
pub use super::cluster_space::Cluster;
use super::cluster_space::{
    Normalised, chiu_accepts, chiu_stops, circular_d2, circular_d2_of, diff,
};
use super::line_fit::Line;
use super::max_tree::MaxTree;
use super::params::{ClusterMethod, ClusterParams};
use super::potential::{self, PotentialScratch};

/// Reusable buffers for clustering, and the potentials of the previous call: when most lines
/// are the same as last time (a new ping refits a few windows), only the rows of the lines that
/// left or joined are evaluated. Potentials are exact fixed-point sums, so the result is the same
/// bits as computing them afresh ([`potential::FIXED_ONE`]).
#[derive(Debug, Default, Clone)]
pub struct ClusterScratch {
    u: Vec<f64>,
    v: Vec<f64>,
    /// ρ offset and scale of the normalisation in force.
    lo: f64,
    span: f64,
    potential: Vec<f64>,
    grid: PotentialScratch,
    /// Single-precision copies of u and v, padded for the vectorised kernel rows.
    uf: Vec<f32>,
    vf: Vec<f32>,
    row: Vec<f32>,
    tree: MaxTree,
    /// Fixed-point potentials of the current lines.
    fixed: Vec<i64>,
    memo: Memo,
    /// Per current line, the previous line it equals (`u32::MAX`: new).
    matched: Vec<u32>,
    removed: Vec<usize>,
    /// Full potentials of the new lines, written once every row has been added.
    own: Vec<i64>,
    best_d2: Vec<f64>,
    best_k: Vec<u32>,
    /// Member lists of the previous call's clusters, kept for their allocations.
    member_pool: Vec<Vec<usize>>,
    /// Whether the last call updated the previous potentials (for tests and benchmarks).
    updated: bool,
    /// Chiu's clustering group by group, with the previous call's groups.
    groups: GroupScratch,
}

/// What the previous call's potentials were computed from.
#[derive(Debug, Default, Clone)]
struct Memo {
    valid: bool,
    lines: Vec<Line>,
    uf: Vec<f32>,
    vf: Vec<f32>,
    fixed: Vec<i64>,
    /// (lo, span, radius) bits.
    key: (u64, u64, u64),
}

/// Most lines that may change for the incremental update to be used; beyond it the grid
/// computes every potential afresh (cheaper when most rows would be evaluated anyway).
fn incremental_limit(n: usize) -> usize {
    n / 4
}

/// Clusters `lines`; `labels[i]` receives the index in `out` of line i's cluster, or `None` for
/// a line no cluster took in. Both outputs are cleared first.
pub fn cluster(
    lines: &[Line],
    p: &ClusterParams,
    s: &mut ClusterScratch,
    out: &mut Vec<Cluster>,
    labels: &mut Vec<Option<usize>>,
) {
    s.member_pool.extend(out.drain(..).map(|c| c.members));
    // Only Chiu's clusters draw from the pool; it never holds more than one call's lists.
    s.member_pool.truncate(out.capacity().max(64));
    labels.clear();
    labels.resize(lines.len(), None);
    if lines.is_empty() {
        return;
    }
    normalise(lines, p.rho_scale_m, s);
    match p.method {
        ClusterMethod::Growing => growing(lines, p, s, out, labels),
        ClusterMethod::Chiu => {
            let normalised = Normalised {
                lines,
                u: &s.u,
                v: &s.v,
                lo: s.lo,
                span: s.span,
            };
            let grouped = s
                .groups
                .chiu(&normalised, p, &mut s.member_pool, out, labels);
            if !grouped {
                chiu(lines, p, s, out, labels);
            }
        }
    }
}

/// [`circular_d2`] over the scratch's normalised lines.
#[inline]
fn dist2(s: &ClusterScratch, i: usize, j: usize) -> f64 {
    circular_d2(&s.u, &s.v, i, j)
}

fn normalise(lines: &[Line], rho_scale: Option<f64>, s: &mut ClusterScratch) {
    s.u.clear();
    s.v.clear();
    let (lo, span) = match rho_scale {
        Some(scale) => (0.0, scale),
        None => {
            // ρ is never NaN (fits give finite lines), so plain comparisons find the range.
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for l in lines {
                lo = if l.rho_m < lo { l.rho_m } else { lo };
                hi = if l.rho_m > hi { l.rho_m } else { hi };
            }
            (lo, if hi - lo > 1e-9 { hi - lo } else { 1.0 })
        }
    };
    s.lo = lo;
    s.span = span;
    s.u.extend(lines.iter().map(|l| (l.rho_m - lo) / span));
    s.v.extend(lines.iter().map(|l| l.alpha_deg / 360.0));
    s.uf.clear();
    s.vf.clear();
    s.uf.extend(s.u.iter().map(|&x| x as f32));
    s.vf.extend(s.v.iter().map(|&x| x as f32));
    // Padding for the vectorised kernel rows; never counted as lines.
    s.uf.resize(potential::padded(lines.len()), potential::PAD_VALUE);
    s.vf.resize(potential::padded(lines.len()), 0.0);
}

/// Eq. 5 for every line: from the previous call's potentials when the normalisation and the
/// radius are unchanged and few lines differ, else afresh.
fn initial_potentials(lines: &[Line], s: &mut ClusterScratch, radius: f64) {
    let n = lines.len();
    let key = (s.lo.to_bits(), s.span.to_bits(), radius.to_bits());
    let mut incremental = false;
    if s.memo.valid && s.memo.key == key {
        diff(&s.memo.lines, lines, &mut s.matched, &mut s.removed);
        let added = s.matched.iter().filter(|&&m| m == u32::MAX).count();
        incremental = added + s.removed.len() <= incremental_limit(n);
    }
    s.updated = incremental;
    if incremental {
        s.fixed.clear();
        s.fixed.resize(potential::padded(n), 0);
        for (i, &m) in s.matched.iter().enumerate() {
            if m != u32::MAX {
                s.fixed[i] = s.memo.fixed[m as usize];
            }
        }
        for &r in &s.removed {
            let (ua, va) = (s.memo.uf[r], s.memo.vf[r]);
            potential::kernel_row_fixed(ua, va, &s.uf, &s.vf, n, radius, &mut s.fixed, true);
        }
        // New lines: their rows change everyone else's potential, and their own potential is
        // the full sum of their row (written once every row has been added).
        s.own.clear();
        for i in 0..n {
            if s.matched[i] == u32::MAX {
                let p = potential::kernel_row_fixed(
                    s.uf[i],
                    s.vf[i],
                    &s.uf,
                    &s.vf,
                    n,
                    radius,
                    &mut s.fixed,
                    false,
                );
                s.own.push(p);
            }
        }
        let new_lines = (0..n).filter(|&i| s.matched[i] == u32::MAX);
        for (i, &p) in new_lines.zip(&s.own) {
            s.fixed[i] = p;
        }
        s.fixed.truncate(n);
    } else {
        potential::potentials(&s.u, &s.v, radius, &mut s.grid, &mut s.fixed);
    }
    s.potential.clear();
    s.potential
        .extend(s.fixed.iter().map(|&p| potential::fixed_to_f64(p)));
    // Remember this call for the next.
    let memo = &mut s.memo;
    memo.valid = true;
    memo.key = key;
    memo.lines.clear();
    memo.lines.extend_from_slice(lines);
    memo.uf.clear();
    memo.uf.extend_from_slice(&s.uf);
    memo.vf.clear();
    memo.vf.extend_from_slice(&s.vf);
    memo.fixed.clear();
    memo.fixed.extend_from_slice(&s.fixed);
}

/// The first and last line a centre's subtraction reached, if any.
type Reach = Option<(usize, usize)>;

/// Eq. 6: removes the chosen centre's influence with kernel radius `radius`. Returns the first
/// and last line it reached (kernel above 0); the others keep their potentials bit for bit.
fn subtract(s: &mut ClusterScratch, center: usize, center_potential: f64, radius: f64) -> Reach {
    let n = s.potential.len();
    s.row.resize(potential::padded(n), 0.0);
    potential::kernel_row(
        s.uf[center],
        s.vf[center],
        &s.uf,
        &s.vf,
        n,
        radius,
        &mut s.row,
    );
    for (p, &k) in s.potential.iter_mut().zip(&s.row) {
        *p -= center_potential * f64::from(k);
    }
    let row = &s.row[..n];
    let first = row.iter().position(|&k| k != 0.0)?;
    let last = row.iter().rposition(|&k| k != 0.0)?;
    Some((first, last))
}

/// Index of the largest potential (first one on ties, for determinism).
fn argmax(pot: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in pot.iter().enumerate() {
        if v > pot[best] {
            best = i;
        }
    }
    best
}

/// Labels every unlabelled line within `radius` of the centre and records the cluster; a
/// cluster that takes in no line (its centre already belongs to another) is not recorded.
fn take_members(
    lines: &[Line],
    s: &ClusterScratch,
    center: usize,
    radius: f64,
    out: &mut Vec<Cluster>,
    labels: &mut [Option<usize>],
) {
    let r2 = radius * radius;
    let id = out.len();
    let members: Vec<usize> = (0..lines.len())
        .filter(|&i| labels[i].is_none() && dist2(s, i, center) <= r2)
        .collect();
    if members.is_empty() {
        return;
    }
    for &i in &members {
        labels[i] = Some(id);
    }
    out.push(Cluster {
        center,
        center_line: lines[center],
        potential: s.potential[center],
        radius,
        members,
    });
}

/// Algorithm 3 as intended: the maximum potential is searched afresh each round; the radius
/// grows by `radius_growth` after each centre and is used both for eq. 6 and for membership;
/// a line keeps the first cluster that takes it in; the round whose best potential falls to
/// `stop_ratio` of the first is not turned into a cluster.
fn growing(
    lines: &[Line],
    p: &ClusterParams,
    s: &mut ClusterScratch,
    out: &mut Vec<Cluster>,
    labels: &mut [Option<usize>],
) {
    let mut radius = p.start_radius;
    initial_potentials(lines, s, radius);
    let mut c = argmax(&s.potential);
    let first = s.potential[c];
    if first <= 0.0 {
        return;
    }
    take_members(lines, s, c, radius, out, labels);
    for _ in 1..p.max_clusters {
        let prev = s.potential[c];
        radius *= p.radius_growth;
        subtract(s, c, prev, radius);
        // A centre is never chosen again, whatever its kernel gave itself.
        s.potential[c] = 0.0;
        c = argmax(&s.potential);
        if s.potential[c] <= first * p.stop_ratio || s.potential[c] < p.min_potential {
            break;
        }
        take_members(lines, s, c, radius, out, labels);
    }
}

/// Chiu's classic subtractive clustering: fixed radius rₐ, subtraction radius squash × rₐ,
/// accept above `chiu_accept` of the first potential, stop below `chiu_reject`, and in between
/// accept only a candidate far enough from existing centres (d_min/rₐ + P/P₁ ≥ 1). Each line
/// joins the nearest centre within the subtraction radius.
fn chiu(
    lines: &[Line],
    p: &ClusterParams,
    s: &mut ClusterScratch,
    out: &mut Vec<Cluster>,
    labels: &mut [Option<usize>],
) {
    let ra = p.chiu_radius;
    let rb = ra * p.chiu_squash;
    initial_potentials(lines, s, ra);
    // The candidate each round is the largest potential (first on ties): a rejected candidate
    // changes only its own potential, so the tree finds the next one in O(log n).
    s.tree.rebuild(&s.potential);
    let Some(top) = s.tree.best() else {
        return;
    };
    let first = s.potential[top];
    if first <= 0.0 {
        return;
    }
    let mut centers: Vec<(usize, f64, Reach)> = Vec::new();
    let mut tries = 0;
    while centers.len() < p.max_clusters && tries <= lines.len() {
        tries += 1;
        let Some(c) = s.tree.best() else {
            break;
        };
        let pc = s.potential[c];
        if chiu_stops(pc, first, p) {
            break;
        }
        let dmin = || {
            centers
                .iter()
                .map(|&(j, _, _)| dist2(s, c, j).sqrt())
                .fold(f64::INFINITY, f64::min)
        };
        let accept = chiu_accepts(pc, first, dmin, p);
        if accept {
            let reach = subtract(s, c, pc, rb);
            if let Some((lo, hi)) = reach {
                s.tree.update_range(&s.potential, lo, hi);
            }
            // A centre is never a candidate again (see `cluster_groups`).
            s.potential[c] = 0.0;
            s.tree.update(&s.potential, c);
            centers.push((c, pc, reach));
        } else {
            s.potential[c] = 0.0;
            s.tree.update(&s.potential, c);
        }
    }
    // Each line joins the nearest centre within rb (the first of equals), centre by centre.
    let rb2 = rb * rb;
    let n = lines.len();
    s.best_d2.clear();
    s.best_d2.resize(n, f64::INFINITY);
    s.best_k.clear();
    s.best_k.resize(n, u32::MAX);
    for (k, &(c, _, reach)) in centers.iter().enumerate() {
        // Only lines the centre's subtraction reached can lie within rb of it (their kernel
        // there is at least e⁻⁴, far above the cut-off).
        let Some((lo, hi)) = reach else {
            continue;
        };
        let (uc, vc) = (s.u[c], s.v[c]);
        let k = k as u32;
        for i in lo..=hi {
            let d2 = circular_d2_of(s.u[i] - uc, s.v[i] - vc);
            let take = (d2 <= rb2) & (d2 < s.best_d2[i]);
            // Selected without a branch: which lines join is unpredictable.
            let mask = u32::from(take).wrapping_neg();
            s.best_k[i] = (k & mask) | (s.best_k[i] & !mask);
            s.best_d2[i] = s.best_d2[i].min(if take { d2 } else { f64::INFINITY });
        }
    }
    // Member lists reuse the previous call's allocations.
    let mut members: Vec<Vec<usize>> = Vec::with_capacity(centers.len());
    for _ in 0..centers.len() {
        let mut m = s.member_pool.pop().unwrap_or_default();
        m.clear();
        members.push(m);
    }
    for (i, (label, &k)) in labels.iter_mut().zip(&s.best_k).enumerate() {
        if k != u32::MAX {
            members[k as usize].push(i);
            *label = Some(k as usize);
        }
    }
    for ((c, pc, _), m) in centers.into_iter().zip(members) {
        out.push(Cluster {
            center: c,
            center_line: lines[c],
            potential: pc,
            radius: rb,
            members: m,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(rho: f64, alpha: f64, n: usize, spread: f64) -> Vec<Line> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 - 0.5;
                Line {
                    rho_m: rho + spread * t,
                    alpha_deg: crate::geom::wrap360(alpha + 20.0 * spread * (0.7 - t)),
                }
            })
            .collect()
    }

    fn run(lines: &[Line], p: &ClusterParams) -> (Vec<Cluster>, Vec<Option<usize>>) {
        let (mut out, mut labels) = (Vec::new(), Vec::new());
        cluster(
            lines,
            p,
            &mut ClusterScratch::default(),
            &mut out,
            &mut labels,
        );
        (out, labels)
    }

    /// Chiu's clustering of every line at once, potentials afresh: the reference the grouped
    /// and incremental paths must equal bit for bit.
    fn all_at_once(lines: &[Line], p: &ClusterParams) -> (Vec<Cluster>, Vec<Option<usize>>) {
        let mut s = ClusterScratch::default();
        let (mut out, mut labels) = (Vec::new(), vec![None; lines.len()]);
        if !lines.is_empty() {
            normalise(lines, p.rho_scale_m, &mut s);
            chiu(lines, p, &mut s, &mut out, &mut labels);
        }
        (out, labels)
    }

    fn three_groups() -> Vec<Line> {
        let mut lines = group(2.0, 45.0, 20, 0.05);
        lines.extend(group(5.0, 135.0, 15, 0.05));
        lines.extend(group(3.5, 260.0, 25, 0.05));
        lines
    }

    #[test]
    fn three_separated_groups_give_three_clusters() {
        let lines = three_groups();
        for method in [ClusterMethod::Growing, ClusterMethod::Chiu] {
            let p = ClusterParams {
                method,
                ..Default::default()
            };
            let (out, labels) = run(&lines, &p);
            assert_eq!(out.len(), 3, "{method:?}: {out:?}");
            // Each group lies wholly in one cluster, and different groups in different ones.
            let ids: Vec<Option<usize>> = [0, 20, 35].iter().map(|&i| labels[i]).collect();
            assert!(ids.iter().all(|i| i.is_some()));
            assert!(ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2]);
            for (range, id) in [(0..20, ids[0]), (20..35, ids[1]), (35..60, ids[2])] {
                assert!(
                    range.clone().all(|i| labels[i] == id),
                    "{method:?} group {range:?}"
                );
            }
        }
    }

    #[test]
    fn the_densest_group_is_found_first() {
        let (out, _) = run(&three_groups(), &ClusterParams::default());
        assert!(
            (out[0].center_line.alpha_deg - 260.0).abs() < 5.0,
            "{:?}",
            out[0]
        );
    }

    #[test]
    fn normals_either_side_of_north_stay_one_cluster() {
        let mut lines = group(3.0, 358.0, 10, 0.02);
        lines.extend(group(3.0, 2.0, 10, 0.02));
        lines.extend(group(6.0, 180.0, 10, 0.02));
        for method in [ClusterMethod::Growing, ClusterMethod::Chiu] {
            let p = ClusterParams {
                method,
                ..Default::default()
            };
            let (out, labels) = run(&lines, &p);
            assert_eq!(out.len(), 2, "{method:?}: {out:?}");
            assert!(
                (0..20).all(|i| labels[i] == labels[0]),
                "{method:?}: {labels:?}"
            );
        }
    }

    #[test]
    fn single_line_and_empty_input() {
        let (out, labels) = run(&[], &ClusterParams::default());
        assert!(out.is_empty() && labels.is_empty());
        let one = [Line {
            rho_m: 1.0,
            alpha_deg: 10.0,
        }];
        let relative_only = ClusterParams {
            min_potential: 0.0,
            ..ClusterParams::default()
        };
        let (out, labels) = run(&one, &relative_only);
        assert_eq!(out.len(), 1);
        assert_eq!(labels, vec![Some(0)]);
        // With a floor: one line alone (potential 1) is no cluster.
        let floor = ClusterParams {
            min_potential: 2.5,
            ..ClusterParams::default()
        };
        let (out, labels) = run(&one, &floor);
        assert!(out.is_empty() && labels == vec![None]);
    }

    #[test]
    fn the_default_cut_off_keeps_a_short_wall_beside_a_long_one() {
        // 100 lines of a long wall and 8 of a short one: the short one's potential is under
        // Chiu's 15 % of the first, but over the default 3 %.
        let mut lines = group(3.0, 90.0, 100, 0.002);
        lines.extend(group(6.0, 200.0, 8, 0.002));
        let chiu = ClusterParams {
            chiu_reject: 0.15,
            min_potential: 0.0,
            ..ClusterParams::default()
        };
        assert_eq!(run(&lines, &chiu).0.len(), 1);
        assert_eq!(run(&lines, &ClusterParams::default()).0.len(), 2);
    }

    #[test]
    fn grid_potentials_equal_brute_force() {
        let lines = three_groups();
        let mut s = ClusterScratch::default();
        normalise(&lines, None, &mut s);
        initial_potentials(&lines, &mut s, 0.05);
        let k = 4.0 / (0.05f64 * 0.05);
        for i in 0..lines.len() {
            let brute: f64 = (0..lines.len()).map(|j| (-k * dist2(&s, i, j)).exp()).sum();
            // The grid may drop only terms below 1e-6 each.
            assert!(
                (brute - s.potential[i]).abs() < 1e-5 * lines.len() as f64,
                "{i}"
            );
        }
    }

    #[test]
    fn clustering_with_the_previous_calls_potentials_equals_clustering_afresh() {
        // A sequence of line sets as pings produce them: a run of lines refitted somewhere
        // (sometimes across the start and end of the sequence at once), a line inserted or
        // dropped, a duplicate, an extreme ρ that moves the normalisation, a different radius.
        let mut r = crate::engine::test_rng::uniform(17);
        let mut lines = three_groups();
        lines.extend(group(4.2, 10.0, 30, 0.03));
        let mut kept = ClusterScratch::default();
        let mut used_incremental = 0;
        let mut groups_reused = 0;
        for step in 0..300 {
            let n = lines.len();
            match step % 7 {
                0..=2 => {
                    let at = (r() * n as f64) as usize;
                    for k in 0..(1 + (r() * 8.0) as usize) {
                        let l = &mut lines[(at + k) % n];
                        l.rho_m += 0.01 * (r() - 0.5);
                        l.alpha_deg = crate::geom::wrap360(l.alpha_deg + (r() - 0.5));
                    }
                }
                3 if n > 20 => {
                    lines.remove((r() * n as f64) as usize);
                }
                4 => {
                    let at = (r() * n as f64) as usize;
                    let copy = lines[at];
                    lines.insert(at, copy);
                }
                5 => {
                    let at = (r() * n as f64) as usize;
                    lines[at].rho_m = 1.0 + 7.0 * r();
                }
                _ => {}
            }
            let mut p = ClusterParams::default();
            if step % 50 == 49 {
                p.chiu_radius = 0.08;
            }
            // Too few clusters allowed: the grouped run gives way to clustering all at once.
            if step % 10 == 7 {
                p.max_clusters = 2;
            }
            let (mut a, mut la) = (Vec::new(), Vec::new());
            cluster(&lines, &p, &mut kept, &mut a, &mut la);
            used_incremental += usize::from(kept.updated);
            groups_reused += kept.groups.reused;
            let mut fresh = ClusterScratch::default();
            let (mut b, mut lb) = (Vec::new(), Vec::new());
            cluster(&lines, &p, &mut fresh, &mut b, &mut lb);
            let (c, lc) = all_at_once(&lines, &p);
            assert_eq!(a, c, "step {step}: clusters against all at once");
            assert_eq!(la, lc, "step {step}: labels against all at once");
            assert_eq!(a, b, "step {step}: clusters");
            assert_eq!(la, lb, "step {step}: labels");
        }
        assert!(used_incremental > 5, "{used_incremental}");
        assert!(groups_reused > 300, "{groups_reused}");
    }

    #[test]
    fn a_kept_group_is_reclustered_when_the_first_potential_moves_its_thresholds() {
        // A short wall that never changes beside a long one that grows ping by ping: the long
        // wall raises the first potential until the short wall falls under the reject
        // threshold, so the short wall's kept decisions must be taken again.
        let short = group(6.0, 200.0, 9, 0.002);
        let mut kept = ClusterScratch::default();
        let p = ClusterParams::default();
        let mut counts = Vec::new();
        for len in (20..=400).step_by(20) {
            let mut lines = group(3.0, 90.0, len, 0.002);
            lines.extend(short.iter().copied());
            let (mut a, mut la) = (Vec::new(), Vec::new());
            cluster(&lines, &p, &mut kept, &mut a, &mut la);
            let (b, lb) = all_at_once(&lines, &p);
            assert_eq!(a, b, "long wall of {len}");
            assert_eq!(la, lb, "long wall of {len}");
            counts.push(a.len());
        }
        // The short wall was a cluster at first and is not at the end.
        assert_eq!(counts.first(), Some(&2), "{counts:?}");
        assert_eq!(counts.last(), Some(&1), "{counts:?}");
    }

    #[test]
    fn clustering_group_by_group_equals_clustering_all_at_once() {
        // Random scenes of walls (tight runs of lines in bearing order), stray lines, walls
        // whose normals straddle north, walls at about the separation from each other, and
        // the same scene nudged ping by ping so that cached groups meet a new first potential.
        let mut r = crate::engine::test_rng::uniform(5);
        let mut reused = 0;
        let mut fell_back = 0;
        for scene in 0..120 {
            let mut lines = Vec::new();
            if scene % 6 == 5 {
                // A wall seen by several hundred windows: its group's potentials come from the
                // grid rather than pair by pair.
                lines.extend(group(
                    3.0 + r(),
                    360.0 * r(),
                    200 + (r() * 300.0) as usize,
                    0.03,
                ));
            }
            for _ in 0..1 + (r() * 7.0) as usize {
                let rho = 0.5 + 8.0 * r();
                let alpha = if r() < 0.2 {
                    359.0 + 2.0 * r()
                } else {
                    360.0 * r()
                };
                let spread = 0.005 + 0.1 * r();
                lines.extend(group(
                    rho,
                    crate::geom::wrap360(alpha),
                    3 + (r() * 60.0) as usize,
                    spread,
                ));
                if r() < 0.3 {
                    // A neighbour at about the separation in ρ.
                    lines.extend(group(
                        rho + 0.4 + 0.6 * r(),
                        alpha,
                        5 + (r() * 20.0) as usize,
                        0.01,
                    ));
                }
                for _ in 0..(r() * 4.0) as usize {
                    lines.push(Line {
                        rho_m: 0.5 + 8.0 * r(),
                        alpha_deg: 360.0 * r(),
                    });
                }
            }
            let mut p = ClusterParams::default();
            match scene % 5 {
                1 => p.chiu_radius = 0.02 + 0.1 * r(),
                2 => p.chiu_squash = 0.8 + r(),
                3 => p.rho_scale_m = Some(10.0),
                4 => p.min_potential = 0.0,
                _ => {}
            }
            let mut kept = ClusterScratch::default();
            for nudge in 0..12 {
                if nudge > 0 {
                    let n = lines.len();
                    let at = (r() * n as f64) as usize;
                    for k in 0..1 + (r() * 6.0) as usize {
                        let l = &mut lines[(at + k) % n];
                        l.rho_m += 0.02 * (r() - 0.5);
                        l.alpha_deg = crate::geom::wrap360(l.alpha_deg + 2.0 * (r() - 0.5));
                    }
                }
                let (mut a, mut la) = (Vec::new(), Vec::new());
                cluster(&lines, &p, &mut kept, &mut a, &mut la);
                let (b, lb) = all_at_once(&lines, &p);
                assert_eq!(a, b, "scene {scene} nudge {nudge}: clusters");
                assert_eq!(la, lb, "scene {scene} nudge {nudge}: labels");
                reused += kept.groups.reused;
                fell_back += usize::from(kept.groups.reused + kept.groups.clustered == 0);
            }
        }
        assert!(reused > 500, "{reused}");
        assert!(fell_back < 200, "{fell_back}");
    }
}
