//! The tuning panel: every engine parameter, grouped by stage, with units; changes apply at once.

use egui::{ComboBox, DragValue, Slider, Ui};

use crate::engine::Params;
use crate::engine::params::{ClusterMethod, FitMethod, WallPick};

/// An optional value edited with a checkbox and a slider.
fn optional(
    ui: &mut Ui,
    label: &str,
    v: &mut Option<f64>,
    range: std::ops::RangeInclusive<f64>,
    default: f64,
    unit: &str,
    tip: &str,
) -> bool {
    let mut on = v.is_some();
    let mut changed = false;
    ui.horizontal(|ui| {
        let check = ui.checkbox(&mut on, label).on_hover_text(tip);
        changed |= check.changed();
        if on {
            let mut x = v.unwrap_or(default);
            changed |= ui
                .add(Slider::new(&mut x, range).suffix(unit))
                .labelled_by(check.id)
                .changed();
            *v = Some(x);
        } else {
            *v = None;
        }
    });
    changed
}

fn slider_f(
    ui: &mut Ui,
    label: &str,
    v: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    unit: &str,
    tip: &str,
) -> bool {
    ui.add(Slider::new(v, range).text(label).suffix(unit))
        .on_hover_text(tip)
        .changed()
}

fn slider_u8(ui: &mut Ui, label: &str, v: &mut u8, tip: &str) -> bool {
    ui.add(Slider::new(v, 0..=255).text(label))
        .on_hover_text(tip)
        .changed()
}

/// Where parameter files are loaded from and saved to, and the last outcome.
#[derive(Debug, Clone, Default)]
pub struct ParamsFile {
    /// Path field.
    pub path: String,
    /// Outcome of the last load or save.
    pub message: Option<String>,
}

/// Draws the panel; returns true when a parameter changed.
pub fn show(ui: &mut Ui, p: &mut Params, file: &mut ParamsFile) -> bool {
    let mut c = false;
    ui.horizontal(|ui| {
        let l = ui.label("TOML");
        ui.add(
            egui::TextEdit::singleline(&mut file.path)
                .desired_width(150.0)
                .hint_text("params.toml"),
        )
        .labelled_by(l.id);
        if ui.button("Load").clicked() {
            file.message = Some(
                match std::fs::read_to_string(&file.path)
                    .map_err(|e| e.to_string())
                    .and_then(|t| Params::from_toml(&t).map_err(|e| e.to_string()))
                {
                    Ok(np) => {
                        *p = np;
                        c = true;
                        format!("loaded {}", file.path)
                    }
                    Err(e) => format!("{}: {e}", file.path),
                },
            );
        }
        if ui.button("Save").clicked() {
            file.message = Some(match std::fs::write(&file.path, p.to_toml()) {
                Ok(()) => format!("saved {}", file.path),
                Err(e) => format!("{}: {e}", file.path),
            });
        }
    });
    if let Some(m) = &file.message {
        ui.small(m.as_str());
    }
    ui.horizontal(|ui| {
        if ui
            .button("Defaults")
            .on_hover_text("sonarwall's defaults (README: where they depart from the paper)")
            .clicked()
        {
            *p = Params::default();
            c = true;
        }
        if ui
            .button("Paper preset")
            .on_hover_text("Simpson (2012) taken literally")
            .clicked()
        {
            *p = Params::paper();
            c = true;
        }
    });
    ui.separator();
    egui::CollapsingHeader::new("1 · Wall filter (Algorithm 1)")
        .default_open(true)
        .show(ui, |ui| {
            let f = &mut p.filter;
            c |= slider_u8(
                ui,
                "threshold",
                &mut f.threshold,
                "initial threshold; a bin counts when strictly above it (0–255)",
            );
            c |= slider_u8(
                ui,
                "initial maxVal",
                &mut f.initial_max,
                "threshold becomes maxVal + margin after a run",
            );
            c |= slider_u8(
                ui,
                "margin",
                &mut f.threshold_margin,
                "added to maxVal after each run",
            );
            c |= ui
                .add(
                    Slider::new(&mut f.run_length, 1..=10)
                        .text("run length")
                        .suffix(" bins"),
                )
                .on_hover_text("bright bins in a row that make a wall candidate")
                .changed();
            c |= slider_f(
                ui,
                "min range",
                &mut f.min_range_m,
                0.0..=5.0,
                " m",
                "bins nearer than this are ignored (near-field ringing)",
            );
            c |= optional(
                ui,
                "max range",
                &mut f.max_range_m,
                0.5..=100.0,
                20.0,
                " m",
                "bins farther than this are ignored",
            );
            c |= ui
                .checkbox(&mut f.skip_ringing, "skip ringing")
                .on_hover_text(
                    "a bright run that starts at the first bin considered and decays is the \
                     transducer ringing, not a wall",
                )
                .changed();
            ComboBox::from_label("wall bin")
                .selected_text(format!("{:?}", f.pick))
                .show_ui(ui, |ui| {
                    for k in [WallPick::Paper, WallPick::LeadingEdge, WallPick::Peak] {
                        c |= ui
                            .selectable_value(&mut f.pick, k, format!("{k:?}"))
                            .changed();
                    }
                });
        });
    egui::CollapsingHeader::new("2 · Scan buffer")
        .default_open(false)
        .show(ui, |ui| {
            let b = &mut p.buffer;
            c |= optional(
                ui,
                "step",
                &mut b.step_deg,
                0.05..=10.0,
                1.8,
                "°",
                "the head's step; off = what the sonar reports or its head angles show",
            );
            c |= optional(
                ui,
                "max age",
                &mut b.max_age_s,
                1.0..=600.0,
                30.0,
                " s",
                "points older than this are dropped",
            );
            c |= slider_f(
                ui,
                "mount offset",
                &mut b.mount_offset_deg,
                -180.0..=180.0,
                "°",
                "added to heading + head angle",
            );
        });
    egui::CollapsingHeader::new("3 · Window fits (eqs. 3–4)")
        .default_open(true)
        .show(ui, |ui| {
            let f = &mut p.fit;
            ComboBox::from_label("method")
                .selected_text(format!("{:?}", f.method))
                .show_ui(ui, |ui| {
                    for m in [FitMethod::Polar, FitMethod::Xy] {
                        c |= ui
                            .selectable_value(&mut f.method, m, format!("{m:?}"))
                            .changed();
                    }
                });
            c |= ui
                .add(
                    Slider::new(&mut f.window_points, 2..=41)
                        .text("window")
                        .suffix(" points"),
                )
                .on_hover_text("points a window gathers, nearest in bearing first")
                .changed();
            c |= slider_f(
                ui,
                "window width",
                &mut f.window_deg,
                0.0..=f.max_window_deg,
                "°",
                "a window also takes every point within this width; 0 = count only (the paper)",
            );
            c |= slider_f(
                ui,
                "max width",
                &mut f.max_window_deg,
                1.0..=90.0,
                "°",
                "a window never reaches further than this",
            );
            f.window_deg = f.window_deg.min(f.max_window_deg);
            f.min_points = f.min_points.clamp(2, f.window_points);
            c |= ui
                .add(Slider::new(&mut f.min_points, 2..=f.window_points).text("min points"))
                .on_hover_text("fewest points for a fit when a gap cuts a window short")
                .changed();
            c |= slider_f(
                ui,
                "gap factor",
                &mut f.gap_factor,
                1.0..=10.0,
                "×",
                "neighbours further apart than this × the beam's advance per ping are a gap",
            );
        });
    egui::CollapsingHeader::new("4 · Outliers (eq. 2)")
        .default_open(true)
        .show(ui, |ui| {
            let o = &mut p.outlier;
            c |= slider_f(
                ui,
                "max point error",
                &mut o.max_point_error_m,
                0.01..=1.0,
                " m",
                "one point farther than this from its eq. 2 prediction rejects the fit",
            );
            c |= ui
                .add(
                    Slider::new(&mut o.max_mse_m2, 0.0001..=0.1)
                        .logarithmic(true)
                        .text("max MSE")
                        .suffix(" m²"),
                )
                .changed();
            c |= optional(
                ui,
                "max error share",
                &mut o.max_error_share,
                0.3..=1.0,
                0.8,
                "",
                "one point carrying more of the squared error rejects the fit",
            );
            c |= slider_f(
                ui,
                "max incidence",
                &mut o.max_incidence_deg,
                30.0..=89.0,
                "°",
                "beams more oblique than this reject the fit",
            );
        });
    egui::CollapsingHeader::new("5 · Clustering (Algorithm 3)")
        .default_open(true)
        .show(ui, |ui| {
            let k = &mut p.cluster;
            ComboBox::from_label("method")
                .selected_text(format!("{:?}", k.method))
                .show_ui(ui, |ui| {
                    for m in [ClusterMethod::Growing, ClusterMethod::Chiu] {
                        c |= ui
                            .selectable_value(&mut k.method, m, format!("{m:?}"))
                            .changed();
                    }
                });
            match k.method {
                ClusterMethod::Growing => {
                    c |= slider_f(
                        ui,
                        "start radius",
                        &mut k.start_radius,
                        0.005..=0.5,
                        "",
                        "first radius in the normalised (ρ, α) square",
                    );
                    c |= slider_f(
                        ui,
                        "radius growth",
                        &mut k.radius_growth,
                        1.0..=3.0,
                        "×",
                        "radius factor per cluster (Chen 1.5, Chiu 1.25)",
                    );
                    c |= slider_f(
                        ui,
                        "stop ratio",
                        &mut k.stop_ratio,
                        0.01..=0.9,
                        "",
                        "stop below this fraction of the first potential",
                    );
                }
                ClusterMethod::Chiu => {
                    c |= slider_f(
                        ui,
                        "radius ra",
                        &mut k.chiu_radius,
                        0.005..=0.5,
                        "",
                        "neighbourhood radius in the normalised square",
                    );
                    c |= slider_f(
                        ui,
                        "squash",
                        &mut k.chiu_squash,
                        1.0..=3.0,
                        "×",
                        "subtraction radius = squash × ra",
                    );
                    c |= slider_f(
                        ui,
                        "accept",
                        &mut k.chiu_accept,
                        k.chiu_reject..=1.0,
                        "",
                        "always accept above this fraction of the first potential",
                    );
                    c |= slider_f(
                        ui,
                        "reject",
                        &mut k.chiu_reject,
                        0.01..=k.chiu_accept,
                        "",
                        "stop below this fraction",
                    );
                }
            }
            c |= optional(
                ui,
                "ρ scale",
                &mut k.rho_scale_m,
                1.0..=100.0,
                10.0,
                " m",
                "fixed ρ normalisation; off = the data's ρ range",
            );
            c |= ui
                .add(Slider::new(&mut k.min_members, 1..=20).text("min members"))
                .changed();
            ui.horizontal(|ui| {
                let l = ui.label("max clusters");
                c |= ui
                    .add(DragValue::new(&mut k.max_clusters).range(1..=256))
                    .labelled_by(l.id)
                    .changed();
            });
        });
    egui::CollapsingHeader::new("6 · Refit, merge and wall ids")
        .default_open(true)
        .show(ui, |ui| {
            c |= ui
                .add(Slider::new(&mut p.refit.min_points, 2..=50).text("refit min points"))
                .changed();
            c |= optional(
                ui,
                "trim",
                &mut p.refit.trim_m,
                0.01..=0.5,
                0.08,
                " m",
                "drop points this far from the first refit and fit again",
            );
            c |= slider_f(
                ui,
                "min span",
                &mut p.refit.min_span_deg,
                0.0..=45.0,
                "°",
                "walls spanning less bearing are dropped (rocks, debris); 0 = keep all",
            );
            let m = &mut p.merge;
            c |= ui
                .checkbox(&mut m.enabled, "merge one line's walls")
                .on_hover_text("walls that are the same line become one wall with segments")
                .changed();
            c |= slider_f(
                ui,
                "merge angle",
                &mut m.max_alpha_deg,
                0.0..=15.0,
                "°",
                "normals differ by at most this",
            );
            c |= slider_f(
                ui,
                "merge distance",
                &mut m.max_distance_m,
                0.0..=0.5,
                " m",
                "every segment end lies within this of the other wall's line",
            );
            let t = &mut p.track;
            c |= slider_f(
                ui,
                "id match ρ",
                &mut t.max_rho_m,
                0.05..=2.0,
                " m",
                "a wall keeps the id of a wall of the last extraction this near in ρ",
            );
            c |= slider_f(
                ui,
                "id match α",
                &mut t.max_alpha_deg,
                1.0..=30.0,
                "°",
                "… and in α",
            );
            c |= slider_f(
                ui,
                "id keep",
                &mut t.keep_s,
                0.0..=120.0,
                " s",
                "a wall unseen this long loses its id",
            );
        });
    egui::CollapsingHeader::new("7 · Target")
        .default_open(true)
        .show(ui, |ui| {
            c |= slider_f(
                ui,
                "sector from",
                &mut p.target.sector_min_deg,
                -180.0..=180.0,
                "°",
                "robot-relative, clockwise from forward",
            );
            c |= slider_f(
                ui,
                "sector to",
                &mut p.target.sector_max_deg,
                -180.0..=180.0,
                "°",
                "min > max wraps through astern",
            );
            c |= slider_f(
                ui,
                "switch margin",
                &mut p.target.switch_margin_m,
                0.0..=1.0,
                " m",
                "keep the current target while it is within this of the nearest wall; 0 = the paper",
            );
            ui.horizontal(|ui| {
                if ui.button("Right wall").clicked() {
                    (p.target.sector_min_deg, p.target.sector_max_deg) = (0.0, 90.0);
                    c = true;
                }
                if ui.button("Left wall").clicked() {
                    (p.target.sector_min_deg, p.target.sector_max_deg) = (-90.0, 0.0);
                    c = true;
                }
            });
        });
    c && p.validate().is_ok()
}
