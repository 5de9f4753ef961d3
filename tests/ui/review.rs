//! The console as a review tool, driven through egui_kittest: the whole-recording target history
//! computed in the background.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::console::Command;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Runs frames until the whole-recording pass has finished (at most ~20 s).
fn until_history_done(h: &mut Harness<'static, ConsoleApp>) {
    for _ in 0..2000 {
        h.run_steps(1);
        let done = h
            .state()
            .session
            .as_ref()
            .and_then(|s| s.whole_history())
            .is_some_and(|(_, running)| running.is_none());
        if done {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the whole-recording pass did not finish");
}

/// The whole-recording history's samples so far.
fn whole_samples(
    h: &Harness<'static, ConsoleApp>,
) -> Vec<sonarwall::console::history_pass::HistorySample> {
    h.state()
        .session
        .as_ref()
        .and_then(|s| s.whole_history())
        .map(|(x, _)| x.to_vec())
        .unwrap_or_default()
}

#[test]
fn the_target_history_covers_the_whole_demo_right_after_opening_it() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    until_history_done(&mut h);
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("demo");
    let (samples, _) = s.whole_history().expect("a recording has a whole history");
    let samples = samples.to_vec();
    // Played: a few pings at most. Covered: the whole recording.
    assert!(s.index().is_some_and(|i| i < 50), "{:?}", s.index());
    let last = samples.last().expect("samples");
    assert_eq!(last.ping, s.len() - 1, "up to the last ping");
    assert!((last.time_s - s.duration_s()).abs() < 1e-9);
    let revolutions = s.revolution().1;
    assert!(
        samples.len() >= revolutions,
        "{} samples for {revolutions} revolutions",
        samples.len()
    );
    let with_target = samples.iter().filter(|x| x.target.is_some()).count();
    assert!(
        with_target * 10 >= samples.len() * 8,
        "{with_target} of {}",
        samples.len()
    );
    assert!(h.query_by_label_contains("whole recording:").is_some());

    // Each sample is what playing to its ping shows (geometry; ids are numbered per run).
    let mut h = h;
    for x in samples.iter().step_by(samples.len() / 7 + 1) {
        h.state_mut().command(Command::Seek(x.ping));
        let s = h.state().session.as_ref().expect("demo");
        let shown = s.snapshot();
        assert_eq!(shown.walls.len(), x.walls, "walls at ping {}", x.ping);
        match (shown.target, x.target) {
            (Some(t), Some((rho, alpha, _))) => {
                assert_eq!(
                    (t.rho_m, t.alpha_robot_deg),
                    (rho, alpha),
                    "ping {}",
                    x.ping
                );
            }
            (None, None) => {}
            (a, b) => panic!("ping {}: shown {a:?}, history {b:?}", x.ping),
        }
    }
}

#[test]
fn a_parameter_change_recomputes_the_whole_history_with_a_progress_bar() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    until_history_done(&mut h);
    let before = whole_samples(&h);
    let mut p = h.state().settings.params.clone();
    p.filter.threshold = p.filter.threshold.saturating_add(60);
    p.target.sector_min_deg = 20.0;
    h.state_mut().command(Command::Params(Box::new(p)));
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("whole recording 0 %").is_some(),
        "the progress bar shows while the pass waits and runs"
    );
    until_history_done(&mut h);
    let after = whole_samples(&h);
    assert_eq!(before.len(), after.len(), "the same sample points");
    let differ = before
        .iter()
        .zip(&after)
        .filter(|(a, b)| a.target.map(|t| (t.0, t.1)) != b.target.map(|t| (t.0, t.1)))
        .count();
    assert!(differ > 0, "new parameters, new history");
}

#[test]
fn a_preset_saved_under_a_name_comes_back_from_the_list() {
    let mut h = common::console(StartSource::Demo, 1366.0, 1000.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(5);
    let mut tuned = h.state().settings.params.clone();
    tuned.filter.threshold = tuned.filter.threshold.saturating_add(17);
    h.state_mut().settings.params = tuned.clone();
    h.run_steps(2);
    h.get_by_label("save as").focus();
    h.get_by_label("save as").type_text("pool");
    h.run_steps(2);
    h.get_by_label("Save preset").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("preset \"pool\" saved").is_some());
    assert_eq!(h.state().settings.presets.get("pool"), Some(&tuned));

    // Pick "paper", then "pool" again: the tuned set is back and the engine runs with it.
    for (name, expect) in [
        ("paper", sonarwall::engine::Params::paper()),
        ("pool", tuned),
    ] {
        h.get_by_label("preset").click();
        h.run_steps(2);
        h.get_by_label(name).click();
        h.run_steps(3);
        assert_eq!(h.state().settings.params, expect, "after picking {name}");
        let s = h.state().session.as_ref().expect("demo");
        assert_eq!(s.params(), &expect, "the engine has {name}");
    }
}

#[test]
fn bookmarks_are_marked_saved_beside_the_recording_and_walked_with_the_marker_keys() {
    let dir = common::temp_dir("bookmarks");
    let rec = dir.join("dive.mcap");
    std::fs::write(&rec, sonarwall::console::session::DEMO_MCAP).expect("write");
    let mut h = common::console(StartSource::File(rec.clone()), 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(3);
    // Two bookmarks: one with a note typed in the timeline, by the button; one by the B key.
    h.state_mut().command(Command::Seek(300));
    h.run_steps(1);
    h.get_by_label("note").focus();
    h.get_by_label("note").type_text("doorway");
    h.run_steps(1);
    h.get_by_label("Bookmark").click();
    h.run_steps(2);
    h.state_mut().command(Command::Seek(900));
    h.run_steps(2);
    h.key_press(egui::Key::B);
    h.run_steps(2);
    let saved = std::fs::read_to_string(dir.join("dive.mcap.bookmarks.json")).expect("saved");
    assert!(
        saved.contains("doorway") && saved.contains("\"ping\": 900"),
        "{saved}"
    );
    assert_eq!(h.get_all_by_label_contains("bookmark at ").count(), 2);

    // A parameter change (at ping 900) is a marker too.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "threshold")
        .set_value_accesskit(120.0);
    h.run_steps(2);
    assert_eq!(h.get_all_by_label_contains("changed at ").count(), 1);
    h.state_mut().command(Command::Home);
    h.run_steps(2);

    // Walk them: ] from the start goes to 300, then 900; [ goes back; a click seeks.
    let index =
        |h: &Harness<'static, ConsoleApp>| h.state().session.as_ref().and_then(|s| s.index());
    h.key_press(egui::Key::CloseBracket);
    h.run_steps(2);
    assert_eq!(index(&h), Some(300));
    h.key_press(egui::Key::CloseBracket);
    h.run_steps(2);
    assert_eq!(index(&h), Some(900));
    h.key_press(egui::Key::OpenBracket);
    h.run_steps(2);
    assert_eq!(index(&h), Some(300));
    h.state_mut().command(Command::End);
    h.run_steps(2);
    h.get_all_by_label_contains("bookmark at ")
        .next()
        .expect("a bookmark marker")
        .click();
    h.run_steps(2);
    assert_eq!(index(&h), Some(300), "the first bookmark's marker");

    // Opened again, the recording has its bookmarks back.
    let h2 = common::console(StartSource::File(rec.clone()), 1366.0, 768.0);
    let marks = h2
        .state()
        .session
        .as_ref()
        .expect("file")
        .bookmarks()
        .items()
        .to_vec();
    let pings: Vec<usize> = marks.iter().map(|b| b.ping).collect();
    assert_eq!(pings, [300, 900]);
    assert_eq!(marks[0].note, "doorway");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_export_menu_writes_the_walls_of_the_whole_recording() {
    let dir = common::temp_dir("export-menu");
    let out = dir.join("walls.geojson");
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(3);
    h.get_by_label("Export").click();
    h.run_steps(2);
    // Replace the default file name with ours.
    h.get_by_label("export to").focus();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("export to")
        .type_text(&out.display().to_string());
    h.run_steps(2);
    h.get_by_label("Export walls").click();
    let mut t = 0;
    while h.query_by_label_contains("wall segments to").is_none() {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(10));
        t += 1;
        assert!(t < 1000, "the export did not finish");
    }
    let text = std::fs::read_to_string(&out).expect("written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("GeoJSON parses");
    assert_eq!(v["type"], "FeatureCollection");
    let features = v["features"].as_array().expect("features");
    assert!(!features.is_empty());
    assert!(
        features
            .iter()
            .all(|f| f["geometry"]["type"] == "LineString")
    );
    // The same as `sonarwall export` with the same parameters.
    let input =
        sonarwall::source::file::Input::bytes("demo.mcap", sonarwall::console::session::DEMO_MCAP);
    let mut rec =
        sonarwall::source::file::open_input(&input, None, &Default::default()).expect("demo");
    let mut direct = Vec::new();
    let s = sonarwall::report::export::export_recording(
        rec.as_mut(),
        h.state().settings.params.clone(),
        sonarwall::report::extract::Every::Scan,
        sonarwall::report::export::ExportFormat::GeoJson,
        &mut direct,
    )
    .expect("export");
    assert_eq!(features.len() as u64, s.segments);
    assert_eq!(text.as_bytes(), direct.as_slice());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_b_with_a_different_threshold_shows_other_walls_and_lists_the_difference() {
    let dir = common::temp_dir("ab");
    let toml = dir.join("b.toml");
    let mut pb = sonarwall::engine::Params::default();
    pb.filter.threshold = 250;
    std::fs::write(&toml, pb.to_toml()).expect("write");
    let mut h = common::console(StartSource::Demo, 1366.0, 1000.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(2));
    h.run_steps(3);
    let walls_a = h
        .state()
        .session
        .as_ref()
        .map_or(0, |s| s.snapshot().walls.len());
    assert!(walls_a > 0);
    h.get_by_label("A/B comparison").click();
    h.run_steps(2);
    h.get_by_label("compare with a second set (B)").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("B equals A").is_some());
    assert_eq!(h.get_all_by_label_contains("both: ").count(), walls_a);
    // B from a file with a threshold nothing passes.
    h.get_by_label("TOML").focus();
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("TOML")
        .type_text(&toml.display().to_string());
    h.run_steps(1);
    h.get_by_label("Load B").click();
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("filter.threshold: A 50 · B 250")
            .is_some()
    );
    assert_eq!(h.get_all_by_label_contains("only in A: ").count(), walls_a);
    assert_eq!(h.query_all_by_label_contains("only in B: ").count(), 0);
    assert!(
        h.query_by_label_contains("target B: no wall in sector")
            .is_some()
    );
    let s = h.state().session.as_ref().expect("demo");
    assert_eq!(s.b_snapshot().map(|b| b.walls.len()), Some(0));
    // Over the whole recording, every revolution's target differs.
    let mut t = 0;
    loop {
        h.run_steps(1);
        let r = h.state().session.as_ref().and_then(|s| s.ab_revolutions());
        if let Some((differ, total, false)) = r {
            assert!(
                total >= 8 && differ * 10 >= total * 8,
                "{differ} of {total}"
            );
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
        t += 1;
        assert!(t < 2000, "the passes did not finish");
    }
    assert!(h.query_by_label_contains("targets differ in").is_some());
    // Swap: B's threshold goes into force.
    h.get_by_label("Swap A and B").click();
    h.run_steps(3);
    assert_eq!(h.state().settings.params.filter.threshold, 250);
    let s = h.state().session.as_ref().expect("demo");
    assert!(s.snapshot().walls.is_empty());
    assert_eq!(s.b_snapshot().map(|b| b.walls.len()), Some(walls_a));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn parameter_changes_mark_only_the_timeline_of_the_source_they_were_made_on() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(3);
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "threshold")
        .set_value_accesskit(90.0);
    h.run_steps(2);
    assert_eq!(h.get_all_by_label_contains("changed at ").count(), 1);
    // Another source: the change is still in the log, but not on this timeline.
    h.state_mut().open(StartSource::Simulator("pool".into()));
    h.run_steps(3);
    assert!(h.query_by_label_contains("changed at ").is_none());
    assert_eq!(h.state().work.history.log.len(), 1);
}

#[test]
fn b_is_edited_in_its_own_panel_and_a_stays_as_it_is() {
    let mut h = common::console(StartSource::Demo, 1366.0, 1200.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(3);
    let a = h.state().settings.params.clone();
    h.get_by_label("A/B comparison").click();
    h.run_steps(2);
    h.get_by_label("compare with a second set (B)").click();
    h.run_steps(2);
    h.get_by_label("B's parameters").click();
    h.run_steps(3);
    // B's panel comes first in the tree (it sits above A's): its preset list.
    h.get_all_by_label("preset")
        .next()
        .expect("B's preset list")
        .click();
    h.run_steps(2);
    h.get_by_label("paper").click();
    h.run_steps(3);
    let s = h.state().session.as_ref().expect("demo");
    let (b, _) = s.ab().expect("comparing");
    assert_eq!(
        b,
        &sonarwall::engine::Params::paper(),
        "B is the paper preset"
    );
    assert_eq!(s.params(), &a, "A is as it was");
    assert_eq!(h.state().settings.params, a);
    assert!(
        h.query_by_label_contains("filter.pick: A").is_some(),
        "the keys that differ are listed"
    );
}
