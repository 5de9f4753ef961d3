//! Any legal parameter set extracts a scan in bounded time: parameters drawn from the whole
//! valid range of every key in the parameter table (extremes included), a 200-ping scan, one
//! extraction each, under a fixed budget. A tiny clustering radius once took 30 s.

use std::time::{Duration, Instant};

use proptest::prelude::*;
use serde_json::Value;
use sonarwall::engine::param_table::{Kind, PARAMS, set};
use sonarwall::engine::{Engine, Params};
use sonarwall::perf::{feed, scan_pings};
use sonarwall::source::feeder::ping_in;

/// Budget for a 200-ping scan extracted once and then after each of 10 more pings, in the
/// unoptimised test build (defaults take well under a second there).
const BUDGET: Duration = Duration::from_secs(5);

/// Time to extract a scan once, then after each of 10 more pings, with `p`.
fn extraction_time(p: &Params) -> Duration {
    let pings = scan_pings(200, 500);
    let mut engine = Engine::new(p.clone()).expect("valid");
    let (scan, more) = pings.split_at(190);
    let t = Instant::now();
    feed(&mut engine, scan);
    for (ping, heading) in more {
        let _ = engine.push(&ping_in(ping, *heading));
    }
    t.elapsed()
}

/// A value for one parameter: its bounds (just inside open ones), or anywhere on its slider.
fn draw(kind: &Kind, r: &mut impl FnMut() -> f64) -> Value {
    let pick = r();
    match *kind {
        Kind::Int { lo, hi, ui } => {
            let x = if pick < 0.25 {
                lo
            } else if pick < 0.5 {
                hi
            } else {
                ui.0 + ((ui.1 - ui.0) as f64 * r()).round() as i64
            };
            Value::from(x)
        }
        Kind::Real {
            lo,
            lo_open,
            hi,
            hi_open,
            ui,
            optional,
            ..
        } => {
            if optional.is_some() && pick < 0.2 {
                return Value::Null;
            }
            let near = |b: f64, open: bool, toward: f64| {
                if open { b + (toward - b) * 1e-6 } else { b }
            };
            let x = if pick < 0.4 && lo.is_finite() {
                near(lo, lo_open, ui.1.max(lo + 1.0))
            } else if pick < 0.6 && hi.is_finite() {
                near(hi, hi_open, ui.0)
            } else if pick < 0.6 {
                1e6
            } else {
                ui.0 + (ui.1 - ui.0) * r()
            };
            Value::from(x)
        }
        Kind::Bool => Value::from(pick < 0.5),
        Kind::Choice(names) => {
            Value::from(names[((names.len() as f64 * pick) as usize).min(names.len() - 1)])
        }
    }
}

/// Parameters drawn key by key from `seed`; a draw the rules between keys refuse is skipped.
fn params(seed: u64) -> Params {
    let mut s = seed | 1;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut p = Params::default();
    for m in PARAMS {
        if let Ok(next) = set(&p, m.key, draw(&m.kind, &mut r)) {
            p = next;
        }
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_valid_params_extract_a_scan_within_the_budget(seed in any::<u64>()) {
        let p = params(seed);
        prop_assert!(p.validate().is_ok());
        let took = extraction_time(&p);
        prop_assert!(took < BUDGET, "{took:?} for {}", p.to_toml());
    }
}

#[test]
fn the_radius_that_stalled_extraction_is_within_the_budget() {
    for radius in [1e-7, 1e-4] {
        let mut p = Params::default();
        p.cluster.chiu_radius = radius;
        p.cluster.start_radius = radius;
        let took = extraction_time(&p);
        assert!(took < BUDGET, "radius {radius}: {took:?}");
    }
}

/// Time to extract a 600-ping scan once, then after each of 10 more pings, with `p`; the
/// engine afterwards.
fn extraction_time_600(p: &Params) -> (Duration, Engine) {
    let pings = scan_pings(600, 500);
    let mut engine = Engine::new(p.clone()).expect("valid");
    let (scan, more) = pings.split_at(590);
    let t = Instant::now();
    feed(&mut engine, scan);
    for (ping, heading) in more {
        let _ = engine.push(&ping_in(ping, *heading));
    }
    (t.elapsed(), engine)
}

#[test]
fn a_combination_that_stalled_for_minutes_extracts_a_600_ping_scan_within_the_budget() {
    // Wide windows, permissive outliers, a radius of 1e-20, no potential floor and the most
    // clusters the table allows: each line was made a centre again and again (up to
    // max_clusters times, each against every centre before it).
    for method in ["chiu", "growing"] {
        let mut p = Params::default();
        for (k, v) in [
            ("fit.max_window_deg", Value::from(90.0)),
            ("fit.window_deg", Value::from(90.0)),
            ("outlier.max_point_error_m", Value::from(1000.0)),
            ("outlier.max_mse_m2", Value::from(1000.0)),
            ("outlier.max_incidence_deg", Value::from(89.9)),
            ("cluster.method", Value::from(method)),
            ("cluster.chiu_radius", Value::from(1e-20)),
            ("cluster.start_radius", Value::from(1e-20)),
            ("cluster.radius_growth", Value::from(1.0)),
            ("cluster.stop_ratio", Value::from(1e-9)),
            ("cluster.min_potential", Value::from(0.0)),
            ("cluster.max_clusters", Value::from(100_000)),
        ] {
            p = set(&p, k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
        }
        let (took, engine) = extraction_time_600(&p);
        assert!(took < BUDGET, "{method}: {took:?}");
        // No line is the centre of two clusters.
        let s = engine.snapshot();
        let mut centres: Vec<usize> = s.clusters.iter().map(|c| c.center).collect();
        let n = centres.len();
        centres.sort_unstable();
        centres.dedup();
        assert_eq!(
            centres.len(),
            n,
            "{method}: a line is the centre of two clusters"
        );
        assert!(
            n <= s.fits.len(),
            "{method}: {n} clusters of {} lines",
            s.fits.len()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Whole parameter sets drawn at once (every key from its bounds or its slider), over a
    /// 600-ping scan: combinations, not one key at a time.
    #[test]
    fn whole_random_parameter_sets_extract_a_600_ping_scan_within_the_budget(seed in any::<u64>()) {
        let p = params(seed ^ 0x600);
        prop_assert!(p.validate().is_ok());
        let (took, _) = extraction_time_600(&p);
        prop_assert!(took < BUDGET, "{took:?} for {}", p.to_toml());
    }
}
