//! The Map window: the tunnel's map along the whole dive (every wall segment of every
//! revolution placed where it is on the ground, a sample of the wall points, the vehicle's
//! track and where it is now), north up, fitted to the map until the operator zooms (wheel over
//! the map) or pans (drag); double-click fits again. A recording's map is built in the
//! background (its progress shown); a live one grows each revolution.

use egui::{Color32, Pos2, Rect, Sense, Shape, Stroke, Ui, pos2, vec2};

use super::palette::wall_color;
use crate::report::tunnel_map::TunnelMap;

/// Zoom and pan of the map view (kept while the window is open).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapView {
    /// Magnification over the fitted view.
    pub zoom: f32,
    /// Pan (north, east; m) of the view's centre from the map's.
    pub pan_ne: [f64; 2],
}

impl Default for MapView {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            pan_ne: [0.0; 2],
        }
    }
}

/// Draws the map (or what is known of it) into the window's space, with the vehicle where it
/// was at the ping shown (`vehicle_ne`, the map's frame; else at the track's end).
pub fn show(
    ui: &mut Ui,
    map: Option<(&TunnelMap, f64)>,
    vehicle_ne: Option<[f64; 2]>,
    view: &mut MapView,
) {
    let Some((map, progress)) = map else {
        ui.label("no map yet: open a recording or a live head");
        return;
    };
    ui.horizontal(|ui| {
        if progress < 1.0 {
            ui.add(
                egui::ProgressBar::new(progress as f32)
                    .text(format!("building the map: {:.0} %", progress * 100.0)),
            );
        }
        ui.label(format!(
            "{} wall segments · {} revolutions{}",
            map.segments.len(),
            map.track.len(),
            if map.navigated {
                ""
            } else {
                " · no navigation: the scans overlaid around the sonar"
            }
        ));
        if ui.button("Fit").clicked() {
            *view = MapView::default();
        }
    });
    let (rect, resp) = ui.allocate_exact_size(
        ui.available_size().max(vec2(200.0, 200.0)),
        Sense::click_and_drag(),
    );
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_rgb(8, 10, 14));
    let Some((lo, hi)) = map.bounds() else {
        painter.text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "no walls yet",
            egui::FontId::proportional(14.0),
            Color32::GRAY,
        );
        return;
    };
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    let fit = 0.92 * rect.width().min(rect.height()) / span as f32;
    let px = fit * view.zoom;
    if resp.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            view.zoom = (view.zoom * (1.0 + scroll * 0.002)).clamp(0.2, 200.0);
        }
    }
    if resp.dragged() {
        let d = resp.drag_delta();
        view.pan_ne[0] += f64::from(d.y / px);
        view.pan_ne[1] -= f64::from(d.x / px);
    }
    if resp.double_clicked() {
        *view = MapView::default();
    }
    let mid = [
        (lo[0] + hi[0]) / 2.0 + view.pan_ne[0],
        (lo[1] + hi[1]) / 2.0 + view.pan_ne[1],
    ];
    let at = |p: [f64; 2]| -> Pos2 {
        rect.center()
            + vec2(
                ((p[1] - mid[1]) as f32) * px,
                -((p[0] - mid[0]) as f32) * px,
            )
    };
    let point = Color32::from_rgba_unmultiplied(150, 150, 140, 120);
    for &p in &map.points {
        let q = at(p);
        if rect.contains(q) {
            painter.circle_filled(q, 1.0, point);
        }
    }
    for s in &map.segments {
        painter.line_segment(
            [at(s.ends_ne[0]), at(s.ends_ne[1])],
            Stroke::new(1.5, wall_color(s.wall_id)),
        );
    }
    if map.track.len() >= 2 {
        let pts: Vec<Pos2> = map.track.iter().map(|&p| at(p)).collect();
        painter.add(Shape::line(
            pts,
            Stroke::new(1.5, Color32::from_rgb(120, 220, 255)),
        ));
    }
    if let Some(v) = vehicle_ne.or(map.track.last().copied()) {
        painter.circle_filled(at(v), 4.0, Color32::from_rgb(255, 216, 51));
    }
    scale_bar(&painter, rect, px);
}

/// A bar of a round number of metres at the bottom left.
fn scale_bar(painter: &egui::Painter, rect: Rect, px_per_m: f32) {
    let want = 120.0 / px_per_m;
    let m = [
        0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0,
    ]
    .into_iter()
    .find(|&m| m >= want * 0.5)
    .unwrap_or(1000.0);
    let a = pos2(rect.left() + 12.0, rect.bottom() - 14.0);
    let b = a + vec2(m * px_per_m, 0.0);
    painter.line_segment([a, b], Stroke::new(2.0, Color32::WHITE));
    painter.text(
        b + vec2(6.0, 0.0),
        egui::Align2::LEFT_CENTER,
        format!("{m} m"),
        egui::FontId::proportional(12.0),
        Color32::WHITE,
    );
}
