//! The ground-truth evidence behind the defaults that depart from the paper (README,
//! "Defaults"), each measured by putting that one default back to the paper's (or Chiu's)
//! choice. The sweep is a compact cut of `tests/scan_geometry.rs`: the three scenes at every
//! head step (1.8° vs the rest) and at four yaw rates, judged by the same rules (every wall
//! within 0.10 m and 2°, no false or duplicate wall, the right target). Other evidence lives
//! where its data is: the ringing rule on the real V4LOG (`tests/real_data.rs`), the cluster
//! method on the well (`tests/scenes.rs`), the wall pick on the synthetic room
//! (`tests/synthetic_room.rs`), the span minimum on the shipped tunnel's rocks
//! (`tests/scenes.rs::min_span_keeps_rocks_out`).

use crate::common;

use common::sweep::{self, Disturb, KINDS};
use sonarwall::engine::Params;
use sonarwall::source::WireProtocol;

/// Judged runs of the evidence sweep that go wrong with `p`.
fn wrong(p: &Params) -> usize {
    failures(p).len()
}

/// The failures of each run of the evidence sweep that goes wrong with `p`, labelled.
fn failures(p: &Params) -> Vec<String> {
    let steps = [
        (WireProtocol::Tritech, 0.225),
        (WireProtocol::Tritech, 0.45),
        (WireProtocol::Tritech, 0.9),
        (WireProtocol::Tritech, 3.6),
        (WireProtocol::Ping360, 0.9),
        (WireProtocol::Ping360, 3.6),
    ];
    let mut bad = Vec::new();
    for kind in KINDS {
        for (i, &(proto, step)) in steps.iter().enumerate() {
            let r = sweep::run(
                sweep::scene(kind, proto, step, 1.0, 1.0),
                p,
                Disturb::default(),
                11 + i as u64,
            );
            let errs = sweep::check(
                &format!("{kind:?} {proto:?} {step}°"),
                &r,
                &[0, 1],
                &p.target,
            );
            if !errs.is_empty() {
                bad.push(errs.join("\n"));
            }
        }
        for (i, rate) in [-20.0, -10.0, -4.0, 4.0, 8.0, 10.0, 16.0, 20.0]
            .into_iter()
            .enumerate()
        {
            let scene = sweep::scene(kind, WireProtocol::Tritech, 1.8, rate, 3.0);
            let r = sweep::run(scene, p, Disturb::default(), 2000 + i as u64);
            let errs = sweep::check(&format!("{kind:?} at {rate}°/s"), &r, &[1, 3], &p.target);
            if !errs.is_empty() {
                bad.push(errs.join("\n"));
            }
        }
    }
    bad
}

/// 42 runs of the evidence sweep.
const RUNS: usize = 42;

#[test]
fn the_defaults_make_no_error_on_the_evidence_sweep() {
    assert_eq!(wrong(&Params::default()), 0);
}

#[test]
fn merging_removes_duplicate_walls_and_angular_windows_most_of_them_at_the_source() {
    let mut unmerged = Params::default();
    unmerged.merge.enabled = false;
    let mut count_windows = unmerged.clone();
    count_windows.fit.window_deg = Params::paper().fit.window_deg;
    let (a, b) = (wrong(&unmerged), wrong(&count_windows));
    eprintln!("merge off: {a} of {RUNS} runs wrong; and count-only windows: {b}");
    assert!(a > 0, "merging changes nothing");
    assert!(
        b > a,
        "angular windows split no fewer walls than count windows ({a} vs {b})"
    );
}

#[test]
fn chius_cut_off_loses_the_short_side_passage_wall() {
    let mut p = Params::default();
    p.cluster.chiu_reject = 0.15;
    let f = failures(&p);
    eprintln!("chiu_reject 0.15: {} of {RUNS} runs wrong", f.len());
    // What the README says it does: a tunnel wall goes missing (the side passage's short one).
    assert!(
        f.iter()
            .any(|e| e.starts_with("Tunnel") && e.contains("missing wall")),
        "{f:#?}"
    );
}

#[test]
fn without_trimming_corner_points_bias_the_walls() {
    let mut p = Params::default();
    p.refit.trim_m = None;
    let f = failures(&p);
    eprintln!("refit.trim_m off: {} of {RUNS} runs wrong", f.len());
    // Corner points pull a wall off its line: it is reported off (missing at its true place,
    // or false where it was pulled).
    assert!(
        f.iter()
            .any(|e| e.contains("missing wall") || e.contains("false wall")),
        "{f:#?}"
    );
}

#[test]
fn weighting_the_refit_lowers_the_error_under_heading_noise() {
    let run = |p: &Params| {
        let mut e = (0.0, 0.0, 0usize);
        for kind in KINDS {
            for (i, rate) in [-12.0, 0.0, 12.0].into_iter().enumerate() {
                let d = Disturb {
                    drop: 0.02,
                    heading_noise_deg: 0.5,
                    ..Disturb::default()
                };
                let r = sweep::run(
                    sweep::scene(kind, WireProtocol::Tritech, 1.8, rate, 3.0),
                    p,
                    d,
                    7000 + i as u64,
                );
                let x = sweep::wall_errors(&r, &[1, 3]);
                e = (e.0 + x.0, e.1 + x.1, e.2 + x.2);
            }
        }
        ((e.0 / e.2 as f64).sqrt(), (e.1 / e.2 as f64).sqrt())
    };
    let weighted = run(&Params::default());
    let mut p = Params::default();
    p.refit.bearing_sigma_deg = None;
    let plain = run(&p);
    eprintln!(
        "RMS error weighted ρ {:.4} m α {:.3}°, equal weights ρ {:.4} m α {:.3}°",
        weighted.0, weighted.1, plain.0, plain.1
    );
    assert!(weighted.0 < plain.0 && weighted.1 < plain.1);
}
