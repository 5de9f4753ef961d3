//! Any legal parameter set extracts a scan, and its work is bounded by what the scan holds:
//! parameters drawn from the whole valid range of every key in the parameter table (extremes
//! included), over 200- and 600-ping scans: every extraction finishes, no line is the centre of
//! two clusters and there are never more clusters than lines (a tiny clustering radius once made
//! one line a centre again and again, for minutes). The time budget itself (2 s per whole set on
//! a 600-ping scan) is timed in the optimised build, in `tests/release_checks.rs`.

use crate::common::param_draw;
use proptest::prelude::*;
use serde_json::Value;
use sonarwall::engine::param_table::set;
use sonarwall::engine::{Engine, Params};
use sonarwall::perf::{feed, scan_pings};
use sonarwall::source::feeder::ping_in;

/// A scan of `n` pings extracted once, then after each of 10 more pings, with `p`; the engine.
fn extract(p: &Params, n: usize) -> Engine {
    let pings = scan_pings(n, 500);
    let mut engine = Engine::new(p.clone()).expect("valid");
    let (scan, more) = pings.split_at(n - 10);
    feed(&mut engine, scan);
    for (ping, heading) in more {
        let _ = engine.push(&ping_in(ping, *heading));
    }
    engine
}

/// The work bounds of a finished extraction: distinct centres, no more clusters than lines.
fn bounded(label: &str, engine: &Engine) -> Result<(), String> {
    let s = engine.snapshot();
    let mut centres: Vec<usize> = s.clusters.iter().map(|c| c.center).collect();
    let n = centres.len();
    centres.sort_unstable();
    centres.dedup();
    if centres.len() != n {
        return Err(format!("{label}: a line is the centre of two clusters"));
    }
    if n > s.fits.len() {
        return Err(format!("{label}: {n} clusters of {} lines", s.fits.len()));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_valid_params_extract_a_scan_within_the_budget(seed in any::<u64>()) {
        let p = param_draw::params(seed);
        prop_assert!(p.validate().is_ok());
        let engine = extract(&p, 200);
        prop_assert!(bounded("200 pings", &engine).is_ok(), "{:?} for {}", bounded("", &engine), p.to_toml());
    }
}

#[test]
fn the_radius_that_stalled_extraction_is_within_the_budget() {
    for radius in [1e-7, 1e-4] {
        let mut p = Params::default();
        p.cluster.chiu_radius = radius;
        p.cluster.start_radius = radius;
        let engine = extract(&p, 200);
        bounded(&format!("radius {radius}"), &engine).unwrap_or_else(|e| panic!("{e}"));
    }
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
        let engine = extract(&p, 600);
        bounded(method, &engine).unwrap_or_else(|e| panic!("{e}"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]

    /// Whole parameter sets drawn at once (every key from its bounds or its slider), over a
    /// 600-ping scan: combinations, not one key at a time.
    #[test]
    fn whole_random_parameter_sets_extract_a_600_ping_scan_within_the_budget(seed in any::<u64>()) {
        let p = param_draw::params(seed ^ 0x600);
        prop_assert!(p.validate().is_ok());
        let engine = extract(&p, 600);
        prop_assert!(bounded("600 pings", &engine).is_ok(), "{:?} for {}", bounded("", &engine), p.to_toml());
    }
}
