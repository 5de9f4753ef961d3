//! Every shipped scene, simulated through its wire protocol into an MCAP recording and
//! extracted from that file: every wall that at least 12 beams of a revolution hit is found
//! within 0.10 m and 2°, and the target is the right one.

use crate::common;

use sonarwall::engine::Params;
use sonarwall::geom::bearing_diff;
use sonarwall::report::extract::{Every, extract_recording};
use sonarwall::report::results::ResultsAnnotator;
use sonarwall::source::file::{self, ReadOptions};
use sonarwall::source::record::NoAnnotation;
use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
use sonarwall::source::sim::truth::{MIN_BEAMS, TruthRevolution};
use sonarwall::source::sim::wire::{SCENES, load_scene};

/// Simulates a scene into MCAP and extracts it; returns (truth, extract lines).
fn run_scene(
    name: &str,
    params: Params,
) -> (
    Vec<sonarwall::source::sim::truth::TruthRevolution>,
    Vec<serde_json::Value>,
) {
    // One directory per scene and parameter set: tests run in parallel.
    let key = {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        params.to_toml().hash(&mut h);
        h.finish()
    };
    let dir = common::temp_dir(&format!("scene-{name}-{key:x}"));
    let path = dir.join(format!("{name}.mcap"));
    let scene = load_scene(name).expect("shipped scene");
    let sum = simulate_to_file(
        scene,
        None,
        11,
        SimOutput::Mcap,
        &path,
        None,
        &mut NoAnnotation,
    )
    .expect("simulate");
    let mut rec = file::open(&path, None, &ReadOptions::default()).expect("opens");
    let mut out = Vec::new();
    extract_recording(rec.as_mut(), params, Every::Scan, &mut out).expect("extract");
    let _ = std::fs::remove_dir_all(&dir);
    let lines = String::from_utf8(out)
        .expect("utf8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    (sum.truth, lines)
}

fn near(rho: f64, alpha: f64, w: &serde_json::Value) -> bool {
    (w["rho_m"].as_f64().unwrap_or(f64::NAN) - rho).abs() <= 0.10
        && bearing_diff(w["alpha_deg"].as_f64().unwrap_or(f64::NAN), alpha) <= 2.0
}

/// Walls hit by ≥ 12 beams that the extraction missed, over all revolutions.
fn missed(name: &str, params: Params) -> usize {
    let (truth, lines) = run_scene(name, params);
    truth
        .iter()
        .filter_map(|t| {
            lines
                .iter()
                .find(|l| l["ping"].as_u64() == Some(t.ping))
                .map(|l| (t, l))
        })
        .map(|(t, l)| {
            let walls = l["walls"].as_array().cloned().unwrap_or_default();
            t.walls
                .iter()
                .filter(|tw| {
                    tw.beams >= MIN_BEAMS && !walls.iter().any(|w| near(tw.rho_m, tw.alpha_deg, w))
                })
                .count()
        })
        .sum()
}

fn check_scene(name: &str) {
    let (truth, lines) = run_scene(name, Params::default());
    check_lines(name, truth, &lines);
}

/// Every revolution: every wall hit by ≥ 12 beams found, one wall per line, the right target.
fn check_lines(name: &str, truth: Vec<TruthRevolution>, lines: &[serde_json::Value]) {
    let sum = Sum { truth };
    let mut checked = 0;
    let mut errors = Vec::new();
    for t in &sum.truth {
        let Some(l) = lines.iter().find(|l| l["ping"].as_u64() == Some(t.ping)) else {
            errors.push(format!(
                "{name}: no extraction at the end of the revolution at ping {}",
                t.ping
            ));
            continue;
        };
        let walls = l["walls"].as_array().expect("walls");
        for tw in t.walls.iter().filter(|w| w.beams >= MIN_BEAMS) {
            assert!(
                walls.iter().any(|w| near(tw.rho_m, tw.alpha_deg, w)),
                "{name}, ping {}: wall ({:.3} m, {:.2}°, {} beams) missing from {walls:?}",
                t.ping,
                tw.rho_m,
                tw.alpha_deg,
                tw.beams
            );
        }
        for e in one_wall_per_line(t, walls) {
            errors.push(format!("{name}, ping {}: {e}", t.ping));
        }
        match (&t.target, l["target"].is_null()) {
            (Some(tt), false) => assert!(
                near(tt.rho_m, tt.alpha_deg, &l["target"]),
                "{name}, ping {}: target {} vs {tt:?}",
                t.ping,
                l["target"]
            ),
            (None, true) => {}
            (tt, _) => panic!("{name}, ping {}: target {} vs {tt:?}", t.ping, l["target"]),
        }
        checked += 1;
    }
    eprintln!(
        "{name}: {checked} of {} revolutions judged",
        sum.truth.len()
    );
    assert!(checked >= 2, "{name}: only {checked} revolutions checked");
    assert!(errors.is_empty(), "{}", errors.join("\n"));
    assert_eq!(
        checked,
        sum.truth.len(),
        "{name}: every revolution is judged"
    );
}

/// No false and no duplicate wall: every extracted wall is a wall of the scene (within
/// 0.10 m and 2°, or within 0.25 m and 5° of one too few beams hit to be required), and no two
/// extracted walls are the same physical line (collinear segments count as one line).
fn one_wall_per_line(t: &TruthRevolution, walls: &[serde_json::Value]) -> Vec<String> {
    let mut lines: Vec<(f64, f64, usize)> = Vec::new();
    for w in &t.walls {
        match lines
            .iter_mut()
            .find(|l| (l.0 - w.rho_m).abs() < 1e-6 && bearing_diff(l.1, w.alpha_deg) < 1e-6)
        {
            Some(l) => l.2 += w.beams,
            None => lines.push((w.rho_m, w.alpha_deg, w.beams)),
        }
    }
    let mut errs = Vec::new();
    for w in walls {
        let (r, a) = (
            w["rho_m"].as_f64().unwrap_or(f64::NAN),
            w["alpha_deg"].as_f64().unwrap_or(f64::NAN),
        );
        let real = lines.iter().any(|l| {
            near(l.0, l.1, w)
                || (l.2 < MIN_BEAMS && (l.0 - r).abs() <= 0.25 && bearing_diff(l.1, a) <= 5.0)
        });
        if !real {
            errs.push(format!("false wall {w}"));
        }
    }
    for l in &lines {
        let n = walls.iter().filter(|w| near(l.0, l.1, w)).count();
        if n > 1 {
            errs.push(format!(
                "{n} walls for the line ({:.2} m, {:.1}°)",
                l.0, l.1
            ));
        }
    }
    errs
}

struct Sum {
    truth: Vec<sonarwall::source::sim::truth::TruthRevolution>,
}

#[test]
fn default_clustering_and_refit_beat_the_paper_preset_on_many_walls() {
    // The well's eight faces: the paper's growing radius reaches across faces and the corner
    // windows bias the refits; the defaults (Chiu's fixed radius, refit trimming) find them all.
    let (paper, default) = (
        missed("well", Params::paper()),
        missed("well", Params::default()),
    );
    assert_eq!(default, 0);
    assert!(
        paper > default,
        "paper preset missed {paper}, defaults {default}"
    );
}

/// `assets/demo.mcap` is `assets/demo.toml` (a moving vehicle along a tunnel, with navigation)
/// simulated with seed 1 (`sonarwall simulate --scene assets/demo.toml --out assets/demo.mcap`);
/// extracting it gives one wall per physical line and the right target at every revolution.
#[test]
fn the_demo_recording_gives_one_wall_per_line() {
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo.mcap");
    let dir = common::temp_dir("demo-truth");
    let again = dir.join("demo.mcap");
    let sum = simulate_to_file(
        load_scene(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/demo.toml")
                .to_str()
                .expect("path"),
        )
        .expect("scene"),
        None,
        1,
        SimOutput::Mcap,
        &again,
        None,
        &mut ResultsAnnotator::new(Params::default(), Every::Scan).expect("params"),
    )
    .expect("simulate");
    let same = std::fs::read(&demo).expect("demo") == std::fs::read(&again).expect("simulated");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        same,
        "assets/demo.mcap is not assets/demo.toml with seed 1: regenerate it"
    );
    let mut rec = file::open(&demo, None, &ReadOptions::default()).expect("opens");
    let mut out = Vec::new();
    extract_recording(rec.as_mut(), Params::default(), Every::Scan, &mut out).expect("extract");
    let lines: Vec<serde_json::Value> = String::from_utf8(out)
        .expect("utf8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    check_lines("demo", sum.truth, &lines);
}

#[test]
fn every_scene_is_shipped_and_parses() {
    for (name, _) in SCENES {
        load_scene(name).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn pool() {
    check_scene("pool");
}

#[test]
fn cistern() {
    check_scene("cistern");
}

#[test]
fn tunnel() {
    check_scene("tunnel");
}

#[test]
fn well() {
    check_scene("well");
}

/// `extract --every ping`: a wall that persists from one ping to the next (the same line
/// within 0.10 m and 2°) keeps its id on at least 99 % of consecutive pings, in every scene.
#[test]
fn wall_ids_persist_from_ping_to_ping() {
    for (name, _) in SCENES {
        let dir = common::temp_dir(&format!("ids-{name}"));
        let path = dir.join(format!("{name}.mcap"));
        simulate_to_file(
            load_scene(name).expect("scene"),
            Some(40.0),
            3,
            SimOutput::Mcap,
            &path,
            None,
            &mut NoAnnotation,
        )
        .expect("simulate");
        let mut rec = file::open(&path, None, &ReadOptions::default()).expect("opens");
        let mut out = Vec::new();
        extract_recording(rec.as_mut(), Params::default(), Every::Ping, &mut out).expect("extract");
        let _ = std::fs::remove_dir_all(&dir);
        let lines: Vec<serde_json::Value> = String::from_utf8(out)
            .expect("utf8")
            .lines()
            .map(|l| serde_json::from_str(l).expect("json"))
            .collect();
        let (mut pairs, mut kept) = (0usize, 0usize);
        for w in lines.windows(2) {
            let (a, b) = (
                w[0]["walls"].as_array().cloned().unwrap_or_default(),
                w[1]["walls"].as_array().cloned().unwrap_or_default(),
            );
            for wb in &b {
                let (r, al) = (
                    wb["rho_m"].as_f64().unwrap_or(f64::NAN),
                    wb["alpha_deg"].as_f64().unwrap_or(f64::NAN),
                );
                if let Some(wa) = a.iter().find(|wa| near(r, al, wa)) {
                    pairs += 1;
                    kept += usize::from(wa["id"] == wb["id"]);
                }
            }
        }
        let share = kept as f64 / pairs.max(1) as f64;
        assert!(pairs > 1000, "{name}: only {pairs} wall pairs");
        assert!(
            share >= 0.99,
            "{name}: ids kept on {kept} of {pairs} consecutive pings ({:.2} %)",
            100.0 * share
        );
        eprintln!(
            "{name}: ids kept on {kept} of {pairs} consecutive pings ({:.3} %)",
            100.0 * share
        );
    }
}

/// Evidence for `refit.min_span_deg` (README, "Defaults"): the shipped tunnel's debris forms
/// walls a few degrees wide when nothing keeps them out.
#[test]
fn min_span_keeps_rocks_out() {
    // The span minimum and the length minimum both keep the debris out; without either of
    // them it becomes walls.
    let mut p = Params::default();
    p.refit.min_span_deg = 0.0;
    p.refit.min_length_m = 0.0;
    let (truth, lines) = run_scene("tunnel", p);
    let false_walls: usize = truth
        .iter()
        .filter_map(|t| {
            lines
                .iter()
                .find(|l| l["ping"].as_u64() == Some(t.ping))
                .map(|l| (t, l["walls"].as_array().cloned().unwrap_or_default()))
        })
        .map(|(t, walls)| {
            one_wall_per_line(t, &walls)
                .iter()
                .filter(|e| e.starts_with("false wall"))
                .count()
        })
        .sum();
    assert!(
        false_walls > 0,
        "no rock became a wall without the span minimum"
    );
}
