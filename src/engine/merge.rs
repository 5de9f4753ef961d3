//! Stage 6b — one line, one wall: refitted walls that are the same line merge, so a wall split
//! over two clusters, or seen in pieces either side of a doorway, is reported once, with its
//! pieces as segments. Not in the paper (its clusters map one to one onto walls); off in
//! [`super::Params::paper`].
//!
//! Two walls are the same line when their normals differ by at most `max_alpha_deg` and every
//! segment end of each lies within `max_distance_m` of the other's line; the union of their
//! points is then refitted (with the refit's trimming) and replaces both.
//!
//! A wall most of whose points already lie on larger walls (within `max_distance_m` of their
//! lines and within their extent) is no wall of its own: it is the bevel that windows straddling
//! a shallow corner produce, and it is dropped ([`drop_explained`]).

use super::params::{FitMethod, MergeParams, RefitParams};
use super::refit::{self, RefitScratch, SegmentRule, Wall};
use super::window_fit::SeqPoint;
use crate::geom::bearing_diff;

/// True when `a` and `b` are one line under `p`.
pub fn same_line(a: &Wall, b: &Wall, p: &MergeParams) -> bool {
    if bearing_diff(a.line.alpha_deg, b.line.alpha_deg) > p.max_alpha_deg {
        return false;
    }
    let ends_near = |w: &Wall, other: &Wall| {
        w.segments.iter().all(|s| {
            [s.start_ne, s.end_ne]
                .iter()
                .all(|q| other.line.signed_distance(q[0], q[1]).abs() <= p.max_distance_m)
        })
    };
    ends_near(a, b) && ends_near(b, a)
}

/// True when bearing `b` lies within `margin` degrees of the wall's extent.
fn within_extent(w: &Wall, b: f64, margin: f64) -> bool {
    let span = crate::geom::wrap360(w.end_deg - w.start_deg);
    let d = crate::geom::wrap360(b - (w.start_deg - margin));
    d <= span + 2.0 * margin
}

/// Degrees of `w`'s extent that lie within `margin` of `v`'s extent.
fn arc_overlap(w: &Wall, v: &Wall, margin: f64) -> f64 {
    use crate::geom::wrap360;
    let (ws, wl) = (w.start_deg, wrap360(w.end_deg - w.start_deg));
    let (vs, vl) = (
        wrap360(v.start_deg - margin),
        wrap360(v.end_deg - v.start_deg) + 2.0 * margin,
    );
    if vl >= 360.0 {
        return wl;
    }
    // Intersect [0, wl] with v's arc shifted to start at w's start, and with its copy one
    // turn earlier (an arc that began before w's start).
    let o = wrap360(vs - ws);
    let seg = |a: f64, b: f64| (b.min(wl) - a.max(0.0)).max(0.0);
    seg(o, o + vl) + seg(o - 360.0, o - 360.0 + vl)
}

/// Drops every wall of which at least `p.max_explained` of the points lie within
/// `p.max_distance_m` of a larger wall's line and within that wall's extent; larger walls are
/// judged first, and a dropped wall explains nothing.
pub fn drop_explained(walls: &mut Vec<Wall>, seq: &[SeqPoint], p: &MergeParams, margin_deg: f64) {
    if !p.enabled || walls.len() < 2 {
        return;
    }
    let mut order: Vec<usize> = (0..walls.len()).collect();
    order.sort_by(|&a, &b| walls[b].points.cmp(&walls[a].points).then(a.cmp(&b)));
    let mut keep = vec![true; walls.len()];
    let normals: Vec<(f64, f64)> = walls.iter().map(|w| w.line.normal()).collect();
    for (rank, &i) in order.iter().enumerate() {
        let w = &walls[i];
        // Only a wall lying mostly within larger walls' extents can be explained by them:
        // most walls overlap their neighbours at the corners only, and are skipped here.
        let span = crate::geom::wrap360(w.end_deg - w.start_deg);
        let covered: f64 = order[..rank]
            .iter()
            .filter(|&&j| keep[j])
            .map(|&j| arc_overlap(w, &walls[j], margin_deg))
            .sum();
        if covered < p.max_explained * span {
            continue;
        }
        let explained = w
            .members
            .iter()
            .filter(|&&k| {
                let q = &seq[k];
                order[..rank].iter().any(|&j| {
                    let (ca, sa) = normals[j];
                    keep[j]
                        && (q.point.north * ca + q.point.east * sa - walls[j].line.rho_m).abs()
                            <= p.max_distance_m
                        && within_extent(&walls[j], q.bearing_deg, margin_deg)
                })
            })
            .count();
        if explained as f64 >= p.max_explained * w.points as f64 {
            keep[i] = false;
        }
    }
    let mut k = 0;
    walls.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// Merges walls that are one line until no pair is left; the merged wall keeps the lower
/// cluster index and takes the place of the first of the two.
#[allow(clippy::too_many_arguments)]
pub fn merge_walls(
    walls: &mut Vec<Wall>,
    seq: &[SeqPoint],
    method: FitMethod,
    refit_params: &RefitParams,
    rule: &SegmentRule,
    p: &MergeParams,
    scratch: &mut RefitScratch,
    union: &mut Vec<usize>,
) {
    if !p.enabled {
        return;
    }
    // Pairs that were tried and refused (the union did not refit), so the loop ends.
    let mut refused: Vec<(usize, usize)> = Vec::new();
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..walls.len() {
            for j in i + 1..walls.len() {
                if refused.contains(&(i, j)) || !same_line(&walls[i], &walls[j], p) {
                    continue;
                }
                let d = (walls[i].line.rho_m - walls[j].line.rho_m).abs()
                    + bearing_diff(walls[i].line.alpha_deg, walls[j].line.alpha_deg).to_radians();
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, i, j));
                }
            }
        }
        let Some((_, i, j)) = best else {
            return;
        };
        union.clear();
        union.extend_from_slice(&walls[i].members);
        union.extend_from_slice(&walls[j].members);
        union.sort_unstable();
        union.dedup();
        let cluster = walls[i].cluster.min(walls[j].cluster);
        match refit::refit_points(
            seq,
            union,
            method,
            refit_params,
            rule,
            cluster,
            None,
            scratch,
        ) {
            Some(m) => {
                walls[i] = m;
                walls.remove(j);
                // Indices above j moved down by one; refusals no longer line up.
                refused.clear();
            }
            None => refused.push((i, j)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq_on_line(rho: f64, alpha: f64, ks: &[usize]) -> Vec<SeqPoint> {
        refit::seq_on_line(rho, alpha, ks.iter().copied())
    }

    const RULE: SegmentRule = SegmentRule {
        step_deg: 1.8,
        gap_factor: 2.5,
        min_gap_deg: 6.0,
    };

    fn wall(seq: &[SeqPoint], positions: std::ops::Range<usize>, cluster: usize) -> Wall {
        let pos: Vec<usize> = positions.collect();
        refit::refit_points(
            seq,
            &pos,
            FitMethod::Polar,
            &RefitParams::default(),
            &RULE,
            cluster,
            None,
            &mut RefitScratch::default(),
        )
        .expect("wall")
    }

    #[test]
    fn pieces_of_one_line_become_one_wall_with_two_segments() {
        // North wall at 4 m seen from 330° to 350° and, past a doorway, from 10° to 30°.
        let ks: Vec<usize> = (5..=16).chain(183..=194).collect();
        let mut seq = seq_on_line(4.0, 0.0, &ks);
        seq.sort_by(|a, b| a.bearing_deg.total_cmp(&b.bearing_deg));
        let mut walls = vec![wall(&seq, 0..12, 3), wall(&seq, 12..24, 1)];
        let (mut s, mut u) = (RefitScratch::default(), Vec::new());
        merge_walls(
            &mut walls,
            &seq,
            FitMethod::Polar,
            &RefitParams::default(),
            &RULE,
            &MergeParams::default(),
            &mut s,
            &mut u,
        );
        assert_eq!(walls.len(), 1);
        let w = &walls[0];
        assert_eq!((w.points, w.cluster), (24, 1));
        assert_eq!(w.segments.len(), 2);
        assert!((w.start_deg - 329.4).abs() < 1e-9, "{}", w.start_deg);
        assert!((w.line.rho_m - 4.0).abs() < 1e-9);
    }

    #[test]
    fn a_corner_bevel_is_dropped_and_the_faces_kept() {
        // Face A: ρ 4, α 20° over bearings 0–45°; face B: ρ 4, α 70° over 46.8–90°: they meet
        // at 45°.
        let mut seq = seq_on_line(4.0, 20.0, &(0..=25).collect::<Vec<_>>());
        seq.extend(seq_on_line(4.0, 70.0, &(26..=50).collect::<Vec<_>>()));
        let a = wall(&seq, 0..26, 0);
        let b = wall(&seq, 26..51, 1);
        // The bevel: the five points either side of the corner.
        let plain = RefitParams {
            trim_m: None,
            bearing_sigma_deg: None,
            ..RefitParams::default()
        };
        let pos: Vec<usize> = (21..31).collect();
        let bevel = refit::refit_points(
            &seq,
            &pos,
            FitMethod::Polar,
            &plain,
            &RULE,
            2,
            None,
            &mut RefitScratch::default(),
        )
        .expect("bevel");
        assert!(
            (bevel.line.alpha_deg - 45.0).abs() < 10.0,
            "{:?}",
            bevel.line
        );
        let mut walls = vec![a, b, bevel];
        drop_explained(&mut walls, &seq, &MergeParams::default(), 6.0);
        assert_eq!(walls.len(), 2);
        assert!(walls.iter().all(|w| w.cluster != 2));
    }

    #[test]
    fn parallel_and_crossing_walls_stay_apart() {
        let a_seq = seq_on_line(4.0, 0.0, &(190..200).collect::<Vec<_>>());
        let a = wall(&a_seq, 0..10, 0);
        let b_seq = seq_on_line(4.3, 0.0, &(190..200).collect::<Vec<_>>());
        let b = wall(&b_seq, 0..10, 1);
        let p = MergeParams::default();
        assert!(!same_line(&a, &b, &p), "0.3 m apart");
        let c_seq = seq_on_line(4.0, 10.0, &(190..200).collect::<Vec<_>>());
        let c = wall(&c_seq, 0..10, 2);
        assert!(!same_line(&a, &c, &p), "10° apart");
        assert!(same_line(&a, &a.clone(), &p));
    }
}
