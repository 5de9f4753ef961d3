//! Pool calibration in the console (issue 28): a rectangular pool entered, the score appears
//! and equals `sonarwall score`; the truth is saved beside the recording and comes back with
//! it; failing revolutions are marked on the timeline and a click goes there; Tune runs while
//! frames go on and its best set is offered as B.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::calibration::{RectPool, Score};
use sonarwall::console::Command;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Runs frames until A's score is in; the score.
fn until_scored(h: &mut Harness<'static, ConsoleApp>) -> Score {
    for _ in 0..3000 {
        h.run_steps(1);
        if let Some(r) = h.state().work.calibration.score_a() {
            return r.clone().expect("scored");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("no score");
}

/// The still rectangular pool of the simulator (walls at north 5 and -3, east 6 and -4, the
/// sonar at the origin) as a recording.
fn still_pool(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("pool.mcap");
    common::simulate_mcap(sonarwall::source::sim::Scene::rectangular_pool(), 3, &path);
    path
}

#[test]
fn a_pool_entered_is_scored_as_score_does_and_its_truth_comes_back_with_the_recording() {
    let dir = common::temp_dir("ui-calibration");
    let rec = still_pool(&dir);
    let mut h = common::console(StartSource::File(rec.clone()), 1366.0, 1000.0);
    h.run_steps(3);
    assert!(
        h.state().work.calibration.truth().is_none(),
        "no truth beside it yet"
    );
    h.get_by_label("Pool calibration (score, tune)").click();
    h.run_steps(2);
    h.get_by_label("a rectangular pool").click();
    h.run_steps(2);
    // 8 m north-south, 10 m east-west, centred 1 m north and 1 m east of the sonar.
    h.state_mut().calibration_panel.pool = RectPool {
        length_m: 8.0,
        width_m: 10.0,
        bearing_deg: 0.0,
        along_m: -1.0,
        across_m: -1.0,
    };
    h.get_by_label("Use this pool").click();
    let score = until_scored(&mut h);
    assert!(score.all_pass(), "{}", score.summary().line());
    let line = score.summary().line();
    h.run_steps(2);
    assert!(h.query_by_label_contains(&format!("A: {line}")).is_some());
    // Saved beside the recording; `score` on it says the same.
    h.get_by_label("Save truth").click();
    h.run_steps(2);
    let beside = sonarwall::calibration::truth_path(&rec);
    assert!(beside.exists(), "saved as {}", beside.display());
    let (code, out, err) = common::sonarwall(&["score", &rec.display().to_string()]);
    assert_eq!(code, 0, "{out}{err}");
    assert_eq!(
        out.lines().last(),
        Some(line.as_str()),
        "the console's score is score's"
    );
    // Opened again, the recording brings its truth.
    h.state_mut().open(StartSource::File(rec.clone()));
    let again = until_scored(&mut h);
    assert_eq!(again, score);
    assert!(matches!(
        h.state().work.calibration.truth(),
        Some((_, sonarwall::console::calibrating::TruthOrigin::File(_)))
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn failing_revolutions_are_marked_on_the_timeline_and_tune_offers_its_best_as_b() {
    let mut h = common::console(StartSource::Demo, 1366.0, 1000.0);
    h.state_mut().command(Command::Pause);
    h.run_steps(2);
    let good = until_scored(&mut h);
    assert!(good.all_pass(), "the demo passes with its own truth");
    let mut bad = h.state().settings.params.clone();
    bad.filter.threshold = 250;
    bad.filter.initial_max = 250;
    h.state_mut().settings.params = bad.clone();
    h.state_mut()
        .command(Command::Params(Box::new(bad.clone())));
    let mut score = until_scored(&mut h);
    for _ in 0..200 {
        if !score.all_pass() {
            break;
        }
        score = until_scored(&mut h);
    }
    assert!(score.revolutions.iter().all(|r| !r.pass));
    h.run_steps(2);
    let marks = h.query_all_by_label_contains("fails:").count();
    assert_eq!(
        marks,
        score.revolutions.len(),
        "one mark per failing revolution"
    );
    // Each names the truth walls it missed (at threshold 250 no echo passes: all of them).
    let first = &score.revolutions[2];
    let truth = h
        .state()
        .work
        .calibration
        .truth()
        .map(|(t, _)| t.clone())
        .expect("the demo's truth");
    let names: Vec<String> = first
        .expected
        .iter()
        .map(|m| truth.wall_name(m.truth))
        .collect();
    assert!(!names.is_empty());
    let _ = h.get_by_label_contains(&format!("revolution 3 fails: missed {}", names.join(", ")));
    h.get_by_label_contains("revolution 3 fails").click();
    h.run_steps(2);
    let second_end = score.revolutions[1].ping as usize;
    assert_eq!(
        h.state().session.as_ref().and_then(|s| s.index()),
        Some(second_end + 1),
        "the click goes to the revolution's first ping"
    );
    // Tune from the bad set, frames going on meanwhile.
    h.get_by_label("Pool calibration (score, tune)").click();
    h.run_steps(2);
    h.get_by_label("Tune").click();
    let mut frames = 0;
    let best = loop {
        h.run_steps(1);
        frames += 1;
        std::thread::sleep(std::time::Duration::from_millis(10));
        match h.state().work.calibration.tune_state() {
            Some(sonarwall::console::calibrating::TuneState::Done(r)) => break r.clone(),
            Some(sonarwall::console::calibrating::TuneState::Failed(e)) => panic!("{e}"),
            _ => assert!(frames < 20_000, "the search did not end"),
        }
    };
    assert!(frames > 3, "frames went on while it searched ({frames})");
    assert!(
        best.best_score.all_pass(),
        "{}",
        best.best_score.summary().line()
    );
    h.run_steps(2);
    h.get_by_label("Compare as B").click();
    h.run_steps(3);
    let s = h.state().session.as_ref().expect("demo");
    assert_eq!(s.b_params(), Some(&best.best), "B is the best set");
}
