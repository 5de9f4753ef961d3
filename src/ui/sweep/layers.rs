//! The layers of the sweep view drawn over the image, one function each: the range grid, the
//! window fits, the wall points, the walls (and B's), the target with its sector, the vehicle
//! with its beam, the selection and the measurement, and the read-out line.

use egui::{Align2, Color32, FontId, Mesh, Painter, Rect, Response, Shape, Stroke, pos2, vec2};

use super::super::palette::{cluster_color, wall_color};
use super::super::settings::Settings;
use super::{STALE_COLOUR, SweepState, VEHICLE_PX, Xf, nice_step, range_label};
use crate::engine::Snapshot;
use crate::engine::params::TargetParams;
use crate::geom::wrap180;

/// The image: a quad with the texture's corners at ±range about its centre, which lies
/// `offset` (north, east; m) from the vehicle (zero without navigation), rotated with the view.
pub(super) fn image(painter: &Painter, xf: &Xf, range: f64, offset: [f64; 2], st: &SweepState) {
    if let Some(tex) = &st.texture {
        let mut mesh = Mesh::with_texture(tex.id());
        let corners = [
            (range, -range, 0.0, 0.0),
            (range, range, 1.0, 0.0),
            (-range, range, 1.0, 1.0),
            (-range, -range, 0.0, 1.0),
        ];
        for (n, e, u, v) in corners {
            mesh.vertices.push(egui::epaint::Vertex {
                pos: xf.to_screen(n + offset[0], e + offset[1]),
                uv: pos2(u, v),
                color: Color32::WHITE,
            });
        }
        mesh.add_triangle(0, 1, 2);
        mesh.add_triangle(0, 2, 3);
        painter.add(Shape::mesh(mesh));
    }
}

/// Range rings every "nice" step with their labels, and bearing ticks every 30°.
pub(super) fn grid(painter: &Painter, xf: &Xf, range: f64, font: &FontId) {
    let px_per_m = xf.px_per_m;
    let step = nice_step(range);
    let grid = Color32::from_rgba_unmultiplied(120, 160, 200, 70);
    let label = Color32::from_rgb(150, 180, 210);
    let center = xf.to_screen(0.0, 0.0);
    let mut r = step;
    while r <= range + 1e-9 {
        painter.circle_stroke(center, r as f32 * px_per_m, Stroke::new(1.0, grid));
        let p = xf.to_screen(
            r * std::f64::consts::FRAC_1_SQRT_2,
            r * std::f64::consts::FRAC_1_SQRT_2,
        );
        painter.text(
            p,
            Align2::LEFT_BOTTOM,
            range_label(r, step),
            font.clone(),
            label,
        );
        r += step;
    }
    for b in (0..360).step_by(30) {
        let t = f64::from(b).to_radians();
        let (s, c) = t.sin_cos();
        let a = xf.to_screen(range * c * 0.97, range * s * 0.97);
        let z = xf.to_screen(range * c, range * s);
        painter.line_segment([a, z], Stroke::new(1.5, label));
        let txt = super::bearing_label(b);
        let lp = xf.to_screen(range * c * 1.04, range * s * 1.04);
        painter.text(lp, Align2::CENTER_CENTER, txt, font.clone(), label);
    }
}

/// The window fits, in their cluster's colour (rejected ones grey, when asked for).
pub(super) fn fits(painter: &Painter, xf: &Xf, snap: &Snapshot, rejected: bool) {
    for (i, f) in snap.fits.iter().enumerate() {
        if f.rejected.is_some() && !rejected {
            continue;
        }
        let color = match (f.rejected, snap.fit_cluster.get(i).copied().flatten()) {
            (Some(_), _) => Color32::from_rgba_unmultiplied(140, 140, 140, 90),
            (None, Some(c)) => cluster_color(c).gamma_multiply(0.6),
            (None, None) => Color32::from_rgba_unmultiplied(200, 200, 200, 120),
        };
        if let Some([p, q]) = snap.fit_ends(f) {
            let ends = [xf.to_screen(p[0], p[1]), xf.to_screen(q[0], q[1])];
            painter.line_segment(ends, Stroke::new(1.0, color));
        }
    }
}

/// The pool's truth (or the pool being entered, brighter), dashed, as the vehicle sees it.
pub(super) fn truth(painter: &Painter, xf: &Xf, walls: &[[[f64; 2]; 2]], preview: bool) {
    let colour = if preview {
        Color32::from_rgb(120, 255, 140)
    } else {
        Color32::from_rgba_unmultiplied(120, 255, 140, 150)
    };
    for [a, b] in walls {
        let ends = [xf.to_screen(a[0], a[1]), xf.to_screen(b[0], b[1])];
        painter.extend(Shape::dashed_line(
            &ends,
            Stroke::new(1.5, colour),
            6.0,
            6.0,
        ));
    }
}

/// The point being explained: its window's points ringed, the window's line (red when eq. 2
/// rejected it), the other lines of its cluster bold in the cluster's colour.
pub(super) fn explained(
    painter: &Painter,
    xf: &Xf,
    snap: &Snapshot,
    story: &crate::console::explain::PointStory,
) {
    if let Some(c) = story.cluster
        && let Some(cl) = snap.clusters.get(c)
    {
        for &m in &cl.members {
            if let Some([p, q]) = snap.fits.get(m).and_then(|f| snap.fit_ends(f)) {
                let ends = [xf.to_screen(p[0], p[1]), xf.to_screen(q[0], q[1])];
                painter.line_segment(ends, Stroke::new(2.5, cluster_color(c)));
            }
        }
    }
    let ring = Color32::from_rgb(120, 220, 255);
    if let Some(w) = &story.window {
        for &k in &w.points {
            if let Some(p) = snap.points.get(k) {
                let [n, e] = snap.point_ne(p);
                painter.circle_stroke(xf.to_screen(n, e), 3.5, Stroke::new(1.2, ring));
            }
        }
        let colour = if w.rejected.is_some() {
            Color32::from_rgb(255, 80, 80)
        } else {
            Color32::WHITE
        };
        if let Some([p, q]) = snap.fits.get(w.fit).and_then(|f| snap.fit_ends(f)) {
            let ends = [xf.to_screen(p[0], p[1]), xf.to_screen(q[0], q[1])];
            painter.line_segment(ends, Stroke::new(2.0, colour));
        }
    }
    if let Some(p) = snap.points.get(story.point) {
        let [n, e] = snap.point_ne(p);
        let at = xf.to_screen(n, e);
        painter.circle_stroke(at, 6.0, Stroke::new(2.0, Color32::from_rgb(255, 240, 120)));
    }
}

/// The vehicle's track (with navigation): where it has been, as seen from where it is.
pub(super) fn trail(painter: &Painter, xf: &Xf, track: &[[f64; 2]]) {
    if track.len() < 2 {
        return;
    }
    let pts: Vec<_> = track.iter().map(|p| xf.to_screen(p[0], p[1])).collect();
    painter.add(Shape::line(
        pts,
        Stroke::new(1.5, Color32::from_rgba_unmultiplied(120, 220, 255, 170)),
    ));
}

/// The wall points: small and half transparent, so the echo under one stays visible.
pub(super) fn points(painter: &Painter, xf: &Xf, snap: &Snapshot) {
    let point = Color32::from_rgba_unmultiplied(255, 240, 120, 150);
    for p in &snap.points {
        let [n, e] = snap.point_ne(p);
        painter.circle_filled(xf.to_screen(n, e), 1.4, point);
    }
}

/// The walls in their id colours (the one picked in the table highlighted), and B's dashed
/// beside them while comparing.
pub(super) fn walls(
    painter: &Painter,
    xf: &Xf,
    snap: &Snapshot,
    selected: Option<u64>,
    b: Option<&Snapshot>,
) {
    {
        for w in &snap.walls {
            for seg in &w.segments {
                let a = xf.to_screen(seg.start_ne[0], seg.start_ne[1]);
                let b = xf.to_screen(seg.end_ne[0], seg.end_ne[1]);
                if selected == Some(w.id) {
                    painter.line_segment(
                        [a, b],
                        Stroke::new(9.0, Color32::from_rgba_unmultiplied(255, 255, 255, 60)),
                    );
                }
                painter.line_segment([a, b], Stroke::new(3.0, wall_color(w.id)));
            }
            // Its id beside its longest piece, on the side away from the sonar (as the wall
            // table and the exported picture name it).
            if let Some(seg) = w.segments.iter().max_by_key(|s| s.points) {
                let mid = [
                    (seg.start_ne[0] + seg.end_ne[0]) / 2.0,
                    (seg.start_ne[1] + seg.end_ne[1]) / 2.0,
                ];
                let r = mid[0].hypot(mid[1]).max(1e-6);
                let out = f64::from(12.0 / xf.px_per_m);
                let at = xf.to_screen(mid[0] + mid[0] / r * out, mid[1] + mid[1] / r * out);
                painter.text(
                    at,
                    Align2::CENTER_CENTER,
                    w.id.to_string(),
                    FontId::proportional(13.0),
                    wall_color(w.id),
                );
            }
        }
    }
    if let Some(b) = b {
        // B's walls (A/B comparison), dashed beside A's.
        let stroke = Stroke::new(2.0, super::super::ab_panel::B_COLOUR);
        for w in &b.walls {
            for seg in &w.segments {
                let a = xf.to_screen(seg.start_ne[0], seg.start_ne[1]);
                let z = xf.to_screen(seg.end_ne[0], seg.end_ne[1]);
                painter.extend(Shape::dashed_line(&[a, z], stroke, 7.0, 5.0));
            }
        }
    }
}

/// The target wall, the perpendicular to it and its label (marked stale with its age), the
/// target sector's bounding bearings, and a word when no wall lies in the sector.
#[allow(clippy::too_many_arguments)]
pub(super) fn target(
    painter: &Painter,
    rect: Rect,
    xf: &Xf,
    snap: &Snapshot,
    stale: Option<f64>,
    tp: &TargetParams,
    heading: f64,
    range: f64,
) {
    if let Some(t) = snap.target
        && let Some(w) = snap.walls.get(t.wall)
    {
        for seg in &w.segments {
            let a = xf.to_screen(seg.start_ne[0], seg.start_ne[1]);
            let b = xf.to_screen(seg.end_ne[0], seg.end_ne[1]);
            painter.line_segment(
                [a, b],
                Stroke::new(7.0, Color32::from_rgba_unmultiplied(255, 255, 255, 70)),
            );
            painter.line_segment([a, b], Stroke::new(3.0, Color32::WHITE));
        }
        let (s, c) = t.alpha_deg.to_radians().sin_cos();
        let foot = xf.to_screen(t.rho_m * c, t.rho_m * s);
        let o = xf.to_screen(0.0, 0.0);
        let dashes = Shape::dashed_line(&[o, foot], Stroke::new(1.5, Color32::WHITE), 6.0, 4.0);
        painter.extend(dashes);
        let mut text = format!(
            "wall {}  ρ* {:.2} m   α* {:.1}° ({:+.1}° robot)",
            t.id, t.rho_m, t.alpha_deg, t.alpha_robot_deg
        );
        // A target from data that stopped coming is not a target now: it says how old it is.
        let colour = match stale {
            Some(age) => {
                text += &format!("   STALE {age:.1} s");
                STALE_COLOUR
            }
            None => Color32::WHITE,
        };
        // In the header's second line: a fixed place, over no wall and no bearing label.
        let galley = painter.layout_no_wrap(text, FontId::proportional(13.0), colour);
        painter.galley(rect.left_top() + vec2(8.0, 24.0), galley, colour);
    }
    {
        // The target sector's two bounding bearings (robot-relative, so they turn with the
        // vehicle), and an explicit state when no wall lies in it.
        let edge = Stroke::new(1.0, Color32::from_rgba_unmultiplied(255, 255, 255, 90));
        let o = xf.to_screen(0.0, 0.0);
        for b in [tp.sector_min_deg, tp.sector_max_deg] {
            let g = (heading + b).to_radians();
            let end = xf.to_screen(range * g.cos(), range * g.sin());
            painter.extend(Shape::dashed_line(&[o, end], edge, 3.0, 5.0));
        }
        if snap.target.is_none() {
            painter.text(
                rect.left_top() + vec2(8.0, 24.0),
                Align2::LEFT_TOP,
                "no wall in the target sector",
                FontId::proportional(14.0),
                Color32::from_rgb(255, 170, 60),
            );
        }
    }
}

/// The vehicle (a triangle along the heading, sized in pixels), the beam where the engine
/// placed the newest ping, the bearing picked for the A-scan and the measurement.
pub(super) fn vehicle(
    painter: &Painter,
    xf: &Xf,
    snap: &Snapshot,
    heading: f64,
    range: f64,
    st: &SweepState,
    font: &FontId,
) {
    // Vehicle: a triangle along the heading, sized in pixels (not metres, so it neither hides
    // the near field of a short range nor vanishes at a long one), and the current beam.
    let o = xf.to_screen(0.0, 0.0);
    let h = heading.to_radians();
    let dir = |a: f64| (xf.to_screen(a.cos(), a.sin()) - o).normalized();
    let tip = o + dir(h) * VEHICLE_PX;
    let l = o + dir(h + 2.5) * VEHICLE_PX * 0.5;
    let r = o + dir(h - 2.5) * VEHICLE_PX * 0.5;
    painter.add(Shape::convex_polygon(
        vec![tip, l, o, r],
        Color32::from_rgb(90, 200, 255),
        Stroke::new(1.0, Color32::BLACK),
    ));
    // The beam where the engine placed the newest ping (mount offset included).
    let beam = snap.bearing_deg.to_radians();
    painter.line_segment(
        [o, xf.to_screen(range * beam.cos(), range * beam.sin())],
        Stroke::new(1.0, Color32::from_rgba_unmultiplied(90, 200, 255, 90)),
    );
    if let Some(b) = st.selected_bearing {
        let t = b.to_radians();
        let pick = Color32::from_rgb(255, 120, 200);
        let end = xf.to_screen(range * t.cos(), range * t.sin());
        painter.line_segment([o, end], Stroke::new(1.0, pick));
        // Named near its end, on its clockwise side (the ring labels lie on the other side):
        // the line the A-scan shows.
        let at = xf.to_screen(range * 0.75 * t.cos(), range * 0.75 * t.sin());
        let d = (end - o).normalized();
        let side = vec2(-d.y, d.x);
        let anchor = Align2([
            if side.x >= 0.0 {
                egui::Align::Min
            } else {
                egui::Align::Max
            },
            if side.y >= 0.0 {
                egui::Align::Min
            } else {
                egui::Align::Max
            },
        ]);
        painter.text(
            at + side * 8.0,
            anchor,
            format!("A-scan {b:.1}°"),
            font.clone(),
            pick,
        );
    }
    if let Some((a, b)) = st.measure {
        let (pa, pb) = (xf.to_screen(a[0], a[1]), xf.to_screen(b[0], b[1]));
        painter.line_segment([pa, pb], Stroke::new(2.0, Color32::from_rgb(120, 255, 160)));
        let d = (b[0] - a[0]).hypot(b[1] - a[1]);
        let brg = crate::geom::bearing_of([b[0] - a[0], b[1] - a[1]]);
        painter.text(
            pb + vec2(8.0, 0.0),
            Align2::LEFT_CENTER,
            format!("{d:.2} m  {brg:.1}°"),
            font.clone(),
            Color32::from_rgb(120, 255, 160),
        );
    }
}

/// The display mode, range, zoom and heading, and where the pointer is.
#[allow(clippy::too_many_arguments)]
pub(super) fn readout(
    painter: &Painter,
    rect: Rect,
    resp: &Response,
    xf: &Xf,
    settings: &Settings,
    range: f64,
    zoom: f32,
    heading: Option<f64>,
    font: FontId,
) {
    // Read-out of the pointer position, and the display mode.
    let mut info = format!(
        "{}   range {}   zoom {:.1}×   {}",
        if settings.north_up {
            "north up"
        } else {
            "head up"
        },
        crate::console::head_state::range_setting_text(range),
        zoom,
        heading.map_or("no heading".to_string(), |h| format!("heading {h:.1}°"))
    );
    let heading = heading.unwrap_or(0.0);
    if let Some(p) = resp.hover_pos() {
        let w = xf.to_world(p);
        let r = w[0].hypot(w[1]);
        let b = crate::geom::bearing_of(w);
        info += &format!(
            "   pointer {r:.2} m at {b:.1}° ({:+.1}° rel.)",
            wrap180(b - heading)
        );
    }
    painter.text(
        rect.left_top() + vec2(8.0, 6.0),
        Align2::LEFT_TOP,
        info,
        font,
        Color32::from_rgb(190, 200, 210),
    );
}
