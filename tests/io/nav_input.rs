//! Navigation beside a recording: the simulator records `/nav` and replay reads it back; the
//! same fixes as a CSV log given with `--nav` to a recording without them give the same walls;
//! a damaged log is skipped row by row and counted, a log without the columns is refused naming
//! the file and line.

use crate::common;

use sonarwall::report::json::ExtractLine;

use common::sonarwall as run;

/// The shipped tunnel's walls with the vehicle moving north at 0.3 m/s and a 5 Hz navigation.
const SCENE: &str = r#"
name = "moving along a tunnel"
duration_s = 25.0

[sonar]
protocol = "tritech"
range_m = 10.0
bins = 500
step_deg = 1.8
ping_rate_hz = 20.0

[[walls]]
points = [[12.0, -2.0], [-9.0, -2.0], [-9.0, 2.0], [12.0, 2.0]]
closed = false
roughness_m = 0.01

[[trajectory]]
t_s = 0.0
ne = [-5.0, 0.3]
heading_deg = 15.0

[[trajectory]]
t_s = 30.0
ne = [4.0, 0.3]
heading_deg = 15.0

[nav]
rate_hz = 5.0
noise_m = 0.005
origin_ne = [100.0, -40.0]
"#;

fn lines(out: &str) -> Vec<ExtractLine> {
    out.lines()
        .map(|l| serde_json::from_str(l).expect("an extract line"))
        .collect()
}

/// The scene simulated into `dir` with its `/nav` channel and without it (the table taken
/// out), and the fixes the first recorded.
fn dive_with_and_without_nav(
    dir: &std::path::Path,
) -> (
    std::path::PathBuf,
    std::path::PathBuf,
    Vec<sonarwall::source::Nav>,
) {
    let scene = dir.join("moving.toml");
    std::fs::write(&scene, SCENE).expect("scene");
    let bare_scene = dir.join("bare.toml");
    std::fs::write(&bare_scene, SCENE.split("[nav]").next().expect("scene")).expect("scene");
    let (with, bare) = (dir.join("with-nav.mcap"), dir.join("bare.mcap"));
    for (s, out) in [(&scene, &with), (&bare_scene, &bare)] {
        let (code, _, err) = run(&[
            "simulate",
            "--scene",
            s.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let mut rec = sonarwall::source::file::open(&with, None, &Default::default()).expect("open");
    let fixes = rec
        .by_ref()
        .filter_map(|e| match e {
            Ok(sonarwall::source::Event::Nav(n)) => Some(n),
            _ => None,
        })
        .collect();
    (with, bare, fixes)
}

#[test]
fn a_navigation_log_places_the_pings_as_the_recorded_channel_does() {
    let dir = common::temp_dir("nav-input");
    let (with, bare, fixes) = dive_with_and_without_nav(&dir);
    // The fixes of /nav as a CSV log, damaged on purpose.
    assert!(fixes.len() > 100, "{} fixes recorded", fixes.len());
    let mut csv = String::from("depth_m,east_m,time,north_m\n");
    for (k, f) in fixes.iter().enumerate() {
        csv.push_str(&format!(",{},{},{}\n", f.east_m, f.time_s, f.north_m));
        if k == 40 {
            csv.push_str("1,2,three,4\n");
            csv.push_str(&format!(",0,{},0\n", f.time_s - 5.0));
        }
    }
    let log = dir.join("nav.csv");
    std::fs::write(&log, csv).expect("log");

    let (code, recorded, err) = run(&["extract", with.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    let (code, logged, err) = run(&[
        "extract",
        bare.to_str().expect("utf-8"),
        "--nav",
        log.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!("{} fixes", fixes.len()))
            && err.contains("1 rows unparsable, 1 out of order"),
        "{err}"
    );
    let (recorded, logged) = (lines(&recorded), lines(&logged));
    assert!(recorded.len() >= 3);
    assert_eq!(recorded, logged, "the log places the pings as /nav does");
    let last = recorded.last().expect("a line");
    assert!(last.position_ne.is_some());
    // Without navigation the same dive gives other walls astern.
    let (_, without, _) = run(&["extract", bare.to_str().expect("utf-8")]);
    let without = lines(&without);
    assert!(without.iter().all(|l| l.position_ne.is_none()));
    assert_ne!(
        without.last().map(|l| l.walls.len()),
        None,
        "lines without navigation"
    );
    let rho = |l: &ExtractLine, alpha: f64| {
        l.walls
            .iter()
            .find(|w| sonarwall::geom::bearing_diff(w.alpha_deg, alpha) < 5.0)
            .map(|w| w.rho_m)
    };
    // The south end after the first revolution (ping 200, 10 s: the vehicle 2 m north of the
    // start, the end 7 m astern), with and without navigation.
    let at = |ls: &[ExtractLine]| ls.iter().find(|l| (150..300).contains(&l.ping)).cloned();
    let (a, b) = (
        at(&recorded).expect("a line"),
        at(&without).expect("a line"),
    );
    assert_eq!(a.ping, b.ping);
    let truth_end = 9.0 + (-5.0 + 0.3 * a.ping as f64 / 20.0);
    let (ra, rb) = (rho(&a, 180.0).expect("the end wall"), rho(&b, 180.0));
    assert!(
        (ra - truth_end).abs() < 0.1,
        "with navigation {ra} vs {truth_end}"
    );
    assert!(
        rb.is_none_or(|r| (r - truth_end).abs() > 0.2),
        "without navigation {rb:?} vs {truth_end}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_without_the_columns_is_refused_naming_file_and_line() {
    let dir = common::temp_dir("nav-bad");
    let log = dir.join("track.csv");
    std::fs::write(&log, "t,x,y\n1,2,3\n").expect("log");
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.mcap");
    let (code, _, err) = run(&["extract", demo, "--nav", log.to_str().expect("utf-8")]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("track.csv") && err.contains("line 1") && err.contains("time"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_tunnel_map_lies_on_the_tunnel_and_follows_the_track() {
    let dir = common::temp_dir("nav-map");
    let scene = dir.join("moving.toml");
    std::fs::write(&scene, SCENE).expect("scene");
    let rec = dir.join("dive.mcap");
    let (code, _, err) = run(&[
        "simulate",
        "--scene",
        scene.to_str().expect("utf-8"),
        "--out",
        rec.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let geo = dir.join("map.geojson");
    let png = dir.join("map.png");
    let (code, _, err) = run(&[
        "export",
        rec.to_str().expect("utf-8"),
        "--map",
        geo.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[
        "export",
        rec.to_str().expect("utf-8"),
        "--map",
        png.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata(&png).expect("png").len() > 1000);
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&geo).expect("map")).expect("GeoJSON");
    assert!(
        doc["sonarwall_frame"]
            .as_str()
            .expect("frame")
            .contains("navigation")
    );
    // The scene's walls in the navigation frame (its origin at 100 N, −40 E).
    let o = [100.0, -40.0];
    let poly = [[12.0, -2.0], [-9.0, -2.0], [-9.0, 2.0], [12.0, 2.0]];
    let truth: Vec<([f64; 2], [f64; 2])> = poly
        .windows(2)
        .map(|w| {
            (
                [w[0][0] + o[0], w[0][1] + o[1]],
                [w[1][0] + o[0], w[1][1] + o[1]],
            )
        })
        .collect();
    let (mut walls, mut worst) = (0, 0.0f64);
    let mut track = Vec::new();
    for f in doc["features"].as_array().expect("features") {
        let coords: Vec<[f64; 2]> = f["geometry"]["coordinates"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|c| Some([c[1].as_f64()?, c[0].as_f64()?]))
                    .collect()
            })
            .unwrap_or_default();
        match f["properties"]["kind"].as_str() {
            Some("wall") => {
                walls += 1;
                for q in &coords {
                    let d = truth
                        .iter()
                        .map(|&(a, b)| common::sweep::to_segment(*q, [a, b]))
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(d);
                }
            }
            Some("track") => track = coords,
            _ => {}
        }
    }
    assert!(walls >= 6, "{walls} wall segments");
    assert!(
        worst <= 0.10,
        "a map segment ends {worst:.3} m from every wall"
    );
    // The track: one position per update along the vehicle's path (0.3 m/s north, 0.3 m east
    // of the axis), in the navigation frame.
    assert!(track.len() >= 3);
    for p in &track {
        assert!((p[1] - (o[1] + 0.3)).abs() < 0.05, "track {p:?}");
    }
    assert!(
        track.windows(2).all(|w| w[1][0] > w[0][0]),
        "the track goes north"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_live_recording_takes_a_dvl_not_a_log() {
    let dir = common::temp_dir("nav-record");
    let out = dir.join("dive.mcap");
    let (code, _, err) = run(&[
        "record",
        "--sonar",
        "tcp://127.0.0.1:9",
        "--protocol",
        "tritech",
        "--out",
        out.to_str().expect("utf-8"),
        "--nav",
        "track.csv",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dvl:tcp://"), "{err}");
    assert!(!out.exists(), "nothing recorded");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_first_fix_kilometres_off_and_one_in_the_far_future_cost_a_revolution_not_the_dive() {
    let dir = common::temp_dir("nav-wedge");
    let (_, bare, fixes) = dive_with_and_without_nav(&dir);
    let csv = |bad: bool| {
        let mut csv = String::from("time,north_m,east_m\n");
        if bad {
            // A first row 5 km off, a moment before the real track starts.
            let f = fixes[0];
            csv.push_str(&format!(
                "{},{},{}\n",
                f.time_s - 0.1,
                f.north_m + 5000.0,
                f.east_m
            ));
        }
        for (k, f) in fixes.iter().enumerate() {
            csv.push_str(&format!("{},{},{}\n", f.time_s, f.north_m, f.east_m));
            if bad && k == 60 {
                csv.push_str(&format!("{},{},{}\n", f.time_s + 1e9, f.north_m, f.east_m));
            }
        }
        csv
    };
    let extract = |name: &str, text: String| {
        let log = dir.join(name);
        std::fs::write(&log, text).expect("log");
        let (code, out, err) = run(&[
            "extract",
            bare.to_str().expect("utf-8"),
            "--nav",
            log.to_str().expect("utf-8"),
        ]);
        assert_eq!(code, 0, "{err}");
        (lines(&out), err)
    };
    let (clean, _) = extract("clean.csv", csv(false));
    let (damaged, err) = extract("damaged.csv", csv(true));
    assert!(
        err.contains("1 out of order"),
        "the future row is outvoted: {err}"
    );
    assert!(
        err.contains("nav: 3 refused (3 jump), re-anchored 1×"),
        "the far first fix is outvoted by the next three: {err}"
    );
    assert!(clean.len() >= 3, "{} lines", clean.len());
    assert_eq!(clean.len(), damaged.len());
    // The first revolution still holds pings placed from the far fix; from the second on,
    // every line is the clean log's but for the ids (walls the far fix made in the first
    // revolution took numbers: ids carry the whole dive's history).
    let without_ids = |ls: &[ExtractLine]| {
        let mut ls = ls.to_vec();
        for l in &mut ls {
            l.walls.iter_mut().for_each(|w| w.id = 0);
            if let Some(t) = l.target.as_mut() {
                t.id = 0;
            }
        }
        ls
    };
    assert_eq!(without_ids(&clean[1..]), without_ids(&damaged[1..]));
    let last = damaged
        .last()
        .and_then(|l| l.position_ne)
        .expect("a position");
    let truth = fixes.last().expect("a fix");
    assert!(
        (last[0] - truth.north_m).abs() < 0.5 && (last[1] - truth.east_m).abs() < 0.5,
        "{last:?} against the track's {:?}",
        (truth.north_m, truth.east_m)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
