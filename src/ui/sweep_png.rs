//! The sweep as a picture without a window (`sonarwall export --image`): the console's raster,
//! north up, in its palette, with the wall points, the walls in their id colours (and their ids)
//! and the target drawn on it, range rings, bearings, a north arrow, a scale bar, the time and a
//! legend, for reports and papers.

use egui::{Align2, Color32, ColorImage};

use super::palette::{Palette, wall_color};
use super::raster_text::RasterText;
use crate::console::SweepImage;
use crate::engine::Snapshot;

/// Renders `image` with the overlays of `snap`, in a frame with the range rings and their
/// labels, the bearings, a north arrow, a scale bar, `caption` (what and when) and a legend.
pub fn render(
    image: &SweepImage,
    snap: &Snapshot,
    palette: Palette,
    gain: f32,
    contrast: f32,
    caption: &str,
) -> ColorImage {
    let n = image.size;
    let m = (n / 10).max(60);
    let size = n + 2 * m;
    let lut = palette.table(gain, contrast);
    let mut out = ColorImage::new(
        [size, size],
        vec![Color32::from_rgb(8, 10, 14); size * size],
    );
    let half = n as f64 / 2.0;
    for (k, &v) in image.pixels.iter().enumerate() {
        let (px, py) = (k % n, k / n);
        // Only the disc the sonar sees: its square's corners stay the frame's colour.
        let (dx, dy) = (px as f64 + 0.5 - half, py as f64 + 0.5 - half);
        if dx * dx + dy * dy <= half * half {
            out.pixels[(py + m) * size + px + m] = lut[usize::from(v)];
        }
    }
    let c = size as f64 / 2.0;
    let scale = n as f64 / 2.0 / image.range_m;
    // North up: north is up the rows, east to the right.
    let at = |north: f64, east: f64| (c + east * scale, c - north * scale);
    let text = RasterText::new();
    frame(&mut out, &text, c, scale, image.range_m);
    let point = Color32::from_rgb(255, 240, 120);
    for p in &snap.points {
        let [n, e] = snap.point_ne(p);
        let (x, y) = at(n, e);
        disc(&mut out, x, y, 1.2, point);
    }
    let target_wall = snap.target.map(|t| t.wall);
    for (k, w) in snap.walls.iter().enumerate() {
        let (colour, width) = if Some(k) == target_wall {
            (Color32::WHITE, 2.5)
        } else {
            (wall_color(w.id), 2.0)
        };
        for s in &w.segments {
            let a = at(s.start_ne[0], s.start_ne[1]);
            let b = at(s.end_ne[0], s.end_ne[1]);
            line(&mut out, a, b, width, colour);
        }
        // Its id beside its longest piece, away from the sonar.
        if let Some(s) = w.segments.iter().max_by_key(|s| s.points) {
            let mid = [
                (s.start_ne[0] + s.end_ne[0]) / 2.0,
                (s.start_ne[1] + s.end_ne[1]) / 2.0,
            ];
            let r = mid[0].hypot(mid[1]).max(1e-6);
            let out_by = 14.0 / scale;
            let (x, y) = at(mid[0] + mid[0] / r * out_by, mid[1] + mid[1] / r * out_by);
            text.draw(
                &mut out,
                (x, y),
                Align2::CENTER_CENTER,
                &w.id.to_string(),
                15.0,
                colour,
            );
        }
    }
    if let Some(t) = snap.target {
        let (s, co) = t.alpha_deg.to_radians().sin_cos();
        let foot = at(t.rho_m * co, t.rho_m * s);
        line(&mut out, (c, c), foot, 0.8, Color32::WHITE);
    }
    disc(&mut out, c, c, 3.0, VEHICLE);
    let m = m as f64;
    text.draw(
        &mut out,
        (12.0, 10.0),
        Align2::LEFT_TOP,
        caption,
        15.0,
        Color32::from_gray(220),
    );
    let target = match snap.target {
        Some(t) => format!(
            "target: wall {}  ρ* {:.2} m  α* {:.1}° ({:+.1}° robot)",
            t.id, t.rho_m, t.alpha_deg, t.alpha_robot_deg
        ),
        None => "target: no wall in the sector".into(),
    };
    text.draw(
        &mut out,
        (12.0, 30.0),
        Align2::LEFT_TOP,
        &target,
        14.0,
        Color32::from_gray(200),
    );
    north_arrow(&mut out, &text, (size as f64 - m / 2.0, m * 0.55));
    scale_bar(
        &mut out,
        &text,
        (16.0, size as f64 - 22.0),
        scale,
        image.range_m,
    );
    legend(&mut out, &text, (size as f64 - 12.0, size as f64 - 10.0));
    out
}

/// The vehicle's colour.
const VEHICLE: Color32 = Color32::from_rgb(120, 220, 255);

/// Range rings with their labels, bearing ticks every 30° with theirs.
fn frame(out: &mut ColorImage, text: &RasterText, c: f64, scale: f64, range: f64) {
    let grid = Color32::from_rgb(70, 95, 120);
    let label = Color32::from_rgb(150, 180, 210);
    let step = super::sweep::nice_step(range);
    let mut r = step;
    while r <= range + 1e-9 {
        ring(out, (c, c), r * scale, grid);
        let d = r * scale * std::f64::consts::FRAC_1_SQRT_2;
        text.draw(
            out,
            (c + d + 3.0, c - d - 3.0),
            Align2::LEFT_BOTTOM,
            &super::sweep::range_label(r, step),
            13.0,
            label,
        );
        r += step;
    }
    for b in (0..360).step_by(30) {
        let (s, co) = f64::from(b).to_radians().sin_cos();
        let rr = range * scale;
        line(
            out,
            (c + s * rr * 0.97, c - co * rr * 0.97),
            (c + s * rr, c - co * rr),
            1.5,
            label,
        );
        let txt = super::sweep::bearing_label(b);
        let at = (c + s * (rr + 16.0), c - co * (rr + 16.0));
        text.draw(out, at, Align2::CENTER_CENTER, &txt, 14.0, label);
    }
}

/// A circle of radius `r` (px) about `c`, one pixel wide.
fn ring(out: &mut ColorImage, c: (f64, f64), r: f64, colour: Color32) {
    let steps = (r * 7.0).ceil().clamp(16.0, 1e5) as usize;
    for k in 0..steps {
        let t = k as f64 / steps as f64 * std::f64::consts::TAU;
        disc(out, c.0 + r * t.cos(), c.1 + r * t.sin(), 0.6, colour);
    }
}

/// An arrow pointing up with an N under it, centred at `at`.
pub(super) fn north_arrow(out: &mut ColorImage, text: &RasterText, at: (f64, f64)) {
    let white = Color32::WHITE;
    let (x, y) = at;
    line(out, (x, y + 14.0), (x, y - 16.0), 2.0, white);
    line(out, (x, y - 16.0), (x - 7.0, y - 6.0), 2.0, white);
    line(out, (x, y - 16.0), (x + 7.0, y - 6.0), 2.0, white);
    text.draw(out, (x, y + 18.0), Align2::CENTER_TOP, "N", 16.0, white);
}

/// A bar one ring step long with its length, its left end at `at`.
fn scale_bar(out: &mut ColorImage, text: &RasterText, at: (f64, f64), scale: f64, range: f64) {
    let step = super::sweep::nice_step(range);
    let len = step * scale;
    let white = Color32::from_gray(230);
    let (x, y) = at;
    line(out, (x, y), (x + len, y), 2.0, white);
    for end in [x, x + len] {
        line(out, (end, y - 5.0), (end, y + 5.0), 2.0, white);
    }
    let label = super::sweep::range_label(step, step);
    text.draw(
        out,
        (x + len / 2.0, y - 8.0),
        Align2::CENTER_BOTTOM,
        &label,
        14.0,
        white,
    );
}

/// What each mark means, in the corner whose bottom-right is `corner`.
fn legend(out: &mut ColorImage, text: &RasterText, corner: (f64, f64)) {
    let items: [(&str, Color32, bool); 4] = [
        (
            "wall points (Algorithm 1)",
            Color32::from_rgb(255, 240, 120),
            false,
        ),
        ("walls, by id", wall_color(1), true),
        ("target wall", Color32::WHITE, true),
        ("vehicle", VEHICLE, false),
    ];
    let row = 18.0;
    let width = items
        .iter()
        .map(|(t, ..)| text.measure(t, 13.0).0)
        .fold(0.0, f64::max)
        + 30.0;
    let top = corner.1 - row * items.len() as f64;
    let left = corner.0 - width;
    for (k, (label, colour, is_line)) in items.iter().enumerate() {
        let y = top + row * (k as f64 + 0.5);
        if *is_line {
            line(out, (left, y), (left + 16.0, y), 2.5, *colour);
        } else {
            disc(out, left + 8.0, y, 3.0, *colour);
        }
        text.draw(
            out,
            (left + 24.0, y),
            Align2::LEFT_CENTER,
            label,
            13.0,
            Color32::from_gray(220),
        );
    }
}

/// A line of `width` pixels from `a` to `b`.
pub(super) fn line(img: &mut ColorImage, a: (f64, f64), b: (f64, f64), width: f64, c: Color32) {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let steps = (len * 2.0).ceil().clamp(1.0, 1e5) as usize;
    for i in 0..=steps {
        let f = i as f64 / steps as f64;
        disc(
            img,
            a.0 + (b.0 - a.0) * f,
            a.1 + (b.1 - a.1) * f,
            width / 2.0,
            c,
        );
    }
}

/// A filled disc; the parts outside the image are dropped.
pub(super) fn disc(img: &mut ColorImage, x: f64, y: f64, r: f64, c: Color32) {
    let [w, h] = img.size;
    if !(x.is_finite() && y.is_finite()) {
        return;
    }
    let r = r.max(0.5);
    let (x0, x1) = ((x - r).floor().max(0.0), (x + r).ceil().min(w as f64 - 1.0));
    let (y0, y1) = ((y - r).floor().max(0.0), (y + r).ceil().min(h as f64 - 1.0));
    if x0 > x1 || y0 > y1 {
        return;
    }
    for py in y0 as usize..=y1 as usize {
        for px in x0 as usize..=x1 as usize {
            let (dx, dy) = (px as f64 + 0.5 - x, py as f64 + 0.5 - y);
            if dx * dx + dy * dy <= r * r {
                img.pixels[py * w + px] = c;
            }
        }
    }
}
