//! Console frame build time without a renderer competing for the CPU, replaying the demo at 10×
//! with every overlay on: the app's own p95 on a plain egui context (as eframe runs it, without
//! the AccessKit tree it builds only for a screen reader), then the same driven by egui_kittest
//! (which builds that tree every frame), then the slowest frame around opens and seeks made
//! through the UI (the Demo button, the Home/End and revolution keys), where the work happens
//! inside the frame.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::console::Command;
use sonarwall::ui::settings::Settings;
use sonarwall::ui::{AutoRun, ConsoleApp, StartSource};

/// The slowest of the frame that does `act` and the three after it (the sweep texture is
/// uploaded on the next one).
fn worst_after(
    h: &mut Harness<'static, ConsoleApp>,
    act: impl FnOnce(&mut Harness<'static, ConsoleApp>),
) -> f32 {
    act(h);
    let mut worst = 0.0f32;
    for _ in 0..4 {
        h.step();
        worst = worst.max(h.state().last_frame_ms());
    }
    worst
}

/// The playback p95 as the console builds frames for eframe: a plain egui context, no
/// renderer, and no AccessKit tree (eframe builds one only while a screen reader is attached).
fn p95_without_accessibility_tree() -> (f32, usize) {
    let auto = AutoRun {
        all_overlays: true,
        play_speed: Some(10.0),
        ..AutoRun::default()
    };
    let mut app = ConsoleApp::new(Settings::default(), StartSource::Demo, auto);
    let ctx = egui::Context::default();
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1366.0, 768.0),
        )),
        ..Default::default()
    };
    let _ = ctx.run_ui(input(), |ui| app.show_with_dt(ui, 1.0 / 60.0));
    app.command(Command::Home);
    app.command(Command::Play);
    for _ in 0..520 {
        let _ = ctx.run_ui(input(), |ui| app.show_with_dt(ui, 1.0 / 60.0));
    }
    app.playing_frame_p95_ms()
}

fn main() {
    let (p95, n) = p95_without_accessibility_tree();
    println!(
        "console frame build, demo at 10x, all overlays, headless: p95 {p95:.2} ms over {n} frames (target <= 4 ms)"
    );
    let auto = AutoRun {
        all_overlays: true,
        play_speed: Some(10.0),
        ..AutoRun::default()
    };
    let app = ConsoleApp::new(Settings::default(), StartSource::Demo, auto);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1366.0, 768.0))
        .build_ui_state(
            |ui, app: &mut ConsoleApp| app.show_with_dt(ui, 1.0 / 60.0),
            app,
        );
    h.state_mut().command(Command::Home);
    h.state_mut().command(Command::Play);
    // 90 s of demo at 10× and 60 frames/s: 540 frames of playback.
    for _ in 0..520 {
        h.step();
    }
    let (p95, n) = h.state().playing_frame_p95_ms();
    println!(
        "the same through egui_kittest, which also builds the AccessKit tree every frame: p95 {p95:.2} ms over {n} frames"
    );
    h.state_mut().command(Command::Pause);
    h.step();
    let mut worst = Vec::new();
    worst.push((
        "open the demo",
        worst_after(&mut h, |h| h.get_by_label("Demo").click()),
    ));
    for (what, key, mods) in [
        ("seek to the end", egui::Key::End, egui::Modifiers::NONE),
        ("seek to the start", egui::Key::Home, egui::Modifiers::NONE),
        (
            "one revolution on",
            egui::Key::ArrowRight,
            egui::Modifiers::SHIFT,
        ),
        (
            "one revolution on",
            egui::Key::ArrowRight,
            egui::Modifiers::SHIFT,
        ),
        ("seek to the end", egui::Key::End, egui::Modifiers::NONE),
        (
            "one revolution back",
            egui::Key::ArrowLeft,
            egui::Modifiers::SHIFT,
        ),
    ] {
        worst.push((
            what,
            worst_after(&mut h, |h| h.key_press_modifiers(mods, key)),
        ));
    }
    let max = worst.iter().map(|w| w.1).fold(0.0f32, f32::max);
    for (what, ms) in &worst {
        println!("  slowest frame after '{what}': {ms:.2} ms");
    }
    println!("slowest frame after an open or a seek: {max:.2} ms (target <= 30 ms)");
    // A parameter change starts the whole-recording pass again once the parameters have stayed
    // put for 0.3 s, inside some later frame: the slowest frame over the next second.
    let mut p = h.state().settings.params.clone();
    p.filter.threshold = p.filter.threshold.saturating_add(10);
    h.state_mut().command(Command::Params(Box::new(p)));
    let mut slowest = 0.0f32;
    for _ in 0..60 {
        std::thread::sleep(std::time::Duration::from_millis(16));
        h.step();
        slowest = slowest.max(h.state().last_frame_ms());
    }
    let done = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.history_pass_time())
        .map_or("not finished".into(), |d| {
            format!("finished in {:.1} ms", d.as_secs_f64() * 1e3)
        });
    println!(
        "slowest frame while the whole-recording pass restarts and runs: {slowest:.2} ms (target <= 16 ms; pass {done})"
    );
    // Tune on the demo (its own truth), from a threshold nothing passes: the search runs on a
    // thread of its own; the slowest frame while it runs.
    let mut bad = h.state().settings.params.clone();
    bad.filter.threshold = 250;
    bad.filter.initial_max = 250;
    h.state_mut().settings.params = bad.clone();
    h.state_mut()
        .command(Command::Params(Box::new(bad.clone())));
    let started = std::time::Instant::now();
    h.state_mut()
        .work
        .calibration
        .start_tune(&bad, sonarwall::calibration::TuneSpec::default())
        .expect("the demo has its truth");
    let (mut slowest, mut frames) = (0.0f32, 0usize);
    loop {
        std::thread::sleep(std::time::Duration::from_millis(16));
        h.step();
        frames += 1;
        slowest = slowest.max(h.state().last_frame_ms());
        match h.state().work.calibration.tune_state() {
            Some(sonarwall::console::calibrating::TuneState::Running(_)) => {}
            _ => break,
        }
    }
    let outcome = match h.state().work.calibration.tune_state() {
        Some(sonarwall::console::calibrating::TuneState::Done(r)) => r.best_score.summary().line(),
        other => format!("{other:?}"),
    };
    println!(
        "slowest frame while Tune runs: {slowest:.2} ms over {frames} frames (target <= 16 ms); the search took {:.1} s: {outcome}",
        started.elapsed().as_secs_f64()
    );
}
