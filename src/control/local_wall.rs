//! The followed wall where the vehicle is: the engine's target line is fitted over a whole
//! revolution, so on a bend it is a chord that lies off the wall beside the vehicle. A total
//! least-squares line through the wall points near the target line, from a little behind the
//! vehicle to a little ahead, gives the wall's distance and direction here.

use crate::geom::wrap180;

/// The line (ρ, α relative to the heading; m, deg) through the `points` (north, east offsets
/// from the sonar) that lie within `band_m` of the line (`rho_m`, `alpha_robot_deg`) and from
/// `behind_m` behind to `ahead_m` ahead of the vehicle; `None` with fewer than `min_points`
/// or when they span less than a metre along the line.
#[allow(clippy::too_many_arguments)]
pub fn local_line(
    points: &[[f64; 2]],
    heading_deg: f64,
    rho_m: f64,
    alpha_robot_deg: f64,
    band_m: f64,
    behind_m: f64,
    ahead_m: f64,
    min_points: usize,
) -> Option<(f64, f64)> {
    let (s, c) = heading_deg.to_radians().sin_cos();
    let (ns, nc) = alpha_robot_deg.to_radians().sin_cos();
    let mut sel: Vec<[f64; 2]> = Vec::new();
    for p in points {
        // Forward and right of the vehicle.
        let b = [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        let d = b[0] * nc + b[1] * ns - rho_m;
        if d.abs() <= band_m && b[0] >= -behind_m && b[0] <= ahead_m {
            sel.push(b);
        }
    }
    let (rho, alpha) = fit(&sel, min_points)?;
    // Once more on the points near that line: an echo off the wall does not pull it.
    let (ns, nc) = alpha.to_radians().sin_cos();
    sel.retain(|b| (b[0] * nc + b[1] * ns - rho).abs() <= 0.1);
    fit(&sel, min_points)
}

/// The total least-squares line (ρ, α in the vehicle's frame) through `sel` (forward, right).
fn fit(sel: &[[f64; 2]], min_points: usize) -> Option<(f64, f64)> {
    if sel.len() < min_points.max(2) {
        return None;
    }
    let n = sel.len() as f64;
    let mx = sel.iter().map(|b| b[0]).sum::<f64>() / n;
    let my = sel.iter().map(|b| b[1]).sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for b in sel {
        let (dx, dy) = (b[0] - mx, b[1] - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    // The direction of the most spread is the line's; its normal is a quarter turn on.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let spread = {
        let (ts, tc) = theta.sin_cos();
        let along: Vec<f64> = sel
            .iter()
            .map(|b| (b[0] - mx) * tc + (b[1] - my) * ts)
            .collect();
        let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    };
    if spread < 1.0 {
        return None;
    }
    let mut alpha = theta + std::f64::consts::FRAC_PI_2;
    let mut rho = mx * alpha.cos() + my * alpha.sin();
    if rho < 0.0 {
        rho = -rho;
        alpha += std::f64::consts::PI;
    }
    Some((rho, wrap180(alpha.to_degrees())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_points_of_a_curving_wall_beside_the_vehicle_give_its_local_tangent() {
        // Heading north; a wall curving to the left (west) on a circle of radius 6.5 m about
        // (0, -5.5): the vehicle sits 1 m inside it; the tangent beside is north–south.
        let pts: Vec<[f64; 2]> = (0..60)
            .map(|k| {
                let a = (-30.0 + k as f64).to_radians();
                [6.5 * a.sin(), -5.5 + 6.5 * a.cos()]
            })
            .collect();
        // The chord of the revolution (0.8 m, normal 80° right) is off; the local line is not:
        // fitted over 2.5 m of the arc it lies inside the wall beside by the arc's sagitta
        // there, x²/2R averaged (about 4 cm), and parallel to it.
        let (rho, alpha) = local_line(&pts, 0.0, 0.8, 80.0, 0.5, 1.0, 1.5, 8).expect("line");
        assert!((rho - 0.965).abs() < 0.02, "{rho}");
        assert!((alpha - 90.0).abs() < 3.0, "{alpha}");
    }

    #[test]
    fn too_few_points_or_too_short_a_stretch_gives_nothing() {
        let pts = [[0.0, 1.0], [0.1, 1.0], [0.2, 1.0]];
        assert_eq!(local_line(&pts, 0.0, 1.0, 90.0, 0.5, 1.0, 1.5, 8), None);
        let many: Vec<[f64; 2]> = (0..20).map(|k| [k as f64 * 0.02, 1.0]).collect();
        assert_eq!(local_line(&many, 0.0, 1.0, 90.0, 0.5, 1.0, 1.5, 8), None);
    }
}
