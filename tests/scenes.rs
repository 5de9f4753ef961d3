//! Every shipped scene, simulated through its wire protocol into an MCAP recording and
//! extracted from that file: every wall that at least 12 beams of a revolution hit is found
//! within 0.10 m and 2°, and the target is the right one.

mod common;

use sonarwall::engine::Params;
use sonarwall::engine::angle::bearing_diff;
use sonarwall::report::extract::{Every, extract_recording};
use sonarwall::source::file::{self, ReadOptions};
use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
use sonarwall::source::sim::truth::MIN_BEAMS;
use sonarwall::source::sim::wire::{SCENES, load_scene};

/// Simulates a scene into MCAP and extracts it; returns (truth, extract lines).
fn run_scene(
    name: &str,
    params: Params,
) -> (
    Vec<sonarwall::source::sim::truth::TruthRevolution>,
    Vec<serde_json::Value>,
) {
    let dir = common::temp_dir(&format!("scene-{name}-{}", params.cluster.chiu_radius));
    let path = dir.join(format!("{name}.mcap"));
    let scene = load_scene(name).expect("shipped scene");
    let sum = simulate_to_file(scene, None, 11, SimOutput::Mcap, &path, None).expect("simulate");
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
    let sum = Sum { truth };
    let mut checked = 0;
    for t in &sum.truth {
        let Some(l) = lines.iter().find(|l| l["ping"].as_u64() == Some(t.ping)) else {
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
    assert!(checked >= 2, "{name}: only {checked} revolutions checked");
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
