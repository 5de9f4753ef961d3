//! A/B comparison in the console: the controls (compare, copy A to B, swap, load B from a TOML
//! file) and the table of what differs between A's and B's extraction of the scan shown, with
//! the whole recording's count of revolutions whose targets differ.

use egui::{Color32, Ui};

use crate::console::Session;
use crate::console::ab::{self, AbDiff};
use crate::engine::Params;

/// The colour B's walls are drawn in (dashed) on the sweep.
pub const B_COLOUR: Color32 = Color32::from_rgb(90, 230, 255);

/// What the operator asked of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum AbAction {
    /// Start comparing, B a copy of A.
    Start,
    /// Stop comparing.
    Stop,
    /// B becomes a copy of A.
    CopyAToB,
    /// A and B change places.
    Swap,
    /// B from this TOML file.
    LoadB(String),
    /// B edited in its own tuning panel.
    SetB(Box<Params>),
}

/// The controls, under the tuning panel's parameter file row; `path` is that row's file. B's own
/// tuning panel (folded) edits B key by key, with its own file row and the preset list.
pub fn controls(
    ui: &mut Ui,
    a: &Params,
    b: Option<&Params>,
    path: &str,
    b_file: &mut super::tuning::ParamsFile,
    presets: &mut crate::console::presets::UserPresets,
) -> Option<AbAction> {
    let mut action = None;
    egui::CollapsingHeader::new("A/B comparison")
        .default_open(b.is_some())
        .show(ui, |ui| {
            let mut on = b.is_some();
            if ui
                .checkbox(&mut on, "compare with a second set (B)")
                .on_hover_text(
                    "B runs on the same scan beside the set in force (A): its walls are drawn \
                     dashed, and the inspector lists what differs",
                )
                .changed()
            {
                action = Some(if on { AbAction::Start } else { AbAction::Stop });
            }
            let Some(b) = b else {
                return;
            };
            ui.horizontal(|ui| {
                if ui.button("Copy A to B").clicked() {
                    action = Some(AbAction::CopyAToB);
                }
                if ui
                    .button("Swap A and B")
                    .on_hover_text("B goes into force (undo brings A back)")
                    .clicked()
                {
                    action = Some(AbAction::Swap);
                }
                if ui
                    .button("Load B")
                    .on_hover_text(format!("B from the TOML file above ({path})"))
                    .clicked()
                {
                    action = Some(AbAction::LoadB(path.to_string()));
                }
            });
            let keys = ab::differing_keys(a, b);
            if keys.is_empty() {
                ui.weak("B equals A: tune A, or load B from a file");
            }
            for (key, va, vb) in keys {
                ui.label(format!("{key}: A {va} · B {vb}"));
            }
            egui::CollapsingHeader::new("B's parameters")
                .default_open(false)
                .show(ui, |ui| {
                    // Its own ids: the same widgets as A's panel, for another set.
                    ui.push_id("b-params", |ui| {
                        let mut edited = b.clone();
                        if super::tuning::show(ui, &mut edited, b_file, presets).is_some() {
                            action = Some(AbAction::SetB(Box::new(edited)));
                        }
                    });
                });
        });
    action
}

/// The table of differences, for the inspector.
pub fn table(ui: &mut Ui, session: &Session) {
    let Some((_, d)) = session.ab() else {
        return;
    };
    ui.strong("A/B");
    show_diff(ui, &d);
    match session.ab_revolutions() {
        Some((differ, total, running)) => {
            let text = format!(
                "whole recording: targets differ in {differ} of {total} revolutions{}",
                if running { " (computing…)" } else { "" }
            );
            ui.label(text);
        }
        None => {
            ui.weak("whole recording: computing…");
        }
    }
}

fn show_diff(ui: &mut Ui, d: &AbDiff) {
    let target = |t: Option<(f64, f64)>| match t {
        Some((r, a)) => format!("ρ* {r:.2} m α* {a:+.1}°"),
        None => "no wall in sector".into(),
    };
    let colour = if d.targets_differ() {
        ui.visuals().warn_fg_color
    } else {
        ui.visuals().text_color()
    };
    ui.colored_label(colour, format!("target A: {}", target(d.target_a)));
    ui.colored_label(colour, format!("target B: {}", target(d.target_b)));
    for (r, a) in &d.only_a {
        ui.label(format!("only in A: ρ {r:.2} m α {a:.1}°"));
    }
    for (r, a) in &d.only_b {
        ui.colored_label(B_COLOUR, format!("only in B: ρ {r:.2} m α {a:.1}°"));
    }
    for (ra, aa, rb, abeta) in &d.both {
        ui.weak(format!(
            "both: ρ {ra:.2} m α {aa:.1}° · Δρ {:+.3} m Δα {:+.2}°",
            rb - ra,
            crate::geom::wrap180(abeta - aa)
        ));
    }
}
