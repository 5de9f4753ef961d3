//! The tuning panel: every engine parameter, grouped by stage, drawn from the parameter table
//! (`engine::param_table`) with its unit, range and explanation; valid changes apply at once and
//! a refused one says why.

use egui::{ComboBox, Slider, Ui};
use serde_json::Value;

use crate::console::param_history::How;
use crate::console::presets::{self, UserPresets};
use crate::engine::Params;
use crate::engine::param_table::{Kind, PARAMS, ParamMeta, SECTIONS, get_from, set, values};
use crate::engine::params::ClusterMethod;

/// Where parameter files are loaded from and saved to, the last outcome, and why the last
/// change was refused.
#[derive(Debug, Clone, Default)]
pub struct ParamsFile {
    /// Path field.
    pub path: String,
    /// Outcome of the last load, save or refused change, for the app to show as a message and
    /// clear (the panel itself never grows a row for it).
    pub message: Option<Result<String, String>>,
    /// The last change the parameters' rules refused: its key, and why (in the labels the
    /// panel shows, not TOML keys).
    pub refused: Option<(String, String)>,
    /// Name field for saving a preset.
    pub preset_name: String,
}

/// The preset picker (shipped and the operator's sets), and saving the set in force under a
/// name; returns the name of the preset picked.
fn presets_row(
    ui: &mut Ui,
    p: &mut Params,
    file: &mut ParamsFile,
    user: &mut UserPresets,
) -> Option<String> {
    let mut c = None;
    ui.horizontal(|ui| {
        let l = ui.label("preset");
        let current = presets::name_of(user, p)
            .unwrap_or("(modified)")
            .to_string();
        let mut pick = None;
        ComboBox::from_id_salt("preset")
            .selected_text(current.as_str())
            .show_ui(ui, |ui| {
                for (name, why, _) in presets::shipped() {
                    if ui
                        .selectable_label(current == name, name)
                        .on_hover_text(why)
                        .clicked()
                    {
                        pick = Some(name.to_string());
                    }
                }
                for name in user.keys() {
                    if ui
                        .selectable_label(current == *name, name.as_str())
                        .clicked()
                    {
                        pick = Some(name.clone());
                    }
                }
            })
            .response
            .labelled_by(l.id);
        if let Some((name, np)) = pick.and_then(|n| presets::find(user, &n).map(|p| (n, p))) {
            *p = np;
            c = Some(name);
        }
        if user.contains_key(&current)
            && ui
                .button("Delete")
                .on_hover_text(format!("forget the preset \"{current}\""))
                .clicked()
        {
            user.remove(&current);
        }
    });
    ui.horizontal(|ui| {
        let l = ui.label("save as");
        ui.add(
            egui::TextEdit::singleline(&mut file.preset_name)
                .desired_width(120.0)
                .hint_text("pool, tunnel…"),
        )
        .labelled_by(l.id);
        if ui
            .button("Save preset")
            .on_hover_text("keep the parameters in force under this name")
            .clicked()
        {
            file.message = Some(match presets::check_name(&file.preset_name) {
                Ok(name) => {
                    user.insert(name.to_string(), p.clone());
                    Ok(format!("preset \"{name}\" saved"))
                }
                Err(e) => Err(e),
            });
        }
    });
    c
}

/// The stages open when the console starts: Algorithm 1 (what an operator tunes first for a
/// new sonar or water) and the target. The others open with a click and stay as left; laying out
/// all fifty-odd rows every frame would cost more than the sweep.
const OPEN_AT_START: [&str; 2] = ["filter", "target"];

/// Draws the panel; returns how the parameters changed, when they did.
pub fn show(
    ui: &mut Ui,
    p: &mut Params,
    file: &mut ParamsFile,
    presets: &mut UserPresets,
) -> Option<How> {
    let mut c = false;
    let mut how = How::Edit;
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
                match crate::source::user_files::read_text(
                    std::path::Path::new(&file.path),
                    crate::engine::params::MAX_TOML_BYTES,
                )
                .and_then(|t| Params::from_toml(&t).map_err(|e| e.to_string()))
                {
                    Ok(np) => {
                        *p = np;
                        c = true;
                        how = How::Loaded(file.path.clone());
                        Ok(format!("loaded {}", file.path))
                    }
                    Err(e) => Err(format!("{}: {e}", file.path)),
                },
            );
        }
        if ui.button("Save").clicked() {
            let path = std::path::Path::new(&file.path);
            file.message = Some(
                crate::source::user_files::replace(path, p.to_toml().as_bytes())
                    .map(|()| format!("saved {}", file.path)),
            );
        }
    });
    if let Some(name) = presets_row(ui, p, file, presets) {
        c = true;
        how = How::Preset(name);
    }
    ui.separator();
    // Serialised once per frame, again only after a change.
    let mut tree = values(p);
    for (section, heading) in SECTIONS {
        egui::CollapsingHeader::new(*heading)
            .default_open(OPEN_AT_START.contains(section))
            .show(ui, |ui| {
                for m in PARAMS.iter().filter(|m| in_section(m, section)) {
                    if !relevant(p, m.key) {
                        continue;
                    }
                    let refused = file.refused.as_ref().filter(|(k, _)| k == m.key);
                    let asked = ui
                        .horizontal(|ui| {
                            let v = widget(ui, m, get_from(&tree, m.key));
                            // Beside the control it is about, on its own row: nothing moves.
                            if let Some((_, why)) = refused {
                                ui.colored_label(REFUSED, "refused").on_hover_text(why);
                            }
                            v
                        })
                        .inner;
                    if let Some(v) = asked {
                        match set(p, m.key, v) {
                            Ok(np) => {
                                *p = np;
                                tree = values(p);
                                file.refused = None;
                                c = true;
                            }
                            Err(e) => {
                                let why = with_labels(&e.0);
                                file.message = Some(Err(format!("{}: refused: {why}", m.label)));
                                file.refused = Some((m.key.to_string(), why));
                            }
                        }
                    }
                }
                if *section == "target" {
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
                }
            });
    }
    (c && p.validate().is_ok()).then_some(how)
}

/// The colour of a refused change.
const REFUSED: egui::Color32 = egui::Color32::from_rgb(255, 110, 110);

/// `why` with every parameter key replaced by its label in quotes (longest keys first, so no key
/// is cut by a shorter one).
pub fn with_labels(why: &str) -> String {
    let mut metas: Vec<&ParamMeta> = PARAMS.iter().collect();
    metas.sort_by_key(|m| std::cmp::Reverse(m.key.len()));
    let mut out = why.to_string();
    for m in metas {
        if out.contains(m.key) {
            out = out.replace(m.key, &format!("\"{}\"", m.label));
        }
    }
    out
}

fn in_section(m: &ParamMeta, section: &str) -> bool {
    m.key.split_once('.').is_some_and(|(s, _)| s == section)
}

/// Parameters of the clustering method not in use are hidden.
fn relevant(p: &Params, key: &str) -> bool {
    let growing = [
        "cluster.start_radius",
        "cluster.radius_growth",
        "cluster.stop_ratio",
    ];
    let chiu = [
        "cluster.chiu_radius",
        "cluster.chiu_squash",
        "cluster.chiu_accept",
        "cluster.chiu_reject",
    ];
    match p.cluster.method {
        ClusterMethod::Chiu => !growing.contains(&key),
        ClusterMethod::Growing => !chiu.contains(&key),
    }
}

fn suffix(unit: &str) -> String {
    match unit {
        "" => String::new(),
        "°" | "×" => unit.to_string(),
        u => format!(" {u}"),
    }
}

/// One parameter's widget, from its table entry; the new value when the operator changed it.
fn widget(ui: &mut Ui, m: &ParamMeta, v: Value) -> Option<Value> {
    let tip = format!("{} ({})", m.doc, m.key);
    match m.kind {
        Kind::Int { ui: (lo, hi), .. } => {
            let mut x = v.as_i64().unwrap_or(lo);
            let mut s = Slider::new(&mut x, lo..=hi)
                .text(m.label)
                .clamping(egui::SliderClamping::Never);
            if !m.unit.is_empty() {
                s = s.suffix(suffix(m.unit));
            }
            let changed = ui.add(s).on_hover_text(tip).changed();
            changed.then(|| Value::from(x))
        }
        Kind::Real {
            ui: (lo, hi),
            log,
            optional,
            ..
        } => {
            let mut changed = false;
            let mut out = v.clone();
            ui.horizontal(|ui| {
                let mut on = !v.is_null();
                let label_id = if let Some(default) = optional {
                    let check = ui.checkbox(&mut on, m.label).on_hover_text(&tip);
                    if check.changed() {
                        changed = true;
                        out = if on {
                            Value::from(default)
                        } else {
                            Value::Null
                        };
                    }
                    Some((check.id, default))
                } else {
                    None
                };
                if on {
                    let mut x = out.as_f64().or(label_id.map(|l| l.1)).unwrap_or(lo);
                    let mut s = Slider::new(&mut x, lo..=hi)
                        .logarithmic(log)
                        .suffix(suffix(m.unit))
                        .clamping(egui::SliderClamping::Never);
                    if label_id.is_none() {
                        s = s.text(m.label);
                    }
                    let mut r = ui.add(s);
                    if let Some((id, _)) = label_id {
                        r = r.labelled_by(id);
                    }
                    if r.on_hover_text(&tip).changed() {
                        changed = true;
                        out = Value::from(x);
                    }
                }
            });
            changed.then_some(out)
        }
        Kind::Bool => {
            let mut b = v.as_bool().unwrap_or(false);
            let changed = ui.checkbox(&mut b, m.label).on_hover_text(tip).changed();
            changed.then(|| Value::from(b))
        }
        Kind::Choice(names) => {
            let mut cur = v.as_str().unwrap_or("").to_string();
            let before = cur.clone();
            ComboBox::from_label(m.label)
                .selected_text(cur.replace('_', " "))
                .show_ui(ui, |ui| {
                    for n in names {
                        ui.selectable_value(&mut cur, n.to_string(), n.replace('_', " "));
                    }
                })
                .response
                .on_hover_text(tip);
            (cur != before).then(|| Value::from(cur))
        }
    }
}
