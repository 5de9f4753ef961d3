//! A Girona-format dataset written by the test (known walls, the vehicle yawing during the scan)
//! read back and extracted: at every scan, every wall within 0.15 m and 3°, and no other.

use crate::common;

use common::temp_dir;
use sonarwall::geom::bearing_diff;
use sonarwall::report::extract::{Every, extract_recording};
use sonarwall::source::file::{self, ReadOptions, write};
use sonarwall::source::sim::Scene;

#[test]
fn extract_recovers_the_walls_of_a_girona_scene() {
    let mut scene = Scene::rectangular_pool();
    // Yawing 6°/s: 60° per revolution.
    scene.trajectory[0].heading_deg = 300.0;
    scene.trajectory[1].heading_deg = 300.0 + 6.0 * scene.trajectory[1].t_s;
    scene.duration_s = 25.0;
    let truth = scene.truth(0.0);
    let (pings, mut headings) = sonarwall::perf::simulated_log(scene, 3, 1_200_000_000.0);
    for h in &mut headings {
        h.degrees += 720.0; // the MTi's yaw is not wrapped
    }
    let dir = temp_dir("girona-scene");
    let is = write::girona(&dir, "sim_", &pings, &headings).expect("write");
    let mut rec = file::open(&is, None, &ReadOptions::default()).expect("opens as Girona");
    let mut out = Vec::new();
    extract_recording(rec.as_mut(), Default::default(), Every::Scan, &mut out).expect("extract");
    let text = String::from_utf8(out).expect("utf8");
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    assert!(lines.len() >= 3, "{} scans", lines.len());
    let near = |w: &serde_json::Value, t: &sonarwall::source::sim::TruthWall| {
        let (rho, alpha) = (
            w["rho_m"].as_f64().unwrap_or(f64::NAN),
            w["alpha_deg"].as_f64().unwrap_or(f64::NAN),
        );
        (rho - t.line.rho_m).abs() <= 0.15 && bearing_diff(alpha, t.line.alpha_deg) <= 3.0
    };
    // Every scan: every wall of the pool found, and every wall found is one of the pool's.
    for (k, line) in lines.iter().enumerate() {
        let walls = line["walls"].as_array().expect("walls");
        for t in &truth {
            assert!(
                walls.iter().any(|w| near(w, t)),
                "scan {k}: wall {:?} not found in {walls:?}",
                t.line
            );
        }
        for w in walls {
            assert!(
                truth.iter().any(|t| near(w, t)),
                "scan {k}: false wall {w} (the pool's: {truth:?})"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
