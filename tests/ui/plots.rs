//! The inspector's plots tell the truth and stay where the operator put them: the wheel scrolls
//! the panel, not the plots; a gap in the recording is a gap on the target strips; what other
//! parameters made is not shown as current (issue 27, items 3 and 4).

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::console::Command;
use sonarwall::ui::inspector::{plot_bounds, strip_spans};
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Turns the mouse wheel by `lines` over `at`.
fn wheel(h: &mut Harness<'static, ConsoleApp>, at: egui::Pos2, lines: f32) {
    h.hover_at(at);
    h.run_steps(1);
    for _ in 0..5 {
        h.event(egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Line,
            delta: egui::vec2(0.0, lines),
            phase: egui::TouchPhase::Move,
            modifiers: egui::Modifiers::NONE,
            source: egui::MouseWheelSource::Wheel,
        });
        h.run_steps(1);
    }
    h.run_steps(5);
}

#[test]
fn the_wheel_over_the_inspector_scrolls_the_panel_and_leaves_every_plot_as_it_was() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.run_steps(10);
    let ctx = h.ctx.clone();
    let (ascan, fits) = (
        plot_bounds(&ctx, "ascan").expect("the A-scan is drawn"),
        plot_bounds(&ctx, "rho_alpha").expect("the fits are drawn"),
    );
    let title = h.get_by_label("A-scan").rect();
    // Over the middle of the A-scan plot, then over the window-fit plot.
    let over_ascan = title.left_bottom() + egui::vec2(150.0, 80.0);
    wheel(&mut h, over_ascan, -6.0);
    let moved = h.get_by_label("A-scan").rect();
    assert!(
        moved.top() < title.top() - 20.0,
        "the panel scrolled: the A-scan title went from {} to {}",
        title.top(),
        moved.top()
    );
    let over_fits =
        h.get_by_label("Window fits (ρ, α)").rect().left_bottom() + egui::vec2(150.0, 60.0);
    wheel(&mut h, over_fits, 3.0);
    let close = |a: [[f64; 2]; 2], b: [[f64; 2]; 2]| {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| (x - y).abs() < 1e-6)
    };
    let after = (
        plot_bounds(&ctx, "ascan").expect("A-scan"),
        plot_bounds(&ctx, "rho_alpha").expect("fits"),
    );
    assert!(
        close(after.0, ascan),
        "the A-scan moved: {ascan:?} -> {:?}",
        after.0
    );
    assert!(
        close(after.1, fits),
        "the fits moved: {fits:?} -> {:?}",
        after.1
    );
}

#[test]
fn a_panned_plot_starts_fresh_on_the_next_source() {
    let mut h = common::console(StartSource::Demo, 1366.0, 1000.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.run_steps(10);
    let ctx = h.ctx.clone();
    let fresh = plot_bounds(&ctx, "ascan").expect("A-scan");
    // A drag across the A-scan pans it.
    let at = h.get_by_label("A-scan").rect().left_bottom() + egui::vec2(150.0, 80.0);
    h.drag_at(at);
    h.run_steps(1);
    for k in 1..=10 {
        h.hover_at(at + egui::vec2(12.0 * k as f32, 0.0));
        h.run_steps(1);
    }
    h.drop_at(at + egui::vec2(120.0, 0.0));
    h.run_steps(3);
    let panned = plot_bounds(&ctx, "ascan").expect("A-scan");
    assert!(
        (panned[0][0] - fresh[0][0]).abs() > 0.5,
        "the drag panned the A-scan: {fresh:?} -> {panned:?}"
    );
    h.state_mut().open(StartSource::Demo);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.run_steps(10);
    let reopened = plot_bounds(&ctx, "ascan").expect("A-scan");
    assert!(
        (reopened[0][0] - fresh[0][0]).abs() < 0.5,
        "a new source starts with a fresh view: {fresh:?}, reopened {reopened:?}"
    );
}

/// The pool, still, with no pings from 4 s to 7 s (an unplugged head), as a ping stream.
fn pool_with_a_gap(dir: &std::path::Path) -> (std::path::PathBuf, [f64; 2]) {
    let pings = common::tcp_head::pool_pings();
    let t0 = pings[0].time_s;
    let gap = [4.0, 7.0];
    let kept: Vec<_> = pings
        .into_iter()
        .filter(|p| !(gap[0]..gap[1]).contains(&(p.time_s - t0)))
        .collect();
    let path = dir.join("gap.v4log");
    let mut out = Vec::new();
    sonarwall::source::file::write::v4log(&kept, 1500.0, &mut out).expect("encode");
    std::fs::write(&path, out).expect("write");
    (path, gap)
}

/// Plays the open recording to its end at 5× with the harness.
fn play_to_the_end(h: &mut Harness<'static, ConsoleApp>) {
    h.state_mut().command(Command::Home);
    h.state_mut().command(Command::Speed(5.0));
    h.state_mut().command(Command::Play);
    for _ in 0..2000 {
        h.run_steps(1);
        if !h.state().session.as_ref().is_some_and(|s| s.is_playing()) {
            break;
        }
    }
    // The whole-recording pass has finished too.
    for _ in 0..2000 {
        h.run_steps(1);
        let s = h.state().session.as_ref().expect("open");
        if s.whole_history()
            .is_some_and(|(_, running)| running.is_none())
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    h.run_steps(3);
}

#[test]
fn a_gap_in_the_recording_is_a_gap_on_the_target_strips_and_old_parameters_are_not_current() {
    let dir = common::temp_dir("strip-gap");
    let (path, gap) = pool_with_a_gap(&dir);
    let mut h = common::console(StartSource::File(path), 1366.0, 1000.0);
    play_to_the_end(&mut h);
    let ctx = h.ctx.clone();
    for strip in ["target-rho", "target-alpha"] {
        let spans = strip_spans(&ctx, strip).expect("drawn");
        assert!(
            !spans.played.is_empty() && !spans.whole.is_empty(),
            "{strip}: {spans:?}"
        );
        for s in spans.played.iter().chain(&spans.whole) {
            assert!(
                !(s[0] < gap[0] && s[1] > gap[1]),
                "{strip}: a line from {:.2} s to {:.2} s crosses the gap {gap:?}",
                s[0],
                s[1]
            );
        }
        // Both sides of the gap are drawn.
        assert!(spans.played.iter().any(|s| s[1] <= gap[0] + 0.1));
        assert!(spans.played.iter().any(|s| s[0] >= gap[1] - 0.1));
    }
    // A threshold no echo reaches: no wall anywhere. Nothing drawn as current comes from the
    // earlier parameters, and the whole recording, recomputed, has no target either.
    let mut p = h.state().settings.params.clone();
    p.filter.threshold = 250;
    p.filter.initial_max = 250;
    h.state_mut().settings.params = p.clone();
    h.state_mut().command(Command::Params(Box::new(p)));
    play_to_the_end(&mut h);
    let spans = strip_spans(&ctx, "target-rho").expect("drawn");
    assert!(spans.played.is_empty(), "{:?}", spans.played);
    assert!(spans.whole.is_empty(), "{:?}", spans.whole);
    assert!(h.query_by_label_contains("ρ* (m)").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}
