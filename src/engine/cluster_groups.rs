//! Chiu's subtractive clustering (`clustering`) run group by group, so that a ping
//! which refits a few windows of one wall re-clusters that wall only.
//!
//! Lines farther apart than every radius the algorithm uses (the kernel cut-offs of rₐ and r_b,
//! and rₐ itself in the distance test) never influence each other: a centre's subtraction,
//! membership and distance test leave them exactly as they were. The lines therefore fall into
//! groups that cluster independently, given the first (largest) potential, which sets the
//! accept and reject thresholds for all. The global algorithm picks candidates in order of
//! potential (the lowest index among equals), and within a group the candidates come in that
//! same order, so the global sequence is all groups' candidates sorted by (potential, index).
//!
//! A group whose lines are bit for bit those of a group of the previous call has the same
//! potentials and the same candidates; its recorded decisions are re-checked against the new
//! first potential and, when they all stand, reused. The result is the same bits as clustering
//! every line at once; when the cluster count limit would cut the sequence short, or the lines
//! form too many separate runs to group cheaply, the caller clusters everything at once.

use super::cluster_space::{
    Cluster, Normalised, chiu_accepts, chiu_stops, circular_d2, diff, same,
};
use super::line_fit::Line;
use super::line_groups::{LineGrouper, MAX_RUNS};
use super::max_tree::MaxTree;
use super::params::ClusterParams;
use super::potential::{self, PotentialScratch};

/// Most groups kept for their buffers.
const SPARE_GROUPS: usize = 2 * MAX_RUNS;

/// Groups up to this many lines get their potentials pair by pair, bigger ones by the grid.
const DIRECT_LIMIT: usize = 192;

/// One candidate of a group's run: its decision and what the decision was taken from.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    local: u32,
    potential: f64,
    /// Distance to the nearest earlier centre of the group (∞: none).
    dmin: f64,
    accepted: bool,
}

/// How a group's run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    /// At a candidate with this potential (below a threshold, or ≤ 0).
    At(f64),
    /// The group alone reached the cluster count limit.
    Full,
}

/// A group's run, reusable while its lines and decisions stay the same.
#[derive(Debug, Default, Clone)]
struct Group {
    lines: Vec<Line>,
    /// Fixed-point initial potentials, per line of the group.
    fixed: Vec<i64>,
    /// Largest initial potential.
    top: f64,
    /// The first potential the run was made with (`None`: not run yet).
    first: Option<f64>,
    candidates: Vec<Candidate>,
    stop: Option<Stop>,
    /// Per line of the group, its centre among the accepted candidates (`u32::MAX`: none).
    label: Vec<u32>,
    /// Global index of each line, in this call.
    index: Vec<u32>,
}

/// Reusable state: the previous call's groups and the buffers of this one.
#[derive(Debug, Default, Clone)]
pub struct GroupScratch {
    /// Normalisation and parameter bits the cached groups were made under.
    key: Option<[u64; 8]>,
    cache: Vec<Group>,
    groups: Vec<Group>,
    /// Groups no longer used, kept for their buffers.
    spare: Vec<Group>,
    grouper: LineGrouper,
    uf: Vec<f32>,
    vf: Vec<f32>,
    u: Vec<f64>,
    v: Vec<f64>,
    pot: Vec<f64>,
    row: Vec<f32>,
    tree: MaxTree,
    grid: PotentialScratch,
    accepted: Vec<(f64, u32, u32, u32)>,
    cluster_of: Vec<Vec<u32>>,
    matched: Vec<u32>,
    removed: Vec<usize>,
    own: Vec<i64>,
    rows: Vec<(f32, f32)>,
    /// Groups reused and groups clustered in the last call (for tests and benchmarks).
    pub reused: usize,
    /// Groups clustered afresh in the last call.
    pub clustered: usize,
}

/// Bitwise equality of two line sequences.
#[inline]
fn same_lines(a: &[Line], b: &[Line]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(x, y))
}

/// Whether a cached run still holds for `first`: every decision it took comes out the same.
fn still_holds(g: &Group, first: f64, p: &ClusterParams) -> bool {
    if g.first.map(f64::to_bits) == Some(first.to_bits()) {
        return true;
    }
    if g.first.is_none() {
        return false;
    }
    let stops = |pc: f64| chiu_stops(pc, first, p);
    for c in &g.candidates {
        let pc = c.potential;
        if stops(pc) {
            return false;
        }
        let accept = chiu_accepts(pc, first, || c.dmin, p);
        if accept != c.accepted {
            return false;
        }
    }
    matches!(g.stop, Some(Stop::At(pc)) if stops(pc))
}

impl GroupScratch {
    /// Moves the cached groups to the spares, whose buffers later groups reuse.
    fn retire_cache(&mut self) {
        let room = SPARE_GROUPS.saturating_sub(self.spare.len());
        let take = self.cache.len().min(room);
        self.spare.extend(self.cache.drain(..take));
        self.cache.clear();
    }

    /// The potentials of every group (those a cache entry holds are taken from it), the
    /// largest of all, and the group whose coordinates the local buffers hold afterwards.
    fn group_potentials(&mut self, n: &Normalised, ra: f64) -> (f64, Option<usize>) {
        let mut first = f64::NEG_INFINITY;
        // The group whose coordinates the local buffers hold (usually the one group a ping
        // changed, which is gathered once for its potentials and its run).
        let mut gathered = None;
        for gi in 0..self.groups.len() {
            let g = &self.groups[gi];
            let hit = self
                .cache
                .iter()
                .position(|c| same_lines(&c.lines, &g.lines));
            let mut g = std::mem::take(&mut self.groups[gi]);
            match hit {
                Some(h) => {
                    let mut cached = self.cache.swap_remove(h);
                    std::mem::swap(&mut cached.index, &mut g.index);
                    if self.spare.len() < SPARE_GROUPS {
                        self.spare.push(g);
                    }
                    g = cached;
                }
                None => {
                    self.gather(n, &g.index);
                    gathered = Some(gi);
                    let len = g.index.len();
                    if !self.update_potentials(n, &mut g, ra) {
                        if len <= DIRECT_LIMIT {
                            potential::potentials_direct(&self.uf, &self.vf, len, ra, &mut g.fixed);
                        } else {
                            potential::potentials(
                                &self.u,
                                &self.v,
                                ra,
                                &mut self.grid,
                                &mut g.fixed,
                            );
                        }
                    }
                    let top = g.fixed.iter().copied().max().unwrap_or(0);
                    g.top = potential::fixed_to_f64(top);
                    g.first = None;
                }
            }
            first = first.max(g.top);
            self.groups[gi] = g;
        }
        (first, gathered)
    }

    /// Clusters the lines with Chiu's method group by group; `false` when the caller must
    /// cluster them all at once (nothing is written then).
    pub fn chiu(
        &mut self,
        n: &Normalised,
        p: &ClusterParams,
        member_pool: &mut Vec<Vec<usize>>,
        out: &mut Vec<Cluster>,
        labels: &mut [Option<usize>],
    ) -> bool {
        let ra = p.chiu_radius;
        let rb = ra * p.chiu_squash;
        let key = [
            n.lo.to_bits(),
            n.span.to_bits(),
            ra.to_bits(),
            rb.to_bits(),
            p.chiu_accept.to_bits(),
            p.chiu_reject.to_bits(),
            p.min_potential.to_bits(),
            p.max_clusters as u64,
        ];
        if self.key != Some(key) {
            self.retire_cache();
            self.key = Some(key);
        }
        let sep = potential::reach(ra)
            .max(potential::reach(rb))
            .max(ra * 1.01);
        if !self.group(n, sep * sep) {
            self.retire_cache();
            return false;
        }
        // Potentials of the groups not seen last time; the first potential over all.
        self.reused = 0;
        self.clustered = 0;
        let (first, mut gathered) = self.group_potentials(n, ra);
        // Cached groups not seen this call are dropped; this call's groups replace them.
        self.retire_cache();
        if first <= 0.0 {
            self.keep_groups();
            return true;
        }
        for gi in 0..self.groups.len() {
            if still_holds(&self.groups[gi], first, p) {
                self.reused += 1;
                continue;
            }
            self.clustered += 1;
            let mut g = std::mem::take(&mut self.groups[gi]);
            if gathered != Some(gi) {
                self.gather(n, &g.index);
                gathered = Some(gi);
            }
            self.run(&mut g, first, p);
            self.groups[gi] = g;
        }
        // Every accepted centre in global order: potential descending, index ascending.
        self.accepted.clear();
        for (gi, g) in self.groups.iter().enumerate() {
            if g.stop == Some(Stop::Full) {
                self.keep_groups();
                return false;
            }
            for (rank, c) in g.candidates.iter().filter(|c| c.accepted).enumerate() {
                let global = g.index[c.local as usize];
                self.accepted
                    .push((c.potential, global, gi as u32, rank as u32));
            }
        }
        if self.accepted.len() > p.max_clusters {
            self.keep_groups();
            return false;
        }
        self.accepted
            .sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        // Cluster number of each group's k-th centre.
        self.cluster_of.resize_with(self.groups.len(), Vec::new);
        for (g, map) in self.groups.iter().zip(&mut self.cluster_of) {
            map.clear();
            map.resize(g.candidates.iter().filter(|c| c.accepted).count(), 0);
        }
        for (k, &(_, _, gi, rank)) in self.accepted.iter().enumerate() {
            self.cluster_of[gi as usize][rank as usize] = k as u32;
        }
        let mut members: Vec<Vec<usize>> = Vec::with_capacity(self.accepted.len());
        for _ in 0..self.accepted.len() {
            let mut m = member_pool.pop().unwrap_or_default();
            m.clear();
            members.push(m);
        }
        // A cluster lies within one group, whose lines are in bearing order: its members
        // come out ascending.
        for (g, map) in self.groups.iter().zip(&self.cluster_of) {
            for (&i, &l) in g.index.iter().zip(&g.label) {
                if l != u32::MAX {
                    let k = map[l as usize] as usize;
                    labels[i as usize] = Some(k);
                    members[k].push(i as usize);
                }
            }
        }
        for (&(pc, c, _, _), m) in self.accepted.iter().zip(members) {
            out.push(Cluster {
                center: c as usize,
                center_line: n.lines[c as usize],
                potential: pc,
                radius: rb,
                members: m,
            });
        }
        self.keep_groups();
        true
    }

    /// Potentials of group `g` (its coordinates gathered) from a previous group that shares
    /// lines with it: a group holds every line within the kernel's reach of its own, so each
    /// potential is the old one less the rows of the lines that left and plus those of the
    /// lines that joined (exact in fixed point). `false`: no such group, or too much changed.
    fn update_potentials(&mut self, n: &Normalised, g: &mut Group, ra: f64) -> bool {
        let len = g.lines.len();
        let probes = [g.lines[0], g.lines[len / 2], g.lines[len - 1]];
        let shares = |c: &Group| c.lines.iter().any(|l| probes.iter().any(|p| same(l, p)));
        let Some(old) = self.cache.iter().find(|c| shares(c)) else {
            return false;
        };
        diff(&old.lines, &g.lines, &mut self.matched, &mut self.removed);
        let added = self.matched.iter().filter(|&&m| m == u32::MAX).count();
        if added + self.removed.len() > len / 2 {
            return false;
        }
        let fixed = &mut g.fixed;
        fixed.clear();
        fixed.resize(potential::padded(len), 0);
        for (f, &m) in fixed.iter_mut().zip(&self.matched) {
            if m != u32::MAX {
                *f = old.fixed[m as usize];
            }
        }
        // Rows of the lines that left, then of those that joined (whose own potential is the
        // full sum of their row, written once every row has been added).
        self.rows.clear();
        self.rows.extend(self.removed.iter().map(|&r| {
            let l = &old.lines[r];
            (
                ((l.rho_m - n.lo) / n.span) as f32,
                (l.alpha_deg / 360.0) as f32,
            )
        }));
        let left = self.rows.len();
        let joined = (0..len).filter(|&i| self.matched[i] == u32::MAX);
        self.rows
            .extend(joined.clone().map(|i| (self.uf[i], self.vf[i])));
        self.own.clear();
        potential::kernel_rows_fixed(
            &self.rows,
            left,
            &self.uf,
            &self.vf,
            len,
            ra,
            fixed,
            &mut self.own,
        );
        for (i, &own) in joined.zip(&self.own[left..]) {
            fixed[i] = own;
        }
        fixed.truncate(len);
        true
    }

    /// This call's groups become the cache of the next.
    fn keep_groups(&mut self) {
        self.retire_cache();
        self.cache.append(&mut self.groups);
    }

    /// This call's groups from the grouping: their lines and indices in bearing order, in
    /// buffers reused from spare groups. `false`: too many runs to group.
    fn group(&mut self, n: &Normalised, sep2: f64) -> bool {
        let count = n.lines.len();
        if !self.grouper.group(&n.u[..count], &n.v[..count], sep2) {
            return false;
        }
        let mut groups = std::mem::take(&mut self.groups);
        self.spare.append(&mut groups);
        self.spare.truncate(SPARE_GROUPS);
        for _ in 0..self.grouper.count() {
            let mut g = self.spare.pop().unwrap_or_default();
            g.first = None;
            g.lines.clear();
            g.index.clear();
            groups.push(g);
        }
        // Runs come in bearing order, so each group's lines are listed ascending.
        for (gi, lines) in self.grouper.runs() {
            groups[gi].index.extend(lines);
        }
        for g in &mut groups {
            debug_assert!(g.index.is_sorted());
            g.lines.extend(g.index.iter().map(|&i| n.lines[i as usize]));
        }
        self.groups = groups;
        true
    }

    /// Copies the coordinates of the lines `index` into the local buffers.
    fn gather(&mut self, n: &Normalised, index: &[u32]) {
        self.u.clear();
        self.v.clear();
        self.u.extend(index.iter().map(|&i| n.u[i as usize]));
        self.v.extend(index.iter().map(|&i| n.v[i as usize]));
        self.uf.clear();
        self.vf.clear();
        self.uf.extend(self.u.iter().map(|&x| x as f32));
        self.vf.extend(self.v.iter().map(|&x| x as f32));
        self.uf
            .resize(potential::padded(index.len()), potential::PAD_VALUE);
        self.vf.resize(potential::padded(index.len()), 0.0);
    }

    /// Chiu's loop and membership over one group (its coordinates gathered), as
    /// `clustering` runs it over all lines.
    fn run(&mut self, g: &mut Group, first: f64, p: &ClusterParams) {
        let ra = p.chiu_radius;
        let rb = ra * p.chiu_squash;
        let len = g.index.len();
        self.pot.clear();
        self.pot
            .extend(g.fixed.iter().map(|&x| potential::fixed_to_f64(x)));
        self.tree.rebuild(&self.pot);
        g.candidates.clear();
        g.first = Some(first);
        let mut centres = 0usize;
        let stop = loop {
            if centres == p.max_clusters {
                break Stop::Full;
            }
            let Some(c) = self.tree.best() else {
                break Stop::At(0.0);
            };
            let pc = self.pot[c];
            if chiu_stops(pc, first, p) {
                break Stop::At(pc);
            }
            let dmin = g
                .candidates
                .iter()
                .filter(|k| k.accepted)
                .map(|k| circular_d2(&self.u, &self.v, c, k.local as usize).sqrt())
                .fold(f64::INFINITY, f64::min);
            let accepted = chiu_accepts(pc, first, || dmin, p);
            g.candidates.push(Candidate {
                local: c as u32,
                potential: pc,
                dmin,
                accepted,
            });
            if accepted {
                centres += 1;
                self.row.resize(potential::padded(len), 0.0);
                potential::kernel_row(
                    self.uf[c],
                    self.vf[c],
                    &self.uf,
                    &self.vf,
                    len,
                    rb,
                    &mut self.row,
                );
                for (x, &k) in self.pot.iter_mut().zip(&self.row) {
                    *x -= pc * f64::from(k);
                }
                let row = &self.row[..len];
                if let (Some(lo), Some(hi)) = (
                    row.iter().position(|&k| k != 0.0),
                    row.iter().rposition(|&k| k != 0.0),
                ) {
                    self.tree.update_range(&self.pot, lo, hi);
                }
                // A centre is never a candidate again, whatever its kernel gave itself (a
                // radius of 1e-20 underflows to nothing: the same line was a centre up to
                // max_clusters times, each time measured against every centre before it).
                self.pot[c] = 0.0;
                self.tree.update(&self.pot, c);
            } else {
                self.pot[c] = 0.0;
                self.tree.update(&self.pot, c);
            }
        };
        g.stop = Some(stop);
        // Each line joins the nearest centre within r_b, the first of equals.
        let rb2 = rb * rb;
        g.label.clear();
        g.label.resize(len, u32::MAX);
        let (u, v) = (&self.u, &self.v);
        for (i, label) in g.label.iter_mut().enumerate() {
            let mut best = f64::INFINITY;
            for (k, c) in g.candidates.iter().filter(|c| c.accepted).enumerate() {
                let ci = c.local as usize;
                let dd = circular_d2(u, v, i, ci);
                let take = (dd <= rb2) & (dd < best);
                // Selected without a branch: which lines join is unpredictable.
                let mask = u32::from(take).wrapping_neg();
                *label = (k as u32 & mask) | (*label & !mask);
                best = best.min(if take { dd } else { f64::INFINITY });
            }
        }
    }
}
