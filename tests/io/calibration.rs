//! Pool calibration (issue 28): `score` against a pool's truth passes every revolution of the
//! shipped scenes with the defaults and fails every wall with a threshold no echo passes; its
//! numbers equal a hand check of one revolution; `tune` from a bad set reaches a set that
//! passes everything, deterministically, and `score` confirms the file it wrote.

use std::path::Path;

use sonarwall::calibration::{Tolerances, Truth, TuneSpec, score_events, tune};
use sonarwall::engine::Params;
use sonarwall::report::extract::{Every, Extractor};
use sonarwall::source::Event;

use crate::common;

/// Simulates `scene` to `dir/NAME.mcap` with its truth beside it; the recording's path.
fn simulated(dir: &Path, scene: &str, seconds: Option<f64>) -> std::path::PathBuf {
    let out = dir.join(format!("{scene}.mcap"));
    let truth = dir.join(format!("{scene}.mcap.truth.json"));
    let mut args = vec![
        "simulate".to_string(),
        "--scene".into(),
        scene.into(),
        "--out".into(),
        out.display().to_string(),
        "--truth".into(),
        truth.display().to_string(),
    ];
    if let Some(s) = seconds {
        args.extend(["--seconds".into(), s.to_string()]);
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, _, err) = common::sonarwall(&refs);
    assert_eq!(code, 0, "{err}");
    out
}

#[test]
fn score_passes_every_revolution_of_the_shipped_scenes_and_fails_every_wall_at_threshold_250() {
    let dir = common::temp_dir("score-scenes");
    for scene in ["pool", "cistern", "tunnel", "well"] {
        let rec = simulated(&dir, scene, None);
        let path = rec.display().to_string();
        let (code, out, err) = common::sonarwall(&["score", &path]);
        assert_eq!(code, 0, "{scene}: {out}{err}");
        let last = out.lines().last().unwrap_or_default();
        let revs: usize = last
            .split('/')
            .next()
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or(0);
        assert!(revs >= 3, "{scene}: {last}");
        assert!(
            last.starts_with(&format!("{revs}/{revs} revolutions pass")),
            "{scene}: {last}"
        );
    }
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[filter]\nthreshold = 250\ninitial_max = 250\n").expect("write");
    let pool = dir.join("pool.mcap").display().to_string();
    let (code, out, err) =
        common::sonarwall(&["score", &pool, "--params", &bad.display().to_string()]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(err.contains("6 of 6 revolutions fail"), "{err}");
    let summary = out.lines().last().unwrap_or_default();
    assert!(summary.contains("walls found 0/24"), "{summary}");
    // Each revolution names every wall missed.
    let rows: Vec<&str> = out.lines().filter(|l| l.contains("FAIL")).collect();
    assert_eq!(rows.len(), 6);
    assert!(
        rows.iter()
            .all(|r| r.contains("missed wall 0, wall 1, wall 2, wall 3")),
        "{rows:#?}"
    );
    // A truth that is not one: named, with its line.
    let broken = dir.join("broken.truth.json");
    std::fs::write(
        &broken,
        "{\n  \"format\": \"sonarwall-truth\",\n  \"version\": 1,\n  \"walls\": [oops]\n}\n",
    )
    .expect("write");
    let (code, _, err) =
        common::sonarwall(&["score", &pool, "--truth", &broken.display().to_string()]);
    assert_eq!(code, 1);
    assert!(err.contains("broken.truth.json: line 4"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every event of a recording.
fn events(path: &Path) -> Vec<Event> {
    let mut rec = sonarwall::source::file::open(path, None, &Default::default()).expect("open");
    rec.as_mut().map(|e| e.expect("event")).collect()
}

#[test]
fn the_score_of_one_revolution_equals_a_hand_check() {
    let dir = common::temp_dir("score-hand");
    let rec = simulated(&dir, "pool", Some(30.0));
    let evs = events(&rec);
    let truth = Truth::load(&dir.join("pool.mcap.truth.json")).expect("truth");
    let p = Params::default();
    let score = score_events(&evs, &p, &truth, &Tolerances::default()).expect("score");
    assert!(score.revolutions.len() >= 3);
    // The extraction's own lines, one per revolution.
    let mut x = Extractor::new(p, Every::Scan).expect("params");
    let lines: Vec<_> = evs.iter().filter_map(|e| x.push(e)).collect();
    let k = 1;
    let (r, line) = (&score.revolutions[k], &lines[k]);
    assert_eq!(r.ping, line.ping);
    // The pool of assets/scenes/pool.toml by hand: walls at north 4.5 and -3.5, east 7 and -5;
    // the sonar drifts from (0, 0) to (0.2, 0.1) over 60 s.
    let t = line.time_s;
    let (n, e) = (0.2 * t / 60.0, 0.1 * t / 60.0);
    let hand = [
        (4.5 - n, 0.0),
        (7.0 - e, 90.0),
        (3.5 + n, 180.0),
        (5.0 + e, 270.0),
    ];
    assert_eq!(r.expected.len(), 4, "all four walls are in range");
    for m in &r.expected {
        let (rho, alpha) = hand
            .iter()
            .copied()
            .find(|h| {
                (h.1 - m.truth_alpha_deg).abs() < 1e-6 || (h.1 - m.truth_alpha_deg).abs() > 359.9
            })
            .expect("a wall of the pool");
        assert!(
            (m.truth_rho_m - rho).abs() < 1e-9,
            "{} vs {rho}",
            m.truth_rho_m
        );
        let (id, dr, da) = m.found.expect("found");
        let w = line
            .walls
            .iter()
            .find(|w| w.id == id)
            .expect("the wall found");
        assert!((dr - (w.rho_m - rho)).abs() < 1e-9);
        let mut want_da = w.alpha_deg - alpha;
        if want_da > 180.0 {
            want_da -= 360.0;
        }
        if want_da <= -180.0 {
            want_da += 360.0;
        }
        assert!((da - want_da).abs() < 1e-9, "{da} vs {want_da}");
        assert!(dr.abs() < 0.05 && da.abs() < 1.0, "{dr} {da}");
    }
    // The target by hand: the nearest wall whose normal is 0–90° right of the heading.
    let nearest = hand
        .iter()
        .filter(|h| {
            let mut a = h.1 - line.heading_deg;
            while a <= -180.0 {
                a += 360.0;
            }
            while a > 180.0 {
                a -= 360.0;
            }
            (3.0..=87.0).contains(&a)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    // (A wall on the sector's edge may be taken or not: the hand check uses the narrowed sector.)
    if let Some(h) = nearest {
        let truth_target = r
            .truth_target
            .and_then(|t| r.expected.iter().find(|m| m.truth == t))
            .map(|m| m.truth_alpha_deg);
        assert_eq!(
            truth_target.map(f64::round),
            Some(h.1),
            "the truth's target"
        );
    }
    assert!(r.pass);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tune_from_a_bad_set_reaches_one_that_passes_everything_and_score_confirms_it() {
    let dir = common::temp_dir("tune");
    let rec = simulated(&dir, "pool", Some(30.0));
    let evs = events(&rec);
    let truth = Truth::load(&dir.join("pool.mcap.truth.json")).expect("truth");
    let tol = Tolerances::default();
    let mut bad = Params::default();
    bad.filter.threshold = 250;
    bad.filter.initial_max = 250;
    let spec = TuneSpec {
        evals: 60,
        budget_s: 600.0,
        seed: 7,
        ..TuneSpec::default()
    };
    let mut seen = 0;
    let r = tune(&evs, &truth, &tol, &bad, &spec, |p| {
        seen = p.done;
        true
    })
    .expect("tune");
    assert!(!r.start_score.all_pass());
    assert!(r.best_score.all_pass(), "{}", r.best_score.summary().line());
    assert!(!r.budget_hit && seen >= 2);
    assert!(r.changed.iter().any(|(k, _, _)| *k == "filter.threshold"));
    // Deterministic: the same seed, the same set.
    let again = tune(&evs, &truth, &tol, &bad, &spec, |_| true).expect("tune");
    assert_eq!(again.best, r.best);
    // The CLI writes it; it loads as parameters and `score` passes with it.
    let bad_file = dir.join("bad.toml");
    std::fs::write(&bad_file, bad.to_toml()).expect("write");
    let out = dir.join("best.toml");
    let (code, stdout, err) = common::sonarwall(&[
        "tune",
        &rec.display().to_string(),
        "--params",
        &bad_file.display().to_string(),
        "--evals",
        "60",
        "--seed",
        "7",
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("best:  3/3 revolutions pass")
            || stdout.contains("best:  4/4 revolutions pass"),
        "{stdout}"
    );
    let loaded =
        Params::from_toml(&std::fs::read_to_string(&out).expect("written")).expect("loads");
    assert_eq!(loaded, r.best, "the CLI found the same set");
    let (code, s, e) = common::sonarwall(&[
        "score",
        &rec.display().to_string(),
        "--params",
        &out.display().to_string(),
    ]);
    assert_eq!(code, 0, "{s}{e}");
    // A second recording (another seed) scores the best set too: over-fitting shows there.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).expect("dir");
    let (code, _, err) = common::sonarwall(&[
        "simulate",
        "--scene",
        "pool",
        "--seconds",
        "30",
        "--seed",
        "2",
        "--out",
        &other.join("pool.mcap").display().to_string(),
        "--truth",
        &other.join("pool.mcap.truth.json").display().to_string(),
    ]);
    assert_eq!(code, 0, "{err}");
    let out2 = dir.join("best2.toml");
    let (code, stdout, err) = common::sonarwall(&[
        "tune",
        &rec.display().to_string(),
        "--params",
        &bad_file.display().to_string(),
        "--evals",
        "30",
        "--holdout",
        &other.join("pool.mcap").display().to_string(),
        "--out",
        &out2.display().to_string(),
    ]);
    assert_eq!(code, 0, "{stdout}{err}");
    let holdout: Vec<&str> = stdout
        .lines()
        .skip_while(|l| !l.starts_with("holdout "))
        .collect();
    assert_eq!(holdout.len(), 3, "{stdout}");
    assert!(
        holdout[1].contains("start: 0/3 revolutions pass"),
        "{stdout}"
    );
    assert!(holdout[2].contains("best:"), "{stdout}");
    // Never over an existing file.
    let (code, _, err) = common::sonarwall(&[
        "tune",
        &rec.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("never written over"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene file's walls as segments and its trajectory, read from its TOML by the test itself
/// (not by the simulator's parser): the truth a shipped truth file must equal.
struct SceneText {
    /// Every wall segment (rocks are not walls), shifted by the navigation's origin.
    walls: Vec<[[f64; 2]; 2]>,
    /// (t, north, east) way-points, unshifted.
    trajectory: Vec<[f64; 3]>,
    /// The navigation frame's origin (north, east); zero without `[nav]`.
    origin: [f64; 2],
    duration_s: f64,
    ping_rate_hz: f64,
}

fn scene_text(path: &Path) -> SceneText {
    let text = std::fs::read_to_string(path).expect("scene file");
    let doc: toml::Table = text.parse().expect("scene TOML");
    let num = |v: &toml::Value| {
        v.as_float()
            .or_else(|| v.as_integer().map(|i| i as f64))
            .expect("a number")
    };
    let pair = |v: &toml::Value| {
        let a = v.as_array().expect("a pair");
        [num(&a[0]), num(&a[1])]
    };
    let origin = doc
        .get("nav")
        .and_then(|n| n.get("origin_ne"))
        .map_or([0.0; 2], pair);
    let mut walls = Vec::new();
    for w in doc["walls"].as_array().expect("walls") {
        let pts: Vec<[f64; 2]> = w["points"]
            .as_array()
            .expect("points")
            .iter()
            .map(pair)
            .collect();
        let mut add = |a: [f64; 2], b: [f64; 2]| {
            walls.push([
                [a[0] + origin[0], a[1] + origin[1]],
                [b[0] + origin[0], b[1] + origin[1]],
            ])
        };
        for k in 1..pts.len() {
            add(pts[k - 1], pts[k]);
        }
        if w.get("closed").and_then(toml::Value::as_bool) == Some(true) {
            add(pts[pts.len() - 1], pts[0]);
        }
    }
    let trajectory = doc["trajectory"]
        .as_array()
        .expect("trajectory")
        .iter()
        .map(|w| {
            let ne = pair(&w["ne"]);
            [num(&w["t_s"]), ne[0], ne[1]]
        })
        .collect();
    SceneText {
        walls,
        trajectory,
        origin,
        duration_s: num(&doc["duration_s"]),
        ping_rate_hz: num(&doc["sonar"]["ping_rate_hz"]),
    }
}

impl SceneText {
    /// The vehicle's (north, east) at `t`: straight between way-points, held beyond the ends.
    fn at(&self, t: f64) -> [f64; 2] {
        let tr = &self.trajectory;
        let last = tr[tr.len() - 1];
        if t <= tr[0][0] {
            return [tr[0][1], tr[0][2]];
        }
        for w in tr.windows(2) {
            if t <= w[1][0] {
                let f = (t - w[0][0]) / (w[1][0] - w[0][0]);
                return [
                    w[0][1] + f * (w[1][1] - w[0][1]),
                    w[0][2] + f * (w[1][2] - w[0][2]),
                ];
            }
        }
        [last[1], last[2]]
    }
}

/// A shipped truth file equals its scene file read independently: the same wall segments in
/// the scene's order, and a track every 0.25 s over the whole run (times from the first ping,
/// which comes within one ping period of the start) on the straight way-point path.
fn assert_truth_is_scene(truth: &Truth, scene: &SceneText, what: &str) {
    let got: Vec<[[f64; 2]; 2]> = truth.walls.iter().map(|w| [w.a_ne, w.b_ne]).collect();
    assert_eq!(got.len(), scene.walls.len(), "{what}: wall count");
    for (g, w) in got.iter().zip(&scene.walls) {
        let d = (0..2)
            .flat_map(|e| (0..2).map(move |c| (g[e][c] - w[e][c]).abs()))
            .fold(0.0, f64::max);
        assert!(d < 1e-9, "{what}: segment {g:?}, the scene says {w:?}");
    }
    let tr = &truth.track;
    assert!(tr.len() >= 2, "{what}: a track");
    let first_ping = -tr[0][0];
    assert!(
        (0.0..=1.0 / scene.ping_rate_hz + 1e-9).contains(&first_ping),
        "{what}: the track starts {first_ping} s before the first ping"
    );
    let steps = (scene.duration_s / 0.25).ceil() as usize;
    assert_eq!(tr.len(), steps + 1, "{what}: a fix every 0.25 s");
    for (k, f) in tr.iter().enumerate() {
        let t = (k as f64 * 0.25).min(scene.duration_s);
        assert!(
            (f[0] + first_ping - t).abs() < 1e-9,
            "{what}: fix {k} at {}",
            f[0]
        );
        let p = scene.at(t);
        let want = [p[0] + scene.origin[0], p[1] + scene.origin[1]];
        assert!(
            (f[1] - want[0]).abs() < 1e-9 && (f[2] - want[1]).abs() < 1e-9,
            "{what}: fix {k} at {t} s is {:?}, the scene's path {want:?}",
            &f[1..]
        );
    }
}

#[test]
fn the_shipped_truth_files_are_their_scenes_truth() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    for scene in ["pool", "cistern", "tunnel", "well"] {
        let text = scene_text(&assets.join(format!("scenes/{scene}.toml")));
        let file = assets.join(format!("scenes/{scene}.truth.json"));
        let got = Truth::load(&file).expect("shipped truth");
        assert_truth_is_scene(&got, &text, scene);
    }
    let text = scene_text(&assets.join("demo.toml"));
    assert!(
        text.origin != [0.0; 2],
        "the demo's navigation has an origin"
    );
    let demo = Truth::load(&assets.join("demo.mcap.truth.json")).expect("demo truth");
    assert_truth_is_scene(&demo, &text, "demo");
}

#[test]
fn tune_reads_its_holdout_before_searching_and_leaves_no_file_when_it_fails() {
    let dir = common::temp_dir("tune-holdout");
    let rec = simulated(&dir, "pool", Some(30.0));
    let out = dir.join("best.toml");
    let missing = dir.join("missing.mcap");
    let (code, stdout, err) = common::sonarwall(&[
        "tune",
        &rec.display().to_string(),
        "--evals",
        "400",
        "--holdout",
        &missing.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert_ne!(code, 0, "{stdout}{err}");
    assert!(err.contains("missing.mcap"), "the holdout is named: {err}");
    assert!(
        !stdout.contains("evaluations") && !err.contains("evaluations"),
        "no search ran: {stdout}{err}"
    );
    assert!(!out.exists(), "no --out file left to block the name");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn score_places_the_sonar_by_the_truth_s_track_so_a_wrong_navigation_fails() {
    use sonarwall::source::sim::wire::load_scene;
    use sonarwall::source::sim::{EchoModel, NavSpec, Simulator};
    // The pool with the vehicle crossing it, 2 m east over 40 s, and a 5 Hz navigation.
    let mut scene = load_scene("pool").expect("scene");
    scene.duration_s = 40.0;
    for w in &mut scene.trajectory {
        w.ne = [0.0, -1.0 + 2.0 * (w.t_s / 40.0).min(1.0)];
    }
    scene.nav = Some(NavSpec {
        rate_hz: 5.0,
        noise_m: 0.005,
        scale_error: 0.0,
        origin_ne: [100.0, -40.0],
    });
    let events: Vec<Event> = Simulator::new(scene.clone(), EchoModel::default(), 11).collect();
    let first_ping = events
        .iter()
        .find_map(|e| match e {
            Event::Ping(p) => Some(p.time_s),
            _ => None,
        })
        .expect("pings");
    let truth = Truth::of_scene(&scene, first_ping);
    let (p, tol) = (Params::default(), Tolerances::default());
    let right = score_events(&events, &p, &truth, &tol).expect("score");
    assert!(right.all_pass(), "{}", right.summary().line());
    // The same dive with the navigation's east running the wrong way (mirrored about its
    // first fix): the walls come out wrong, and the truth, placed by its own track (not where
    // the navigation says), says so.
    let e0 = events
        .iter()
        .find_map(|e| match e {
            Event::Nav(n) => Some(n.east_m),
            _ => None,
        })
        .expect("fixes");
    let wrong: Vec<Event> = events
        .iter()
        .map(|e| match e {
            Event::Nav(n) => Event::Nav(sonarwall::source::Nav {
                east_m: 2.0 * e0 - n.east_m,
                ..*n
            }),
            other => other.clone(),
        })
        .collect();
    let s = score_events(&wrong, &p, &truth, &tol).expect("score");
    assert!(
        right.revolutions.len() >= 3,
        "{} revolutions",
        right.revolutions.len()
    );
    assert!(
        !s.all_pass(),
        "a wrong navigation passes: {}",
        s.summary().line()
    );
}
