//! The picture of a wall-following run (`sonarwall follow --plot RUN.png`): above, the scene's
//! walls and the vehicle's true track, north up, with a scale bar and a north arrow; below, the
//! true distance error along the distance travelled, with the ±0.1 m and ±0.3 m bands and gaps
//! where no wall was beside the vehicle (an opening, a corner turned on the spot).

use egui::{Align2, Color32, ColorImage};

use super::raster_text::RasterText;
use super::sweep_png::{disc, line, north_arrow};

/// What a run drew: the scene's wall polylines, the true track and the error along the way
/// (distance travelled m, error m when judged).
#[derive(Debug, Clone, Default)]
pub struct FollowPlot {
    /// Each wall as its corner points (north, east; m).
    pub walls: Vec<Vec<[f64; 2]>>,
    /// The true track (north, east; m), one point per ping.
    pub track: Vec<[f64; 2]>,
    /// (distance travelled, distance error) per ping; `None` where no error was judged.
    pub errors: Vec<(f64, Option<f64>)>,
    /// The title line.
    pub title: String,
}

/// Renders `plot` `width` pixels wide: the map on top, the error strip below.
pub fn render(plot: &FollowPlot, width: usize) -> ColorImage {
    let map_h = width * 5 / 8;
    let strip_h = width / 4;
    let height = map_h + strip_h + 40;
    let mut img = ColorImage::new(
        [width, height],
        vec![Color32::from_rgb(8, 10, 14); width * height],
    );
    let text = RasterText::new();
    text.draw(
        &mut img,
        (10.0, 6.0),
        Align2::LEFT_TOP,
        &plot.title,
        15.0,
        Color32::WHITE,
    );
    draw_map(
        &mut img,
        &text,
        plot,
        (0.0, 28.0),
        (width as f64, map_h as f64),
    );
    draw_errors(
        &mut img,
        &text,
        plot,
        (0.0, 28.0 + map_h as f64),
        (width as f64, strip_h as f64),
    );
    img
}

fn draw_map(
    img: &mut ColorImage,
    text: &RasterText,
    p: &FollowPlot,
    at: (f64, f64),
    size: (f64, f64),
) {
    let all = p.walls.iter().flatten().chain(p.track.iter());
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for q in all {
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    if !(lo[0].is_finite() && hi[0].is_finite()) {
        return;
    }
    let margin = 24.0;
    let scale = ((size.0 - 2.0 * margin) / (hi[1] - lo[1]).max(1.0))
        .min((size.1 - 2.0 * margin) / (hi[0] - lo[0]).max(1.0));
    let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let (cx, cy) = (at.0 + size.0 / 2.0, at.1 + size.1 / 2.0);
    let px = |q: [f64; 2]| (cx + (q[1] - mid[1]) * scale, cy - (q[0] - mid[0]) * scale);
    let wall = Color32::from_rgb(200, 190, 160);
    for w in &p.walls {
        for s in w.windows(2) {
            line(img, px(s[0]), px(s[1]), 2.0, wall);
        }
    }
    let track = Color32::from_rgb(120, 220, 255);
    for s in p.track.windows(2) {
        line(img, px(s[0]), px(s[1]), 1.5, track);
    }
    if let Some(&end) = p.track.last() {
        let (x, y) = px(end);
        disc(img, x, y, 4.0, Color32::from_rgb(255, 216, 51));
    }
    // A 10 m scale bar (1 m when the scene is small) and north.
    let bar = if scale * 10.0 < size.0 / 2.0 {
        10.0
    } else {
        1.0
    };
    let y = at.1 + size.1 - 10.0;
    line(
        img,
        (margin, y),
        (margin + bar * scale, y),
        3.0,
        Color32::WHITE,
    );
    text.draw(
        img,
        (margin + bar * scale / 2.0, y - 5.0),
        Align2::CENTER_BOTTOM,
        &format!("{bar:.0} m"),
        13.0,
        Color32::WHITE,
    );
    north_arrow(img, text, (at.0 + size.0 - 24.0, at.1 + 30.0));
}

fn draw_errors(
    img: &mut ColorImage,
    text: &RasterText,
    p: &FollowPlot,
    at: (f64, f64),
    size: (f64, f64),
) {
    let (left, right) = (at.0 + 56.0, at.0 + size.0 - 12.0);
    let (top, bottom) = (at.1 + 8.0, at.1 + size.1 - 20.0);
    let span = 0.5; // ±0.5 m
    let length = p.errors.last().map_or(1.0, |e| e.0).max(1.0);
    let x = |d: f64| left + (right - left) * d / length;
    let y = |e: f64| (top + bottom) / 2.0 - (bottom - top) / 2.0 * (e / span).clamp(-1.0, 1.0);
    for (e, c) in [
        (0.0, Color32::from_rgb(90, 90, 90)),
        (0.1, Color32::from_rgb(40, 90, 60)),
        (-0.1, Color32::from_rgb(40, 90, 60)),
        (0.3, Color32::from_rgb(110, 60, 40)),
        (-0.3, Color32::from_rgb(110, 60, 40)),
    ] {
        line(img, (left, y(e)), (right, y(e)), 1.0, c);
        text.draw(
            img,
            (left - 6.0, y(e)),
            Align2::RIGHT_CENTER,
            &format!("{e:+.1}"),
            11.0,
            Color32::LIGHT_GRAY,
        );
    }
    let curve = Color32::from_rgb(255, 216, 51);
    for w in p.errors.windows(2) {
        if let ((d0, Some(e0)), (d1, Some(e1))) = (w[0], w[1]) {
            line(img, (x(d0), y(e0)), (x(d1), y(e1)), 1.5, curve);
        }
    }
    let label = format!("distance error (m) along {length:.0} m travelled");
    text.draw(
        img,
        ((left + right) / 2.0, bottom + 4.0),
        Align2::CENTER_TOP,
        &label,
        12.0,
        Color32::LIGHT_GRAY,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_track_and_the_error_curve_are_drawn_and_a_gap_stays_a_gap() {
        let plot = FollowPlot {
            walls: vec![
                vec![[0.0, 1.0], [20.0, 1.0]],
                vec![[0.0, -2.0], [20.0, -2.0]],
            ],
            track: (0..=20).map(|k| [k as f64, 0.0]).collect(),
            errors: (0..=20)
                .map(|k| (k as f64, (!(8..12).contains(&k)).then_some(0.05)))
                .collect(),
            title: "test".into(),
        };
        let img = render(&plot, 400);
        let yellow = Color32::from_rgb(255, 216, 51);
        let [w, h] = img.size;
        let map_h = w * 5 / 8;
        // Columns of the strip holding the curve's colour: none inside the gap.
        let strip = 28 + map_h..h;
        let has = |col: usize| strip.clone().any(|r| img.pixels[r * w + col] == yellow);
        let (left, right) = (56.0, w as f64 - 12.0);
        let col = |d: f64| (left + (right - left) * d / 20.0) as usize;
        assert!(has(col(4.0)) && has(col(16.0)));
        assert!(!has(col(10.0)), "the gap was drawn over");
    }
}
