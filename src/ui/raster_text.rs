//! Text drawn into a picture without a window (`export --image`, the map's PNG): egui's own
//! fonts lay the text out and rasterise its glyphs into their atlas, and each glyph is blended
//! from the atlas into the picture. The same fonts as the console, no font file of our own.

use egui::{Align2, Color32, ColorImage, FontId};

/// A text painter for pictures.
pub struct RasterText {
    ctx: egui::Context,
}

impl Default for RasterText {
    fn default() -> Self {
        Self::new()
    }
}

impl RasterText {
    /// A painter with egui's default fonts at one pixel per point.
    pub fn new() -> Self {
        let ctx = egui::Context::default();
        // One empty pass installs the fonts.
        let mut out = ctx.run_ui(egui::RawInput::default(), |_| {});
        // No renderer takes the font texture: the atlas is read from the fonts directly.
        out.textures_delta.clear();
        Self { ctx }
    }

    /// The size of `text` at `size` px (width, height).
    pub fn measure(&self, text: &str, size: f32) -> (f64, f64) {
        let g = self.ctx.fonts_mut(|f| {
            f.layout_no_wrap(text.to_string(), FontId::proportional(size), Color32::WHITE)
        });
        (f64::from(g.size().x), f64::from(g.size().y))
    }

    /// Draws `text` at `size` px in `colour` into `img`, placed by `anchor` about `at` (x, y in
    /// pixels); the parts outside the picture are dropped.
    pub fn draw(
        &self,
        img: &mut ColorImage,
        at: (f64, f64),
        anchor: Align2,
        text: &str,
        size: f32,
        colour: Color32,
    ) {
        let galley = self
            .ctx
            .fonts_mut(|f| f.layout_no_wrap(text.to_string(), FontId::proportional(size), colour));
        let atlas = self.ctx.fonts(|f| f.image());
        let [aw, _] = atlas.size;
        let (w, h) = (f64::from(galley.size().x), f64::from(galley.size().y));
        let left = at.0 - w * f64::from(anchor.x().to_factor());
        let top = at.1 - h * f64::from(anchor.y().to_factor());
        let [iw, ih] = img.size;
        for row in &galley.rows {
            for g in &row.glyphs {
                let uv = g.uv_rect;
                if uv.is_nothing() {
                    continue;
                }
                let x0 = left + f64::from(row.pos.x + g.pos.x + uv.offset.x);
                let y0 = top + f64::from(row.pos.y + g.pos.y + uv.offset.y);
                for ty in uv.min[1]..uv.max[1] {
                    for tx in uv.min[0]..uv.max[0] {
                        let cover = atlas.pixels[usize::from(ty) * aw + usize::from(tx)].a();
                        if cover == 0 {
                            continue;
                        }
                        let x = (x0 + f64::from(tx - uv.min[0])).round();
                        let y = (y0 + f64::from(ty - uv.min[1])).round();
                        if x < 0.0 || y < 0.0 || x >= iw as f64 || y >= ih as f64 {
                            continue;
                        }
                        let px = &mut img.pixels[y as usize * iw + x as usize];
                        *px = blend(*px, colour, cover);
                    }
                }
            }
        }
    }
}

/// `top` over `under` with coverage `a` (0–255).
fn blend(under: Color32, top: Color32, a: u8) -> Color32 {
    let a = u16::from(a);
    let mix = |u: u8, t: u8| ((u16::from(u) * (255 - a) + u16::from(t) * a) / 255) as u8;
    Color32::from_rgb(
        mix(under.r(), top.r()),
        mix(under.g(), top.g()),
        mix(under.b(), top.b()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_where_it_is_placed_and_nowhere_else() {
        let t = RasterText::new();
        let mut img = ColorImage::new([200, 60], vec![Color32::BLACK; 200 * 60]);
        t.draw(
            &mut img,
            (10.0, 10.0),
            Align2::LEFT_TOP,
            "N 10 m",
            20.0,
            Color32::WHITE,
        );
        let lit: Vec<(usize, usize)> = img
            .pixels
            .iter()
            .enumerate()
            .filter(|(_, p)| p.r() > 128)
            .map(|(k, _)| (k % 200, k / 200))
            .collect();
        assert!(lit.len() > 60, "{} pixels lit", lit.len());
        let (w, h) = t.measure("N 10 m", 20.0);
        assert!(lit.iter().all(|&(x, y)| {
            (x as f64) >= 9.0
                && (x as f64) <= 11.0 + w
                && (y as f64) >= 9.0
                && (y as f64) <= 11.0 + h
        }));
    }
}
