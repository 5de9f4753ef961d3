//! The console on a recorded dive that moves: the walls it shows are where the scene's walls
//! are as seen from the vehicle at each ping, after a straight play and after seeks; the status
//! bar says what navigation there is; the trail on the sweep is the vehicle's track.

use crate::common;

use sonarwall::console::{Command, Session};
use sonarwall::engine::Params;
use sonarwall::geom::bearing_diff;
use sonarwall::source::sim::{NavSpec, Scene, SonarSetup, WallSpec, Waypoint};

/// A 4 m tunnel closed at its south end; the vehicle moves north along it at 0.3 m/s.
fn scene() -> Scene {
    Scene {
        name: "moving tunnel".into(),
        sonar: SonarSetup {
            range_m: 10.0,
            bins: 500,
            step_deg: 1.8,
            ping_rate_hz: 20.0,
            ..SonarSetup::default()
        },
        walls: vec![WallSpec {
            points: vec![[12.0, -2.0], [-9.0, -2.0], [-9.0, 2.0], [12.0, 2.0]],
            closed: false,
            roughness_m: 0.01,
            smooth: false,
        }],
        trajectory: vec![
            Waypoint {
                t_s: 0.0,
                ne: [-5.0, 0.4],
                heading_deg: 5.0,
            },
            Waypoint {
                t_s: 40.0,
                ne: [7.0, 0.4],
                heading_deg: 5.0,
            },
        ],
        duration_s: 30.0,
        nav: Some(NavSpec {
            origin_ne: [2_000.0, 300.0],
            noise_m: 0.005,
            ..NavSpec::default()
        }),
        ..Scene::default()
    }
}

/// What is wrong with the walls shown at ping `i` against the scene seen from the vehicle then.
fn wrong(s: &Session, scene: &Scene, i: usize) -> Vec<String> {
    let snap = s.snapshot();
    let truth = scene.truth(i as f64 / 20.0);
    snap.walls
        .iter()
        .filter(|w| {
            !truth.iter().any(|t| {
                (t.line.rho_m - w.line.rho_m).abs() <= 0.10
                    && bearing_diff(t.line.alpha_deg, w.line.alpha_deg) <= 2.0
            })
        })
        .map(|w| {
            format!(
                "ping {i}: wall ({:.2} m, {:.1}°) is nowhere",
                w.line.rho_m, w.line.alpha_deg
            )
        })
        .collect()
}

#[test]
fn a_moving_dive_replays_with_its_walls_where_they_are() {
    let dir = common::temp_dir("console-nav");
    let path = dir.join("moving.mcap");
    common::simulate_mcap(scene(), 3, &path);
    let mut s = Session::open(&path, Params::default()).expect("open");
    s.tick(0.0);
    let scene = scene();
    // A straight play from the second revolution on, every 37th ping judged.
    s.command(Command::Seek(200));
    let mut errs = Vec::new();
    let mut judged = 0;
    for _ in 200..s.len().min(590) {
        s.command(Command::Step(1));
        let i = s.index().expect("a ping");
        if i.is_multiple_of(37) {
            errs.extend(wrong(&s, &scene, i));
            judged += 1;
        }
    }
    // Seeks land on the same picture.
    for i in [420, 250, 575, 300] {
        s.command(Command::Seek(i));
        errs.extend(wrong(&s, &scene, i));
        judged += 1;
    }
    assert!(judged >= 12, "{judged}");
    assert!(errs.is_empty(), "{}", errs.join("\n"));
    // The east wall (α 90°) is shown, 1.6 m off, and the status bar says where the vehicle is.
    let snap = s.snapshot();
    assert!(snap
        .walls
        .iter()
        .any(|w| bearing_diff(w.line.alpha_deg, 90.0) < 2.0 && (w.line.rho_m - 1.6).abs() < 0.1));
    let (line, stale) = s.nav_status().expect("navigation");
    assert!(
        !stale && line.contains("fixes") && line.contains("vehicle at"),
        "{line}"
    );
    // The trail: the last two minutes of track as seen from the vehicle, ending where it is,
    // straight behind it (south) at the speed it went.
    let trail = s.trail(120.0);
    assert!(trail.len() > 50, "{} trail points", trail.len());
    let last = trail[trail.len() - 1];
    assert!(last[0].abs() < 1e-9 && last[1].abs() < 1e-9);
    let first = trail[0];
    let t = 300.0 / 20.0; // seconds since the first ping at ping 300
    assert!(
        (first[0] + 0.3 * t).abs() < 0.1 && first[1].abs() < 0.05,
        "trail starts at {first:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_map_window_draws_the_dive_s_map_where_the_tunnel_is() {
    use egui_kittest::kittest::Queryable;
    let dir = common::temp_dir("console-map");
    let path = dir.join("moving.mcap");
    common::simulate_mcap(scene(), 3, &path);
    let mut h = common::console(sonarwall::ui::StartSource::File(path), 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    let t = std::time::Instant::now();
    loop {
        h.run_steps(1);
        let done = h
            .state()
            .session
            .as_ref()
            .and_then(|s| s.tunnel_map())
            .is_some_and(|(_, p)| p >= 1.0);
        if done {
            break;
        }
        assert!(
            t.elapsed().as_secs() < 60,
            "the map is built in the background"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(2);
    h.get_by_label("map").click();
    h.run_steps(3);
    let _ = h.get_by_label_contains("wall segments");
    // The vehicle's dot follows the ping shown: at the first ping it is south of (below) where
    // it is at the last, the vehicle going north.
    let dot = |h: &egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp>| {
        let yellow = egui::Color32::from_rgb(255, 216, 51);
        let dots: Vec<egui::Pos2> = h
            .output()
            .shapes
            .iter()
            .filter_map(|c| match &c.shape {
                egui::Shape::Circle(k) if k.radius == 4.0 && k.fill == yellow => Some(k.center),
                _ => None,
            })
            .collect();
        assert_eq!(dots.len(), 1, "one vehicle on the map");
        dots[0]
    };
    h.state_mut().command(Command::End);
    h.run_steps(2);
    let end = dot(&h);
    h.state_mut().command(Command::Home);
    h.run_steps(2);
    let home = dot(&h);
    assert!(
        home.y > end.y + 20.0 && (home.x - end.x).abs() < 5.0,
        "at the first ping {home:?}, at the last {end:?}"
    );
    let session = h.state().session.as_ref().expect("session");
    let (map, _) = session.tunnel_map().expect("a map");
    assert!(map.navigated);
    assert!(map.segments.len() >= 6, "{} segments", map.segments.len());
    // The scene's walls in the navigation frame (origin 2000 N, 300 E): every segment's ends
    // within 0.10 m of one.
    let o = [2_000.0, 300.0];
    let poly = [[12.0, -2.0], [-9.0, -2.0], [-9.0, 2.0], [12.0, 2.0]];
    let worst = map
        .segments
        .iter()
        .flat_map(|s| s.ends_ne)
        .map(|q| {
            poly.windows(2)
                .map(|w| {
                    let (a, b) = (
                        [w[0][0] + o[0], w[0][1] + o[1]],
                        [w[1][0] + o[0], w[1][1] + o[1]],
                    );
                    common::sweep::to_segment(q, [a, b])
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(worst <= 0.10, "a segment ends {worst:.3} m from every wall");
    // The trail of the map follows the vehicle: 0.4 m east of the axis, going north.
    assert!(map.track.iter().all(|p| (p[1] - (o[1] + 0.4)).abs() < 0.05));
    assert!(map.track.windows(2).all(|w| w[1][0] > w[0][0]));
    // The Export menu writes it as GeoJSON and as a picture.
    let segments = map.segments.len();
    for name in ["map.geojson", "map.png"] {
        let out = dir.join(name);
        h.state_mut().export_menu.map_path = out.display().to_string();
        h.get_by_label("Export").click();
        h.run_steps(2);
        h.get_by_label("Export map").click();
        h.run_steps(2);
        let len = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "{name}: {len} bytes");
        let msg = h
            .state()
            .export_menu
            .map_message
            .clone()
            .unwrap_or_default();
        assert!(msg.contains(&format!("{segments} map segments")), "{msg}");
        h.key_press(egui::Key::Escape);
        h.run_steps(2);
    }
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("map.geojson")).expect("map"))
            .expect("json");
    let walls = doc["features"]
        .as_array()
        .expect("features")
        .iter()
        .filter(|f| f["properties"]["kind"] == "wall")
        .count();
    assert_eq!(walls, segments);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_opened_with_a_navigation_log_shows_what_its_recorded_nav_shows() {
    let dir = common::temp_dir("console-nav-log");
    let simulate = |scene: Scene, name: &str| {
        let path = dir.join(name);
        common::simulate_mcap(scene, 3, &path);
        path
    };
    let with = simulate(scene(), "with.mcap");
    let bare = simulate(
        Scene {
            nav: None,
            ..scene()
        },
        "bare.mcap",
    );
    // The recorded fixes as a CSV log.
    let mut rec = sonarwall::source::file::open(&with, None, &Default::default()).expect("open");
    let mut csv = String::from("time,north_m,east_m\n");
    for e in rec.by_ref() {
        if let Ok(sonarwall::source::Event::Nav(n)) = e {
            csv.push_str(&format!("{},{},{}\n", n.time_s, n.north_m, n.east_m));
        }
    }
    let log = dir.join("nav.csv");
    std::fs::write(&log, csv).expect("log");
    let mut a = Session::open(&with, Params::default()).expect("open");
    let mut b = Session::open_with_nav(&bare, Some(&log), Params::default()).expect("open");
    let mut c = Session::open(&bare, Params::default()).expect("open");
    for i in [250, 420, 575] {
        for s in [&mut a, &mut b, &mut c] {
            s.command(Command::Seek(i));
        }
        let lines = |s: &Session| -> Vec<(f64, f64)> {
            s.snapshot()
                .walls
                .iter()
                .map(|w| (w.line.rho_m, w.line.alpha_deg))
                .collect()
        };
        assert_eq!(
            lines(&a),
            lines(&b),
            "ping {i}: the log places the pings as /nav does"
        );
        assert!(b.nav_status().is_some() && c.nav_status().is_none());
    }
    assert!(Session::open_with_nav(&bare, Some(&dir.join("none.csv")), Params::default()).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_demo_s_map_lies_on_its_tunnel_and_its_trail_on_its_track() {
    // The bundled demo moves (assets/demo.toml): its map, built in the background, must lie on
    // the tunnel's walls in the navigation frame, and its track follow the scene's.
    let scene = sonarwall::source::sim::wire::load_scene(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/demo.toml")
            .to_str()
            .expect("path"),
    )
    .expect("the demo's scene");
    let o = scene
        .nav
        .as_ref()
        .expect("the demo has navigation")
        .origin_ne;
    let mut h = common::console(sonarwall::ui::StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    let t = std::time::Instant::now();
    while !h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.tunnel_map())
        .is_some_and(|(_, p)| p >= 1.0)
    {
        h.run_steps(1);
        assert!(t.elapsed().as_secs() < 90, "the demo's map is built");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let session = h.state().session.as_ref().expect("session");
    let (map, _) = session.tunnel_map().expect("a map");
    assert!(map.navigated);
    assert!(map.segments.len() >= 6, "{} segments", map.segments.len());
    let walls: Vec<[[f64; 2]; 2]> = scene
        .walls
        .iter()
        .flat_map(|w| {
            w.points
                .windows(2)
                .map(|p| {
                    [
                        [p[0][0] + o[0], p[0][1] + o[1]],
                        [p[1][0] + o[0], p[1][1] + o[1]],
                    ]
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let worst = map
        .segments
        .iter()
        .flat_map(|s| s.ends_ne)
        .map(|q| {
            walls
                .iter()
                .map(|&g| common::sweep::to_segment(q, g))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(
        worst <= 0.10,
        "a map segment ends {worst:.3} m from every wall"
    );
    // The trail (one point per map update): each within 5 cm of the scene's track, going north.
    assert!(map.track.len() >= 5, "{} track points", map.track.len());
    let track = |n: f64| {
        // The scene's track is straight between waypoints; east as a function of north.
        let w = &scene.trajectory;
        let k = w
            .windows(2)
            .find(|p| n <= p[1].ne[0] + 1e-9)
            .unwrap_or(&w[w.len() - 2..]);
        let f = ((n - k[0].ne[0]) / (k[1].ne[0] - k[0].ne[0])).clamp(0.0, 1.0);
        k[0].ne[1] + f * (k[1].ne[1] - k[0].ne[1])
    };
    for p in &map.track {
        let (n, e) = (p[0] - o[0], p[1] - o[1]);
        assert!(
            (e - track(n)).abs() < 0.05,
            "fix ({n:.2}, {e:.2}) off the track"
        );
    }
    assert!(map.track.windows(2).all(|w| w[1][0] >= w[0][0] - 0.05));
    eprintln!(
        "demo map: {} segments, worst end {:.3} m from a wall, {} track points",
        map.segments.len(),
        worst,
        map.track.len()
    );
}

#[test]
fn a_navigation_log_given_for_one_recording_is_not_applied_to_the_next() {
    let dir = common::temp_dir("console-nav-sticks");
    let bare = |name: &str| {
        let path = dir.join(name);
        common::simulate_mcap(
            Scene {
                nav: None,
                ..scene()
            },
            3,
            &path,
        );
        path
    };
    let (first, second) = (bare("first.mcap"), bare("second.mcap"));
    let log = dir.join("nav.csv");
    std::fs::write(&log, "time,north_m,east_m\n0,0,0\n1,0.1,0\n2,0.2,0\n").expect("log");
    let mut h = common::console(sonarwall::ui::StartSource::Demo, 1366.0, 768.0);
    let has_nav = |h: &egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp>| {
        h.state()
            .session
            .as_ref()
            .is_some_and(|s| s.nav_status().is_some())
    };
    // Typed for the first file: it opens with it, and again when the same file is reopened.
    h.state_mut().source_bar.nav = log.display().to_string();
    h.state_mut()
        .open(sonarwall::ui::StartSource::File(first.clone()));
    h.run_steps(2);
    assert!(has_nav(&h), "the first file opens with its log");
    h.state_mut()
        .open(sonarwall::ui::StartSource::File(first.clone()));
    h.run_steps(2);
    assert!(has_nav(&h), "and again when reopened");
    // Another file: the log is not carried over, and the field says so by being empty.
    h.state_mut()
        .open(sonarwall::ui::StartSource::File(second.clone()));
    h.run_steps(2);
    assert!(
        !has_nav(&h),
        "the second file opens without the first's log"
    );
    assert!(h.state().source_bar.nav.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
