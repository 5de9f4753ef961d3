//! The tuning panel's "Pool calibration" section: the pool's truth (the source's own, a truth
//! file, or a rectangular pool entered by its size and the sonar's place in it, previewed on the
//! sweep), the score of the whole recording with A and B, this revolution's verdict, and Tune.

use egui::{Color32, Ui};

use crate::calibration::{RectPool, RevolutionScore, Score, TuneSpec};
use crate::console::calibrating::{Calibration, TruthOrigin, TuneState};
use crate::engine::Params;

/// What the operator asked of the section.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationAction {
    /// Use this rectangular pool as the truth.
    UsePool(RectPool),
    /// Load the truth from this file.
    LoadTruth(String),
    /// Save the truth in force to this file.
    SaveTruth(String),
    /// Start a search with the parameters in force as the start.
    Tune(TuneSpec),
    /// Stop the search (it ends with its best so far).
    StopTune,
    /// Compare with the search's best set (as B).
    BestAsB(Box<Params>),
    /// Keep the best set as a named preset.
    BestAsPreset(String, Box<Params>),
}

/// The section's fields.
#[derive(Debug, Clone, Default)]
pub struct CalibrationPanel {
    /// The pool being entered.
    pub pool: RectPool,
    /// The pool is drawn on the sweep while it is entered.
    pub preview: bool,
    /// The truth file field.
    pub path: String,
    /// The name for a preset of the best set.
    pub preset_name: String,
    /// The section is open (the truth is drawn on the sweep only then).
    pub open: bool,
    /// Open the section in the first frame (`view --calibration`).
    pub open_at_start: bool,
}

/// Colour of a passing revolution.
pub const PASS: Color32 = Color32::from_rgb(110, 210, 120);
/// Colour of a failing revolution.
pub const FAIL: Color32 = Color32::from_rgb(255, 90, 70);

/// The revolution `ping` (0-based) lies in: the first whose last ping is at or after it.
pub fn revolution_of(score: &Score, ping: usize) -> Option<&RevolutionScore> {
    score
        .revolutions
        .iter()
        .find(|r| r.ping as usize >= ping)
        .or(score.revolutions.last())
}

impl CalibrationPanel {
    /// Draws the section; `shown` is the ping shown.
    pub fn ui(
        &mut self,
        ui: &mut Ui,
        cal: &Calibration,
        shown: Option<usize>,
    ) -> Option<CalibrationAction> {
        let mut action = None;
        let r = egui::CollapsingHeader::new("Pool calibration (score, tune)")
            .id_salt("calibration")
            .default_open(self.open_at_start)
            .show(ui, |ui| {
                self.truth_rows(ui, cal, &mut action);
                ui.separator();
                score_rows(ui, cal, shown);
                ui.separator();
                self.tune_rows(ui, cal, &mut action);
            });
        self.open = r.body_returned.is_some();
        action
    }

    fn truth_rows(
        &mut self,
        ui: &mut Ui,
        cal: &Calibration,
        action: &mut Option<CalibrationAction>,
    ) {
        match cal.truth() {
            Some((t, origin)) => {
                let from = match origin {
                    TruthOrigin::File(p) => p.display().to_string(),
                    TruthOrigin::Shipped(s) => s.clone(),
                    TruthOrigin::Pool(p) => format!(
                        "a pool of {:.2} × {:.2} m at {:.1}°",
                        p.length_m, p.width_m, p.bearing_deg
                    ),
                };
                ui.label(format!("truth: {} walls, {from}", t.walls.len()));
            }
            None => {
                ui.weak("no truth: enter the pool, or load its truth file");
            }
        }
        ui.horizontal(|ui| {
            let l = ui.label("truth file");
            ui.add(
                egui::TextEdit::singleline(&mut self.path)
                    .desired_width(ui.available_width().min(220.0))
                    .hint_text("FILE.truth.json"),
            )
            .labelled_by(l.id)
            .on_hover_text(self.path.clone());
        });
        ui.horizontal(|ui| {
            if ui.button("Load truth").clicked() {
                *action = Some(CalibrationAction::LoadTruth(self.path.trim().to_string()));
            }
            if ui
                .add_enabled(cal.truth().is_some(), egui::Button::new("Save truth"))
                .on_hover_text("never over a file that is not a truth file")
                .clicked()
            {
                *action = Some(CalibrationAction::SaveTruth(self.path.trim().to_string()));
            }
        });
        egui::CollapsingHeader::new("a rectangular pool")
            .id_salt("rect pool")
            .show(ui, |ui| {
                let p = &mut self.pool;
                let row = |ui: &mut Ui, label: &str, v: &mut f64, range: (f64, f64), unit: &str| {
                    ui.horizontal(|ui| {
                        ui.add(
                            egui::DragValue::new(v)
                                .range(range.0..=range.1)
                                .speed(0.01)
                                .suffix(unit),
                        );
                        ui.label(label);
                    });
                };
                row(ui, "length", &mut p.length_m, (0.5, 200.0), " m");
                row(ui, "width", &mut p.width_m, (0.5, 200.0), " m");
                row(
                    ui,
                    "bearing of the length",
                    &mut p.bearing_deg,
                    (0.0, 360.0),
                    "°",
                );
                row(
                    ui,
                    "sonar along (from the centre)",
                    &mut p.along_m,
                    (-100.0, 100.0),
                    " m",
                );
                row(
                    ui,
                    "sonar across (to the right)",
                    &mut p.across_m,
                    (-100.0, 100.0),
                    " m",
                );
                ui.checkbox(&mut self.preview, "show it on the sweep")
                    .on_hover_text("drag the numbers until the dashed pool lies on the echoes");
                if ui.button("Use this pool").clicked() {
                    *action = Some(CalibrationAction::UsePool(*p));
                }
            });
    }

    fn tune_rows(
        &mut self,
        ui: &mut Ui,
        cal: &Calibration,
        action: &mut Option<CalibrationAction>,
    ) {
        let running = matches!(cal.tune_state(), Some(TuneState::Running(_)));
        ui.horizontal(|ui| {
            if ui
                .add_enabled(cal.truth().is_some() && !running, egui::Button::new("Tune"))
                .on_hover_text(
                    "search the wall filter's threshold and maxVal, the window width, the \
                     clustering radius and the outlier gate for the set that scores best \
                     (240 passes at most, 60 s at most, on a thread of its own)",
                )
                .clicked()
            {
                *action = Some(CalibrationAction::Tune(TuneSpec::default()));
            }
            if running && ui.button("Stop").clicked() {
                *action = Some(CalibrationAction::StopTune);
            }
        });
        match cal.tune_state() {
            Some(TuneState::Running(p)) => {
                let (done, planned) = p.as_ref().map_or((0, 1), |p| (p.done, p.planned));
                ui.add(
                    egui::ProgressBar::new(done as f32 / planned.max(1) as f32)
                        .text(format!("tuning: {done} / {planned} passes")),
                );
                if let Some(p) = p {
                    ui.add(
                        egui::Label::new(format!("best so far: {}", p.best_summary.line())).wrap(),
                    );
                }
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(100));
            }
            Some(TuneState::Done(r)) => {
                ui.label(format!("start: {}", r.start_score.summary().line()));
                ui.colored_label(PASS, format!("best: {}", r.best_score.summary().line()));
                for (k, old, new) in &r.changed {
                    ui.label(format!("  {k}: {old} -> {new}"));
                }
                ui.horizontal(|ui| {
                    if ui
                        .button("Compare as B")
                        .on_hover_text("the A/B panel compares the best set with the set in force")
                        .clicked()
                    {
                        *action = Some(CalibrationAction::BestAsB(Box::new(r.best.clone())));
                    }
                    let l = ui.label("preset");
                    ui.add(egui::TextEdit::singleline(&mut self.preset_name).desired_width(80.0))
                        .labelled_by(l.id);
                    if ui.button("Save as preset").clicked() {
                        *action = Some(CalibrationAction::BestAsPreset(
                            self.preset_name.trim().to_string(),
                            Box::new(r.best.clone()),
                        ));
                    }
                });
            }
            Some(TuneState::Failed(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e);
            }
            None => {}
        }
    }
}

/// A's and B's scores over the recording and this revolution's verdict.
fn score_rows(ui: &mut Ui, cal: &Calibration, shown: Option<usize>) {
    if cal.truth().is_none() {
        return;
    }
    for (name, s) in [("A", cal.score_a()), ("B", cal.score_b())] {
        match s {
            Some(Ok(score)) => {
                let sum = score.summary();
                let colour = if score.all_pass() { PASS } else { FAIL };
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(format!("{name}: {}", sum.line())).color(colour),
                    )
                    .wrap(),
                );
                if name == "A"
                    && let Some(r) = shown.and_then(|i| revolution_of(score, i))
                {
                    let (dr, da) = r.worst();
                    let verdict = if r.pass {
                        format!(
                            "this revolution passes: {} walls, ρ error ≤ {dr:.3} m, α error ≤ {da:.2}°",
                            r.expected.len()
                        )
                    } else {
                        format!(
                            "this revolution FAILS: {} of {} walls missed, {} false, target {}",
                            r.missed(),
                            r.expected.len(),
                            r.false_walls.len(),
                            if r.target_ok { "right" } else { "wrong" }
                        )
                    };
                    ui.colored_label(if r.pass { PASS } else { FAIL }, verdict);
                }
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("{name}: {e}"));
            }
            None if name == "A" || cal.scoring_b() => {
                ui.weak(format!("{name}: scoring…"));
            }
            None => {}
        }
    }
    if cal.scoring() {
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(100));
    }
}
