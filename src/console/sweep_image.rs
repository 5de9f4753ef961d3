//! The polar sweep as a north-up raster: each ping paints its wedge (only pixels that changed),
//! so the texture upload per ping is small.

/// A square raster of intensities centred on the sonar, north up.
#[derive(Debug, Clone)]
pub struct SweepImage {
    /// Side (pixels).
    pub size: usize,
    /// Range shown from the centre to the edge (m).
    pub range_m: f64,
    /// Intensities, row-major, row 0 at the north edge.
    pub pixels: Vec<u8>,
    /// Pixel rectangle changed since the last [`SweepImage::take_dirty`]: (x0, y0, x1, y1).
    dirty: Option<(usize, usize, usize, usize)>,
}

impl SweepImage {
    /// A blank image.
    pub fn new(size: usize, range_m: f64) -> Self {
        Self { size, range_m: range_m.max(0.1), pixels: vec![0; size * size], dirty: Some((0, 0, size, size)) }
    }

    /// Clears to black (e.g. after a seek or a new range).
    pub fn clear(&mut self, range_m: f64) {
        self.range_m = range_m.max(0.1);
        self.pixels.iter_mut().for_each(|p| *p = 0);
        self.dirty = Some((0, 0, self.size, self.size));
    }

    /// The changed rectangle since the last call, if any.
    pub fn take_dirty(&mut self) -> Option<(usize, usize, usize, usize)> {
        self.dirty.take()
    }

    fn mark(&mut self, x0: usize, y0: usize, x1: usize, y1: usize) {
        self.dirty = Some(match self.dirty {
            Some((a, b, c, d)) => (a.min(x0), b.min(y0), c.max(x1), d.max(y1)),
            None => (x0, y0, x1, y1),
        });
    }

    /// Paints one ping: the wedge `bearing ± width/2` (deg, compass) out to the image edge.
    pub fn paint(&mut self, bearing_deg: f64, width_deg: f64, bin_length_m: f64, bins: &[u8]) {
        if bins.is_empty() || !(bin_length_m > 0.0) || !bearing_deg.is_finite() {
            return;
        }
        let n = self.size as f64;
        let c = n / 2.0;
        let scale = c / self.range_m; // pixels per metre
        let max_r_m = (bins.len() as f64 * bin_length_m).min(self.range_m);
        let half = (width_deg.clamp(0.05, 30.0) / 2.0 + 0.05).to_radians();
        let b = bearing_deg.to_radians();
        // Bounding box of the wedge: centre and the two far corners and the mid arc.
        let mut xs = vec![c];
        let mut ys = vec![c];
        for a in [b - half, b, b + half] {
            xs.push(c + a.sin() * max_r_m * scale);
            ys.push(c - a.cos() * max_r_m * scale);
        }
        let clampi = |v: f64| v.clamp(0.0, n - 1.0) as usize;
        let x0 = clampi(xs.iter().copied().fold(f64::INFINITY, f64::min).floor());
        let x1 = clampi(xs.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil()) + 1;
        let y0 = clampi(ys.iter().copied().fold(f64::INFINITY, f64::min).floor());
        let y1 = clampi(ys.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil()) + 1;
        let (x1, y1) = (x1.min(self.size), y1.min(self.size));
        let cos_half = half.cos();
        let (sb, cb) = b.sin_cos();
        let r_px_max = max_r_m * scale;
        for y in y0..y1 {
            let dy = c - (y as f64 + 0.5); // north
            for x in x0..x1 {
                let dx = x as f64 + 0.5 - c; // east
                let r = (dx * dx + dy * dy).sqrt();
                if r > r_px_max || r < 0.5 {
                    continue;
                }
                // Inside the wedge when the angle to the beam axis is below half the width.
                if (dx * sb + dy * cb) / r < cos_half {
                    continue;
                }
                let k = ((r / scale) / bin_length_m) as usize;
                if let Some(&v) = bins.get(k) {
                    self.pixels[y * self.size + x] = v;
                }
            }
        }
        self.mark(x0, y0, x1, y1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ping_to_the_east_paints_only_east_of_centre() {
        let mut im = SweepImage::new(101, 10.0);
        im.take_dirty();
        im.paint(90.0, 4.0, 0.1, &[200; 100]);
        let (x0, _, x1, _) = im.take_dirty().expect("dirty");
        assert!(x0 >= 49 && x1 == 101, "{x0} {x1}");
        assert_eq!(im.pixels[50 * 101 + 90], 200, "on the beam axis east");
        assert_eq!(im.pixels[50 * 101 + 10], 0, "nothing west");
        assert_eq!(im.pixels[10 * 101 + 50], 0, "nothing north");
    }

    #[test]
    fn range_maps_to_the_right_bin() {
        let mut im = SweepImage::new(201, 10.0);
        let mut bins = vec![0u8; 100];
        bins[50] = 255; // 5.0–5.1 m
        im.paint(0.0, 2.0, 0.1, &bins);
        // North of the centre (row 100) at 5.05 m: 10 px per metre → row 100 − 50.5.
        assert_eq!(im.pixels[49 * 201 + 100], 255);
        assert_eq!(im.pixels[60 * 201 + 100], 0);
    }
}
