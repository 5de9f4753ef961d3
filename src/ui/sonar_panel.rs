//! Live sonar controls (what Ping Viewer and SeaNet put on the main screen): range, gain, step,
//! bins, sector limits and the Ping360's transmit frequency, applied to the head as soon as a
//! choice is made, beside the values the head itself reports in its newest ping.

use egui::Ui;

use crate::console::head_state::{HeadState, range_text};
use crate::console::session::SonarControl;
use crate::source::live::ScanConfig;
use crate::source::live::sonar_control::PING360_FREQUENCY_KHZ;
use crate::source::{DeviceMeta, WireProtocol};

pub use crate::console::head_state::RANGES_M;

/// Tritech step sizes (deg) by their SeaNet names.
const TRITECH_STEPS: &[(f64, &str)] = &[
    (0.225, "Ultimate 0.225°"),
    (0.45, "High 0.45°"),
    (0.9, "Medium 0.9°"),
    (1.8, "Low 1.8°"),
    (3.6, "Coarse 3.6°"),
];

/// Ping360 gain settings.
const PING360_GAINS: &[(u8, &str)] = &[(0, "low"), (1, "normal"), (2, "high")];

/// What the head reports, in one line.
pub fn reported(d: &DeviceMeta) -> String {
    let mut parts = Vec::new();
    if let Some(r) = d.range_m {
        parts.push(format!("range {}", range_text(r)));
    }
    if let Some(g) = d.gain {
        parts.push(format!("gain {g:.0}"));
    }
    if let Some(s) = d.step_deg {
        parts.push(format!("step {s:.3}°"));
    }
    parts.push(match d.sector_deg {
        Some((l, r)) => format!("sector {l:.0}°…{r:.0}°"),
        None => "full circle".into(),
    });
    parts.join(" · ")
}

/// The colour of a setting the head has not taken.
const UNTAKEN: egui::Color32 = egui::Color32::from_rgb(255, 170, 60);

/// The head's state under its report, always on one row (the controls below never move): its
/// own settings kept, a command being taken, the settings asked that it has not taken (with a
/// button to send them again), or all taken. Returns true when asked to send again.
fn state_row(ui: &mut Ui, state: &HeadState, sent: bool) -> bool {
    let mut again = false;
    ui.horizontal(|ui| {
        if !sent {
            ui.weak("the head keeps its own settings until one is changed here");
        } else if state.waiting {
            ui.weak("sent; waiting for the head's next pings");
        } else if state.untaken.is_empty() {
            ui.weak("the head has taken the settings asked");
        } else {
            again = ui
                .button("Send again")
                .on_hover_text("send the settings asked for to the head once more")
                .clicked();
            let text: Vec<String> = state
                .untaken
                .iter()
                .map(|u| {
                    format!(
                        "{} {} (the head reports {})",
                        u.setting, u.asked, u.reported
                    )
                })
                .collect();
            let text = format!("not taken: {}", text.join(", "));
            ui.add(egui::Label::new(egui::RichText::new(&text).color(UNTAKEN)).truncate())
                .on_hover_text(format!(
                    "{text}. The head's pings still carry its own setting. A Micron takes a \
                     command at its next scan line: a head that keeps its setting may be in a \
                     mode that ignores commands (check it in its own tool), or the command was \
                     lost on the link."
                ));
        }
    });
    again
}

/// Draws the controls; returns the configuration to send when the operator changed one (or
/// asked to send it again).
pub fn show(
    ui: &mut Ui,
    sonar: SonarControl,
    state: &HeadState,
    head: Option<&DeviceMeta>,
) -> Option<ScanConfig> {
    let mut c = state.shown;
    let mut commit = false;
    ui.strong("sonar");
    match head {
        Some(d) => ui.label(format!("head reports: {}", reported(d))),
        None => ui.label("head reports: nothing yet"),
    };
    if state_row(ui, state, sonar.sent) {
        return Some(sonar.config);
    }
    let l = ui.label("range");
    egui::ComboBox::from_id_salt("sonar range")
        .selected_text(range_text(c.range_m))
        .show_ui(ui, |ui| {
            for &r in RANGES_M {
                commit |= ui
                    .selectable_value(&mut c.range_m, r, range_text(r))
                    .clicked();
            }
        })
        .response
        .labelled_by(l.id);
    match sonar.protocol {
        WireProtocol::Tritech => {
            let r = ui.add(egui::Slider::new(&mut c.gain, 0..=210).text("gain"));
            commit |= r.drag_stopped() || (r.changed() && !r.dragged());
            let l = ui.label("step");
            let name = TRITECH_STEPS
                .iter()
                .find(|(s, _)| (s - c.step_deg).abs() < 1e-6)
                .map(|(_, n)| n.to_string())
                .unwrap_or_else(|| format!("{:.3}°", c.step_deg));
            egui::ComboBox::from_id_salt("sonar step")
                .selected_text(name)
                .show_ui(ui, |ui| {
                    for &(s, n) in TRITECH_STEPS {
                        commit |= ui.selectable_value(&mut c.step_deg, s, n).clicked();
                    }
                })
                .response
                .labelled_by(l.id);
        }
        WireProtocol::Ping360 => {
            let l = ui.label("gain");
            let g = c.gain.min(2);
            egui::ComboBox::from_id_salt("sonar gain")
                .selected_text(PING360_GAINS[usize::from(g)].1)
                .show_ui(ui, |ui| {
                    for &(v, n) in PING360_GAINS {
                        commit |= ui.selectable_value(&mut c.gain, v, n).clicked();
                    }
                })
                .response
                .labelled_by(l.id);
            let mut grads = (c.step_deg / 0.9).round().clamp(1.0, 10.0) as u8;
            let r = ui.add(egui::Slider::new(&mut grads, 1..=10).text("step (gradians)"));
            c.step_deg = f64::from(grads) * 0.9;
            commit |= r.drag_stopped() || (r.changed() && !r.dragged());
            let r = ui.add(
                egui::Slider::new(
                    &mut c.frequency_khz,
                    PING360_FREQUENCY_KHZ.0..=PING360_FREQUENCY_KHZ.1,
                )
                .text("frequency (kHz)"),
            );
            commit |= r.drag_stopped() || (r.changed() && !r.dragged());
        }
    }
    let r = ui.add(egui::Slider::new(&mut c.bins, 100..=1200).text("bins"));
    commit |= r.drag_stopped() || (r.changed() && !r.dragged());
    let mut full = c.sector_deg.is_none();
    if ui.checkbox(&mut full, "full circle").changed() {
        c.sector_deg = (!full).then_some((-90.0, 90.0));
        commit = true;
    }
    if let Some((mut lo, mut hi)) = c.sector_deg {
        let r1 = ui.add(egui::Slider::new(&mut lo, -180.0..=180.0).text("left limit (°)"));
        let r2 = ui.add(egui::Slider::new(&mut hi, -180.0..=180.0).text("right limit (°)"));
        c.sector_deg = Some((lo.min(hi), hi.max(lo)));
        for r in [r1, r2] {
            commit |= r.drag_stopped() || (r.changed() && !r.dragged());
        }
    }
    (commit && (c != state.shown || !sonar.sent)).then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_head_s_report_reads_as_one_line() {
        let d = DeviceMeta {
            range_m: Some(20.0),
            gain: Some(60.0),
            step_deg: Some(0.45),
            sector_deg: Some((-45.0, 45.0)),
            ..DeviceMeta::default()
        };
        assert_eq!(
            reported(&d),
            "range 20 m · gain 60 · step 0.450° · sector -45°…45°"
        );
        assert_eq!(reported(&DeviceMeta::default()), "full circle");
    }
}
