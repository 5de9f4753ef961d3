//! Accuracy over a range, not a point: the scan geometry holds at any yaw rate, any head step,
//! with dropped pings and heading noise, in three scenes written here. Every wall within
//! 0.10 m and 2°, no false or duplicate wall, the right target.

use crate::common;

use common::sweep::{self, Bounds, Disturb, KINDS, Kind, Sweep};
use sonarwall::engine::Params;
use sonarwall::source::WireProtocol;

/// Yaw rates from −20 to +20 °/s in steps of 0.5 °/s at 1.8° steps, judged after the first
/// revolution of the turn and after three.
fn yaw_sweep(kind: Kind) {
    let p = Params::default();
    let mut sw = Sweep::default();
    for k in -40..=40 {
        let rate = k as f64 * 0.5;
        let scene = sweep::scene(kind, WireProtocol::Tritech, 1.8, rate, 3.0);
        let r = sweep::run(scene, &p, Disturb::default(), (1000 + k) as u64);
        sw.judge(
            &format!("{kind:?} at {rate:+.1}°/s"),
            &r,
            &[1, 3],
            &p.target,
        );
    }
    sw.finish(&format!("{kind:?}, every yaw rate"), YAW_BOUNDS);
}

#[test]
fn room_at_every_yaw_rate() {
    yaw_sweep(Kind::Room);
}

#[test]
fn octagon_at_every_yaw_rate() {
    yaw_sweep(Kind::Octagon);
}

#[test]
fn tunnel_at_every_yaw_rate() {
    yaw_sweep(Kind::Tunnel);
}

/// Tritech steps 0.225°–3.6° and Ping360 steps of 1, 2 and 4 gradians, same default parameters,
/// the vehicle turning slowly.
#[test]
fn every_head_step_with_the_same_defaults() {
    let p = Params::default();
    let cases = sweep::HEAD_STEPS;
    let mut sw = Sweep::default();
    for kind in KINDS {
        for (i, &(proto, step)) in cases.iter().enumerate() {
            let scene = sweep::scene(kind, proto, step, 1.0, 1.0);
            let r = sweep::run(scene, &p, Disturb::default(), 7 + i as u64);
            sw.judge(
                &format!("{kind:?}, {proto:?} {step}°"),
                &r,
                &[0, 1],
                &p.target,
            );
        }
    }
    sw.finish("every head step", STEP_BOUNDS);
}

/// 2 % of pings dropped and 0.5° of heading noise, while turning either way or holding still,
/// over seeds 900–904 (one per yaw rate); the release checks run the same sweep over 20 seeds
/// each. Known limitations fail as recorded in `sweep::KNOWN_NOISY_FAILURES`, and only those.
#[test]
fn dropped_pings_and_heading_noise() {
    let mut sw = Sweep::default();
    for kind in KINDS {
        for (i, rate) in sweep::NOISY_RATES.into_iter().enumerate() {
            for step in sweep::NOISY_STEPS {
                sweep::noisy_run(&mut sw, kind, rate, step, 900 + i as u64);
            }
        }
    }
    sw.finish("noisy: 2 % dropped, 0.5° heading noise", NOISY_BOUNDS);
}

/// Error bounds of the clean yaw sweeps: measured (room, octagon, tunnel) ρ bias −0.5, −1.9,
/// +2.9 mm and RMS 1.6, 2.8, 11.7 mm; α bias within 0.06° and RMS 0.07°, 0.20°, 0.24°. A few
/// centimetres of bias, or twice the scatter, fails.
const YAW_BOUNDS: Bounds = Bounds {
    rho_bias_m: 0.008,
    rho_rms_m: 0.02,
    alpha_bias_deg: 0.2,
    alpha_rms_deg: 0.4,
};

/// Error bounds of the head-step sweep: measured ρ bias −0.2 mm, RMS 6.3 mm; α bias +0.025°,
/// RMS 0.19°.
const STEP_BOUNDS: Bounds = Bounds {
    rho_bias_m: 0.005,
    rho_rms_m: 0.012,
    alpha_bias_deg: 0.15,
    alpha_rms_deg: 0.35,
};

/// Error bounds of the noisy sweep: measured ρ bias −0.7 mm, RMS 8.7 mm; α bias −0.05°, RMS
/// 0.27°.
pub const NOISY_BOUNDS: Bounds = Bounds {
    rho_bias_m: 0.005,
    rho_rms_m: 0.015,
    alpha_bias_deg: 0.2,
    alpha_rms_deg: 0.45,
};

/// Evidence that the judge decides which walls are required from the truth alone: with the
/// range cut to 3 m, Algorithm 1 finds no point on the room's far walls, and the judge must
/// report them missing (a judge that asked the engine's own detector would excuse them).
#[test]
fn the_judge_requires_walls_the_detector_never_saw() {
    let mut p = Params::default();
    p.filter.max_range_m = Some(3.0);
    let scene = sweep::scene(Kind::Room, WireProtocol::Tritech, 1.8, 0.0, 1.0);
    let r = sweep::run(scene, &p, Disturb::default(), 11);
    let errs = sweep::check("range cut to 3 m", &r, &[0, 1], &p.target);
    let missing = errs.iter().filter(|e| e.contains("missing wall")).count();
    eprintln!("{} missing of {} errors", missing, errs.len());
    assert!(missing >= 2, "{errs:#?}");
    assert!(!errs.iter().any(|e| e.contains("too weak")), "{errs:#?}");
}

/// The judge looks at where a wall runs, not only at its line: the tunnel's east wall as seen
/// (south of the side opening) passes; the same wall as one segment bridging the 5 m opening
/// to the wall's piece beyond it fails (its (ρ, α) are the same, so a judge of lines alone
/// would pass it).
#[test]
fn a_wall_bridging_an_opening_fails_the_judge() {
    let p = Params::default();
    let scene = sweep::scene(Kind::Tunnel, WireProtocol::Tritech, 1.8, 0.0, 3.0);
    let r = sweep::run(scene, &p, Disturb::default(), 5);
    let (t, s) = (&r.truth[2], &r.snaps[2]);
    let east = s
        .walls
        .iter()
        .find(|w| (w.line.alpha_deg - 90.0).abs() < 5.0)
        .unwrap_or_else(|| panic!("the east wall: {}", sweep::describe(s)));
    assert_eq!(sweep::off_its_wall(t, east, r.half_beam_deg), None);
    // The east wall's pieces in the truth (either side of the opening); the north one's far end.
    let far = t
        .walls
        .iter()
        .filter(|tw| (tw.rho_m - east.line.rho_m).abs() < 0.1 && (tw.alpha_deg - 90.0).abs() < 2.0)
        .flat_map(|tw| tw.ends_ne)
        .fold(
            [f64::NEG_INFINITY, 0.0],
            |a, e| if e[0] > a[0] { e } else { a },
        );
    assert!(far[0] > 8.0, "the wall beyond the opening ends at {far:?}");
    let mut bridged = east.clone();
    bridged.segments.truncate(1);
    bridged.segments[0].end_ne = far;
    let e = sweep::off_its_wall(t, &bridged, r.half_beam_deg).expect("the bridge is seen");
    assert!(e.contains("off the wall"), "{e}");
    let mut judged = s.clone();
    for w in &mut judged.walls {
        if w.id == east.id {
            *w = bridged.clone();
        }
    }
    let errs = sweep::judge(t, &judged, &[1000; 64], &p.target, (1.8, r.half_beam_deg));
    assert!(errs.iter().any(|e| e.contains("off the wall")), "{errs:?}");
}
