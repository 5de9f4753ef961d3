//! A Girona-format dataset written by the test (known walls, the vehicle yawing during the scan)
//! read back and extracted: every wall within 0.15 m and 3°.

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
    let last: serde_json::Value = serde_json::from_str(
        String::from_utf8(out)
            .expect("utf8")
            .lines()
            .last()
            .expect("a line"),
    )
    .expect("json");
    let walls = last["walls"].as_array().expect("walls");
    for t in &truth {
        let hit = walls.iter().any(|w| {
            let (rho, alpha) = (
                w["rho_m"].as_f64().unwrap_or(f64::NAN),
                w["alpha_deg"].as_f64().unwrap_or(f64::NAN),
            );
            (rho - t.line.rho_m).abs() <= 0.15 && bearing_diff(alpha, t.line.alpha_deg) <= 3.0
        });
        assert!(hit, "wall {:?} not found in {walls:?}", t.line);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
