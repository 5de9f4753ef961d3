//! The sweep view: the polar image as a texture, range rings and bearing ticks, the vehicle, and
//! the extraction overlays, with zoom, pan, hover read-out, measuring and bearing selection.

use egui::{
    Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, TextureHandle, TextureOptions, Ui, Vec2,
    pos2, vec2,
};

use super::palette::Palette;
use super::settings::Settings;
use crate::console::Session;

mod interact;
mod layers;

/// View state that is not saved: zoom, pan, selection, measuring.
#[derive(Clone, Default)]
pub struct SweepState {
    /// Zoom (1 = range fills the view).
    pub zoom: f32,
    /// Pan offset (m, north/east).
    pub pan_ne: [f64; 2],
    /// Selected global bearing for the A-scan.
    pub selected_bearing: Option<f64>,
    /// Measuring from this world point to the pointer (right-drag; right-click or Esc clears).
    pub measure: Option<([f64; 2], [f64; 2])>,
    /// The wall picked in the wall table, highlighted.
    pub selected_wall: Option<u64>,
    /// The diameter of the range ring at zoom 1 in the last frame (px): how much room the
    /// layout gave the sweep.
    pub disc_px: f32,
    /// The wall point picked to be explained, by its ping's running number (stable while the
    /// snapshot changes).
    pub selected_point: Option<u64>,
    /// The last frame's world-to-screen transform.
    xf: Option<Xf>,
    /// The selection before the last click, restored when that click turns out to be the first
    /// of a double-click (which resets the view).
    before_click: Option<f64>,
    texture: Option<TextureHandle>,
    lut_key: Option<(Palette, u32, u32)>,
    lut: Vec<Color32>,
}

#[derive(Clone, Copy)]
struct Xf {
    center: Pos2,
    px_per_m: f32,
    /// The bearing drawn straight up (rad): 0 north up, the heading head up. A bearing b is
    /// drawn at screen angle b − rot, clockwise from up.
    rot: f32,
    pan: [f64; 2],
}

impl Xf {
    /// World (north, east) relative to the sonar → screen.
    fn to_screen(self, n: f64, e: f64) -> Pos2 {
        let (n, e) = ((n - self.pan[0]) as f32, (e - self.pan[1]) as f32);
        let (s, c) = self.rot.sin_cos();
        let x = e * c - n * s;
        let y = -(e * s + n * c);
        self.center + vec2(x, y) * self.px_per_m
    }
    /// Screen → world (north, east).
    fn to_world(self, p: Pos2) -> [f64; 2] {
        let d = (p - self.center) / self.px_per_m;
        let (s, c) = self.rot.sin_cos();
        // Inverse of the rotation above.
        let e = d.x * c - d.y * s;
        let n = -(d.x * s + d.y * c);
        [f64::from(n) + self.pan[0], f64::from(e) + self.pan[1]]
    }
}

/// The bearing at the top of the view: north, or (head-up) the vehicle's heading, so the
/// vehicle's forward points up and its starboard side is on the right.
fn view_rotation(north_up: bool, heading_deg: f64) -> f32 {
    if north_up {
        0.0
    } else {
        (heading_deg as f32).to_radians()
    }
}

/// Decimals a value needs to show steps of `step` (0.5 → 1, 0.25 → 2, 2 → 0).
fn decimals_for(step: f64) -> usize {
    let mut d = 0;
    while d < 3
        && ((step * 10f64.powi(d as i32)).round() - step * 10f64.powi(d as i32)).abs() > 1e-6
    {
        d += 1;
    }
    d
}

fn trim_number(v: f64, decimals: usize) -> String {
    format!("{v:.decimals$}")
}

/// A range ring's label with the precision its spacing needs (a 2 m view: 0.5 m, 1.0 m, …).
/// A bearing tick's label: the cardinal points by letter, the others in degrees.
pub(crate) fn bearing_label(b: u32) -> String {
    match b {
        0 => "N".to_string(),
        90 => "E".to_string(),
        180 => "S".to_string(),
        270 => "W".to_string(),
        _ => format!("{b}°"),
    }
}

/// A ring's label: its range to the precision its spacing needs.
pub(crate) fn range_label(r: f64, step: f64) -> String {
    format!("{} m", trim_number(r, decimals_for(step)))
}

/// The spacing of the range rings: 1, 2 or 5 × a power of ten, about a quarter of the range.
pub(crate) fn nice_step(range: f64) -> f64 {
    let raw = range / 4.0;
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(p * 10.0)
}

/// The pixels `lo..hi` of row `y` of a `size`-pixel square whose centres lie inside its
/// inscribed disc (an empty span when none does).
fn disc_span(y: usize, size: usize) -> (usize, usize) {
    let half = size as f64 / 2.0;
    let dy = y as f64 + 0.5 - half;
    if dy.abs() >= half {
        return (0, 0);
    }
    let w = (half * half - dy * dy).sqrt();
    // Pixel x is inside when |x + 0.5 − half| ≤ w.
    let lo = (half - w - 0.5).ceil().max(0.0) as usize;
    let hi = ((half + w - 0.5).floor().max(-1.0) + 1.0) as usize;
    (lo.min(size), hi.min(size).max(lo.min(size)))
}

/// Steps of the colour bar.
const BAR_STEPS: usize = 64;

/// The colours of the intensity bar, low to high: the palette with the display gain and
/// contrast applied, exactly as the sweep is painted.
pub fn colour_bar(lut: &[Color32]) -> Vec<Color32> {
    if lut.is_empty() {
        return Vec::new();
    }
    (0..BAR_STEPS)
        .map(|k| lut[(k * (lut.len() - 1)) / (BAR_STEPS - 1)])
        .collect()
}

/// The intensity colour bar in the sweep's bottom-left corner, labelled 0 … 255.
fn draw_colour_bar(painter: &egui::Painter, rect: Rect, lut: &[Color32], font: &FontId) {
    let colours = colour_bar(lut);
    if colours.is_empty() {
        return;
    }
    let (w, h) = (160.0f32, 9.0f32);
    let origin = rect.left_bottom() + vec2(12.0, -30.0);
    let dx = w / colours.len() as f32;
    for (k, c) in colours.iter().enumerate() {
        let x = origin.x + k as f32 * dx;
        painter.rect_filled(
            Rect::from_min_max(pos2(x, origin.y), pos2(x + dx + 0.5, origin.y + h)),
            0.0,
            *c,
        );
    }
    painter.rect_stroke(
        Rect::from_min_size(origin, vec2(w, h)),
        0.0,
        Stroke::new(1.0, Color32::from_gray(120)),
        egui::StrokeKind::Outside,
    );
    let label = Color32::from_rgb(150, 180, 210);
    let below = origin.y + h + 2.0;
    painter.text(
        pos2(origin.x, below),
        Align2::LEFT_TOP,
        "0",
        font.clone(),
        label,
    );
    painter.text(
        pos2(origin.x + w / 2.0, below),
        Align2::CENTER_TOP,
        "echo intensity",
        font.clone(),
        label,
    );
    painter.text(
        pos2(origin.x + w, below),
        Align2::RIGHT_TOP,
        "255",
        font.clone(),
        label,
    );
}

/// Draws the sweep view filling the available space.
/// Draws the sweep; `story` is the explanation of the wall point picked, to highlight;
/// `truth` the pool's walls as the vehicle sees them (and whether they are a preview).
pub fn show(
    ui: &mut Ui,
    session: &mut Session,
    settings: &Settings,
    st: &mut SweepState,
    story: Option<&crate::console::explain::PointStory>,
    truth: (&[[[f64; 2]; 2]], bool),
) {
    if st.zoom <= 0.0 {
        st.zoom = 1.0;
    }
    let (rect, resp) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, Color32::from_rgb(8, 10, 14));
    update_texture(ui, session, settings, st);

    let heading = session.snapshot().heading_deg;
    let stale = session.stale_age_s();
    let range = session.image_mut().range_m;
    // The disc below the two header lines, so no header text lies over a bearing label.
    let disc = Rect::from_min_max(rect.min + vec2(0.0, HEADER_PX), rect.max);
    st.disc_px = 2.0 * disc_scale(disc, range, 1.0) * range as f32;
    let xf = Xf {
        center: disc.center(),
        px_per_m: disc_scale(disc, range, st.zoom),
        rot: view_rotation(settings.north_up, heading),
        pan: st.pan_ne,
    };
    interact::interact(ui, &resp, disc, range, &xf, st);
    st.xf = Some(xf);
    if resp.clicked()
        && !resp.double_clicked()
        && let Some(at) = resp.interact_pointer_pos()
    {
        // A click on (or within 8 px of) a wall point picks it to be explained; elsewhere it
        // only picks the bearing.
        let snap = session.snapshot();
        st.selected_point = snap
            .points
            .iter()
            .map(|p| {
                let [n, e] = snap.point_ne(p);
                (p.ping, xf.to_screen(n, e).distance(at))
            })
            .filter(|(_, d)| *d <= PICK_PX)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(ping, _)| ping);
    }
    let offset = session.image_mut().offset_from_vehicle();
    layers::image(&painter, &xf, range, offset, st);

    let ov = settings.overlays;
    let snap = session.snapshot();
    let font = FontId::proportional(12.0);
    if ov.grid {
        layers::grid(&painter, &xf, range, &font);
    }
    if ov.fits {
        layers::fits(&painter, &xf, snap, ov.rejected);
    }
    if ov.points {
        layers::points(&painter, &xf, snap);
    }
    if let Some(story) = story {
        layers::explained(&painter, &xf, snap, story);
    }
    layers::truth(&painter, &xf, truth.0, truth.1);
    if ov.walls {
        layers::walls(&painter, &xf, snap, st.selected_wall, session.b_snapshot());
    }
    if ov.target {
        let tp = &session.params().target;
        layers::target(&painter, rect, &xf, snap, stale, tp, heading, range);
    }
    layers::trail(&painter, &xf, &session.trail(TRAIL_S));
    layers::vehicle(&painter, &xf, snap, heading, range, st, &font);
    draw_colour_bar(&painter, rect, &st.lut, &font);
    if let Some(age) = stale {
        no_data(ui, rect, age);
    }
    let shown_heading = session.has_heading().then_some(heading);
    // When the picture is from: the dive time of the ping shown, at the right end of the
    // header's second line (the first is as long as the pointer's read-out).
    if let Some(i) = session.index() {
        painter.text(
            rect.right_top() + vec2(-8.0, 24.0),
            egui::Align2::RIGHT_TOP,
            format!("t = {:.2} s", session.time_of(i)),
            font.clone(),
            Color32::from_rgb(190, 200, 210),
        );
    }
    layers::readout(
        &painter,
        rect,
        &resp,
        &xf,
        settings,
        range,
        st.zoom,
        shown_heading,
        font,
    );
}

/// How near a click must be to a wall point to pick it (px).
const PICK_PX: f32 = 8.0;

impl SweepState {
    /// Where a point (north, east of the vehicle; m) was drawn in the last frame.
    pub fn screen_of(&self, ne: [f64; 2]) -> Option<egui::Pos2> {
        self.xf.map(|x| x.to_screen(ne[0], ne[1]))
    }
}

/// The height of the sweep's header (two lines: the view's state, then the target).
const HEADER_PX: f32 = 44.0;

/// Pixels per metre of the disc in `disc` at `zoom`: the range ring and its bearing labels
/// (at 1.04 of the range) fit inside at zoom 1.
fn disc_scale(disc: Rect, range: f64, zoom: f32) -> f32 {
    disc.width().min(disc.height()) / 2.0 / range as f32 * zoom * 0.91
}

/// How much of the vehicle's track the sweep shows (s).
const TRAIL_S: f64 = 120.0;

/// The colour of data that stopped coming.
const STALE_COLOUR: Color32 = Color32::from_rgb(255, 170, 60);

/// The live source went quiet: across the middle of the view, NO DATA and since when, over
/// what is left on screen (a label, so that screen readers and tests see it too).
fn no_data(ui: &mut Ui, rect: Rect, age_s: f64) {
    let text = egui::RichText::new(format!("NO DATA — last ping {age_s:.1} s ago"))
        .font(FontId::proportional(22.0))
        .color(STALE_COLOUR);
    let size = vec2(rect.width().min(420.0), 44.0);
    let back = Rect::from_center_size(rect.center(), size);
    ui.painter()
        .rect_filled(back, 4.0, Color32::from_rgba_unmultiplied(0, 0, 0, 190));
    ui.put(
        back,
        egui::Label::new(text).wrap_mode(egui::TextWrapMode::Truncate),
    );
}

/// Length of the vehicle icon (px).
const VEHICLE_PX: f32 = 18.0;

fn update_texture(ui: &Ui, session: &mut Session, settings: &Settings, st: &mut SweepState) {
    let key = (
        settings.palette,
        (settings.gain * 100.0) as u32,
        (settings.contrast * 100.0) as u32,
    );
    let full = st.lut_key != Some(key) || st.texture.is_none();
    if st.lut_key != Some(key) {
        st.lut = settings
            .palette
            .table(settings.gain, settings.contrast)
            .to_vec();
        st.lut_key = Some(key);
    }
    let img = session.image_mut();
    let size = img.size;
    let dirty = img.take_dirty();
    let rects = if full {
        vec![(0, 0, size, size)]
    } else {
        dirty
    };
    for (x0, y0, x1, y1) in rects {
        if x1 <= x0 || y1 <= y0 {
            continue;
        }
        let mut px = Vec::with_capacity((x1 - x0) * (y1 - y0));
        // Outside the range disc nothing is drawn (the background shows, not the palette's 0):
        // each row's span inside the disc is found once, not pixel by pixel.
        for y in y0..y1 {
            let (lo, hi) = disc_span(y, size);
            let (lo, hi) = (lo.clamp(x0, x1), hi.clamp(x0, x1));
            let row = &img.pixels[y * size..(y + 1) * size];
            px.extend(std::iter::repeat_n(Color32::TRANSPARENT, lo.max(x0) - x0));
            px.extend(row[lo..hi.max(lo)].iter().map(|&v| st.lut[v as usize]));
            px.extend(std::iter::repeat_n(Color32::TRANSPARENT, x1 - hi.max(lo)));
        }
        let part = egui::ColorImage::new([x1 - x0, y1 - y0], px);
        match &mut st.texture {
            Some(t) if t.size() == [size, size] && !(full && x1 - x0 != size) => {
                t.set_partial([x0, y0], part, TextureOptions::LINEAR)
            }
            _ => st.texture = Some(ui.ctx().load_texture("sweep", part, TextureOptions::LINEAR)),
        }
    }
    let _ = Vec2::ZERO;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_disc_span_is_the_pixels_whose_centres_are_inside() {
        for size in [7usize, 100, 101, 768] {
            let half = size as f64 / 2.0;
            for y in 0..size {
                let (lo, hi) = disc_span(y, size);
                for x in 0..size {
                    let (dx, dy) = (x as f64 + 0.5 - half, y as f64 + 0.5 - half);
                    let inside = dx * dx + dy * dy <= half * half;
                    assert_eq!(x >= lo && x < hi, inside, "size {size}, ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn the_colour_bar_is_the_painted_scale_with_gain_applied() {
        let plain = Palette::Grey.table(1.0, 1.0);
        let bar = colour_bar(&plain);
        assert_eq!(bar.len(), BAR_STEPS);
        assert_eq!(bar[0], plain[0]);
        assert_eq!(bar[BAR_STEPS - 1], plain[255]);
        // More display gain: every step at least as bright, the middle brighter.
        let bright = colour_bar(&Palette::Grey.table(3.0, 1.0));
        assert!(bar.iter().zip(&bright).all(|(a, b)| b.r() >= a.r()));
        assert!(bright[BAR_STEPS / 2].r() > bar[BAR_STEPS / 2].r());
        assert!(colour_bar(&[]).is_empty());
    }

    fn at(xf: &Xf, bearing_deg: f64) -> Vec2 {
        let b = bearing_deg.to_radians();
        xf.to_screen(b.cos(), b.sin()) - xf.center
    }

    #[test]
    fn ring_labels_carry_the_precision_their_spacing_needs() {
        let labels = |range: f64| {
            let step = nice_step(range);
            (1..=4)
                .map(|k| range_label(step * k as f64, step))
                .collect::<Vec<_>>()
        };
        assert_eq!(labels(2.0), ["0.5 m", "1.0 m", "1.5 m", "2.0 m"]);
        assert_eq!(labels(0.8), ["0.2 m", "0.4 m", "0.6 m", "0.8 m"]);
        assert_eq!(range_label(0.75, 0.25), "0.75 m");
        assert_eq!(labels(40.0), ["10 m", "20 m", "30 m", "40 m"]);
    }

    #[test]
    fn head_up_puts_forward_at_the_top_and_starboard_on_the_right() {
        for heading in [0.0, 37.0, 93.3, 180.0, 271.5] {
            let xf = Xf {
                center: pos2(500.0, 400.0),
                px_per_m: 100.0,
                rot: view_rotation(false, heading),
                pan: [0.0, 0.0],
            };
            let fwd = at(&xf, heading);
            assert!(
                fwd.y < -99.0 && fwd.x.abs() < 1e-3,
                "heading {heading}: forward at {fwd:?}"
            );
            let right = at(&xf, heading + 90.0);
            assert!(
                right.x > 99.0 && right.y.abs() < 1e-3,
                "heading {heading}: +90° at {right:?}"
            );
            // Screen → world → screen is the identity.
            let p = xf.center + vec2(37.0, -12.0);
            let [n, e] = xf.to_world(p);
            assert!((xf.to_screen(n, e) - p).length() < 1e-3);
        }
        let north_up = Xf {
            center: pos2(0.0, 0.0),
            px_per_m: 1.0,
            rot: view_rotation(true, 93.3),
            pan: [0.0, 0.0],
        };
        assert!(at(&north_up, 0.0).y < -0.99, "north up: north at the top");
        assert!(at(&north_up, 90.0).x > 0.99, "north up: east on the right");
    }
}
