//! Click-to-explain (issue 27, item 13): a click on a wall point of the demo tells what each
//! stage did with it, with the deciding numbers: its window, eq. 2's verdict, its cluster, its
//! wall; a point of a rejected window names the stage and the numbers.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::console::Command;
use sonarwall::engine::outlier::RejectReason;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Pings of the wall points of the snapshot shown that satisfy `want` (given the point, its
/// window's fit index) and that no other point lies within 1 px of on screen (the nearest is picked).
fn isolated_points(
    h: &Harness<'static, ConsoleApp>,
    want: impl Fn(usize, usize) -> bool,
) -> Vec<(u64, egui::Pos2, usize)> {
    let app = h.state();
    let snap = app.session.as_ref().expect("demo").snapshot();
    let screen: Vec<egui::Pos2> = snap
        .points
        .iter()
        .map(|p| app.sweep.screen_of(snap.point_ne(p)).expect("drawn"))
        .collect();
    snap.points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let fit = snap.fits.iter().position(|f| f.center == p.entry)?;
            let alone = screen
                .iter()
                .enumerate()
                .all(|(k, q)| k == i || q.distance(screen[i]) > 1.0);
            (alone && want(i, fit)).then_some((p.ping, screen[i], fit))
        })
        .collect()
}

/// The demo two revolutions in, paused, once the whole-recording pass has numbered its walls
/// (the ids the inspector names are the recording's from then on).
fn demo() -> Harness<'static, ConsoleApp> {
    let mut h = common::console(StartSource::Demo, 1366.0, 1000.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.state_mut().command(Command::StepRevolution(1));
    let t = std::time::Instant::now();
    while h
        .state()
        .session
        .as_ref()
        .is_some_and(|s| s.history_pass_time().is_none())
    {
        assert!(t.elapsed().as_secs() < 120, "the whole-recording pass");
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    h.run_steps(8);
    h
}

#[test]
fn a_click_on_a_wall_point_shows_its_window_its_verdict_its_cluster_and_its_wall() {
    let mut h = demo();
    let snap = h.state().session.as_ref().expect("demo").snapshot().clone();
    let candidates = isolated_points(&h, |_, fit| {
        snap.fits[fit].rejected.is_none() && snap.fit_cluster[fit].is_some()
    });
    let (ping, at, fit) = *candidates.first().expect("an accepted, clustered window");
    h.hover_at(at);
    h.run_steps(1);
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(1);
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(3);
    assert_eq!(
        h.state().sweep.selected_point,
        Some(ping),
        "the click picked the point"
    );
    let f = &snap.fits[fit];
    let c = snap.fit_cluster[fit].expect("clustered");
    let story = h.state().story.clone().expect("explained");
    assert_eq!(story.cluster, Some(c));
    assert_eq!(story.window.as_ref().map(|w| w.points.len()), Some(f.len()));
    for text in [
        format!("1 · Algorithm 1: ping {} at", ping + 1),
        format!("3 · window fit: {} points", f.len()),
        format!("4 · eq. 2: accepted: largest error {:.3} m", f.max_error_m),
        format!(
            "5 · clustering: joined cluster {c}: {} window lines",
            snap.clusters[c].members.len()
        ),
        format!("potential {:.2}", snap.clusters[c].potential),
    ] {
        assert!(
            h.query_by_label_contains(&text).is_some(),
            "the inspector says '{text}': {:#?}",
            story.lines
        );
    }
    // The wall it became, by id, when the refit kept it.
    if let Some(w) = snap.walls.iter().find(|w| {
        w.members
            .iter()
            .any(|&m| snap.points.get(m).is_some_and(|p| p.ping == ping))
    }) {
        assert!(
            h.query_by_label_contains(&format!("6 · refit: wall {}:", w.id))
                .is_some()
        );
    }
}

#[test]
fn a_point_of_a_rejected_window_names_the_stage_and_the_numbers() {
    let mut h = demo();
    // The first revolution of the demo with a rejected window.
    let mut found = None;
    for _ in 0..8 {
        let snap = h.state().session.as_ref().expect("demo").snapshot().clone();
        let candidates = isolated_points(&h, |_, fit| snap.fits[fit].rejected.is_some());
        if let Some(&c) = candidates.first() {
            found = Some((c, snap));
            break;
        }
        h.state_mut().command(Command::StepRevolution(1));
        h.run_steps(4);
    }
    let ((ping, at, fit), snap) = found.expect("a rejected window in the demo");
    h.hover_at(at);
    h.run_steps(1);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.run_steps(1);
    }
    h.run_steps(3);
    assert_eq!(h.state().sweep.selected_point, Some(ping));
    let p = h.state().settings.params.outlier.clone();
    let expect = match snap.fits[fit].rejected.expect("rejected") {
        RejectReason::PointError { error_m, .. } => format!(
            "lies {error_m:.3} m from where eq. 2 predicts it, over {:.3} m (outlier.max_point_error_m)",
            p.max_point_error_m
        ),
        RejectReason::MeanSquaredError { mse_m2 } => format!(
            "mean squared error {mse_m2:.5} m², over {:.5} m²",
            p.max_mse_m2
        ),
        RejectReason::Grazing { incidence_deg, .. } => format!(
            "at {incidence_deg:.1}° from its normal, over {:.1}° (outlier.max_incidence_deg)",
            p.max_incidence_deg
        ),
        RejectReason::ErrorShare { share, .. } => {
            format!("carries {:.0} % of the squared error", share * 100.0)
        }
    };
    for text in [
        "4 · eq. 2: rejected".to_string(),
        expect,
        "5 · clustering: not clustered (its window was rejected)".to_string(),
    ] {
        assert!(
            h.query_by_label_contains(&text).is_some(),
            "the inspector says '{text}': {:#?}",
            h.state().story.as_ref().map(|s| s.lines.clone())
        );
    }
    // Close: the explanation goes.
    h.get_by_label("Close").click();
    h.run_steps(3);
    assert!(h.state().story.is_none());
    assert!(h.query_by_label_contains("4 · eq. 2").is_none());
}
