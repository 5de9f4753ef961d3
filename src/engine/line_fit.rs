//! Line fitting primitives of section 5: the Arras/Siegwart polar least squares (eqs. 3–4) and an
//! orthogonal least squares in north/east coordinates. Both return the line in the crate's (ρ, α)
//! convention: points with n·cos α + e·sin α = ρ, ρ ≥ 0, α ∈ [0°, 360°).

use nalgebra::{Matrix2, SymmetricEigen};

use super::params::FitMethod;
use crate::geom::wrap360;

/// A wall point in both polar and Cartesian form (relative to the sonar, global frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarPoint {
    /// Range r (m).
    pub range_m: f64,
    /// Global bearing θ (rad, clockwise from north).
    pub bearing_rad: f64,
    /// North n = r cos θ (m).
    pub north: f64,
    /// East e = r sin θ (m).
    pub east: f64,
}

impl PolarPoint {
    /// A point from range and compass bearing in degrees.
    pub fn from_range_bearing(range_m: f64, bearing_deg: f64) -> Self {
        let t = bearing_deg.to_radians();
        let (s, c) = t.sin_cos();
        Self {
            range_m,
            bearing_rad: t,
            north: range_m * c,
            east: range_m * s,
        }
    }
}

/// A line in Hessian normal form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Perpendicular distance from the sonar (m, ≥ 0).
    pub rho_m: f64,
    /// Compass bearing of the perpendicular foot (deg, [0, 360)).
    pub alpha_deg: f64,
}

impl Line {
    /// Builds a normalised line from any signed ρ and any angle (radians).
    pub fn from_signed(rho: f64, alpha_rad: f64) -> Self {
        let (rho, a) = if rho < 0.0 {
            (-rho, alpha_rad + std::f64::consts::PI)
        } else {
            (rho, alpha_rad)
        };
        Self {
            rho_m: rho,
            alpha_deg: wrap360(a.to_degrees()),
        }
    }

    /// Signed perpendicular distance of a point from the line (positive beyond it).
    pub fn signed_distance(&self, north: f64, east: f64) -> f64 {
        let (s, c) = self.alpha_deg.to_radians().sin_cos();
        north * c + east * s - self.rho_m
    }

    /// (cos α, sin α), for evaluating many points against one line without trigonometry.
    pub fn normal(&self) -> (f64, f64) {
        let (s, c) = self.alpha_deg.to_radians().sin_cos();
        (c, s)
    }

    /// Range at which a beam at bearing θ meets the line, eq. 2 r = ρ / cos(θ − α); `None` when
    /// the beam points away from the line or runs within `min_cos` of parallel to it.
    pub fn predicted_range(&self, bearing_rad: f64, min_cos: f64) -> Option<f64> {
        let c = (bearing_rad - self.alpha_deg.to_radians()).cos();
        if c > min_cos {
            Some(self.rho_m / c)
        } else {
            None
        }
    }
}

/// Fits a line with the chosen method; `None` for fewer than two points or a degenerate set
/// (all points coincide).
pub fn fit(method: FitMethod, points: &[PolarPoint]) -> Option<Line> {
    match method {
        FitMethod::Polar => fit_polar(points),
        FitMethod::Xy => fit_xy(points),
    }
}

/// Arras/Siegwart polar least squares with unit weights, eqs. 3–4 of the paper.
///
/// Eq. 3's double sums factor exactly: ΣᵢΣⱼ ρᵢρⱼ cos αᵢ sin αⱼ = (Σ ρ cos α)(Σ ρ sin α) and
/// ΣᵢΣⱼ ρᵢρⱼ cos(αᵢ + αⱼ) = (Σ ρ cos α)² − (Σ ρ sin α)², so the fit is O(n); and since
/// ρ cos α = n, ρ sin α = e, ρ² sin 2α = 2ne and ρ² cos 2α = n² − e², every sum is one of the
/// point's own coordinates, with no trigonometry per point. The half-angle of eq. 3 is the
/// direction of the points' principal axis; the normal is a quarter turn from it, and eq. 4
/// (ρ = Σ ρᵢ cos(αᵢ − α)/‖w‖ = (cos α Σn + sin α Σe)/‖w‖) then gives ρ; a negative ρ flips α.
pub fn fit_polar(points: &[PolarPoint]) -> Option<Line> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let w = n as f64;
    // Σ ρ² sin 2α, Σ ρ² cos 2α, Σ ρ cos α, Σ ρ sin α, Σ ρ².
    let (mut s_sin2, mut s_cos2, mut s_c, mut s_s, mut s_r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let (x, y) = (p.north, p.east);
        s_sin2 += 2.0 * x * y;
        s_cos2 += x * x - y * y;
        s_c += x;
        s_s += y;
        s_r2 += x * x + y * y;
    }
    // Total scatter about the centroid; (almost) none means the points coincide.
    let spread = s_r2 - (s_c * s_c + s_s * s_s) / w;
    if spread.is_nan() || spread <= 1e-12 * s_r2.max(1e-12) {
        return None;
    }
    let num = s_sin2 - 2.0 / w * s_c * s_s;
    let den = s_cos2 - 1.0 / w * (s_c * s_c - s_s * s_s);
    let alpha = 0.5 * num.atan2(den) + std::f64::consts::FRAC_PI_2;
    let (sa, ca) = alpha.sin_cos();
    let rho = (ca * s_c + sa * s_s) / w;
    Some(Line::from_signed(rho, alpha))
}

/// Weighted least squares (Siegwart's eqs. 3–4 with their weights; the orthogonal fit with a
/// weighted centroid and scatter): `weights[i]` is point i's weight (> 0). `None` as [`fit`].
pub fn fit_weighted(method: FitMethod, points: &[PolarPoint], weights: &[f64]) -> Option<Line> {
    if points.len() < 2 || weights.len() != points.len() {
        return None;
    }
    let w: f64 = weights.iter().sum();
    if !(w.is_finite() && w > 0.0) {
        return None;
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    for (p, &k) in points.iter().zip(weights) {
        sx += k * p.north;
        sy += k * p.east;
    }
    let (mx, my) = (sx / w, sy / w);
    let (mut sxx, mut syy, mut sxy, mut r2) = (0.0, 0.0, 0.0, 0.0);
    for (p, &k) in points.iter().zip(weights) {
        let (dx, dy) = (p.north - mx, p.east - my);
        sxx += k * dx * dx;
        syy += k * dy * dy;
        sxy += k * dx * dy;
        r2 += k * p.range_m * p.range_m;
    }
    if (sxx + syy).is_nan() || sxx + syy <= 1e-12 * r2.max(1e-12) {
        return None;
    }
    let alpha = match method {
        // The weighted polar solution: half the angle of the weighted scatter, a quarter turn.
        FitMethod::Polar => 0.5 * (2.0 * sxy).atan2(sxx - syy) + std::f64::consts::FRAC_PI_2,
        FitMethod::Xy => {
            let eig = SymmetricEigen::new(Matrix2::new(sxx, sxy, sxy, syy));
            let i = usize::from(eig.eigenvalues[0] > eig.eigenvalues[1]);
            let n = eig.eigenvectors.column(i);
            n[1].atan2(n[0])
        }
    };
    let (sa, ca) = alpha.sin_cos();
    Some(Line::from_signed(ca * mx + sa * my, alpha))
}

/// Orthogonal (total) least squares in north/east coordinates: the normal is the eigenvector of
/// the points' 2×2 scatter matrix with the smallest eigenvalue. Unlike y = mx + c it treats
/// every wall direction alike, so a wall running north–south does not break it.
pub fn fit_xy(points: &[PolarPoint]) -> Option<Line> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let w = n as f64;
    let mn = points.iter().map(|p| p.north).sum::<f64>() / w;
    let me = points.iter().map(|p| p.east).sum::<f64>() / w;
    let (mut snn, mut see, mut sne) = (0.0, 0.0, 0.0);
    for p in points {
        let (dn, de) = (p.north - mn, p.east - me);
        snn += dn * dn;
        see += de * de;
        sne += dn * de;
    }
    let scale = points.iter().map(|p| p.range_m * p.range_m).sum::<f64>();
    if (snn + see).is_nan() || snn + see <= 1e-12 * scale.max(1e-12) {
        return None;
    }
    let eig = SymmetricEigen::new(Matrix2::new(snn, sne, sne, see));
    let i = if eig.eigenvalues[0] <= eig.eigenvalues[1] {
        0
    } else {
        1
    };
    let normal = eig.eigenvectors.column(i);
    let (cn, ce) = (normal[0], normal[1]);
    let alpha = ce.atan2(cn);
    let rho = mn * cn + me * ce;
    Some(Line::from_signed(rho, alpha))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_fits_equal_plain_fits_with_equal_weights_and_follow_heavy_points() {
        let pts = exact_points(3.0, 40.0, &[10.0, 20.0, 30.0, 45.0, 60.0]);
        let ones = vec![1.0; pts.len()];
        for m in [FitMethod::Polar, FitMethod::Xy] {
            let (a, b) = (
                fit(m, &pts).expect("fit"),
                fit_weighted(m, &pts, &ones).expect("fit"),
            );
            assert!(
                (a.rho_m - b.rho_m).abs() < 1e-9
                    && crate::geom::bearing_diff(a.alpha_deg, b.alpha_deg) < 1e-7
            );
        }
        // A stray point with a tiny weight barely moves the line.
        let mut bent = pts.clone();
        bent.push(PolarPoint::from_range_bearing(2.0, 35.0));
        let mut w = ones.clone();
        w.push(1e-6);
        let l = fit_weighted(FitMethod::Polar, &bent, &w).expect("fit");
        assert!((l.rho_m - 3.0).abs() < 1e-5 && (l.alpha_deg - 40.0).abs() < 1e-4);
        assert!(fit_weighted(FitMethod::Polar, &pts, &[1.0]).is_none());
    }

    /// Exact points of the line (ρ, α) seen at the given bearings, by eq. 2.
    pub(crate) fn exact_points(rho: f64, alpha_deg: f64, bearings: &[f64]) -> Vec<PolarPoint> {
        bearings
            .iter()
            .map(|&b| PolarPoint::from_range_bearing(rho / (b - alpha_deg).to_radians().cos(), b))
            .collect()
    }

    fn assert_line(l: Line, rho: f64, alpha: f64, tol: f64) {
        assert!((l.rho_m - rho).abs() < tol, "rho {} vs {}", l.rho_m, rho);
        let da = crate::geom::bearing_diff(l.alpha_deg, alpha);
        assert!(da < tol, "alpha {} vs {}", l.alpha_deg, alpha);
    }

    #[test]
    fn polar_fit_recovers_exact_lines() {
        for &(rho, alpha) in &[
            (2.0, 30.0),
            (5.5, 0.0),
            (1.2, 90.0),
            (3.0, 181.0),
            (0.7, 359.5),
            (4.0, 270.0),
        ] {
            let bearings: Vec<f64> = (-3..=3).map(|i| alpha + 10.0 + 2.0 * i as f64).collect();
            let pts = exact_points(rho, alpha, &bearings);
            assert_line(fit_polar(&pts).expect("fit"), rho, alpha, 1e-9);
        }
    }

    #[test]
    fn xy_fit_recovers_exact_lines_including_north_south_walls() {
        for &(rho, alpha) in &[
            (2.0, 30.0),
            (5.5, 0.0),
            (1.2, 90.0),
            (3.0, 180.0),
            (0.7, 359.5),
        ] {
            let bearings: Vec<f64> = (-3..=3).map(|i| alpha - 20.0 + 3.0 * i as f64).collect();
            let pts = exact_points(rho, alpha, &bearings);
            assert_line(fit_xy(&pts).expect("fit"), rho, alpha, 1e-9);
        }
    }

    #[test]
    fn hand_computed_three_points() {
        // Points (n, e) = (1, -1), (1, 0), (1, 1): the line n = 1, ρ = 1, α = 0°.
        let pts: Vec<PolarPoint> = [(1.0f64, -1.0f64), (1.0, 0.0), (1.0, 1.0)]
            .iter()
            .map(|&(n, e)| PolarPoint::from_range_bearing(n.hypot(e), e.atan2(n).to_degrees()))
            .collect();
        assert_line(fit_polar(&pts).expect("polar"), 1.0, 0.0, 1e-12);
        assert_line(fit_xy(&pts).expect("xy"), 1.0, 0.0, 1e-12);
        // Points (0, 2), (2, 0): the line n + e = 2, ρ = √2, α = 45°.
        let pts = vec![
            PolarPoint::from_range_bearing(2.0, 90.0),
            PolarPoint::from_range_bearing(2.0, 0.0),
        ];
        assert_line(fit_polar(&pts).expect("polar"), 2f64.sqrt(), 45.0, 1e-12);
    }

    #[test]
    fn degenerate_inputs_give_none() {
        assert!(fit_polar(&[]).is_none());
        let p = PolarPoint::from_range_bearing(2.0, 10.0);
        assert!(fit_polar(&[p]).is_none());
        assert!(fit_xy(&[p, p, p]).is_none());
        assert!(fit_polar(&[p, p, p]).is_none());
    }

    #[test]
    fn predicted_range_is_eq2() {
        let l = Line {
            rho_m: 2.0,
            alpha_deg: 30.0,
        };
        let r = l.predicted_range(90f64.to_radians(), 0.1).expect("hits");
        assert!((r - 4.0).abs() < 1e-12); // cos 60° = 0.5
        assert!(l.predicted_range(200f64.to_radians(), 0.1).is_none());
        assert!((l.signed_distance(r * 0.0, 4.0) - 0.0).abs() < 1e-12);
    }
}
