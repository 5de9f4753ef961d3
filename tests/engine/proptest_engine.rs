//! Property tests: fits recover random lines within noise-scaled bounds, and no input or
//! parameter set, however odd, makes the engine panic.

use proptest::prelude::*;
use sonarwall::engine::line_fit::{PolarPoint, fit_polar, fit_xy};
use sonarwall::engine::params::{ClusterMethod, FitMethod, WallPick};
use sonarwall::engine::{Engine, Params, PingIn};
use sonarwall::geom::bearing_diff;

/// Points of line (ρ, α) on `n` beams spread `span` degrees around a bearing `offset` from the
/// normal, with range noise from `noise` (m, already scaled).
fn noisy_points(rho: f64, alpha: f64, offset: f64, span: f64, noise: &[f64]) -> Vec<PolarPoint> {
    let n = noise.len();
    (0..n)
        .map(|i| {
            let b = alpha + offset + span * (i as f64 / (n - 1) as f64 - 0.5);
            let r = rho / (b - alpha).to_radians().cos();
            PolarPoint::from_range_bearing(r + noise[i], b)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn fits_recover_random_lines(
        rho in 0.5f64..40.0,
        alpha in 0.0f64..360.0,
        offset in -30.0f64..30.0,
        span in 8.0f64..30.0,
        sigma in 0.0f64..0.05,
        unit in prop::collection::vec(-1.0f64..1.0, 5..25),
    ) {
        let noise: Vec<f64> = unit.iter().map(|u| u * sigma).collect();
        let pts = noisy_points(rho, alpha, offset, span, &noise);
        // Bounds: a segment of chord length L with point errors ≤ σ (along the beam, within
        // 45° of the normal so ≤ √2 σ across) tilts by at most ~4σ/L rad and shifts by ~2σ.
        let half = (span / 2.0 + offset.abs()).to_radians();
        let chord = rho * ((offset + span / 2.0).to_radians().tan() - (offset - span / 2.0).to_radians().tan());
        let tilt = (6.0 * sigma / chord).to_degrees() + 1e-7;
        let shift = 3.0 * sigma / half.cos() + 6.0 * sigma * (rho * half.tan()) / chord + 1e-7;
        for (name, fit) in [("polar", fit_polar(&pts)), ("xy", fit_xy(&pts))] {
            let l = fit.expect("non-degenerate");
            prop_assert!(bearing_diff(l.alpha_deg, alpha) <= tilt, "{name}: α {} vs {alpha} (bound {tilt})", l.alpha_deg);
            prop_assert!((l.rho_m - rho).abs() <= shift, "{name}: ρ {} vs {rho} (bound {shift})", l.rho_m);
        }
    }

    #[test]
    fn polar_and_xy_agree(
        rho in 0.5f64..40.0,
        alpha in 0.0f64..360.0,
        unit in prop::collection::vec(-1.0f64..1.0, 3..15),
    ) {
        let noise: Vec<f64> = unit.iter().map(|u| u * 0.02).collect();
        let pts = noisy_points(rho, alpha, 0.0, 20.0, &noise);
        let (a, b) = (fit_polar(&pts).expect("polar"), fit_xy(&pts).expect("xy"));
        // Both minimise the same perpendicular error, so they agree to rounding.
        prop_assert!((a.rho_m - b.rho_m).abs() < 1e-6 * rho.max(1.0));
        prop_assert!(bearing_diff(a.alpha_deg, b.alpha_deg) < 1e-6);
    }

    #[test]
    fn arbitrary_pings_and_params_never_panic(
        pings in prop::collection::vec(
            (prop::collection::vec(any::<u8>(), 0..300), -720.0f64..720.0, -720.0f64..720.0, 0.0001f64..1.0),
            1..60),
        threshold in any::<u8>(),
        initial_max in any::<u8>(),
        margin in any::<u8>(),
        run_length in 1u32..6,
        window in 2usize..12,
        min_frac in 0.0f64..1.0,
        slot in prop::option::of(0.05f64..20.0),
        radius in 0.001f64..1.5,
        growth in 1.0f64..3.0,
        chiu in any::<bool>(),
        xy in any::<bool>(),
        pick in 0u8..3,
        age in prop::option::of(0.1f64..10.0),
        steps in prop::option::of(0.05f64..10.0),
        wdeg in 0.0f64..30.0,
        gap in 1.0f64..6.0,
        ringing in any::<bool>(),
        merge in any::<bool>(),
        margin_m in 0.0f64..1.0,
        moving in any::<bool>(),
        edit_at in 0usize..60,
    ) {
        let case = Case { pings, threshold, initial_max, margin, run_length, window, min_frac, slot, radius, growth, chiu, xy, pick, age, steps, wdeg, gap, ringing, merge, margin_m, moving, edit_at };
        pings_and_params_hold(&case)?;
    }
}

/// One draw of `arbitrary_pings_and_params_never_panic`: pings (profile, head angle, heading,
/// bin length) and the parameters they are extracted with.
#[derive(Debug, Clone)]
struct Case {
    pings: Vec<(Vec<u8>, f64, f64, f64)>,
    threshold: u8,
    initial_max: u8,
    margin: u8,
    run_length: u32,
    window: usize,
    min_frac: f64,
    slot: Option<f64>,
    radius: f64,
    growth: f64,
    chiu: bool,
    xy: bool,
    pick: u8,
    age: Option<f64>,
    steps: Option<f64>,
    wdeg: f64,
    gap: f64,
    ringing: bool,
    merge: bool,
    margin_m: f64,
    /// The vehicle moves 5 cm a ping (its points re-placed about a new anchor every metre).
    moving: bool,
    /// Before this ping the parameters change (the threshold and the window's width).
    edit_at: usize,
}

/// The property: extraction never panics, walls are no more than clusters, ids are unique,
/// lines are normalised, segments hold every point, points are in bearing order.
fn pings_and_params_hold(case: &Case) -> Result<(), TestCaseError> {
    let Case {
        pings,
        threshold,
        initial_max,
        margin,
        run_length,
        window,
        min_frac,
        slot,
        radius,
        growth,
        chiu,
        xy,
        pick,
        age,
        steps,
        wdeg,
        gap,
        ringing,
        merge,
        margin_m,
        moving,
        edit_at,
    } = case.clone();
    let mut p = Params::default();
    p.filter.threshold = threshold;
    p.filter.initial_max = initial_max;
    p.filter.threshold_margin = margin;
    p.filter.run_length = run_length;
    p.filter.pick = [WallPick::Paper, WallPick::LeadingEdge, WallPick::Peak][pick as usize];
    p.fit.window_points = window;
    p.fit.window_deg = wdeg;
    p.fit.gap_factor = gap;
    p.fit.min_points = 2 + ((window - 2) as f64 * min_frac) as usize;
    p.fit.method = if xy { FitMethod::Xy } else { FitMethod::Polar };
    p.buffer.step_deg = slot;
    p.filter.skip_ringing = ringing;
    p.merge.enabled = merge;
    p.target.switch_margin_m = margin_m;
    p.buffer.max_age_s = age;
    p.cluster.start_radius = radius;
    p.cluster.radius_growth = growth;
    p.cluster.chiu_radius = radius;
    p.cluster.method = if chiu {
        ClusterMethod::Chiu
    } else {
        ClusterMethod::Growing
    };
    let mut engine = Engine::new(p.clone()).expect("valid params");
    // Every refresh checks the window cache on one window and every refit-cache hit against a
    // recompute (debug builds): random pings, a parameter edit and a moving vehicle exercise
    // each cache's invalidation.
    for (i, (prof, head, heading, bin)) in pings.iter().enumerate() {
        if i == edit_at {
            let mut q = engine.params().clone();
            q.filter.threshold = q.filter.threshold.wrapping_add(7);
            q.fit.window_deg = (q.fit.window_deg + 2.0).min(q.fit.max_window_deg);
            engine.set_params(q).expect("valid");
        }
        let s = engine
            .push(&PingIn {
                time_s: i as f64 * 0.1,
                head_angle_deg: *head,
                heading_deg: *heading,
                bin_length_m: *bin,
                intensities: prof,
                step_deg: steps,
                position_ne: moving.then(|| [i as f64 * 0.04, i as f64 * -0.03]),
            })
            .expect("finite");
        prop_assert!(s.walls.len() <= s.clusters.len());
        let mut ids: Vec<u64> = s.walls.iter().map(|w| w.id).collect();
        ids.sort_unstable();
        ids.dedup();
        prop_assert_eq!(ids.len(), s.walls.len(), "wall ids are unique");
        for w in &s.walls {
            prop_assert!(w.line.rho_m >= 0.0 && (0.0..360.0).contains(&w.line.alpha_deg));
            prop_assert!(w.id > 0 && !w.segments.is_empty());
            prop_assert_eq!(w.segments.iter().map(|g| g.points).sum::<usize>(), w.points);
        }
        prop_assert!(
            s.points
                .windows(2)
                .all(|p| p[0].bearing_deg <= p[1].bearing_deg)
        );
    }
    p.filter.threshold = p.filter.threshold.wrapping_add(1);
    engine.set_params(p).expect("valid");

    Ok(())
}

#[test]
fn the_saved_engine_case_replays_as_a_unit_test() {
    // tests/proptest-regressions/proptest_engine.txt: three empty profiles with a 10 s slot, a
    // 2-point window and the smallest radius.
    let case = Case {
        pings: vec![
            (vec![], -48.87260093282919, 321.648134715361, 0.0001),
            (vec![], 0.0, 0.0, 0.0001),
            (vec![], 469.12316830624525, -193.42175601395166, 0.0001),
        ],
        threshold: 0,
        initial_max: 0,
        margin: 0,
        run_length: 1,
        window: 2,
        min_frac: 0.0,
        slot: Some(10.16351254499793),
        radius: 0.001,
        growth: 1.0,
        chiu: false,
        xy: false,
        pick: 0,
        age: None,
        steps: None,
        wdeg: 0.0,
        gap: 1.0,
        ringing: false,
        merge: false,
        margin_m: 0.0,
        moving: false,
        edit_at: 60,
    };
    pings_and_params_hold(&case).unwrap_or_else(|e| panic!("{e}"));
}
