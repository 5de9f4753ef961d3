//! Stage 4 — outlier rejection of window fits (end of section 5): each wall point is predicted
//! on its own bearing by eq. 2, the error is measured in north/east coordinates, and the fit is
//! reset when one point's error or the mean squared error is too large.

use super::line_fit::{Line, PolarPoint};
use super::params::OutlierParams;

/// Why a window fit was dropped; kept so the console can show it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum RejectReason {
    /// A beam meets the line too obliquely for eq. 2 to predict a point.
    Grazing {
        /// Buffer entry of the offending point.
        entry: usize,
        /// Angle between beam and line normal (deg).
        incidence_deg: f64,
    },
    /// One point lies too far from its predicted point.
    PointError {
        /// Buffer entry of the worst point.
        entry: usize,
        /// Its error (m).
        error_m: f64,
    },
    /// The mean squared error of the window is too large.
    MeanSquaredError {
        /// Mean squared error (m²).
        mse_m2: f64,
    },
    /// One point carries too large a share of the squared error.
    ErrorShare {
        /// Buffer entry of the worst point.
        entry: usize,
        /// Its share of the total squared error (0–1).
        share: f64,
    },
}

/// Outcome of the outlier check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// `None` when the fit is accepted.
    pub rejected: Option<RejectReason>,
    /// Mean squared point error (m²); infinite when a point could not be predicted.
    pub mse_m2: f64,
    /// Largest point error (m).
    pub max_error_m: f64,
}

/// The beam of a point taken from `from` (where the vehicle was, relative to the frame's
/// origin): cos of its incidence on the line and the line's distance along the normal from
/// there, so that eq. 2 predicts along the beam the point was measured on. From the origin,
/// exactly the paper's terms.
fn beam_terms(
    pt: &PolarPoint,
    from: [f64; 2],
    line: &Line,
    (ca, sa): (f64, f64),
) -> (f64, f64, f64) {
    if from == [0.0; 2] {
        // cos(θ − α) = (n cos α + e sin α) / r: eq. 2 without trigonometry per point.
        let cos_inc = if pt.range_m > 0.0 {
            (pt.north * ca + pt.east * sa) / pt.range_m
        } else {
            0.0
        };
        return (cos_inc, line.rho_m, pt.range_m);
    }
    let (qn, qe) = (pt.north - from[0], pt.east - from[1]);
    let r = qn.hypot(qe);
    let mut cos_inc = if r > 0.0 {
        (qn * ca + qe * sa) / r
    } else {
        0.0
    };
    let mut rho = line.rho_m - (from[0] * ca + from[1] * sa);
    if rho < 0.0 {
        (rho, cos_inc) = (-rho, -cos_inc);
    }
    (cos_inc, rho, r)
}

/// Applies the paper's rule to a fitted line and the points it was fitted to; `from[i]` is
/// where the vehicle was when `points[i]` was taken (relative to the frame's origin; zero when
/// it did not move) and `entries[i]` its buffer entry, used only to name the culprit.
pub fn assess(
    line: &Line,
    points: &[PolarPoint],
    from: &[[f64; 2]],
    entries: &[usize],
    p: &OutlierParams,
) -> Assessment {
    let min_cos = p.max_incidence_deg.to_radians().cos();
    let normal = line.normal();
    let mut sum_sq = 0.0;
    let (mut worst, mut worst_err) = (0usize, 0.0f64);
    for (i, pt) in points.iter().enumerate() {
        let at = from.get(i).copied().unwrap_or([0.0; 2]);
        let (cos_inc, rho, range_m) = beam_terms(pt, at, line, normal);
        if cos_inc <= min_cos {
            let inc = cos_inc.clamp(-1.0, 1.0).acos();
            return Assessment {
                rejected: Some(RejectReason::Grazing {
                    entry: entries.get(i).copied().unwrap_or(i),
                    incidence_deg: inc.to_degrees(),
                }),
                mse_m2: f64::INFINITY,
                max_error_m: f64::INFINITY,
            };
        }
        let pred = rho / cos_inc;
        // Measured and predicted points share a beam, so their XY distance is |r − r̂|.
        let err = (range_m - pred).abs();
        sum_sq += err * err;
        if err > worst_err {
            worst_err = err;
            worst = i;
        }
    }
    let n = points.len().max(1) as f64;
    let mse = sum_sq / n;
    let entry = entries.get(worst).copied().unwrap_or(worst);
    let rejected = if worst_err > p.max_point_error_m {
        Some(RejectReason::PointError {
            entry,
            error_m: worst_err,
        })
    } else if mse > p.max_mse_m2 {
        Some(RejectReason::MeanSquaredError { mse_m2: mse })
    } else {
        match p.max_error_share {
            Some(limit) if mse > p.max_mse_m2 / 4.0 && worst_err * worst_err / sum_sq > limit => {
                Some(RejectReason::ErrorShare {
                    entry,
                    share: worst_err * worst_err / sum_sq,
                })
            }
            _ => None,
        }
    };
    Assessment {
        rejected,
        mse_m2: mse,
        max_error_m: worst_err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the beam at bearing 0 (north) at these ranges, seen from the origin: against
    /// the line ρ = 1, α = 0 each point's eq. 2 error is exactly its range − 1 (cos = 1).
    fn on_the_normal(ranges: &[f64]) -> Vec<PolarPoint> {
        ranges
            .iter()
            .map(|&r| PolarPoint {
                range_m: r,
                bearing_rad: 0.0,
                north: r,
                east: 0.0,
            })
            .collect()
    }

    fn judge(ranges: &[f64], p: &OutlierParams) -> Option<RejectReason> {
        let line = Line {
            rho_m: 1.0,
            alpha_deg: 0.0,
        };
        let pts = on_the_normal(ranges);
        let from = vec![[0.0; 2]; pts.len()];
        let entries: Vec<usize> = (0..pts.len()).collect();
        assess(&line, &pts, &from, &entries, p).rejected
    }

    #[test]
    fn each_gate_of_eq_2_holds_its_bound_itself() {
        let open = OutlierParams {
            max_point_error_m: 10.0,
            max_mse_m2: 10.0,
            max_error_share: None,
            max_incidence_deg: 89.0,
        };
        // One point 0.5 m off: a point error of exactly the bound passes, a hair under fails.
        let far = [1.0, 1.0, 1.5];
        let at = |e: f64| OutlierParams {
            max_point_error_m: e,
            ..open
        };
        assert_eq!(judge(&far, &at(0.5)), None);
        assert!(matches!(
            judge(&far, &at(0.499_999)),
            Some(RejectReason::PointError { entry: 2, .. })
        ));
        // Two points 0.5 m off: a mean squared error of exactly 0.25 m² passes.
        let spread = [1.5, 1.5];
        let mse = |m: f64| OutlierParams {
            max_mse_m2: m,
            ..open
        };
        assert_eq!(judge(&spread, &mse(0.25)), None);
        assert!(matches!(
            judge(&spread, &mse(0.249_999)),
            Some(RejectReason::MeanSquaredError { .. })
        ));
        // Errors 0.5, 0.5, 0, 0: MSE 0.125, the worst point's share exactly 0.5. The share rule
        // applies only above a quarter of max MSE (0.125 is not above 0.5 / 4), and a share
        // of exactly the limit passes.
        let two = [1.5, 1.5, 1.0, 1.0];
        let share = |m: f64, limit: f64| OutlierParams {
            max_mse_m2: m,
            max_error_share: Some(limit),
            ..open
        };
        assert_eq!(judge(&two, &share(0.5, 0.3)), None, "MSE not above max / 4");
        assert_eq!(
            judge(&two, &share(0.499_9, 0.5)),
            None,
            "a share of the limit"
        );
        // Refused above it, naming the first worst point and its share, 0.25 / 0.5.
        match judge(&two, &share(0.499_9, 0.499_9)) {
            Some(RejectReason::ErrorShare { entry, share }) => {
                assert_eq!(entry, 0);
                assert!((share - 0.5).abs() < 1e-9, "{share}");
            }
            other => panic!("expected the share rule, got {other:?}"),
        }
        // A beam exactly at the incidence limit is grazing (the limit itself is refused).
        let min_cos = 60f64.to_radians().cos();
        let graze = OutlierParams {
            max_incidence_deg: 60.0,
            ..open
        };
        let line = Line {
            rho_m: min_cos,
            alpha_deg: 0.0,
        };
        let at_limit = [PolarPoint {
            range_m: 1.0,
            bearing_rad: 60f64.to_radians(),
            north: min_cos,
            east: (1.0 - min_cos * min_cos).sqrt(),
        }];
        let r = assess(&line, &at_limit, &[[0.0; 2]], &[0], &graze).rejected;
        assert!(matches!(r, Some(RejectReason::Grazing { .. })), "{r:?}");
        let inside = [PolarPoint {
            north: min_cos + 1e-9,
            ..at_limit[0]
        }];
        let r = assess(&line, &inside, &[[0.0; 2]], &[0], &graze).rejected;
        assert!(!matches!(r, Some(RejectReason::Grazing { .. })), "{r:?}");
    }

    fn pts(ranges: &[f64], bearings: &[f64]) -> Vec<PolarPoint> {
        ranges
            .iter()
            .zip(bearings)
            .map(|(&r, &b)| PolarPoint::from_range_bearing(r, b))
            .collect()
    }

    #[test]
    fn clean_points_are_accepted_with_zero_error() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let b = [-10.0, 0.0, 10.0];
        let r: Vec<f64> = b.iter().map(|x: &f64| 2.0 / x.to_radians().cos()).collect();
        let a = assess(
            &line,
            &pts(&r, &b),
            &[],
            &[0, 1, 2],
            &OutlierParams::default(),
        );
        assert_eq!(a.rejected, None);
        assert!(a.mse_m2 < 1e-24);
    }

    #[test]
    fn eq_2_predicts_along_each_beam_for_a_wall_facing_north_east() {
        // A wall with its normal at 60° (north and east terms both count), 3 m away. Beams at
        // 30°, 60° and 90° meet it at 3 / cos(θ − 60°); the beam at 45° reads 0.3 m short.
        let line = Line {
            rho_m: 3.0,
            alpha_deg: 60.0,
        };
        let on = |b: f64| 3.0 / (b - 60.0_f64).to_radians().cos();
        let b = [30.0, 45.0, 60.0, 90.0];
        let r = [on(30.0), on(45.0) - 0.3, on(60.0), on(90.0)];
        let a = assess(
            &line,
            &pts(&r, &b),
            &[],
            &[0, 1, 2, 3],
            &OutlierParams::default(),
        );
        match a.rejected {
            Some(RejectReason::PointError { entry, error_m }) => {
                assert_eq!(entry, 1);
                assert!((error_m - 0.3).abs() < 1e-9, "{error_m}");
            }
            other => panic!("expected the 45° point, got {other:?}"),
        }
        assert!((a.mse_m2 - 0.09 / 4.0).abs() < 1e-9, "{}", a.mse_m2);
        // The same wall seen from a vehicle moved to (1.0 N, 0.5 E): it is
        // 3 − (1.0 cos 60° + 0.5 sin 60°) away along the normal, and each beam from there meets it
        // at that over cos(θ − 60°).
        let from = [1.0, 0.5];
        let d = 3.0 - (0.5 + 0.5 * 60.0_f64.to_radians().sin());
        let taken: Vec<PolarPoint> = [20.0, 60.0, 100.0]
            .iter()
            .map(|&b: &f64| {
                let range = d / (b - 60.0).to_radians().cos();
                let (n, e) = (
                    from[0] + range * b.to_radians().cos(),
                    from[1] + range * b.to_radians().sin(),
                );
                PolarPoint::from_range_bearing(n.hypot(e), e.atan2(n).to_degrees())
            })
            .collect();
        let a = assess(
            &line,
            &taken,
            &[from; 3],
            &[0, 1, 2],
            &OutlierParams::default(),
        );
        assert_eq!(a.rejected, None);
        assert!(a.max_error_m < 1e-9, "{}", a.max_error_m);
    }

    #[test]
    fn the_error_is_measured_along_the_beam_from_where_the_vehicle_was() {
        // The wall north = 2 (ρ 2, α 0); a point 10 cm beyond it at (2.1 N, 1.0 E), measured
        // from a vehicle at (0, 1.0): its beam runs due north and meets the wall at 2.0, so
        // the error is 0.10 m (from the origin it would be 0.111 m, along a slanting beam).
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let at =
            |n: f64, e: f64| PolarPoint::from_range_bearing(n.hypot(e), e.atan2(n).to_degrees());
        let pts = [at(2.0, 0.8), at(2.1, 1.0), at(2.0, 1.2)];
        let from = [[0.0, 1.0]; 3];
        let a = assess(&line, &pts, &from, &[0, 1, 2], &OutlierParams::default());
        assert!((a.max_error_m - 0.1).abs() < 1e-9, "{}", a.max_error_m);
        // From the origin, the same points: the slanting beam's 0.111 m.
        let a = assess(&line, &pts, &[], &[0, 1, 2], &OutlierParams::default());
        let slant = 2.1f64.hypot(1.0) * (1.0 - 2.0 / 2.1);
        assert!((a.max_error_m - slant).abs() < 1e-9, "{}", a.max_error_m);
    }

    #[test]
    fn a_vehicle_beyond_the_wall_s_line_sees_it_from_the_other_side() {
        // The wall north = 2 (ρ 2, α 0) seen from (3 N, 0 E), north of it: along the normal
        // it is 1 m away on the far side; points on it are predicted exactly.
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let at =
            |e: f64| PolarPoint::from_range_bearing(2.0f64.hypot(e), e.atan2(2.0).to_degrees());
        let pts = [at(-0.3), at(0.0), at(0.3)];
        let a = assess(
            &line,
            &pts,
            &[[3.0, 0.0]; 3],
            &[0, 1, 2],
            &OutlierParams::default(),
        );
        assert_eq!(a.rejected, None, "{a:?}");
        assert!(a.max_error_m < 1e-9, "{}", a.max_error_m);
    }

    #[test]
    fn a_grazing_beam_is_named_with_its_incidence_and_ties_name_the_first_point() {
        // The wall north = 2 met 85° from its normal (beyond the 80° limit).
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let r = 2.0 / 85f64.to_radians().cos();
        let a = assess(
            &line,
            &[PolarPoint::from_range_bearing(r, 85.0)],
            &[],
            &[4],
            &OutlierParams::default(),
        );
        match a.rejected {
            Some(RejectReason::Grazing {
                entry,
                incidence_deg,
            }) => {
                assert_eq!(entry, 4);
                assert!((incidence_deg - 85.0).abs() < 1e-6, "{incidence_deg}");
            }
            other => panic!("expected a grazing beam, got {other:?}"),
        }
        // Two points 0.2 m short along their beams (past the 0.15 m limit): the first is named.
        let short = |b: f64| {
            let r = 2.0 / b.to_radians().cos() - 0.2;
            PolarPoint::from_range_bearing(r, b)
        };
        let a = assess(
            &line,
            &[short(-10.0), short(0.0), short(10.0)],
            &[],
            &[7, 8, 9],
            &OutlierParams::default(),
        );
        match a.rejected {
            Some(RejectReason::PointError { entry, error_m }) => {
                assert_eq!(entry, 7, "the first of equal errors");
                assert!((error_m - 0.2).abs() < 1e-9, "{error_m}");
            }
            other => panic!("expected a point error, got {other:?}"),
        }
    }

    #[test]
    fn a_point_at_the_sonar_cannot_be_predicted() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let p = OutlierParams::default();
        let on =
            |e: f64| PolarPoint::from_range_bearing(2.0f64.hypot(e), e.atan2(2.0).to_degrees());
        // At the frame's origin, the vehicle never moved.
        let pts = [on(-0.2), PolarPoint::from_range_bearing(0.0, 0.0), on(0.2)];
        let a = assess(&line, &pts, &[], &[0, 1, 2], &p);
        assert!(
            matches!(a.rejected, Some(RejectReason::Grazing { entry: 1, .. })),
            "{a:?}"
        );
        // At the vehicle, which moved to (0.5, 0).
        let moved = [on(-0.2), PolarPoint::from_range_bearing(0.5, 0.0), on(0.2)];
        let a = assess(&line, &moved, &[[0.5, 0.0]; 3], &[0, 1, 2], &p);
        assert!(
            matches!(a.rejected, Some(RejectReason::Grazing { entry: 1, .. })),
            "{a:?}"
        );
    }

    #[test]
    fn one_far_point_is_named() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        // Hand values: errors 0, 0.3, 0 → PointError 0.3 at entry 11.
        let a = assess(
            &line,
            &pts(&[2.0, 1.7, 2.0], &[0.0, 0.0, 0.0]),
            &[],
            &[10, 11, 12],
            &OutlierParams::default(),
        );
        match a.rejected {
            Some(RejectReason::PointError { entry, error_m }) => {
                assert_eq!(entry, 11);
                assert!((error_m - 0.3).abs() < 1e-12);
            }
            other => panic!("expected PointError, got {other:?}"),
        }
        assert!((a.mse_m2 - 0.03).abs() < 1e-12);
    }

    #[test]
    fn spread_errors_trip_the_mean_squared_rule() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        // Errors ±0.1 everywhere: max 0.1 < 0.15 but mse 0.01 > 0.004.
        let a = assess(
            &line,
            &pts(&[2.1, 1.9, 2.1, 1.9], &[0.0; 4]),
            &[],
            &[0, 1, 2, 3],
            &OutlierParams::default(),
        );
        match a.rejected {
            Some(RejectReason::MeanSquaredError { mse_m2 }) => {
                assert!((mse_m2 - 0.01).abs() < 1e-12)
            }
            other => panic!("expected MeanSquaredError, got {other:?}"),
        }
    }

    #[test]
    fn beams_along_the_wall_are_grazing() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let a = assess(
            &line,
            &pts(&[5.0], &[85.0]),
            &[],
            &[7],
            &OutlierParams::default(),
        );
        assert!(matches!(
            a.rejected,
            Some(RejectReason::Grazing { entry: 7, .. })
        ));
    }

    #[test]
    fn error_share_rule_is_optional() {
        let line = Line {
            rho_m: 2.0,
            alpha_deg: 0.0,
        };
        let p0 = OutlierParams::default();
        let points = pts(&[2.0, 2.0, 2.0, 2.12], &[0.0; 4]);
        // mse = 0.0036: under 0.004 and max 0.12 < 0.15 → accepted without the share rule.
        assert_eq!(
            assess(&line, &points, &[], &[0, 1, 2, 3], &p0).rejected,
            None
        );
        let p1 = OutlierParams {
            max_error_share: Some(0.9),
            ..p0
        };
        assert!(matches!(
            assess(&line, &points, &[], &[0, 1, 2, 3], &p1).rejected,
            Some(RejectReason::ErrorShare { entry: 3, .. })
        ));
    }
}
