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
    /// Pixel rectangles changed since the last [`SweepImage::take_dirty`]: (x0, y0, x1, y1).
    dirty: Vec<(usize, usize, usize, usize)>,
}

impl SweepImage {
    /// A blank image.
    pub fn new(size: usize, range_m: f64) -> Self {
        Self {
            size,
            range_m: range_m.max(0.1),
            pixels: vec![0; size * size],
            dirty: vec![(0, 0, size, size)],
        }
    }

    /// Clears to black (e.g. after a seek or a new range).
    pub fn clear(&mut self, range_m: f64) {
        self.range_m = range_m.max(0.1);
        self.pixels.iter_mut().for_each(|p| *p = 0);
        self.dirty = vec![(0, 0, self.size, self.size)];
    }

    /// The rectangles changed since the last call: one per painted wedge (each small, so
    /// uploading them is cheap), or their union once there are many.
    pub fn take_dirty(&mut self) -> Vec<(usize, usize, usize, usize)> {
        std::mem::take(&mut self.dirty)
    }

    fn mark(&mut self, x0: usize, y0: usize, x1: usize, y1: usize) {
        if self.dirty.len() >= 32 {
            let u = self.dirty.iter().fold((x0, y0, x1, y1), |(a, b, c, d), r| {
                (a.min(r.0), b.min(r.1), c.max(r.2), d.max(r.3))
            });
            self.dirty = vec![u];
        } else {
            self.dirty.push((x0, y0, x1, y1));
        }
    }

    /// Paints one ping: the wedge `bearing ± width/2` (deg, compass) out to the image edge.
    /// Samples the wedge in polar steps of 0.7 pixel (radially and across), so the work is
    /// proportional to the wedge's area, with no holes at any range.
    pub fn paint(&mut self, bearing_deg: f64, width_deg: f64, bin_length_m: f64, bins: &[u8]) {
        if bins.is_empty()
            || bin_length_m.is_nan()
            || bin_length_m <= 0.0
            || !bearing_deg.is_finite()
            || !width_deg.is_finite()
        {
            return;
        }
        let n = self.size as f64;
        let c = n / 2.0;
        let scale = c / self.range_m; // pixels per metre
        let r_max = (bins.len() as f64 * bin_length_m).min(self.range_m) * scale;
        let half = (width_deg.clamp(0.05, 30.0) / 2.0 + 0.05).to_radians();
        let b = bearing_deg.to_radians();
        let m = ((r_max * 2.0 * half / 0.7).ceil() as usize + 2).min(4096);
        let dirs: Vec<(f64, f64)> = (0..m)
            .map(|j| {
                let t = b - half + 2.0 * half * j as f64 / (m - 1) as f64;
                let (s, co) = t.sin_cos();
                (s, co)
            })
            .collect();
        let (mut x0, mut y0, mut x1, mut y1) = (self.size, self.size, 0usize, 0usize);
        let px_per_bin = bin_length_m * scale;
        let mut r = 0.7;
        while r <= r_max {
            let k = (r / px_per_bin) as usize;
            let Some(&v) = bins.get(k) else { break };
            for &(s, co) in &dirs {
                let x = c + s * r;
                let y = c - co * r;
                if x < 0.0 || y < 0.0 || x >= n || y >= n {
                    continue;
                }
                let (xi, yi) = (x as usize, y as usize);
                self.pixels[yi * self.size + xi] = v;
                x0 = x0.min(xi);
                y0 = y0.min(yi);
                x1 = x1.max(xi + 1);
                y1 = y1.max(yi + 1);
            }
            r += 0.7;
        }
        if x1 > x0 && y1 > y0 {
            self.mark(x0, y0, x1, y1);
        }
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
        let d = im.take_dirty();
        assert_eq!(d.len(), 1);
        let (x0, _, x1, _) = d[0];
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
