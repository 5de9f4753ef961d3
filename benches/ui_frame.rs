//! Console frame build time without a renderer competing for the CPU: the real app state driven
//! by egui_kittest, replaying the demo at 10× with every overlay on; prints the app's own p95.

use egui_kittest::Harness;
use sonarwall::console::Command;
use sonarwall::ui::settings::Settings;
use sonarwall::ui::{AutoRun, ConsoleApp, StartSource};

fn main() {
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
        "console frame build, demo at 10x, all overlays, headless: p95 {p95:.2} ms over {n} frames"
    );
}
