//! The controller target in large type, always on screen: ρ*, α* relative to the vehicle, the
//! wall it belongs to, how old it is, and what the controller was last sent. The operator reads
//! it at a glance in a dive, and cannot mistake a target from data that stopped for a current
//! one.

use std::time::Instant;

use egui::{Color32, RichText, Ui};

use crate::console::{ControllerStatus, Session};

/// The colour of a target from data that stopped coming.
const STALE: Color32 = Color32::from_rgb(255, 170, 60);

/// One row: the target (or that there is none), its age, the controller's last datagram.
pub fn show(ui: &mut Ui, s: &Session) {
    let stale = s.stale_age_s();
    ui.horizontal(|ui| {
        let big = |t: String| RichText::new(t).size(20.0).strong();
        match s.snapshot().target {
            Some(t) => {
                let colour = if stale.is_some() {
                    STALE
                } else {
                    ui.visuals().strong_text_color()
                };
                ui.label(big(format!("ρ* {:.2} m", t.rho_m)).color(colour));
                ui.label(big(format!("α* {:+.1}° robot", t.alpha_robot_deg)).color(colour));
                ui.label(RichText::new(format!("wall {}", t.id)).size(16.0));
            }
            None => {
                ui.label(big("no target".into()).weak());
            }
        }
        match (stale, s.data_age_s()) {
            (Some(age), _) => {
                ui.label(big(format!("STALE {age:.1} s")).color(STALE))
                    .on_hover_text(
                        "the head sent nothing since: this is not where the walls are now",
                    );
            }
            (None, Some(age)) => {
                ui.label(RichText::new(format!("{:.0} ms old", age * 1000.0)).size(14.0));
            }
            (None, None) => {}
        }
        if let Some(c) = s.controller() {
            ui.separator();
            let label = ui.add(egui::Label::new(controller_line(&c, Instant::now())).truncate());
            if let Some((_, text)) = &c.last {
                label.on_hover_text(text);
            }
        }
    });
}

/// What the controller output did last, in words.
fn controller_line(c: &ControllerStatus, now: Instant) -> RichText {
    let Some(spec) = &c.spec else {
        return RichText::new("controller: not fed").weak();
    };
    if c.paused {
        return RichText::new(format!("controller {spec}: PAUSED")).color(STALE);
    }
    match &c.last {
        Some((at, text)) => {
            let age = now.saturating_duration_since(*at).as_secs_f64();
            RichText::new(format!(
                "→ controller {age:.1} s ago: {}",
                datagram_words(text)
            ))
            .monospace()
        }
        None => RichText::new(format!("controller {spec}: nothing sent yet")).weak(),
    }
}

/// What a JSON datagram told the controller, in the readout's words (ρ*, α*, the wall, the
/// alarms), instead of its raw text; other datagrams (MAVLink's, already in words) as they are.
/// The raw text is the label's hover.
fn datagram_words(text: &str) -> String {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        return text.to_string();
    };
    if !v.is_object() {
        return text.to_string();
    }
    let mut out = match (
        v["valid"].as_bool(),
        v["rho_m"].as_f64(),
        v["alpha_robot_deg"].as_f64(),
    ) {
        (Some(true), Some(r), Some(a)) => {
            let wall = v["id"]
                .as_u64()
                .map_or(String::new(), |id| format!(" wall {id}"));
            format!("ρ* {r:.2} m α* {a:+.1}°{wall}")
        }
        _ => "no target".to_string(),
    };
    if let Some(n) = v["alarms"].as_array().map(Vec::len).filter(|&n| n > 0) {
        out.push_str(&format!(" · {n} alarm{}", if n == 1 { "" } else { "s" }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::datagram_words;

    #[test]
    fn a_datagram_reads_as_words() {
        let j = r#"{"time_s":1.0,"valid":true,"id":2,"rho_m":1.4776,"alpha_deg":90.0,"alpha_robot_deg":83.0,"age_s":0.1,"walls":3,"alarms":[]}"#;
        assert_eq!(datagram_words(j), "ρ* 1.48 m α* +83.0° wall 2");
        let none = r#"{"time_s":1.0,"valid":false,"id":null,"rho_m":null,"alpha_deg":null,"alpha_robot_deg":null,"age_s":null,"walls":0,"alarms":[{"time_s":1.0,"kind":"target_lost"}]}"#;
        assert_eq!(datagram_words(none), "no target · 1 alarm");
        assert_eq!(
            datagram_words("OBSTACLE_DISTANCE 72 sectors"),
            "OBSTACLE_DISTANCE 72 sectors"
        );
    }
}
