//! The status bar's motion item: where the vehicle's motion comes from and, from the sweep,
//! what the estimate says and how sure it is (state only, no egui).

use crate::engine::Snapshot;
use crate::engine::motion::MotionSource;

/// The motion item of the status bar: its text, its hover and whether it warns (the sweep's
/// estimate unobservable on an axis, or not yet made). `None` with navigation: the navigation
/// item says it all.
pub fn motion_status(s: &Snapshot) -> Option<(String, String, bool)> {
    match s.motion_source {
        MotionSource::Nav => None,
        MotionSource::None => Some((
            "motion: none (still)".into(),
            "no navigation and motion.source none (or the paper's preset): the vehicle is taken \
             to stand still, as the paper assumes"
                .into(),
            false,
        )),
        MotionSource::Sweep => Some(match &s.motion {
            None => (
                "motion: sweep · first revolution".into(),
                "the velocity is estimated from the sweep once a revolution of echoes is in; \
                 until then the vehicle is taken to stand still"
                    .into(),
                true,
            ),
            Some(m) => {
                let v = m.velocity_ne;
                let course = crate::geom::bearing_of(v);
                let [sn, se] = m.sigma_ne();
                let text = if m.moving {
                    format!(
                        "motion: sweep {:.2} m/s → {course:03.0}° · {}",
                        m.speed_mps(),
                        m.observability()
                    )
                } else {
                    format!("motion: sweep · still · {}", m.observability())
                };
                let hover = format!(
                    "velocity from the sweep: north {:+.3} ± {sn:.3} m/s, east {:+.3} ± {se:.3} \
                     m/s, from {} echoes on {} walls; an axis the walls do not show is taken \
                     still (its along-track scale is unknown)",
                    v[0], v[1], m.echoes, m.walls
                );
                (text, hover, m.observable_axes() < 2)
            }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::motion::{Axis, MotionEstimate};

    #[test]
    fn each_source_says_what_it_is_and_a_blind_axis_warns() {
        let mut s = Snapshot {
            motion_source: MotionSource::Nav,
            ..Snapshot::default()
        };
        assert!(motion_status(&s).is_none());
        s.motion_source = MotionSource::None;
        assert_eq!(motion_status(&s).map(|m| m.2), Some(false));
        s.motion_source = MotionSource::Sweep;
        let (text, _, warn) = motion_status(&s).expect("an item");
        assert!(text.contains("first revolution") && warn, "{text}");
        let axis = |dir_ne, observable| Axis {
            dir_ne,
            sigma_mps: 0.01,
            observable,
        };
        s.motion = Some(MotionEstimate {
            velocity_ne: [0.0, 0.2],
            covariance: [[1e-4, 0.0], [0.0, 1e-4]],
            axes: [axis([1.0, 0.0], true), axis([0.0, 1.0], false)],
            echoes: 300,
            walls: 4,
            moving: true,
        });
        let (text, hover, warn) = motion_status(&s).expect("an item");
        assert!(
            text.contains("0.20 m/s → 090°") && text.contains("one axis"),
            "{text}"
        );
        assert!(hover.contains("east +0.200") && warn, "{hover}");
    }
}
