//! What every parameter is: its key, a label and a sentence for the operator, its unit, the
//! values it may take and the range a slider offers. [`Params::validate`] checks ranges from this
//! table and the tuning panel draws itself from it, so a parameter is described once. Values are
//! read and written by key through the parameters' serde form.

use serde_json::Value;

use super::params::{Params, ParamsError};

/// The values a parameter may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A whole number in `lo..=hi`; the slider offers `ui`.
    Int {
        /// Smallest valid value.
        lo: i64,
        /// Largest valid value.
        hi: i64,
        /// Slider range.
        ui: (i64, i64),
    },
    /// A real number between `lo` and `hi` (each bound excluded when its flag says so).
    Real {
        /// Lower bound.
        lo: f64,
        /// The lower bound itself is invalid.
        lo_open: bool,
        /// Upper bound (may be infinite).
        hi: f64,
        /// The upper bound itself is invalid.
        hi_open: bool,
        /// Slider range.
        ui: (f64, f64),
        /// Logarithmic slider.
        log: bool,
        /// `Some(v)`: the parameter may be off (TOML: absent); `v` is what switching it on gives.
        optional: Option<f64>,
    },
    /// On or off.
    Bool,
    /// One of these names.
    Choice(&'static [&'static str]),
}

/// One parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamMeta {
    /// `section.field`, as in TOML files and error messages.
    pub key: &'static str,
    /// Short label for a widget.
    pub label: &'static str,
    /// What it does, for the operator.
    pub doc: &'static str,
    /// Unit suffix (`m`, `°`, `s`, `m²`, `×` or empty).
    pub unit: &'static str,
    /// Valid values.
    pub kind: Kind,
}

/// The pipeline stages the parameters belong to, in order: (TOML section, heading).
pub const SECTIONS: &[(&str, &str)] = &[
    ("filter", "1 · Wall filter (Algorithm 1)"),
    ("buffer", "2 · Scan buffer"),
    ("fit", "3 · Window fits (eqs. 3–4)"),
    ("outlier", "4 · Outliers (eq. 2)"),
    ("cluster", "5 · Clustering (Algorithm 3)"),
    ("refit", "6 · Refit"),
    ("merge", "7 · One line, one wall"),
    ("track", "8 · Wall ids"),
    ("target", "9 · Target"),
    ("alarms", "10 · Alarms"),
    ("motion", "11 · Motion from the sweep"),
];

const INF: f64 = f64::INFINITY;

const fn int(lo: i64, hi: i64, ui: (i64, i64)) -> Kind {
    Kind::Int { lo, hi, ui }
}

/// A real in (lo|[lo, hi)|hi], with its slider, log scale and off state.
const fn bounded(
    (lo, lo_open): (f64, bool),
    (hi, hi_open): (f64, bool),
    ui: (f64, f64),
    log: bool,
    optional: Option<f64>,
) -> Kind {
    Kind::Real {
        lo,
        lo_open,
        hi,
        hi_open,
        ui,
        log,
        optional,
    }
}

const fn real(lo: f64, lo_open: bool, hi: f64, hi_open: bool, ui: (f64, f64)) -> Kind {
    bounded((lo, lo_open), (hi, hi_open), ui, false, None)
}

const fn log_real(lo: f64, lo_open: bool, hi: f64, hi_open: bool, ui: (f64, f64)) -> Kind {
    bounded((lo, lo_open), (hi, hi_open), ui, true, None)
}

const fn opt(lo: f64, lo_open: bool, hi: f64, hi_open: bool, ui: (f64, f64), on: f64) -> Kind {
    bounded((lo, lo_open), (hi, hi_open), ui, false, Some(on))
}

const fn p(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    kind: Kind,
    doc: &'static str,
) -> ParamMeta {
    ParamMeta {
        key,
        label,
        doc,
        unit,
        kind,
    }
}

/// Every parameter, in pipeline order.
pub const PARAMS: &[ParamMeta] = &[
    p(
        "filter.threshold",
        "threshold",
        "",
        int(0, 255, (0, 255)),
        "initial threshold; a bin counts when strictly above it (0–255)",
    ),
    p(
        "filter.initial_max",
        "initial maxVal",
        "",
        int(0, 255, (0, 255)),
        "the threshold becomes maxVal + margin after a run",
    ),
    p(
        "filter.run_length",
        "run length",
        "bins",
        int(1, 10_000, (1, 10)),
        "bright bins in a row that make a wall candidate",
    ),
    p(
        "filter.threshold_margin",
        "margin",
        "",
        int(0, 255, (0, 255)),
        "added to maxVal after each run",
    ),
    p(
        "filter.min_range_m",
        "min range",
        "m",
        real(0.0, false, INF, true, (0.0, 5.0)),
        "bins nearer than this are ignored (near-field ringing)",
    ),
    p(
        "filter.max_range_m",
        "max range",
        "m",
        opt(0.0, true, INF, true, (0.5, 100.0), 20.0),
        "bins farther than this are ignored",
    ),
    p(
        "filter.pick",
        "wall bin",
        "",
        Kind::Choice(&["paper", "leading_edge", "peak"]),
        "which bin of the bright run is the wall: the paper's third, the first, or the brightest",
    ),
    p(
        "filter.skip_ringing",
        "skip ringing",
        "",
        Kind::Bool,
        "a bright run that starts at the first bin considered and decays is the transducer \
       ringing, not a wall",
    ),
    p(
        "buffer.step_deg",
        "step",
        "°",
        opt(0.0, true, 90.0, false, (0.05, 10.0), 1.8),
        "the head's step; off = what the sonar reports or its head angles show",
    ),
    p(
        "buffer.fallback_step_deg",
        "fallback step",
        "°",
        real(0.0, true, 90.0, false, (0.05, 10.0)),
        "the step assumed until the sonar or its head angles tell",
    ),
    p(
        "buffer.max_age_s",
        "max age",
        "s",
        opt(0.0, true, INF, true, (1.0, 600.0), 30.0),
        "points older than this are dropped",
    ),
    p(
        "buffer.mount_offset_deg",
        "mount offset",
        "°",
        real(-INF, true, INF, true, (-180.0, 180.0)),
        "added to heading + head angle",
    ),
    p(
        "fit.method",
        "fit method",
        "",
        Kind::Choice(&["polar", "xy"]),
        "polar least squares (eqs. 3–4) or orthogonal least squares in north/east",
    ),
    p(
        "fit.window_points",
        "window",
        "points",
        int(2, 10_000, (2, 41)),
        "points a window gathers, nearest in bearing first (the paper's WindowSize)",
    ),
    p(
        "fit.window_deg",
        "window width",
        "°",
        real(0.0, false, 180.0, false, (0.0, 90.0)),
        "a window also takes every point within this width; 0 = count only (the paper)",
    ),
    p(
        "fit.max_window_deg",
        "max width",
        "°",
        real(0.0, true, 180.0, false, (1.0, 90.0)),
        "a window never reaches further than this",
    ),
    p(
        "fit.min_points",
        "min points",
        "",
        int(2, 10_000, (2, 41)),
        "fewest points for a fit when a gap cuts a window short",
    ),
    p(
        "fit.gap_factor",
        "gap factor",
        "×",
        real(1.0, false, 100.0, false, (1.0, 10.0)),
        "neighbours further apart than this × the beam's advance per ping are a gap",
    ),
    p(
        "outlier.max_point_error_m",
        "max point error",
        "m",
        real(0.0, true, INF, true, (0.01, 1.0)),
        "one point farther than this from its eq. 2 prediction rejects the fit",
    ),
    p(
        "outlier.max_mse_m2",
        "max MSE",
        "m²",
        log_real(0.0, true, INF, true, (0.0001, 0.1)),
        "a fit with a larger mean squared error is rejected",
    ),
    p(
        "outlier.max_error_share",
        "max error share",
        "",
        opt(0.0, true, 1.0, false, (0.3, 1.0), 0.8),
        "one point carrying more of the squared error rejects the fit",
    ),
    p(
        "outlier.max_incidence_deg",
        "max incidence",
        "°",
        real(0.0, true, 90.0, true, (30.0, 89.0)),
        "beams more oblique than this reject the fit",
    ),
    p(
        "cluster.method",
        "cluster method",
        "",
        Kind::Choice(&["growing", "chiu"]),
        "the paper's growing radius, or Chiu's fixed radius with accept/reject ratios",
    ),
    p(
        "cluster.start_radius",
        "start radius",
        "",
        real(0.0, true, 2.0, false, (0.005, 0.5)),
        "growing: first radius in the normalised (ρ, α) square",
    ),
    p(
        "cluster.radius_growth",
        "radius growth",
        "×",
        real(1.0, false, INF, true, (1.0, 3.0)),
        "growing: radius factor per cluster (Chen 1.5, Chiu 1.25)",
    ),
    p(
        "cluster.stop_ratio",
        "stop ratio",
        "",
        real(0.0, true, 1.0, true, (0.01, 0.9)),
        "growing: stop below this fraction of the first potential",
    ),
    p(
        "cluster.chiu_radius",
        "radius ra",
        "",
        real(0.0, true, 2.0, false, (0.005, 0.5)),
        "Chiu: neighbourhood radius in the normalised square",
    ),
    p(
        "cluster.chiu_squash",
        "squash",
        "×",
        real(1.0, false, INF, true, (1.0, 3.0)),
        "Chiu: subtraction radius = squash × ra",
    ),
    p(
        "cluster.chiu_accept",
        "accept",
        "",
        real(0.0, true, 1.0, false, (0.01, 1.0)),
        "Chiu: always accept above this fraction of the first potential",
    ),
    p(
        "cluster.chiu_reject",
        "reject",
        "",
        real(0.0, true, 1.0, false, (0.01, 1.0)),
        "Chiu: stop below this fraction of the first potential",
    ),
    p(
        "cluster.rho_scale_m",
        "ρ scale",
        "m",
        opt(0.0, true, INF, true, (1.0, 100.0), 10.0),
        "fixed ρ normalisation; off = the data's ρ range",
    ),
    p(
        "cluster.min_potential",
        "min potential",
        "",
        real(0.0, false, INF, true, (0.0, 20.0)),
        "a centre needs at least this potential (about that many supporting window lines)",
    ),
    p(
        "cluster.max_clusters",
        "max clusters",
        "",
        int(1, 100_000, (1, 256)),
        "most clusters per extraction",
    ),
    p(
        "cluster.min_members",
        "min members",
        "",
        int(0, 100_000, (1, 20)),
        "clusters with fewer window lines make no wall",
    ),
    p(
        "refit.min_points",
        "refit min points",
        "",
        int(2, 100_000, (2, 50)),
        "fewest wall points for a wall",
    ),
    p(
        "refit.trim_m",
        "trim",
        "m",
        opt(0.0, true, INF, true, (0.01, 0.5), 0.08),
        "drop points this far from the refit and fit again",
    ),
    p(
        "refit.bearing_sigma_deg",
        "bearing σ",
        "°",
        opt(0.0, true, 30.0, false, (0.1, 5.0), 1.0),
        "weight points by their error along the beam's width; off = unweighted",
    ),
    p(
        "refit.range_sigma_m",
        "range σ",
        "m",
        real(0.0, true, INF, true, (0.005, 0.2)),
        "range error of one point, for the weights",
    ),
    p(
        "refit.min_span_deg",
        "min span",
        "°",
        real(0.0, false, 360.0, false, (0.0, 45.0)),
        "walls spanning less bearing are dropped (rocks, debris); 0 = keep all",
    ),
    p(
        "refit.min_length_m",
        "min length",
        "m",
        real(0.0, false, INF, true, (0.0, 3.0)),
        "walls seen over less length (pieces summed) are dropped (boulders); 0 = keep all",
    ),
    p(
        "merge.enabled",
        "merge one line's walls",
        "",
        Kind::Bool,
        "walls that are the same line become one wall with segments",
    ),
    p(
        "merge.max_alpha_deg",
        "merge angle",
        "°",
        real(0.0, false, 90.0, false, (0.0, 15.0)),
        "normals differ by at most this",
    ),
    p(
        "merge.max_distance_m",
        "merge distance",
        "m",
        real(0.0, false, INF, true, (0.0, 0.5)),
        "every segment end lies within this of the other wall's line",
    ),
    p(
        "merge.max_explained",
        "max explained",
        "",
        real(0.0, true, 1.0, false, (0.05, 1.0)),
        "a wall whose points lie on larger walls by more than this share is dropped",
    ),
    p(
        "track.max_rho_m",
        "id match ρ",
        "m",
        real(0.0, true, INF, true, (0.05, 2.0)),
        "a wall keeps the id of a wall of the last extraction this near in ρ",
    ),
    p(
        "track.max_alpha_deg",
        "id match α",
        "°",
        real(0.0, true, 180.0, false, (1.0, 30.0)),
        "… and in α",
    ),
    p(
        "track.keep_s",
        "id keep",
        "s",
        real(0.0, false, INF, true, (0.0, 120.0)),
        "a wall unseen this long loses its id",
    ),
    p(
        "target.sector_min_deg",
        "sector from",
        "°",
        real(-180.0, false, 180.0, false, (-180.0, 180.0)),
        "robot-relative, clockwise from forward",
    ),
    p(
        "target.sector_max_deg",
        "sector to",
        "°",
        real(-180.0, false, 180.0, false, (-180.0, 180.0)),
        "min > max wraps through astern",
    ),
    p(
        "target.switch_margin_m",
        "switch margin",
        "m",
        real(0.0, false, INF, true, (0.0, 1.0)),
        "keep the current target while it is within this of the nearest wall; 0 = the paper",
    ),
    p(
        "alarms.near_m",
        "too close",
        "m",
        real(0.0, false, INF, true, (0.0, 5.0)),
        "alarm when a wall is nearer than this, at any bearing (0 = off)",
    ),
    p(
        "alarms.lost_revolutions",
        "target lost after",
        "revs",
        int(1, 1000, (1, 10)),
        "alarm when no wall is in the target sector for this many revolutions",
    ),
    p(
        "motion.source",
        "motion from",
        "",
        Kind::Choice(&["auto", "sweep", "nav", "none"]),
        "auto: the navigation when there is one, else the sweep's own estimate; nav: the navigation only; none: still",
    ),
    p(
        "motion.window_revs",
        "look back",
        "revs",
        real(1.0, false, 10.0, false, (1.0, 4.0)),
        "revolutions of echoes the velocity is solved over (two see every wall twice)",
    ),
    p(
        "motion.max_speed_mps",
        "top speed",
        "m/s",
        real(0.0, true, 20.0, false, (0.1, 5.0)),
        "no velocity estimate exceeds this",
    ),
    p(
        "motion.prior_sigma_mps",
        "still prior σ",
        "m/s",
        real(0.0, true, 10.0, false, (0.01, 2.0)),
        "how far the walls must pull the estimate away from standing still",
    ),
    p(
        "motion.observable_sigma_mps",
        "observable below σ",
        "m/s",
        real(0.0, true, 10.0, false, (0.005, 0.5)),
        "an axis whose velocity σ is above this is unobservable and taken still",
    ),
    p(
        "motion.gate_m",
        "echo gate",
        "m",
        real(0.0, true, 5.0, false, (0.05, 1.0)),
        "farthest an echo may lie from its wall and still count",
    ),
];

/// The entry for `key`.
pub fn meta(key: &str) -> Option<&'static ParamMeta> {
    PARAMS.iter().find(|m| m.key == key)
}

/// The unit in words, for messages.
fn unit_words(unit: &str) -> &'static str {
    match unit {
        "m" => " metres",
        "°" => " degrees",
        "s" => " seconds",
        "m²" => " square metres",
        _ => "",
    }
}

impl Kind {
    /// Why `v` is not a valid value, or `None` when it is.
    pub fn refuse(&self, v: &Value, unit: &str) -> Option<String> {
        match *self {
            Kind::Int { lo, hi, .. } => {
                let x = v.as_i64()?;
                (x < lo || x > hi).then(|| {
                    if hi >= 10_000 {
                        format!("must be at least {lo}")
                    } else {
                        format!("must be between {lo} and {hi}")
                    }
                })
            }
            Kind::Real {
                lo,
                lo_open,
                hi,
                hi_open,
                optional,
                ..
            } => {
                if v.is_null() {
                    return optional.is_none().then(|| "must be set".to_string());
                }
                let Some(x) = v.as_f64() else {
                    return Some("must be a number".into());
                };
                let below = if lo_open { x <= lo } else { x < lo };
                let above = if hi_open { x >= hi } else { x > hi };
                (!x.is_finite() || below || above).then(|| {
                    let u = unit_words(unit);
                    if hi.is_finite() {
                        let (open, close) = (
                            if lo_open { '(' } else { '[' },
                            if hi_open { ')' } else { ']' },
                        );
                        format!("must be in {open}{lo}, {hi}{close}{u}")
                    } else if lo == 0.0 && lo_open {
                        format!("must be a positive number{}", of(u))
                    } else if lo == 0.0 {
                        format!("must be a non-negative number{}", of(u))
                    } else if lo == -INF {
                        format!("must be a finite number{}", of(u))
                    } else {
                        format!("must be at least {lo}{u}")
                    }
                })
            }
            Kind::Bool => (!v.is_boolean()).then(|| "must be true or false".into()),
            Kind::Choice(names) => {
                let ok = v.as_str().is_some_and(|s| names.contains(&s));
                (!ok).then(|| format!("must be one of {}", names.join(", ")))
            }
        }
    }
}

fn of(u: &str) -> String {
    if u.is_empty() {
        String::new()
    } else {
        format!(" of{u}")
    }
}

/// The parameters as a JSON tree, for reading and writing by key.
fn tree(p: &Params) -> Value {
    serde_json::to_value(p).unwrap_or(Value::Null)
}

/// The value of `key` (`Null` for an optional parameter that is off).
pub fn get(p: &Params, key: &str) -> Value {
    get_from(&tree(p), key)
}

/// Every value at once, for reading many keys with [`get_from`] (a panel drawing them all
/// serialises the parameters once, not once per key).
pub fn values(p: &Params) -> Value {
    tree(p)
}

/// The keys whose values differ between two sets, with both values (the change log, the A/B
/// comparison).
pub fn diff(a: &Params, b: &Params) -> Vec<(&'static str, Value, Value)> {
    let (ta, tb) = (values(a), values(b));
    PARAMS
        .iter()
        .filter_map(|m| {
            let (x, y) = (get_from(&ta, m.key), get_from(&tb, m.key));
            (x != y).then_some((m.key, x, y))
        })
        .collect()
}

/// The value of `key` in [`values`]' tree.
pub fn get_from(tree: &Value, key: &str) -> Value {
    let (section, field) = key.split_once('.').unwrap_or((key, ""));
    tree.get(section)
        .and_then(|s| s.get(field))
        .cloned()
        .unwrap_or(Value::Null)
}

/// `p` with `key` set to `v`, checked like a loaded file: the error says why a change is refused.
pub fn set(p: &Params, key: &str, v: Value) -> Result<Params, ParamsError> {
    let (section, field) = key
        .split_once('.')
        .ok_or_else(|| ParamsError(format!("{key}: not a parameter key")))?;
    let mut t = tree(p);
    let slot = t
        .get_mut(section)
        .and_then(Value::as_object_mut)
        .ok_or_else(|| ParamsError(format!("{key}: no such section")))?;
    if !slot.contains_key(field) {
        return Err(ParamsError(format!("{key}: not a parameter key")));
    }
    slot.insert(field.to_string(), v);
    let next: Params = serde_json::from_value(t).map_err(|e| ParamsError(format!("{key}: {e}")))?;
    next.validate()?;
    Ok(next)
}

impl Params {
    /// Checks ranges that would make a stage meaningless, naming the offending key: each value
    /// against its range in [`PARAMS`] (this module, which knows every key), then the rules between values.
    pub fn validate(&self) -> Result<(), ParamsError> {
        self.check_finite()?;
        check_ranges(self)?;
        let bad = |key: &str, what: &str| Err(ParamsError(format!("{key}: {what}")));
        let f = &self.fit;
        if f.min_points > f.window_points {
            return bad("fit.min_points", "must be between 2 and fit.window_points");
        }
        if f.window_deg > f.max_window_deg {
            return bad(
                "fit.window_deg",
                "must be in [0, fit.max_window_deg] degrees",
            );
        }
        let c = &self.cluster;
        if c.chiu_reject > c.chiu_accept {
            return bad(
                "cluster.chiu_accept",
                "need 0 < chiu_reject <= chiu_accept <= 1",
            );
        }
        Ok(())
    }
}

/// Checks every value against its range in [`PARAMS`]; the first one out of range, by key.
pub fn check_ranges(p: &Params) -> Result<(), ParamsError> {
    let t = tree(p);
    for m in PARAMS {
        let (section, field) = m.key.split_once('.').unwrap_or((m.key, ""));
        let v = t
            .get(section)
            .and_then(|s| s.get(field))
            .unwrap_or(&Value::Null);
        if let Some(why) = m.kind.refuse(v, m.unit) {
            return Err(ParamsError(format!("{}: {why}", m.key)));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_names_every_parameter_and_nothing_else() {
        let t = tree(&Params::default());
        let mut keys = Vec::new();
        for (section, v) in t.as_object().expect("sections") {
            assert!(
                SECTIONS.iter().any(|(s, _)| s == section),
                "{section} has no heading"
            );
            for field in v.as_object().expect("fields").keys() {
                keys.push(format!("{section}.{field}"));
            }
        }
        let mut table: Vec<String> = PARAMS.iter().map(|m| m.key.to_string()).collect();
        keys.sort();
        table.sort();
        assert_eq!(keys, table);
    }

    #[test]
    fn defaults_and_paper_are_in_range_and_sliders_lie_inside_the_valid_range() {
        check_ranges(&Params::default()).expect("defaults");
        check_ranges(&Params::paper()).expect("paper");
        for m in PARAMS {
            if let Kind::Real { lo, hi, ui, .. } = m.kind {
                assert!(ui.0 >= lo && ui.1 <= hi && ui.0 < ui.1, "{}", m.key);
            }
            if let Kind::Int { lo, hi, ui } = m.kind {
                assert!(ui.0 >= lo && ui.1 <= hi && ui.0 < ui.1, "{}", m.key);
            }
        }
    }

    #[test]
    fn a_refused_change_says_why_and_a_valid_one_applies() {
        let p = Params::default();
        let e = set(&p, "cluster.chiu_radius", serde_json::json!(3.0)).unwrap_err();
        assert_eq!(e.0, "cluster.chiu_radius: must be in (0, 2]");
        let e = set(&p, "fit.min_points", serde_json::json!(40)).unwrap_err();
        assert!(e.0.starts_with("fit.min_points"), "{e}");
        let e = set(&p, "outlier.max_mse_m2", serde_json::json!(-1.0)).unwrap_err();
        assert_eq!(
            e.0,
            "outlier.max_mse_m2: must be a positive number of square metres"
        );
        let q = set(&p, "filter.threshold", serde_json::json!(70)).expect("valid");
        assert_eq!(q.filter.threshold, 70);
        assert_eq!(get(&q, "filter.threshold"), serde_json::json!(70));
        let q = set(&p, "filter.max_range_m", serde_json::json!(12.5)).expect("switched on");
        assert_eq!(q.filter.max_range_m, Some(12.5));
        let q = set(&q, "filter.max_range_m", Value::Null).expect("switched off");
        assert_eq!(q.filter.max_range_m, None);
        assert!(set(&p, "filter.pick", serde_json::json!("brightest")).is_err());
    }
}
