//! The space stage 5 clusters in, shared by the clustering of all lines at once
//! (`clustering`) and group by group (`cluster_groups`): a cluster, the
//! normalised (ρ, α) coordinates, their circular distance, and the bitwise matching of one
//! ping's lines against the last ping's that lets both reuse earlier potentials.

use super::line_fit::Line;

/// One cluster of window lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Index (into the clustered lines) of the centre line.
    pub center: usize,
    /// The centre's (ρ, α).
    pub center_line: Line,
    /// The centre's potential when it was chosen.
    pub potential: f64,
    /// Membership radius in the normalised square.
    pub radius: f64,
    /// Indices of the member lines, ascending.
    pub members: Vec<usize>,
}

/// Bitwise equality of two lines (the potentials see exactly these bits).
#[inline]
pub fn same(a: &Line, b: &Line) -> bool {
    a.rho_m.to_bits() == b.rho_m.to_bits() && a.alpha_deg.to_bits() == b.alpha_deg.to_bits()
}

/// Lookahead of [`diff`] when the sequences disagree.
const RESYNC: usize = 24;

/// Matches `cur` against `prev`, both in bearing order: `matched[i]` is the index of a previous
/// line bitwise equal to current line i (each used once, order kept) or `u32::MAX`; `removed`
/// receives the previous lines left unmatched. Greedy with a short lookahead: a refit changes a
/// contiguous run of windows, so runs of equal lines resynchronise at once. Any matching of equal
/// lines gives the same potentials; a poor one only costs time.
pub fn diff(prev: &[Line], cur: &[Line], matched: &mut Vec<u32>, removed: &mut Vec<usize>) {
    matched.clear();
    matched.resize(cur.len(), u32::MAX);
    removed.clear();
    let (n, m) = (cur.len(), prev.len());
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        if same(&cur[i], &prev[j]) {
            matched[i] = j as u32;
            i += 1;
            j += 1;
            continue;
        }
        let mut step = None;
        for d in 1..=RESYNC {
            if i + d < n && same(&cur[i + d], &prev[j]) {
                step = Some((d, 0));
            } else if j + d < m && same(&cur[i], &prev[j + d]) {
                step = Some((0, d));
            } else if i + d < n && j + d < m && same(&cur[i + d], &prev[j + d]) {
                step = Some((d, d));
            }
            if step.is_some() {
                break;
            }
        }
        let (di, dj) = step.unwrap_or((1, 1));
        i += di;
        removed.extend(j..j + dj);
        j += dj;
    }
    removed.extend(j..m);
}

/// A coordinate of the normalised square: `f64` for the clustering's decisions, `f32` for the
/// potentials' kernel.
pub trait Coord:
    Copy + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self> + std::ops::Add<Output = Self>
{
    /// One turn of the circular coordinate.
    const ONE: Self;
    /// |x|.
    fn abs(self) -> Self;
    /// The smaller of the two.
    fn min(self, other: Self) -> Self;
}

impl Coord for f64 {
    const ONE: Self = 1.0;
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
}

impl Coord for f32 {
    const ONE: Self = 1.0;
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f32::min(self, other)
    }
}

/// Squared distance in the normalised square (u = scaled ρ, v = α/360°) of two lines `du`
/// and `dv` apart, α circular: the one measure of the potentials, the distance test and
/// membership, at once or group by group.
#[inline(always)]
pub fn circular_d2_of<T: Coord>(du: T, dv: T) -> T {
    let dv = dv.abs();
    let dv = dv.min(T::ONE - dv);
    du * du + dv * dv
}

/// [`circular_d2_of`] lines i and j.
#[inline]
pub fn circular_d2(u: &[f64], v: &[f64], i: usize, j: usize) -> f64 {
    circular_d2_of(u[i] - u[j], v[i] - v[j])
}

/// What the grouped clustering reads: the lines and their normalised coordinates.
pub struct Normalised<'a> {
    /// The lines, in bearing order.
    pub lines: &'a [Line],
    /// ρ coordinate in the unit square.
    pub u: &'a [f64],
    /// α / 360°.
    pub v: &'a [f64],
    /// Offset and scale of ρ.
    pub lo: f64,
    /// Scale of ρ.
    pub span: f64,
}

/// Chiu's stop rule: a candidate of potential `pc` (the first centre's `first`) ends the search
/// when it is not positive, below `chiu_reject` of the first or below `min_potential`.
pub(crate) fn chiu_stops(pc: f64, first: f64, p: &super::params::ClusterParams) -> bool {
    pc <= 0.0 || pc < p.chiu_reject * first || pc < p.min_potential
}

/// Chiu's acceptance of a candidate that does not stop the search: above `chiu_accept` of the
/// first potential, or far enough from the accepted centres (`dmin`: the distance to the
/// nearest, asked for only when needed): d_min/rₐ + P/P₁ ≥ 1.
pub(crate) fn chiu_accepts(
    pc: f64,
    first: f64,
    dmin: impl FnOnce() -> f64,
    p: &super::params::ClusterParams,
) -> bool {
    pc > p.chiu_accept * first || dmin() / p.chiu_radius + pc / first >= 1.0
}
