//! Auto-tune: searches the parameter keys asked for, within their table ranges, for the set that
//! scores best against a pool's truth (`Summary::rank`). Deterministic for a given seed and
//! number of evaluations: a random phase over the whole ranges, then rounds of a coordinate
//! search around the best set with shrinking steps. A wall-clock budget may end it sooner (then
//! the result depends on the machine's speed: the report says when that happened).

use serde_json::Value;

use super::score::{Score, Summary, Tolerances, score_events, score_events_in_search};
use super::truth::Truth;
use crate::engine::Params;
use crate::engine::param_table::{Kind, PARAMS, ParamMeta, get_from, set, values};
use crate::source::Event;

/// The keys searched when none are given: the wall filter's threshold and maxVal, the window
/// width, the clustering radius and the outlier gate.
pub const DEFAULT_KEYS: &[&str] = &[
    "filter.threshold",
    "filter.initial_max",
    "fit.window_deg",
    "cluster.chiu_radius",
    "outlier.max_point_error_m",
];

/// What to search and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneSpec {
    /// The keys searched.
    pub keys: Vec<&'static str>,
    /// Evaluations at most (each is one pass over the recording).
    pub evals: usize,
    /// Wall-clock seconds at most.
    pub budget_s: f64,
    /// The random phase's seed.
    pub seed: u64,
}

impl Default for TuneSpec {
    fn default() -> Self {
        Self {
            keys: DEFAULT_KEYS.to_vec(),
            evals: 240,
            budget_s: 60.0,
            seed: 1,
        }
    }
}

/// The keys of a `--keys` list, checked against the table (numbers only).
pub fn parse_keys(list: &str) -> Result<Vec<&'static str>, String> {
    list.split(',')
        .map(str::trim)
        .filter(|k| !k.is_empty())
        .map(|k| match PARAMS.iter().find(|m| m.key == k) {
            Some(m) if matches!(m.kind, Kind::Int { .. } | Kind::Real { .. }) => Ok(m.key),
            Some(_) => Err(format!(
                "{k}: not a number parameter; tune searches numbers"
            )),
            None => Err(format!("{k}: not a parameter key (see `sonarwall params`)")),
        })
        .collect()
}

/// Where the search is, for a progress bar and a best-so-far table.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Evaluations done.
    pub done: usize,
    /// Evaluations planned.
    pub planned: usize,
    /// The best set so far and its summary.
    pub best: Params,
    /// Its summary.
    pub best_summary: Summary,
}

/// The outcome of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneResult {
    /// The best set found.
    pub best: Params,
    /// Its score.
    pub best_score: Score,
    /// The starting set's score.
    pub start_score: Score,
    /// Evaluations done (sets the rules refused are not counted).
    pub evals: usize,
    /// The wall-clock budget ended the search before its evaluations were done.
    pub budget_hit: bool,
    /// The keys whose value changed: key, old, new.
    pub changed: Vec<(&'static str, Value, Value)>,
}

/// A deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A key's search range: the table's slider range, logarithmic when the slider is.
fn range_of(m: &ParamMeta) -> (f64, f64, bool, bool) {
    match m.kind {
        Kind::Int { ui: (lo, hi), .. } => (lo as f64, hi as f64, false, true),
        Kind::Real {
            ui: (lo, hi), log, ..
        } => (lo, hi, log && lo > 0.0, false),
        _ => (0.0, 0.0, false, false),
    }
}

/// The value at fraction `f` (0–1) of the key's range.
fn value_at(m: &ParamMeta, f: f64) -> Value {
    let (lo, hi, log, int) = range_of(m);
    let f = f.clamp(0.0, 1.0);
    let x = if log {
        (lo.ln() + f * (hi.ln() - lo.ln())).exp()
    } else {
        lo + f * (hi - lo)
    };
    if int {
        Value::from(x.round() as i64)
    } else {
        // Three significant digits: a set an operator can read and type (0.0659, not
        // 0.0659388990343358); finer than any difference a score can tell.
        Value::from(three_digits(x).clamp(lo, hi))
    }
}

/// `x` to three significant digits.
fn three_digits(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(2 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// Where value `v` lies in the key's range (0–1).
fn fraction_of(m: &ParamMeta, v: &Value) -> f64 {
    let (lo, hi, log, _) = range_of(m);
    let x = v.as_f64().unwrap_or(lo);
    let f = if log && x > 0.0 {
        (x.ln() - lo.ln()) / (hi.ln() - lo.ln())
    } else if hi > lo {
        (x - lo) / (hi - lo)
    } else {
        0.0
    };
    f.clamp(0.0, 1.0)
}

/// The state of a search.
struct Search<'a, F: FnMut(&Progress) -> bool> {
    events: &'a [Event],
    truth: &'a Truth,
    tol: &'a Tolerances,
    spec: &'a TuneSpec,
    began: std::time::Instant,
    best: (Params, Score, Summary),
    evals: usize,
    budget_hit: bool,
    stopped: bool,
    progress: &'a mut F,
}

impl<F: FnMut(&Progress) -> bool> Search<'_, F> {
    /// Evaluations and time are left, and no one stopped it.
    fn going(&self) -> bool {
        self.evals < self.spec.evals && !self.budget_hit && !self.stopped
    }

    /// Scores `p` and keeps it when it ranks better; false when the search is over.
    fn try_set(&mut self, p: Params) -> bool {
        if !self.going() {
            return false;
        }
        if self.began.elapsed().as_secs_f64() > self.spec.budget_s {
            self.budget_hit = true;
            return false;
        }
        let Ok(score) = score_events_in_search(self.events, &p, self.truth, self.tol) else {
            return true;
        };
        self.evals += 1;
        let s = score.summary();
        if s.rank() > self.best.2.rank() {
            self.best = (p, score, s);
        }
        let go = (self.progress)(&Progress {
            done: self.evals,
            planned: self.spec.evals,
            best: self.best.0.clone(),
            best_summary: self.best.2,
        });
        self.stopped = !go;
        go
    }
}

/// Searches `spec.keys` from `start` for the set scoring best on `events` against `truth`;
/// `progress` is told after every evaluation and stops the search by returning false.
pub fn tune(
    events: &[Event],
    truth: &Truth,
    tol: &Tolerances,
    start: &Params,
    spec: &TuneSpec,
    mut progress: impl FnMut(&Progress) -> bool,
) -> Result<TuneResult, String> {
    let metas: Vec<&ParamMeta> = spec
        .keys
        .iter()
        .filter_map(|k| PARAMS.iter().find(|m| m.key == *k))
        .collect();
    // The search compares scores of one kind (extracting at revolution ends only); the start and
    // the best are reported as `score` scores them.
    let start_score = score_events(events, start, truth, tol)?;
    let searched = score_events_in_search(events, start, truth, tol)?;
    let mut search = Search {
        events,
        truth,
        tol,
        spec,
        began: std::time::Instant::now(),
        best: (start.clone(), searched.clone(), searched.summary()),
        evals: 1,
        budget_hit: false,
        stopped: false,
        progress: &mut progress,
    };
    let mut rng = Rng(spec.seed);
    // Random phase: a third of the evaluations over the whole ranges.
    for _ in 0..spec.evals / 3 {
        let mut p = start.clone();
        for m in &metas {
            if let Ok(q) = set(&p, m.key, value_at(m, rng.unit())) {
                p = q;
            }
        }
        if !search.try_set(p) {
            break;
        }
    }
    // Coordinate rounds around the best, the step halving each round.
    let mut step = 0.25;
    'rounds: while search.going() {
        let mut improved = false;
        for m in &metas {
            let here = fraction_of(m, &get_from(&values(&search.best.0), m.key));
            for f in [
                here - step,
                here + step,
                here - step / 2.0,
                here + step / 2.0,
            ] {
                let Ok(p) = set(&search.best.0, m.key, value_at(m, f)) else {
                    continue;
                };
                if p == search.best.0 {
                    continue;
                }
                let before = search.best.2.rank();
                if !search.try_set(p) {
                    break 'rounds;
                }
                improved |= search.best.2.rank() > before;
            }
        }
        if !improved {
            step /= 2.0;
            if step < 1.0 / 512.0 {
                break;
            }
        }
    }
    let (evals, budget_hit) = (search.evals, search.budget_hit);
    let best = search.best;
    let (best_params, _, _) = best;
    let best_score = score_events(events, &best_params, truth, tol)?;
    let changed = crate::engine::param_table::diff(start, &best_params);
    Ok(TuneResult {
        best: best_params,
        best_score,
        start_score,
        evals,
        budget_hit,
        changed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proposed_values_have_three_significant_digits() {
        assert_eq!(three_digits(0.065_938_899_034_335_8), 0.0659);
        assert_eq!(three_digits(1234.5), 1230.0);
        assert_eq!(three_digits(-2.345_67), -2.35);
        for m in PARAMS.iter().filter(|m| !range_of(m).3) {
            for k in 0..=40 {
                let v = value_at(m, f64::from(k) / 40.0).as_f64().expect("a number");
                let digits = format!("{:e}", v);
                let mantissa = digits.split('e').next().unwrap_or_default();
                let significant = mantissa.chars().filter(char::is_ascii_digit).count();
                assert!(significant <= 3, "{}: {v}", m.key);
            }
        }
    }

    #[test]
    fn keys_are_checked_against_the_table() {
        assert_eq!(
            parse_keys("filter.threshold, fit.window_deg").expect("keys"),
            ["filter.threshold", "fit.window_deg"]
        );
        assert!(
            parse_keys("filter.nope")
                .unwrap_err()
                .contains("not a parameter key")
        );
        assert!(
            parse_keys("filter.pick")
                .unwrap_err()
                .contains("not a number")
        );
    }

    #[test]
    fn values_span_the_slider_range_and_come_back_to_their_fraction() {
        let m = PARAMS
            .iter()
            .find(|m| m.key == "cluster.chiu_radius")
            .expect("key");
        // Values are rounded to three significant digits: back to within half a per cent.
        let v = value_at(m, 0.5);
        assert!((fraction_of(m, &v) - 0.5).abs() < 0.005, "{v}");
        assert_eq!(
            value_at(m, fraction_of(m, &v)),
            v,
            "a rounded value is its own"
        );
        let t = PARAMS
            .iter()
            .find(|m| m.key == "filter.threshold")
            .expect("key");
        assert_eq!(value_at(t, 1.0), Value::from(255));
        assert_eq!(value_at(t, 0.0), Value::from(0));
    }
}
