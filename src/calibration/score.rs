//! Scores the walls of every revolution against a pool's truth.
//!
//! Matching rules (README "Pool calibration"):
//! - A truth wall is **expected** in a revolution when at least `min_beams` of its beams (the
//!   pings of that revolution, from where the sonar was, out to the ping's range) meet it before
//!   any other truth wall, from the side of it the sonar is on at the revolution's end. Truth
//!   walls on one line (within the tolerances, as seen from the sonar: the two sides of a
//!   doorway) are one wall, as the engine makes them one.
//! - A wall found **matches** a truth wall when its ρ and α (as seen from the sonar at the
//!   revolution's end) are within `rho_m` and `alpha_deg` of the truth's; pairs are taken best
//!   first (smallest normalised error), each wall used once.
//! - An expected truth wall no wall matches is **missed**. A wall found that matches no truth
//!   wall, or matches one another wall already matched (a duplicate), is **false**; a wall that
//!   matches a truth wall seen by too few beams to be expected is neither.
//! - The **target** is right when the wall found as target matches the truth's target: the
//!   nearest expected wall whose normal lies in the target sector, the sector narrowed by the α
//!   tolerance — or widened by it (a wall on the sector's edge may be taken or not); no target
//!   is right when no expected wall lies in the narrowed sector.
//! - A revolution **passes** with nothing missed, nothing false and the target right.

use serde::Serialize;

use super::truth::{Truth, TruthSegment};
use crate::engine::Params;
use crate::engine::params::TargetParams;
use crate::geom::{bearing_diff, wrap180, wrap360};
use crate::report::extract::{Every, Extractor};
use crate::report::json::ExtractLine;
use crate::source::Event;

/// The matching tolerances and the beams a wall needs to be expected.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tolerances {
    /// Largest ρ error of a match (m).
    pub rho_m: f64,
    /// Largest α error of a match (deg).
    pub alpha_deg: f64,
    /// Beams that must meet a truth wall first for it to be expected.
    pub min_beams: usize,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rho_m: 0.15,
            alpha_deg: 3.0,
            min_beams: 12,
        }
    }
}

/// One expected truth wall and what matched it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WallMatch {
    /// Index of the truth wall.
    pub truth: usize,
    /// Its ρ (m) and α (deg) from the sonar.
    pub truth_rho_m: f64,
    /// Its α (deg).
    pub truth_alpha_deg: f64,
    /// Beams that met it.
    pub beams: usize,
    /// The id of the wall found that matched it, with the ρ and α errors (found − truth).
    pub found: Option<(u64, f64, f64)>,
}

/// The score of one revolution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RevolutionScore {
    /// Time of its last ping (s since the first ping).
    pub time_s: f64,
    /// Index of its last ping (0-based).
    pub ping: u64,
    /// The expected walls, each with what matched it.
    pub expected: Vec<WallMatch>,
    /// Ids of the false walls.
    pub false_walls: Vec<u64>,
    /// The truth's target (truth wall index), if any.
    pub truth_target: Option<usize>,
    /// The wall found as target, by the truth wall it matched (`Some(None)`: a target that
    /// matches no truth wall), if any.
    pub found_target: Option<Option<usize>>,
    /// The target is right.
    pub target_ok: bool,
    /// Nothing missed, nothing false, target right.
    pub pass: bool,
}

impl RevolutionScore {
    /// Expected walls no wall matched.
    pub fn missed(&self) -> usize {
        self.expected.iter().filter(|m| m.found.is_none()).count()
    }

    /// The largest |Δρ| (m) and |Δα| (deg) of the matched walls.
    pub fn worst(&self) -> (f64, f64) {
        self.expected
            .iter()
            .filter_map(|m| m.found)
            .fold((0.0, 0.0), |(r, a), (_, dr, da)| {
                (r.max(dr.abs()), a.max(da.abs()))
            })
    }
}

/// The score of a recording.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Score {
    /// Every full revolution.
    pub revolutions: Vec<RevolutionScore>,
}

/// The figures of a [`Score`], for its summary line and for comparing two.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Summary {
    /// Revolutions scored.
    pub revolutions: usize,
    /// Revolutions that passed.
    pub passed: usize,
    /// Expected walls, over all revolutions.
    pub expected: usize,
    /// Of those, found.
    pub found: usize,
    /// False walls, over all revolutions.
    pub false_walls: usize,
    /// Revolutions with the target right.
    pub target_right: usize,
    /// Largest and mean |Δρ| of matched walls (m).
    pub rho_max_m: f64,
    /// Mean |Δρ| (m).
    pub rho_mean_m: f64,
    /// Largest |Δα| (deg).
    pub alpha_max_deg: f64,
    /// Mean |Δα| (deg).
    pub alpha_mean_deg: f64,
}

impl Score {
    /// The figures over every revolution.
    pub fn summary(&self) -> Summary {
        let mut s = Summary {
            revolutions: self.revolutions.len(),
            ..Summary::default()
        };
        let (mut sr, mut sa, mut n) = (0.0, 0.0, 0usize);
        for r in &self.revolutions {
            s.passed += usize::from(r.pass);
            s.expected += r.expected.len();
            s.found += r.expected.len() - r.missed();
            s.false_walls += r.false_walls.len();
            s.target_right += usize::from(r.target_ok);
            for (_, dr, da) in r.expected.iter().filter_map(|m| m.found) {
                s.rho_max_m = s.rho_max_m.max(dr.abs());
                s.alpha_max_deg = s.alpha_max_deg.max(da.abs());
                sr += dr.abs();
                sa += da.abs();
                n += 1;
            }
        }
        if n > 0 {
            s.rho_mean_m = sr / n as f64;
            s.alpha_mean_deg = sa / n as f64;
        }
        s
    }

    /// True when every revolution passed (and there was one).
    pub fn all_pass(&self) -> bool {
        !self.revolutions.is_empty() && self.revolutions.iter().all(|r| r.pass)
    }
}

impl Summary {
    /// The order `tune` improves by: more revolutions passing, then fewer missed and false
    /// walls, more right targets, then smaller mean errors. Greater is better.
    pub fn rank(&self) -> (usize, i64, usize, i64) {
        let errors = self.expected - self.found + self.false_walls;
        // Mean errors in µm and millidegrees: a total order without floats.
        let err = (self.rho_mean_m * 1e6) as i64 + (self.alpha_mean_deg * 1e3) as i64;
        (self.passed, -(errors as i64), self.target_right, -err)
    }

    /// One line: what passed and the errors.
    pub fn line(&self) -> String {
        format!(
            "{}/{} revolutions pass · walls found {}/{} · false {} · target right {}/{} · \
             ρ error max {:.3} m mean {:.3} m · α error max {:.2}° mean {:.2}°",
            self.passed,
            self.revolutions,
            self.found,
            self.expected,
            self.false_walls,
            self.target_right,
            self.revolutions,
            self.rho_max_m,
            self.rho_mean_m,
            self.alpha_max_deg,
            self.alpha_mean_deg
        )
    }
}

/// One beam of a revolution: where it looked from, its compass bearing and how far it reached.
#[derive(Debug, Clone, Copy)]
struct Beam {
    bearing_deg: f64,
    from_ne: Option<[f64; 2]>,
    range_m: f64,
}

/// Scores a stream of events against a truth as they come, extracting as `extract` does (the
/// wall ids in a score are the ones `extract` prints).
pub struct Scorer {
    extractor: Extractor,
    truth: Truth,
    tol: Tolerances,
    sector: TargetParams,
    beams: Vec<Beam>,
    last_revolution_beams: usize,
    score: Score,
    /// Time of the first ping (s): the truth's track counts from it.
    t0: Option<f64>,
    /// Added to heading + head angle to make a compass bearing (deg).
    mount_offset_deg: f64,
}

impl Scorer {
    /// A scorer of walls extracted with `params` against `truth`.
    pub fn new(params: &Params, truth: Truth, tol: Tolerances) -> Result<Self, String> {
        let extractor = Extractor::new(params.clone(), Every::Scan).map_err(|e| e.to_string())?;
        Ok(Self {
            extractor,
            sector: params.target.clone(),
            truth,
            tol,
            beams: Vec::new(),
            last_revolution_beams: 0,
            score: Score::default(),
            t0: None,
            mount_offset_deg: params.buffer.mount_offset_deg,
        })
    }

    /// Where the sonar was at `t_s` (since the first ping), in the truth's frame: the truth's
    /// own track when it has one (so a navigation bug cannot move the truth with the walls),
    /// else the navigation's position `nav`, else the truth's fixed `sonar_ne`.
    fn sonar(&self, t_s: f64, nav: Option<[f64; 2]>) -> [f64; 2] {
        if self.truth.track.is_empty() {
            nav.unwrap_or(self.truth.sonar_ne)
        } else {
            self.truth.sonar_at(t_s)
        }
    }

    /// Takes one event.
    pub fn push(&mut self, ev: &Event) {
        let line = self.extractor.push(ev);
        if let Event::Ping(p) = ev
            && let Some(pair) = self.extractor.last_paired()
        {
            let t = p.time_s - *self.t0.get_or_insert(p.time_s);
            // The beam's compass bearing with this module's own geometry: heading plus head
            // angle plus the mount offset, clockwise from north.
            let bearing_deg =
                (pair.heading_deg + p.head_angle_deg + self.mount_offset_deg).rem_euclid(360.0);
            let from = self.sonar(t, pair.position_ne);
            self.beams.push(Beam {
                bearing_deg,
                from_ne: Some(from),
                range_m: p.bin_length_m * p.intensities.len() as f64,
            });
        }
        if let Some(l) = line {
            self.revolution(&l);
        }
    }

    /// The score so far (the last, partial revolution left out).
    pub fn score(&self) -> &Score {
        &self.score
    }

    /// Ends the stream: the last revolution counts when it is nearly whole.
    pub fn finish(mut self) -> Score {
        if let Some(l) = self.extractor.finish()
            && self.beams.len() * 10 >= self.last_revolution_beams * 9
            && self.last_revolution_beams > 0
        {
            self.revolution(&l);
        }
        self.score
    }

    fn revolution(&mut self, line: &ExtractLine) {
        let beams = std::mem::take(&mut self.beams);
        self.last_revolution_beams = beams.len();
        let sonar = self.sonar(line.time_s, line.position_ne);
        let r = score_revolution(&self.truth, &self.tol, &self.sector, line, sonar, &beams);
        self.score.revolutions.push(r);
    }
}

/// Scores every revolution of `events`.
pub fn score_events<'a>(
    events: impl IntoIterator<Item = &'a Event>,
    params: &Params,
    truth: &Truth,
    tol: &Tolerances,
) -> Result<Score, String> {
    score_with(Scorer::new(params, truth.clone(), *tol)?, events)
}

/// As [`score_events`] with the pipeline run only at each revolution's end (several times
/// faster): the same walls, but ids (and the target's hysteresis) of those extractions alone.
/// For the tuner's search, which compares pass counts; the set it writes is scored again with
/// [`score_events`].
pub fn score_events_in_search<'a>(
    events: impl IntoIterator<Item = &'a Event>,
    params: &Params,
    truth: &Truth,
    tol: &Tolerances,
) -> Result<Score, String> {
    let mut s = Scorer::new(params, truth.clone(), *tol)?;
    s.extractor.extract_only_at_lines();
    score_with(s, events)
}

fn score_with<'a>(
    mut s: Scorer,
    events: impl IntoIterator<Item = &'a Event>,
) -> Result<Score, String> {
    for ev in events {
        s.push(ev);
    }
    Ok(s.finish())
}

/// The truth wall `seg`'s (ρ, α) from `p` (m, deg).
fn line_from(seg: &TruthSegment, p: [f64; 2]) -> (f64, f64) {
    let (dn, de) = (seg.b_ne[0] - seg.a_ne[0], seg.b_ne[1] - seg.a_ne[1]);
    let len = dn.hypot(de);
    let (mut nn, mut ne) = (-de / len, dn / len);
    let mut rho = (seg.a_ne[0] - p[0]) * nn + (seg.a_ne[1] - p[1]) * ne;
    if rho < 0.0 {
        (rho, nn, ne) = (-rho, -nn, -ne);
    }
    (rho, wrap360(ne.atan2(nn).to_degrees()))
}

/// Where a ray from `o` along `d` meets the segment a–b: its distance, if ahead.
fn ray_hit(o: [f64; 2], d: [f64; 2], a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let den = d[0] * e[1] - d[1] * e[0];
    if den.abs() < 1e-12 {
        return None;
    }
    let w = [a[0] - o[0], a[1] - o[1]];
    let t = (w[0] * e[1] - w[1] * e[0]) / den;
    let u = (w[0] * d[1] - w[1] * d[0]) / den;
    (t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
}

/// Which side of the segment's line `p` lies on: positive on the left of a → b, negative on
/// the right, zero on the line.
fn side_of(seg: &TruthSegment, p: [f64; 2]) -> f64 {
    let (dn, de) = (seg.b_ne[0] - seg.a_ne[0], seg.b_ne[1] - seg.a_ne[1]);
    dn * (p[1] - seg.a_ne[1]) - de * (p[0] - seg.a_ne[0])
}

/// Beams that meet each truth wall first, from the side of it the sonar is on at `sonar` (the
/// revolution's end): a moving sonar that has crossed a wall's line since a beam met it (a side
/// passage's wall seen through the opening, then passed) sees that face from behind, and no wall
/// is there to report.
fn beams_per_wall(truth: &Truth, beams: &[Beam], sonar: [f64; 2]) -> Vec<usize> {
    let mut counts = vec![0; truth.walls.len()];
    for b in beams {
        let o = b.from_ne.unwrap_or(sonar);
        let t = b.bearing_deg.to_radians();
        let d = [t.cos(), t.sin()];
        let first = truth
            .walls
            .iter()
            .enumerate()
            .filter_map(|(k, w)| ray_hit(o, d, w.a_ne, w.b_ne).map(|r| (k, r)))
            .filter(|(_, r)| *r <= b.range_m)
            .min_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((k, _)) = first
            && side_of(&truth.walls[k], o) * side_of(&truth.walls[k], sonar) > 0.0
        {
            counts[k] += 1;
        }
    }
    counts
}

fn in_sector(a: f64, s: &TargetParams) -> bool {
    if s.sector_min_deg <= s.sector_max_deg {
        a >= s.sector_min_deg && a <= s.sector_max_deg
    } else {
        a >= s.sector_min_deg || a <= s.sector_max_deg
    }
}

/// The score of one revolution's line, the sonar at `sonar` in the truth's frame.
fn score_revolution(
    truth: &Truth,
    tol: &Tolerances,
    sector: &TargetParams,
    line: &ExtractLine,
    sonar: [f64; 2],
    beams: &[Beam],
) -> RevolutionScore {
    let lines: Vec<(f64, f64)> = truth.walls.iter().map(|w| line_from(w, sonar)).collect();
    // Truth walls on one line (the two sides of a doorway) are one wall, as the engine makes
    // them: each counts under the first of its line, with the beams of all.
    let rep: Vec<usize> = (0..lines.len())
        .map(|i| {
            (0..=i)
                .find(|&j| {
                    (lines[i].0 - lines[j].0).abs() <= tol.rho_m
                        && bearing_diff(lines[i].1, lines[j].1) <= tol.alpha_deg
                })
                .unwrap_or(i)
        })
        .collect();
    let mut counts = vec![0; lines.len()];
    for (i, c) in beams_per_wall(truth, beams, sonar).into_iter().enumerate() {
        counts[rep[i]] += c;
    }
    // Every (truth, found) pair within tolerance, best first.
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, &(rho, alpha)) in lines.iter().enumerate().filter(|(i, _)| rep[*i] == *i) {
        for (j, w) in line.walls.iter().enumerate() {
            let (dr, da) = (w.rho_m - rho, bearing_diff(w.alpha_deg, alpha));
            if dr.abs() <= tol.rho_m && da <= tol.alpha_deg {
                let cost = (dr / tol.rho_m).powi(2) + (da / tol.alpha_deg).powi(2);
                pairs.push((cost, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut truth_of, mut found_of) = (vec![None; line.walls.len()], vec![None; lines.len()]);
    for &(_, i, j) in &pairs {
        if truth_of[j].is_none() && found_of[i].is_none() {
            truth_of[j] = Some(i);
            found_of[i] = Some(j);
        }
    }
    let expected: Vec<WallMatch> = (0..lines.len())
        .filter(|&i| rep[i] == i && counts[i] >= tol.min_beams)
        .map(|i| WallMatch {
            truth: i,
            truth_rho_m: lines[i].0,
            truth_alpha_deg: lines[i].1,
            beams: counts[i],
            found: found_of[i].map(|j| {
                let w = &line.walls[j];
                let da = wrap180(w.alpha_deg - lines[i].1);
                (w.id, w.rho_m - lines[i].0, da)
            }),
        })
        .collect();
    // False: matching no truth wall at all (a duplicate of a matched one included).
    let false_walls: Vec<u64> = line
        .walls
        .iter()
        .zip(&truth_of)
        .filter(|(_, t)| t.is_none())
        .map(|(w, _)| w.id)
        .collect();
    // The nearest expected wall with its normal in the sector, the sector narrowed and widened
    // by the α tolerance: a wall on the sector's edge may be taken or not.
    let nearest_in = |widen: f64| {
        let s = TargetParams {
            sector_min_deg: sector.sector_min_deg - widen,
            sector_max_deg: sector.sector_max_deg + widen,
            ..sector.clone()
        };
        expected
            .iter()
            .filter(|m| in_sector(wrap180(m.truth_alpha_deg - line.heading_deg), &s))
            .min_by(|a, b| a.truth_rho_m.total_cmp(&b.truth_rho_m))
            .map(|m| m.truth)
    };
    let (strict, wide) = (nearest_in(-tol.alpha_deg), nearest_in(tol.alpha_deg));
    let truth_target = strict.or(wide);
    let found_target = line.target.as_ref().map(|t| {
        line.walls
            .iter()
            .position(|w| w.id == t.id)
            .and_then(|j| truth_of[j])
    });
    let target_ok = match found_target {
        None => strict.is_none(),
        Some(None) => false,
        Some(Some(f)) => Some(f) == strict || Some(f) == wide,
    };
    let pass = target_ok && false_walls.is_empty() && expected.iter().all(|m| m.found.is_some());
    RevolutionScore {
        time_s: line.time_s,
        ping: line.ping,
        expected,
        false_walls,
        truth_target,
        found_target,
        target_ok,
        pass,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_a_segment_ahead_only() {
        assert_eq!(
            ray_hit([0.0, 0.0], [1.0, 0.0], [4.0, -1.0], [4.0, 1.0]),
            Some(4.0)
        );
        assert_eq!(
            ray_hit([0.0, 0.0], [-1.0, 0.0], [4.0, -1.0], [4.0, 1.0]),
            None
        );
        assert_eq!(
            ray_hit([0.0, 0.0], [1.0, 0.0], [4.0, 1.0], [4.0, 2.0]),
            None
        );
    }

    #[test]
    fn beams_count_from_the_side_the_sonar_ends_on() {
        // A wall across north at 4 m; twenty beams meet it from the south while the sonar
        // drives north along east 0.
        let seg = TruthSegment {
            name: String::new(),
            a_ne: [4.0, 1.0],
            b_ne: [4.0, 3.0],
        };
        let truth = Truth {
            format: String::new(),
            version: 1,
            walls: vec![seg],
            sonar_ne: [0.0; 2],
            track: Vec::new(),
        };
        let beams: Vec<Beam> = (0..20)
            .map(|k| Beam {
                bearing_deg: 45.0,
                from_ne: Some([1.0 + 0.1 * k as f64, 0.0]),
                range_m: 10.0,
            })
            .collect();
        // Still south of it at the end: every beam counts; past its line: none does.
        assert_eq!(beams_per_wall(&truth, &beams, [3.9, 0.0]), vec![20]);
        assert_eq!(beams_per_wall(&truth, &beams, [4.2, 0.0]), vec![0]);
    }

    #[test]
    fn a_wall_s_line_is_seen_from_where_the_sonar_is() {
        let seg = TruthSegment {
            name: String::new(),
            a_ne: [4.0, -1.0],
            b_ne: [4.0, 1.0],
        };
        let (rho, alpha) = line_from(&seg, [1.0, 0.0]);
        assert!(
            (rho - 3.0).abs() < 1e-12 && alpha.abs() < 1e-9,
            "{rho} {alpha}"
        );
        let (rho, alpha) = line_from(&seg, [5.0, 0.0]);
        assert!(
            (rho - 1.0).abs() < 1e-12 && (alpha - 180.0).abs() < 1e-9,
            "{rho} {alpha}"
        );
    }
}
