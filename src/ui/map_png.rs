//! The tunnel's map as a picture (`sonarwall export --map OUT.png`): north up, scaled to fit,
//! the wall points grey, every wall segment in its id colour, the track cyan with the vehicle's
//! last position marked, a 1 m grid when it fits, a scale bar with its length and a north arrow.

use egui::{Color32, ColorImage};

use super::palette::wall_color;
use super::raster_text::RasterText;
use super::sweep_png::{disc, line, north_arrow};
use crate::report::tunnel_map::TunnelMap;

/// Renders `map` on a `size` × `size` picture; `None` when the map is empty.
pub fn render(map: &TunnelMap, size: usize) -> Option<ColorImage> {
    let (lo, hi) = map.bounds()?;
    let margin = 0.06 * size as f64;
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    let scale = (size as f64 - 2.0 * margin) / span; // px per metre
    let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let c = size as f64 / 2.0;
    let at = |p: [f64; 2]| (c + (p[1] - mid[1]) * scale, c - (p[0] - mid[0]) * scale);
    let mut img = ColorImage::new(
        [size, size],
        vec![Color32::from_rgb(8, 10, 14); size * size],
    );
    // A grid every metre (or every 10 m when metres would be closer than 8 px).
    let step = if scale >= 8.0 { 1.0 } else { 10.0 };
    let grid = Color32::from_rgb(28, 32, 40);
    let (n0, n1) = ((mid[0] - c / scale) / step, (mid[0] + c / scale) / step);
    for k in n0.floor() as i64..=n1.ceil() as i64 {
        let n = k as f64 * step;
        let (_, y) = at([n, mid[1]]);
        line(&mut img, (0.0, y), (size as f64, y), 1.0, grid);
    }
    let (e0, e1) = ((mid[1] - c / scale) / step, (mid[1] + c / scale) / step);
    for k in e0.floor() as i64..=e1.ceil() as i64 {
        let e = k as f64 * step;
        let (x, _) = at([mid[0], e]);
        line(&mut img, (x, 0.0), (x, size as f64), 1.0, grid);
    }
    let point = Color32::from_rgb(120, 120, 110);
    for &p in &map.points {
        let (x, y) = at(p);
        disc(&mut img, x, y, 0.9, point);
    }
    for s in &map.segments {
        line(
            &mut img,
            at(s.ends_ne[0]),
            at(s.ends_ne[1]),
            2.0,
            wall_color(s.wall_id),
        );
    }
    let track = Color32::from_rgb(120, 220, 255);
    for w in map.track.windows(2) {
        line(&mut img, at(w[0]), at(w[1]), 1.5, track);
    }
    if let Some(&last) = map.track.last() {
        let (x, y) = at(last);
        disc(&mut img, x, y, 4.0, Color32::from_rgb(255, 216, 51));
    }
    // Scale bar: `step` metres at the bottom left, with its length above it; north at the top
    // right.
    let text = RasterText::new();
    let y = size as f64 - margin / 2.0;
    line(
        &mut img,
        (margin, y),
        (margin + step * scale, y),
        3.0,
        Color32::WHITE,
    );
    text.draw(
        &mut img,
        (margin + step * scale / 2.0, y - 6.0),
        egui::Align2::CENTER_BOTTOM,
        &format!("{step:.0} m"),
        14.0,
        Color32::WHITE,
    );
    north_arrow(&mut img, &text, (size as f64 - margin, margin + 16.0));
    Some(img)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tunnel_map::MapSegment;

    /// Bright pixels in the box `x0..x1` × `y0..y1`.
    fn bright(img: &ColorImage, (x0, x1): (usize, usize), (y0, y1): (usize, usize)) -> usize {
        let [w, _] = img.size;
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.pixels[y * w + x].r() > 200 && img.pixels[y * w + x].b() > 200)
            .count()
    }

    #[test]
    fn the_map_picture_has_a_labelled_scale_bar_and_a_north_arrow() {
        let map = TunnelMap {
            segments: vec![MapSegment {
                time_s: 0.0,
                wall_id: 1,
                ends_ne: [[0.0, -5.0], [10.0, -5.0]],
            }],
            points: Vec::new(),
            track: vec![[0.0, 0.0], [10.0, 0.0]],
            navigated: true,
        };
        let img = render(&map, 600).expect("a picture");
        // 600 px, a 36 px margin: the arrow stands in the top right corner, the bar's length
        // above the bar at the bottom left (nothing else there is white).
        assert!(bright(&img, (540, 580), (20, 90)) > 40, "north arrow");
        assert!(bright(&img, (36, 120), (560, 578)) > 20, "the bar's length");
    }
}
