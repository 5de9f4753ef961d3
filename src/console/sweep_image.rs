//! The polar sweep as a north-up raster: each ping paints its wedge, and only the 32-pixel tiles
//! it touched are uploaded again (a thin diagonal wedge touches a fraction of its bounding box,
//! and consecutive wedges share most of their tiles), so the texture upload per frame is small.

/// Side of a dirty-tracking tile (pixels).
const TILE: usize = 32;

/// A square raster of intensities centred on the sonar, north up.
#[derive(Debug, Clone)]
pub struct SweepImage {
    /// Side (pixels).
    pub size: usize,
    /// Range shown from the centre to the edge (m).
    pub range_m: f64,
    /// Intensities, row-major, row 0 at the north edge.
    pub pixels: Vec<u8>,
    /// Tiles changed since the last [`SweepImage::take_dirty`], row-major.
    dirty: Vec<bool>,
    /// Tiles per side.
    tiles: usize,
}

impl SweepImage {
    /// A blank image.
    pub fn new(size: usize, range_m: f64) -> Self {
        let tiles = size.div_ceil(TILE);
        Self {
            size,
            range_m: range_m.max(0.1),
            pixels: vec![0; size * size],
            dirty: vec![true; tiles * tiles],
            tiles,
        }
    }

    /// Clears to black (e.g. after a seek or a new range).
    pub fn clear(&mut self, range_m: f64) {
        self.range_m = range_m.max(0.1);
        self.pixels.iter_mut().for_each(|p| *p = 0);
        self.dirty.iter_mut().for_each(|d| *d = true);
    }

    /// The pixel rectangles (x0, y0, x1, y1) changed since the last call: in each row of tiles,
    /// one rectangle per run of changed tiles (the whole image after a clear).
    pub fn take_dirty(&mut self) -> Vec<(usize, usize, usize, usize)> {
        if self.dirty.iter().all(|&d| d) {
            self.dirty.iter_mut().for_each(|d| *d = false);
            return vec![(0, 0, self.size, self.size)];
        }
        let mut out = Vec::new();
        for ty in 0..self.tiles {
            let row = &mut self.dirty[ty * self.tiles..(ty + 1) * self.tiles];
            let mut tx = 0;
            while tx < self.tiles {
                if !row[tx] {
                    tx += 1;
                    continue;
                }
                let start = tx;
                while tx < self.tiles && row[tx] {
                    row[tx] = false;
                    tx += 1;
                }
                out.push((
                    start * TILE,
                    ty * TILE,
                    (tx * TILE).min(self.size),
                    ((ty + 1) * TILE).min(self.size),
                ));
            }
        }
        out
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
        let px_per_bin = bin_length_m * scale;
        let mut r = 0.7;
        while r <= r_max {
            let k = (r / px_per_bin) as usize;
            let Some(&v) = bins.get(k) else { break };
            // As many directions as the arc at this radius needs, taken evenly from the
            // precomputed ones (near the centre a few, at the edge all): planned 0.5 px apart,
            // so the rounding of the pick leaves them under a pixel apart, with no holes.
            let need = ((r * 2.0 * half / 0.5).ceil() as usize + 2).min(m);
            // Direction q is dirs[⌊q (m − 1) / (need − 1)⌋], stepped without a division.
            let den = (need - 1).max(1);
            let (whole, part) = ((m - 1) / den, (m - 1) % den);
            let (mut at, mut acc) = (0usize, 0usize);
            for _ in 0..need {
                let (s, co) = dirs[at.min(m - 1)];
                at += whole;
                acc += part;
                if acc >= den {
                    acc -= den;
                    at += 1;
                }
                let x = c + s * r;
                let y = c - co * r;
                if x < 0.0 || y < 0.0 || x >= n || y >= n {
                    continue;
                }
                let (xi, yi) = (x as usize, y as usize);
                self.pixels[yi * self.size + xi] = v;
                self.dirty[(yi / TILE) * self.tiles + xi / TILE] = true;
            }
            r += 0.7;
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
        // The tiles along the beam to the east: the centre's column of tiles to the edge.
        assert!(!d.is_empty());
        assert!(d.iter().all(|r| r.0 >= 32 && r.2 == 101), "{d:?}");
        assert!(im.take_dirty().is_empty(), "taken once");
        assert_eq!(im.pixels[50 * 101 + 90], 200, "on the beam axis east");
        assert_eq!(im.pixels[50 * 101 + 10], 0, "nothing west");
        assert_eq!(im.pixels[10 * 101 + 50], 0, "nothing north");
    }

    #[test]
    fn a_diagonal_wedge_uploads_far_less_than_its_bounding_box() {
        let mut im = SweepImage::new(768, 20.0);
        im.take_dirty();
        let bins = [100u8; 500];
        for k in 0..3 {
            im.paint(45.0 + 1.8 * f64::from(k), 1.8, 0.04, &bins);
        }
        let area: usize = im
            .take_dirty()
            .iter()
            .map(|r| (r.2 - r.0) * (r.3 - r.1))
            .sum();
        // Three wedges' bounding box is about 290 × 290 px.
        assert!(area < 290 * 290 / 2, "{area} px uploaded");
        // Every painted pixel lies in an uploaded rectangle.
        im.paint(200.0, 1.8, 0.04, &bins);
        let rects = im.take_dirty();
        for y in 0..768 {
            for x in 0..768 {
                if im.pixels[y * 768 + x] != 0 && x < 384 && y > 384 {
                    assert!(
                        rects
                            .iter()
                            .any(|r| x >= r.0 && x < r.2 && y >= r.1 && y < r.3),
                        "({x}, {y}) painted but not uploaded"
                    );
                }
            }
        }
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

    #[test]
    fn the_stepped_directions_are_the_divided_ones() {
        for m in [2usize, 3, 7, 100, 4096] {
            for need in 1..=m.min(300) {
                let den = (need - 1).max(1);
                let (whole, part) = ((m - 1) / den, (m - 1) % den);
                let (mut at, mut acc) = (0usize, 0usize);
                for q in 0..need {
                    assert_eq!(at.min(m - 1), q * (m - 1) / den, "m {m} need {need} q {q}");
                    at += whole;
                    acc += part;
                    if acc >= den {
                        acc -= den;
                        at += 1;
                    }
                }
            }
        }
    }
}
