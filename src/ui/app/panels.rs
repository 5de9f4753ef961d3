//! The side panels: tuning on the left, the inspector on the right.

use egui::{Panel, Ui};

use super::super::{ab_panel, change_log, inspector, sonar_panel, tuning, wall_table};
use super::ConsoleApp;
use crate::console::Command;

/// Below this window width (points) the two side panels share one, as tabs: the sweep keeps
/// the room it needs (at 1024 px two panels left it a 260 px disc).
pub const COMPACT_BELOW: f32 = 1280.0;

/// Which panel the shared side panel of the compact layout shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SideTab {
    /// The parameters.
    #[default]
    Tuning,
    /// Walls, A-scan, fits, target history.
    Inspector,
}

impl ConsoleApp {
    /// The side panels: tuning on the left and the inspector on the right, or, in a window
    /// narrower than [`COMPACT_BELOW`], one panel on the right with a tab for each.
    pub(super) fn side_panels(&mut self, ui: &mut Ui) {
        let compact = ui.ctx().content_rect().width() < COMPACT_BELOW;
        let (tuning, inspector) = (
            self.settings.show_tuning,
            self.settings.show_inspector && self.session.is_some(),
        );
        if !(compact && tuning && inspector) {
            if tuning {
                Panel::left("tuning")
                    .resizable(true)
                    .default_size(if compact { 280.0 } else { 300.0 })
                    .show(ui, |ui| self.tuning_contents(ui));
            }
            if inspector {
                Panel::right("inspector")
                    .resizable(true)
                    .default_size(if compact { 330.0 } else { 360.0 })
                    .show(ui, |ui| self.inspector_contents(ui));
            }
            return;
        }
        Panel::right("side")
            .resizable(true)
            .default_size(340.0)
            .show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.selectable_value(&mut self.rows.side_tab, SideTab::Tuning, "Tuning")
                        .on_hover_text(
                            "the parameters (the window is narrow: one panel at a time)",
                        );
                    ui.selectable_value(&mut self.rows.side_tab, SideTab::Inspector, "Inspector")
                        .on_hover_text("walls, A-scan, window fits and the target over time");
                });
                ui.separator();
                match self.rows.side_tab {
                    SideTab::Tuning => self.tuning_contents(ui),
                    SideTab::Inspector => self.inspector_contents(ui),
                }
            });
    }

    /// The tuning panel's contents: change log, A/B controls, the parameter sliders.
    fn tuning_contents(&mut self, ui: &mut Ui) {
        {
            let mut p = self.settings.params.clone();
            let file = &mut self.rows.params_file;
            let b_file = &mut self.rows.b_params_file;
            let presets = &mut self.settings.presets;
            let history = &self.work.history;
            let b = self.work.b_params.clone();
            // Following a remote sonarwall, what is shown is its engine's work, with its
            // parameters: nothing here would change it.
            let remote = self.session.as_ref().and_then(|s| match s.mode() {
                crate::console::Mode::Remote { following } => Some(following),
                _ => None,
            });
            let (calibration, calibration_panel) =
                (&self.work.calibration, &mut self.calibration_panel);
            let shown = self.session.as_ref().and_then(|s| s.index());
            let (changed, step, ab, cal) = egui::ScrollArea::vertical()
                .id_salt("tuning scroll")
                .show(ui, |ui| {
                    match remote {
                        Some(true) => {
                            ui.colored_label(
                                egui::Color32::from_rgb(230, 180, 60),
                                "showing the remote sonarwall's engine and its parameters: \
                                 pause to tune this console's own extraction of its pings",
                            );
                            ui.disable();
                        }
                        Some(false) => {
                            ui.weak(
                                "paused: this console's engine extracts the remote's pings \
                                 with the parameters below",
                            );
                        }
                        None => {}
                    }
                    let step = change_log::show(ui, history);
                    ui.separator();
                    let ab = ab_panel::controls(ui, &p, b.as_ref(), &file.path, b_file, presets);
                    ui.separator();
                    let cal = calibration_panel.ui(ui, calibration, shown);
                    ui.separator();
                    (tuning::show(ui, &mut p, file, presets), step, ab, cal)
                })
                .inner;
            if let Some(a) = cal {
                self.calibration_action(a);
            }
            if let Some(how) = changed {
                let held = ui.input(|i| i.pointer.any_down());
                self.change_params(p, how, held);
            }
            if let Some(a) = ab {
                self.ab_action(a);
            }
            match step {
                Some(change_log::Step::Undo) => self.undo_params(),
                Some(change_log::Step::Redo) => self.redo_params(),
                None => {}
            }
        }
    }

    /// The Map window, when asked for: the tunnel's map along the dive.
    pub(super) fn map_window(&mut self, ctx: &egui::Context) {
        if !self.settings.show_map {
            return;
        }
        let mut open = true;
        let map = self.session.as_ref().and_then(|s| s.tunnel_map());
        // Where the vehicle was at the ping shown (the engine's position there).
        let vehicle = self.session.as_ref().and_then(|s| s.snapshot().position_ne);
        let view = &mut self.rows.map_view;
        egui::Window::new("Tunnel map")
            .open(&mut open)
            .default_size([520.0, 520.0])
            .show(ctx, |ui| {
                super::super::map_view::show(ui, map, vehicle, view)
            });
        self.settings.show_map = open;
    }

    /// The inspector's contents: the sonar and controller panels of a live head, walls, A/B,
    /// A-scan and fits.
    fn inspector_contents(&mut self, ui: &mut Ui) {
        if let Some(s) = self.session.as_ref() {
            let sel = self.sweep.selected_bearing;
            let change = egui::ScrollArea::vertical()
                .id_salt("inspector scroll")
                .show(ui, |ui| {
                    let change = s.sonar().zip(s.head_state()).and_then(|(sonar, st)| {
                        let c = sonar_panel::show(ui, sonar, &st, s.head_reports());
                        ui.separator();
                        c
                    });
                    let controller = s.controller().and_then(|st| {
                        let c = self.rows.controller_panel.show(ui, &st);
                        ui.separator();
                        c
                    });
                    let follow = s.drive().and_then(|st| {
                        let c = self
                            .rows
                            .follow_panel
                            .show(ui, &st, std::time::Instant::now());
                        ui.separator();
                        c
                    });
                    let controller = follow.or(controller);
                    wall_table::show(
                        ui,
                        s.snapshot(),
                        s.stale_age_s(),
                        &mut self.sweep.selected_wall,
                    );
                    ui.separator();
                    ab_panel::table(ui, s);
                    if let Some(story) = &self.story
                        && super::super::explain_view::show(ui, story)
                    {
                        self.sweep.selected_point = None;
                    }
                    let seek = inspector::show(ui, s, sel, self.work.opened, self.story.as_ref());
                    (change, seek, controller)
                })
                .inner;
            if let Some(s) = self.session.as_mut() {
                if let Some(c) = change.0 {
                    s.command(Command::Sonar(c));
                }
                if let Some(i) = change.1 {
                    s.command(Command::Seek(i));
                }
                if let Some(c) = change.2 {
                    s.command(c);
                }
            }
        }
    }
}
