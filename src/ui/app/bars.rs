//! The top bar (source row, recording row, display and serve menus) and the alarm banner.

use super::super::export_menu::ExportRequest;
use egui::Ui;

use super::super::display_bar;
use super::super::serve_menu::ServeAction;
use super::super::start::ServeRequest;
use super::{ALARM_SHOWN_S, ConsoleApp};
use crate::console::Session;
use crate::console::exporting::ExportStatus;

impl ConsoleApp {
    /// The newest alarm while it is fresh (raised within the last 5 s of dive time up to the
    /// ping shown), in a red strip over the top of the sweep: it covers part of the picture,
    /// never moves a control.
    pub(super) fn alarm_banner(&mut self, ctx: &egui::Context, over: egui::Rect) {
        let Some(s) = self.session.as_ref() else {
            return;
        };
        let alarms = s.alarms();
        let now = self.shown_time();
        let Some((i, a)) = alarms
            .iter()
            .rev()
            .find(|(i, _)| Some(*i) <= s.index())
            .copied()
        else {
            return;
        };
        let t = s.time_of(i);
        if now - t > ALARM_SHOWN_S || t > now {
            return;
        }
        egui::Area::new(egui::Id::unique("alarm banner"))
            .order(egui::Order::Foreground)
            .fixed_pos(over.center_top() + egui::vec2(0.0, 28.0))
            .pivot(egui::Align2::CENTER_TOP)
            .interactable(false)
            .show(ctx, |ui| {
                egui::Frame::popup(ui.style())
                    .fill(egui::Color32::from_rgba_unmultiplied(40, 0, 0, 220))
                    .show(ui, |ui| {
                        ui.horizontal(|ui| {
                            ui.label(
                                egui::RichText::new(format!("ALARM  {t:.1} s  {a}"))
                                    .strong()
                                    .color(egui::Color32::from_rgb(255, 90, 70)),
                            );
                            ui.label(format!(
                                "({} so far; red marks on the timeline)",
                                alarms.len()
                            ));
                        });
                    });
            });
    }

    /// The source row, the recording row of a live source, the display row with its menus.
    pub(super) fn top_bar(&mut self, ui: &mut Ui) {
        let live = self
            .session
            .as_ref()
            .is_some_and(|s| s.live_status().is_some());
        if self.source_bar.discovering() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        let recent = self.settings.recent.clone();
        if let Some(start) = self.source_bar.ui(ui, live, &recent) {
            self.open(start);
        }
        if let Some(info) = self.session.as_ref().and_then(Session::recording)
            && let Some(c) = self.rows.recording_bar.ui(ui, &info, &mut self.settings)
        {
            // Stopping says what was kept, and where.
            if let (crate::console::Command::Record(None), Some((path, secs, bytes))) =
                (&c, &info.file)
            {
                let path = std::path::absolute(path).unwrap_or_else(|_| path.clone());
                self.toasts.info(format!(
                    "recording stopped and kept: {} ({secs:.0} s, {:.1} MB)",
                    path.display(),
                    *bytes as f64 / 1e6
                ));
            }
            self.command(c);
        }
        if live && self.source_bar.disconnect_requested() {
            // The reader, heading and engine threads stop and the recording is finished; what
            // was seen stays, to replay and bookmark.
            if let Some(s) = self.session.as_mut() {
                s.disconnect();
            }
        }
        let serving = self.session.as_ref().and_then(Session::serving);
        let exported = self.session.as_mut().and_then(Session::export_status);
        let can_export = self
            .session
            .as_ref()
            .is_some_and(|s| s.live_status().is_none());
        let menu = &mut self.rows.serve_menu;
        let export_menu = &mut self.export_menu;
        let shortcuts = &mut self.show_shortcuts;
        let mut action = None;
        let mut export_to = None;
        let shot = display_bar::ui(ui, &mut self.settings, |ui| {
            action = menu.ui(ui, serving);
            if can_export {
                export_to = export_menu.ui(ui, exported.as_ref());
            }
            if ui
                .button("Keys")
                .on_hover_text("the keyboard shortcuts (F1 or ?)")
                .clicked()
            {
                *shortcuts = !*shortcuts;
            }
        });
        let history_running = self
            .session
            .as_ref()
            .and_then(Session::whole_history)
            .is_some_and(|(_, running)| running.is_some());
        if history_running || matches!(exported, Some(ExportStatus::Running(_))) {
            // Progress to show even while nothing plays.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(100));
        }
        match (export_to, self.session.as_mut()) {
            (Some(ExportRequest::Walls(path)), Some(s)) => {
                s.command(crate::console::Command::Export(path.into()));
                if let Some(e) = s.take_error() {
                    self.toasts.error(e);
                }
            }
            (Some(ExportRequest::Map(path)), Some(s)) => {
                self.export_menu.map_message = Some(match s.tunnel_map() {
                    Some((map, _)) => {
                        super::super::export_menu::write_map(map, &path).unwrap_or_else(|e| e)
                    }
                    None => "no map yet".into(),
                });
            }
            _ => {}
        }
        if shot {
            self.clock.screenshots.request(ui.ctx());
        }
        match action {
            Some(ServeAction::Start(spec, control)) => {
                self.serve(Some(ServeRequest { spec, control }))
            }
            Some(ServeAction::Stop) => self.serve(None),
            None => {}
        }
    }
}
