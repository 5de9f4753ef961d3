//! The timeline bar: transport buttons, speed, and a scrub slider over the whole recording.

use egui::{Slider, Ui};

use crate::console::{Command, Session};

/// Draws the bar; returns the commands the operator gave.
pub fn show(ui: &mut Ui, session: &Session, speed: &mut f64) -> Vec<Command> {
    let mut out = Vec::new();
    let n = session.len();
    let idx = session.index().unwrap_or(0);
    ui.horizontal(|ui| {
        if ui
            .button("|< Home")
            .on_hover_text("first ping (Home)")
            .clicked()
        {
            out.push(Command::Home);
        }
        if ui
            .button("<< Rev")
            .on_hover_text("one revolution back (Shift+←)")
            .clicked()
        {
            out.push(Command::StepRevolution(-1));
        }
        if ui
            .button("< Ping")
            .on_hover_text("one ping back (←)")
            .clicked()
        {
            out.push(Command::Step(-1));
        }
        let play = if session.playing { "Pause" } else { "Play" };
        if ui.button(play).on_hover_text("Space").clicked() {
            out.push(Command::TogglePlay);
        }
        if ui
            .button("Ping >")
            .on_hover_text("one ping forward (→)")
            .clicked()
        {
            out.push(Command::Step(1));
        }
        if ui
            .button("Rev >>")
            .on_hover_text("one revolution forward (Shift+→)")
            .clicked()
        {
            out.push(Command::StepRevolution(1));
        }
        if ui
            .button("End >|")
            .on_hover_text("last ping (End)")
            .clicked()
        {
            out.push(Command::End);
        }
        ui.separator();
        let l = ui.label("speed");
        if ui
            .add(Slider::new(speed, 0.1..=50.0).logarithmic(true).suffix("×"))
            .labelled_by(l.id)
            .changed()
        {
            out.push(Command::Speed(*speed));
        }
        ui.separator();
        let (rev, revs) = session.revolution();
        ui.label(format!(
            "ping {} / {}   t = {:.2} s / {:.1} s   revolution {} / {}",
            session.index().map(|i| i + 1).unwrap_or(0),
            n,
            session.time_of(idx),
            session.duration_s(),
            rev + 1,
            revs
        ));
    });
    if n > 0 {
        let mut pos = idx;
        ui.horizontal(|ui| {
            let l = ui.label("position");
            ui.spacing_mut().slider_width = ui.available_width() - 20.0;
            let r = ui
                .add(Slider::new(&mut pos, 0..=n - 1).show_value(false))
                .labelled_by(l.id);
            if r.changed() && pos != idx {
                out.push(Command::Seek(pos));
            }
            // Alarm markers above the slider: hover for what happened, click to go there.
            let alarms = session.alarms();
            let rail = r
                .rect
                .shrink2(egui::vec2(ui.spacing().interact_size.y / 2.0, 0.0));
            let color = egui::Color32::from_rgb(255, 90, 70);
            for (k, (i, a)) in alarms.iter().enumerate() {
                let x = rail.left() + rail.width() * (*i as f32 / (n.max(2) - 1) as f32);
                let mark = egui::Rect::from_center_size(
                    egui::pos2(x, r.rect.top() + 1.0),
                    egui::vec2(7.0, 8.0),
                );
                let text = format!("alarm at {:.1} s: {a}", session.time_of(*i));
                let m = ui.interact(
                    mark,
                    ui.scope_id().with(("alarm marker", k)),
                    egui::Sense::click(),
                );
                m.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, text.clone()));
                let m = m.on_hover_text(&text);
                ui.painter().add(egui::Shape::convex_polygon(
                    vec![
                        mark.left_top(),
                        mark.right_top(),
                        egui::pos2(x, mark.bottom()),
                    ],
                    color,
                    egui::Stroke::NONE,
                ));
                if m.clicked() {
                    out.push(Command::Seek(*i));
                }
            }
        });
    }
    out
}
