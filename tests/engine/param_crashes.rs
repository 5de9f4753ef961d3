//! Parameter sets that once crashed the engine, and the engine's defence when a stage fails
//! anyway: the failing set is reported with its ping, the set before it (or the defaults) goes
//! on from the buffered pings, and extraction goes on.

use sonarwall::engine::{Engine, Params};
use sonarwall::report::extract::{Every, Extractor};
use sonarwall::source::Event;

use crate::common;

/// The events of the real V4LOG (468 pings over a ±45° sector), `None` without the data.
fn v4log_events() -> Option<Vec<Event>> {
    let data = common::shared_data()?;
    let path = data.join("tritech_seanet_90deg_target_moving_in.V4LOG");
    let mut rec = sonarwall::source::file::open(&path, None, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"));
    Some(rec.as_mut().filter_map(Result::ok).collect())
}

/// The set that panicked at ping 194 of the V4LOG, every value inside its slider: windows of
/// 25 points on a sector of 27, whose examined arc went round the whole ring between two pings
/// at one bearing, so it read as empty and no window was ever refitted.
fn slider_set() -> Params {
    let mut p = Params::default();
    p.filter.min_range_m = 0.0;
    p.fit.window_points = 25;
    p.fit.max_window_deg = 90.0;
    p.cluster.min_potential = 0.5;
    p
}

#[test]
fn the_slider_set_that_crashed_extracts_the_v4log_after_every_ping_without_a_fault() {
    let Some(events) = v4log_events() else { return };
    let mut x = Extractor::new(slider_set(), Every::Ping).expect("a valid set");
    let (mut lines, mut with_walls) = (0, 0);
    for ev in &events {
        if x.push(ev).is_some() {
            lines += 1;
            with_walls += usize::from(!x.engine().snapshot().clusters.is_empty());
        }
        let faults = x.take_faults();
        assert!(faults.is_empty(), "{}", faults[0]);
    }
    assert_eq!((x.summary().pings, lines), (468, 468));
    // Debug builds check the window and refit caches against a recompute as they go, so the
    // stale windows the bug left would have failed above. The set finds the transducer's
    // ringing (every refit is then dropped as too short), so clusters are what it makes.
    assert!(with_walls > 100, "{with_walls} of 468 pings with clusters");
}

/// A pool scan of `n` pings from the perf module's simulator, as the engine takes them.
fn pool(n: usize) -> Vec<(sonarwall::source::Ping, f64)> {
    sonarwall::perf::scan_pings(n, 500)
}

#[test]
fn a_failing_stage_is_reported_and_the_set_before_it_goes_on_from_the_buffered_pings() {
    let pings = pool(400);
    let mut start = Params::default();
    start.filter.threshold = 45;
    let mut e = Engine::new(start.clone()).expect("valid");
    let (first, rest) = pings.split_at(300);
    for (p, h) in first {
        let _ = e.push(&sonarwall::source::feeder::ping_in(p, *h));
    }
    let walls_before = e.snapshot().walls.len();
    assert!(walls_before >= 3, "the pool's walls: {walls_before}");
    let mut next = start.clone();
    next.fit.window_points = 13;
    e.set_params(next.clone()).expect("valid");
    assert!(e.take_faults().is_empty());
    e.fail_at_ping(Some(320));
    let mut faults = Vec::new();
    for (p, h) in rest {
        let _ = e.push(&sonarwall::source::feeder::ping_in(p, *h));
        faults.extend(e.take_faults());
    }
    assert_eq!(faults.len(), 1, "{faults:?}");
    let f = &faults[0];
    assert_eq!(f.ping, 320);
    assert_eq!(*f.failed, next);
    assert_eq!(
        f.restored.as_deref(),
        Some(&start),
        "the set before the change"
    );
    assert_eq!(e.params(), &start);
    assert_eq!(
        f.changes(),
        [format!(
            "fit.window_points: 13 -> {}",
            start.fit.window_points
        )]
    );
    assert!(
        f.to_string()
            .starts_with("extraction failed at ping 320 (injected failure"),
        "{f}"
    );
    // The scan was rebuilt from the buffer at once: the walls are there on the next pings.
    assert!(!e.extraction_off());
    assert_eq!(e.snapshot().walls.len(), walls_before);
}

#[test]
fn with_no_set_before_the_defaults_go_on_and_when_they_fail_extraction_is_off_until_a_change() {
    let pings = pool(200);
    let ping = |k: usize| sonarwall::source::feeder::ping_in(&pings[k].0, pings[k].1);
    let mut saved = Params::default();
    saved.fit.window_points = 11;
    // A console reopened with saved settings that fail: the defaults take over.
    let mut e = Engine::new(saved.clone()).expect("valid");
    e.fail_at_ping(Some(50));
    for k in 0..100 {
        let _ = e.push(&ping(k));
    }
    let f = e.take_faults();
    assert_eq!(f.len(), 1);
    assert_eq!(f[0].restored.as_deref(), Some(&Params::default()));
    assert_eq!(e.params(), &Params::default());
    // The defaults fail too: nothing is left, extraction is off, pings are still buffered.
    e.fail_at_ping(Some(110));
    for k in 100..150 {
        let _ = e.push(&ping(k));
    }
    let f = e.take_faults();
    assert_eq!((f.len(), f[0].restored.is_none()), (1, true), "{f:?}");
    assert!(f[0].to_string().contains("extraction is off"), "{}", f[0]);
    assert!(e.extraction_off());
    assert!(e.snapshot().walls.is_empty());
    assert_eq!(e.snapshot().pings, 150);
    // A new set switches it on again, over the whole buffered scan.
    e.set_params(saved).expect("valid");
    assert!(!e.extraction_off());
    assert!(!e.snapshot().walls.is_empty());
}
