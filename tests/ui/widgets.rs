//! The console driven through its widgets with egui_kittest, on the real app state.

use egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use sonarwall::console::Command;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Every test builds the app the same way: the bundled demo, default settings, 1366×768.
fn harness() -> Harness<'static, ConsoleApp> {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    // The demo opens playing from its first ping; these tests start from its first revolution.
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.run_steps(10); // let the panels settle into their sizes
    h
}

#[test]
fn the_demo_opens_playing_from_its_first_ping_and_says_when_it_ends() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.run_steps(3);
    let s = h.state().session.as_ref().expect("demo");
    assert!(s.is_playing(), "the demo moves");
    assert!(
        s.index().is_some_and(|i| i < 5),
        "from its first ping: {:?}",
        s.index()
    );
    h.get_by_label("Pause");
    h.state_mut().command(Command::End);
    h.state_mut().command(Command::Play);
    let near_end = h.state().session.as_ref().map_or(0, |s| s.len() - 2);
    h.state_mut().command(Command::Seek(near_end));
    h.run_steps(30);
    assert!(!h.state().session.as_ref().expect("demo").is_playing());
    assert!(h.query_by_label_contains("end of recording").is_some());
}

#[test]
fn the_demo_loads_with_walls_and_a_target() {
    let h = harness();
    let s = h.state().session.as_ref().expect("demo opened");
    assert!(s.len() > 1000);
    assert!(s.index().is_some());
    assert!(!s.snapshot().walls.is_empty());
    assert!(s.snapshot().target.is_some());
    assert!(h.state().error().is_none());
}

#[test]
fn moving_a_slider_changes_the_walls_at_once() {
    let mut h = harness();
    let before = h
        .state()
        .session
        .as_ref()
        .map(|s| s.snapshot().walls.len())
        .unwrap_or(0);
    assert!(before > 0);
    h.get_by_role_and_label(Role::Slider, "threshold")
        .set_value_accesskit(250.0);
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    assert_eq!(s.params().filter.threshold, 250);
    assert!(
        s.snapshot().walls.is_empty(),
        "nothing passes a threshold of 250"
    );
    // Back through the preset list.
    h.get_by_label("preset").click();
    h.run_steps(2);
    h.get_by_label("default").click();
    h.run_steps(2);
    let after = h
        .state()
        .session
        .as_ref()
        .map(|s| s.snapshot().walls.len())
        .unwrap_or(0);
    assert_eq!(after, before, "back to the default walls");
}

#[test]
fn stepping_the_timeline_changes_the_ping_index() {
    let mut h = harness();
    let i = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.index())
        .expect("index");
    h.get_by_label("Ping >").click();
    h.run_steps(2);
    assert_eq!(
        h.state().session.as_ref().and_then(|s| s.index()),
        Some(i + 1)
    );
    h.get_by_label("< Ping").click();
    h.run_steps(2);
    assert_eq!(h.state().session.as_ref().and_then(|s| s.index()), Some(i));
    h.key_press(egui::Key::End);
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    assert_eq!(s.index(), Some(s.len() - 1));
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    assert!(
        h.state().session.as_ref().is_some_and(|s| s.is_playing()),
        "Space at the end plays again from the first ping"
    );
}

/// Every shape painted in the last frame, nested lists flattened.
fn painted(h: &Harness<'static, ConsoleApp>) -> Vec<egui::Shape> {
    fn flatten(s: &egui::Shape, out: &mut Vec<egui::Shape>) {
        match s {
            egui::Shape::Vec(v) => v.iter().for_each(|x| flatten(x, out)),
            other => out.push(other.clone()),
        }
    }
    let mut out = Vec::new();
    for c in &h.output().shapes {
        flatten(&c.shape, &mut out);
    }
    out
}

/// What the sweep painted, by kind: (window fits: 1-px segments, wall segments: 3-px segments
/// not white (the target is), wall points: 1.4-px discs).
fn painted_layers(h: &Harness<'static, ConsoleApp>) -> (usize, usize, usize) {
    let (mut fits, mut walls, mut points) = (0, 0, 0);
    for s in painted(h) {
        match s {
            egui::Shape::LineSegment { stroke, .. } if stroke.width == 1.0 => fits += 1,
            egui::Shape::LineSegment { stroke, .. }
                if stroke.width == 3.0 && stroke.color != egui::Color32::WHITE =>
            {
                walls += 1
            }
            egui::Shape::Circle(c) if c.radius == 1.4 => points += 1,
            _ => {}
        }
    }
    (fits, walls, points)
}

#[test]
fn each_overlay_switch_draws_and_removes_its_shapes() {
    let mut h = harness();
    // A ping with rejected fits on the sweep.
    for _ in 0..2000 {
        let s = h.state().session.as_ref().expect("session");
        if s.snapshot().fits.iter().any(|f| f.rejected.is_some()) {
            break;
        }
        h.state_mut().command(Command::Step(1));
    }
    h.run_steps(1);
    let s = h.state().session.as_ref().expect("session");
    let snap = s.snapshot();
    let accepted = snap.fits.iter().filter(|f| f.rejected.is_none()).count();
    let rejected = snap.fits.len() - accepted;
    let segments: usize = snap.walls.iter().map(|w| w.segments.len()).sum();
    let points = snap.points.len();
    assert!(
        accepted > 20 && rejected > 0 && segments >= 2 && points > 50,
        "{accepted} {rejected} {segments} {points}"
    );
    let (f0, w0, p0) = painted_layers(&h);
    assert_eq!(w0, segments, "one 3-px stroke per wall segment");
    assert!(p0 >= points, "{p0} discs for {points} wall points");

    h.get_by_label("window fits").click();
    h.run_steps(1);
    let (f1, w1, p1) = painted_layers(&h);
    assert_eq!(f1 - f0, accepted, "the accepted window fits appear");
    assert_eq!((w1, p1), (w0, p0), "nothing else changes");

    h.get_by_label("rejected fits").click();
    h.run_steps(1);
    assert_eq!(
        painted_layers(&h).0 - f0,
        accepted + rejected,
        "and the rejected ones"
    );

    h.get_by_label("walls").click();
    h.run_steps(1);
    let (_, w2, p2) = painted_layers(&h);
    assert_eq!(w2, 0, "no wall drawn with walls off");
    assert_eq!(p2, p0);

    h.get_by_label("wall points").click();
    h.run_steps(1);
    assert_eq!(
        painted_layers(&h).2,
        p0 - points,
        "the wall points go with points off"
    );
}

#[test]
fn the_simulator_opens_from_the_ui() {
    let mut h = harness();
    h.get_by_label("Simulate").click();
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    assert!(s.info.name.starts_with("simulator"), "{}", s.info.name);
}

/// The walls drawn on the sweep in this frame: stroke colours of the 3-px wall segments.
fn drawn_wall_colours(h: &Harness<'static, ConsoleApp>) -> Vec<egui::Color32> {
    let mut out = Vec::new();
    for cs in &h.output().shapes {
        if let egui::Shape::LineSegment { stroke, .. } = &cs.shape
            && stroke.width == 3.0
        {
            out.push(stroke.color);
        }
    }
    out
}

#[test]
fn a_wall_keeps_its_colour_over_a_revolution() {
    use sonarwall::geom::bearing_diff;
    use sonarwall::ui::palette::wall_color;
    let mut h = harness();
    // The previous frame's walls as (ρ, α, colour).
    let mut prev: Vec<(f64, f64, egui::Color32)> = Vec::new();
    let (mut pairs, mut same) = (0usize, 0usize);
    for _ in 0..210 {
        h.key_press(egui::Key::ArrowRight);
        h.run_steps(1);
        let s = h.state().session.as_ref().expect("session");
        let drawn = drawn_wall_colours(&h);
        let now: Vec<(f64, f64, egui::Color32)> = s
            .snapshot()
            .walls
            .iter()
            .map(|w| (w.line.rho_m, w.line.alpha_deg, wall_color(w.id)))
            .collect();
        for w in &now {
            assert!(
                drawn.contains(&w.2),
                "wall ({:.2} m, {:.1}°) not drawn in its id's colour",
                w.0,
                w.1
            );
            if let Some(p) = prev
                .iter()
                .find(|p| (p.0 - w.0).abs() <= 0.1 && bearing_diff(p.1, w.1) <= 2.0)
            {
                pairs += 1;
                same += usize::from(p.2 == w.2);
            }
        }
        prev = now;
    }
    assert!(pairs > 500, "only {pairs} wall sightings compared");
    assert_eq!(
        same, pairs,
        "a wall changed colour from one ping to the next"
    );
}

#[test]
fn a_new_source_clears_the_measurement() {
    let mut h = harness();
    h.state_mut().sweep.measure = Some(([0.0, 0.0], [1.0, 1.0]));
    h.get_by_label("Demo").click();
    h.run_steps(2);
    assert!(h.state().sweep.measure.is_none());
}

#[test]
fn nothing_is_clipped_at_1024_by_700() {
    let (w, hgt) = (1024.0, 700.0);
    let mut h = common::console(StartSource::Demo, w, hgt);
    h.state_mut().command(Command::Pause);
    h.run_steps(10);
    // Every control of the top bar and the timeline lies wholly inside the window.
    for label in [
        "Open",
        "Demo",
        "Simulate",
        "Connect",
        "Browse…",
        "Recent",
        "Discover",
        "Screenshot",
        "Serve",
        "tuning",
        "inspector",
        "|< Home",
        "End >|",
        "Play",
    ] {
        let r = h.get_by_label(label).rect();
        assert!(
            r.min.x >= 0.0 && r.min.y >= 0.0 && r.max.x <= w && r.max.y <= hgt,
            "{label} at {r:?} is outside the {w}×{hgt} window"
        );
    }
    // The status bar keeps to one line: what does not fit is folded into "…", not cut off.
    // Every part is either shown inside the window or folded, and then "…" is shown.
    let fold = h.query_by_label("…").map(|n| n.rect());
    if let Some(r) = fold {
        assert!(r.max.x <= w && r.max.y <= hgt, "'…' at {r:?} is outside");
    }
    let mut shown = 0;
    for part in ["last ping", "pings/s", "engine "] {
        match h.query_by_label_contains(part) {
            Some(node) => {
                let r = node.rect();
                assert!(
                    r.max.x <= w && r.max.y <= hgt,
                    "status '{part}' at {r:?} is outside the {w}×{hgt} window"
                );
                shown += 1;
            }
            None => assert!(fold.is_some(), "status '{part}' neither shown nor folded"),
        }
    }
    assert!(shown >= 1, "the status bar shows something at {w}×{hgt}");
}

#[test]
fn the_wall_table_selects_a_wall() {
    let mut h = harness();
    let t = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.snapshot().target)
        .expect("the demo has a target")
        .id;
    h.get_by_label(&format!("{t} target")).click();
    h.run_steps(2);
    assert_eq!(h.state().sweep.selected_wall, Some(t));
    h.get_by_label(&format!("{t} target")).click();
    h.run_steps(2);
    assert_eq!(
        h.state().sweep.selected_wall,
        None,
        "a second click clears it"
    );
}

#[test]
fn the_target_history_survives_a_seek() {
    let mut h = harness();
    for _ in 0..5 {
        h.get_by_label("Ping >").click();
        h.run_steps(2);
    }
    let before = h.state().session.as_ref().map_or(0, |s| s.history().len());
    assert!(before >= 5, "{before} samples after five steps");
    h.key_press(egui::Key::Home);
    h.run_steps(2);
    let after = h.state().session.as_ref().map_or(0, |s| s.history().len());
    assert!(
        after >= before,
        "a seek kept the history ({before} → {after})"
    );
}

#[test]
fn walls_keep_their_ids_and_colours_when_a_slider_moves_a_little() {
    let mut h = harness();
    let ids = |h: &Harness<'static, ConsoleApp>| {
        let mut v: Vec<u64> = h
            .state()
            .session
            .as_ref()
            .map(|s| s.snapshot().walls.iter().map(|w| w.id).collect())
            .unwrap_or_default();
        v.sort_unstable();
        v
    };
    // The colours drawn, in no particular order (the walls' order in the list may change).
    let drawn = |h: &Harness<'static, ConsoleApp>| {
        let mut c: Vec<[u8; 4]> = drawn_wall_colours(h).iter().map(|c| c.to_array()).collect();
        c.sort_unstable();
        c
    };
    let before = ids(&h);
    let colours = drawn(&h);
    assert!(before.len() >= 3, "{before:?}");
    h.get_by_role_and_label(Role::Slider, "threshold")
        .set_value_accesskit(54.0);
    h.run_steps(2);
    assert_eq!(
        h.state()
            .session
            .as_ref()
            .map(|s| s.params().filter.threshold),
        Some(54)
    );
    assert_eq!(ids(&h), before, "the same walls keep their ids");
    assert_eq!(drawn(&h), colours, "and their colours");
}

#[test]
fn a_recording_opens_from_the_picker_and_again_from_recent() {
    let dir = std::env::temp_dir().join(format!("sonarwall-picker-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("dive-a.mcap");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.mcap"),
        &file,
    )
    .expect("copy");
    let mut h = harness();
    assert!(h.state().settings.recent.is_empty());
    // The picker starts in the folder of the file in the box.
    h.state_mut().source_bar.path = dir.join("elsewhere.mcap").display().to_string();
    h.get_by_label("Browse…").click();
    h.run_steps(3);
    h.get_by_label_contains("dive-a.mcap").click();
    h.run_steps(2);
    h.get_by_label("Open selected").click();
    h.run_steps(3);
    let name = |h: &Harness<'static, ConsoleApp>| {
        h.state()
            .session
            .as_ref()
            .map(|s| s.info.name.clone())
            .unwrap_or_default()
    };
    assert_eq!(name(&h), "dive-a.mcap");
    assert_eq!(
        h.state().settings.recent,
        vec![file.display().to_string()],
        "remembered"
    );
    // Another source, then the recording again from Recent.
    h.get_by_label("Demo").click();
    h.run_steps(2);
    assert_ne!(name(&h), "dive-a.mcap");
    h.get_by_label("Recent").click();
    h.run_steps(2);
    h.get_by_label("dive-a.mcap").click();
    h.run_steps(2);
    assert_eq!(name(&h), "dive-a.mcap");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn undo_after_three_changes_restores_the_first_values_and_re_extracts() {
    let mut h = harness();
    let walls = |h: &Harness<'static, ConsoleApp>| {
        let s = h.state().session.as_ref().expect("session");
        s.snapshot()
            .walls
            .iter()
            .map(|w| (w.id, w.line.rho_m.to_bits()))
            .collect::<Vec<_>>()
    };
    // The walls carry the ids of the whole-recording pass once it has finished.
    let t = std::time::Instant::now();
    while h
        .state()
        .session
        .as_ref()
        .expect("s")
        .history_pass_time()
        .is_none()
    {
        assert!(t.elapsed().as_secs() < 120, "the whole-recording pass");
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    h.run_steps(1);
    let first = walls(&h);
    let p0 = h.state().settings.params.clone();
    assert!(!first.is_empty());
    // Three changes, each its own step (a pause between them, as between two drags).
    for (label, v) in [("threshold", 250.0), ("run length", 6.0), ("margin", 9.0)] {
        h.get_by_role_and_label(Role::Slider, label)
            .set_value_accesskit(v);
        h.run_steps(2);
        std::thread::sleep(std::time::Duration::from_millis(900));
    }
    let s = h.state().session.as_ref().expect("session");
    assert_eq!(s.params().filter.threshold, 250);
    assert!(
        s.snapshot().walls.is_empty(),
        "nothing passes a threshold of 250"
    );
    assert_eq!(h.state().work.history.depth(), (3, 0));
    assert!(h.query_by_label_contains("change log (3)").is_some());
    // Ctrl+Z three times: the first values, and the walls extracted with them again.
    for _ in 0..3 {
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
        h.run_steps(2);
    }
    assert_eq!(h.state().settings.params, p0);
    assert_eq!(h.state().session.as_ref().expect("s").params(), &p0);
    assert_eq!(walls(&h), first, "re-extracted with the first values");
    // Redo from the button brings the first change back.
    h.get_by_label("Redo").click();
    h.run_steps(2);
    assert_eq!(h.state().settings.params.filter.threshold, 250);
    // The log lists every step, newest first: three changes, three undos, one redo.
    h.get_by_label_contains("change log (7)").click();
    h.run_steps(2);
    // (Each change is also a timeline marker, "changed at …"; the log's lines are the rest.)
    let log_lines = |h: &Harness<'static, ConsoleApp>, text: &str| {
        h.query_all_by_label_contains(text)
            .filter(|n| {
                !n.accesskit_node()
                    .label()
                    .unwrap_or_default()
                    .starts_with("changed at")
            })
            .count()
    };
    assert_eq!(log_lines(&h, "filter.threshold: 50 -> 250"), 2);
    assert_eq!(
        h.get_all_by_label_contains("changed at ").count(),
        7,
        "one marker per change"
    );
    assert!(log_lines(&h, "filter.threshold: 250 -> 50") > 0);
}

#[test]
fn an_alarm_fires_when_a_wall_comes_within_the_threshold_and_its_marker_seeks() {
    let mut h = harness();
    assert!(h.state().session.as_ref().expect("s").alarms().is_empty());
    // The demo's vehicle passes walls 3–4 m away: a 5 m threshold is crossed as it plays.
    // (The alarms stage opens with a click, as the operator would open it.)
    h.get_by_label("10 · Alarms").click_accesskit();
    h.run_steps(5);
    h.get_by_role_and_label(Role::Slider, "too close")
        .set_value_accesskit(5.0);
    h.run_steps(2);
    h.state_mut().command(Command::Speed(20.0));
    h.state_mut().command(Command::Play);
    let mut t = 0;
    while h.state().session.as_ref().expect("s").alarms().is_empty() {
        h.run_steps(1);
        t += 1;
        assert!(t < 600, "no alarm in 10 s of frames");
    }
    h.state_mut().command(Command::Pause);
    h.run_steps(2);
    let alarms = h.state().session.as_ref().expect("s").alarms();
    let (at, first) = alarms[0];
    assert!(first.to_string().contains("too close"), "{first}");
    assert!(
        h.query_by_label_contains("ALARM").is_some(),
        "the banner shows it"
    );
    assert!(
        h.query_by_label_contains("alarms ").is_some(),
        "and the status bar counts"
    );
    // Away from it, then back by clicking its marker on the timeline.
    h.state_mut().command(Command::End);
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("ALARM").is_none(),
        "an old alarm leaves the banner"
    );
    let marks = h.get_all_by_label_contains("alarm at ").count();
    assert_eq!(marks, alarms.len(), "one marker per alarm");
    h.get_all_by_label_contains("alarm at ")
        .next()
        .expect("a marker")
        .click();
    h.run_steps(2);
    assert_eq!(h.state().session.as_ref().expect("s").index(), Some(at));
}

#[test]
fn a_stage_that_fails_is_told_and_the_panel_shows_the_set_restored() {
    let mut h = harness();
    let mut changed = h.state().settings.params.clone();
    changed.filter.threshold = 45;
    h.state_mut().settings.params = changed.clone();
    h.state_mut()
        .command(Command::Params(Box::new(changed.clone())));
    h.run_steps(3);
    let at = h
        .state()
        .session
        .as_ref()
        .map_or(0, |s| s.snapshot().pings + 3);
    if let Some(s) = h.state_mut().session.as_mut() {
        s.fail_at_ping(at);
    }
    h.state_mut().command(Command::Play);
    h.run_steps(30);
    let default = sonarwall::engine::Params::default();
    assert_eq!(
        h.state().settings.params,
        default,
        "the panel shows the set in force"
    );
    assert_eq!(
        h.state().session.as_ref().map(|s| s.params().clone()),
        Some(default)
    );
    assert!(
        h.query_by_label_contains("extraction failed at ping")
            .is_some(),
        "the operator is told"
    );
    assert!(
        h.query_by_label_contains("filter.threshold: 45 -> 50")
            .is_some()
    );
}

#[test]
fn the_status_bar_times_a_revolution_only_once_one_is_complete() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::Home);
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("first revolution").is_some(),
        "during the first revolution"
    );
    assert!(h.query_by_label_contains("revolution 0.0 s").is_none());
    // The demo's head turns once every 10 s (200 pings of 1.8° at 20 a second).
    h.state_mut().command(Command::StepRevolution(2));
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("revolution 10.0 s").is_some(),
        "after two revolutions"
    );
}

#[test]
fn every_arrow_press_in_a_frame_is_one_step() {
    let mut h = harness();
    let index = |h: &Harness<'static, ConsoleApp>| {
        h.state()
            .session
            .as_ref()
            .and_then(|s| s.index())
            .expect("index")
    };
    let i = index(&h);
    // Key repeat faster than frames: the presses arrive in one frame (kittest's key_press
    // would give each its own frame).
    let presses = |h: &mut Harness<'static, ConsoleApp>, key: egui::Key, n: usize| {
        for k in 0..n {
            h.input_mut().events.push(egui::Event::Key {
                key,
                physical_key: None,
                pressed: true,
                repeat: k > 0,
                modifiers: egui::Modifiers::NONE,
            });
        }
        h.step();
    };
    presses(&mut h, egui::Key::ArrowRight, 5);
    assert_eq!(index(&h), i + 5, "five presses, five pings");
    presses(&mut h, egui::Key::ArrowLeft, 3);
    assert_eq!(index(&h), i + 2);
}
