//! Ground truth of a simulation: at the end of every revolution or sweep, each wall segment's
//! (ρ, α) from the vehicle, how many beams of that revolution hit it (and how many of those
//! the echo model makes loud enough to hear), and the target the extractor should report.
//!
//! Written with its own few lines of geometry — the end of a revolution, the sector test —
//! and none of the engine's or the source layer's, so that a bug there cannot cancel out in a
//! test that judges the engine against this truth.

use serde::Serialize;

use super::{EchoModel, Scene, Simulator};
use crate::engine::params::TargetParams;
use crate::source::Event;

/// Walls hit by fewer beams than this are not expected to be extracted.
pub const MIN_BEAMS: usize = 12;

/// One wall segment in the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TruthWallLine {
    /// ρ (m).
    pub rho_m: f64,
    /// α (deg).
    pub alpha_deg: f64,
    /// The segment's ends relative to the vehicle (north, east; m).
    pub ends_ne: [[f64; 2]; 2],
    /// Segment index in the scene.
    pub segment: usize,
    /// Beams (centre rays) of this revolution that hit it.
    pub beams: usize,
    /// Of those, beams that met it within the profile's range (beyond the ringing) with an
    /// expected echo (the echo model's mean, without speckle) of at least [`HEARD_PEAK`]: what
    /// a detector can be required to find.
    #[serde(skip)]
    pub heard: usize,
}

/// Expected echo peak a beam must reach to count as heard: twice the paper's threshold of 50,
/// so that the model's ray-to-ray spread (×0.6 at worst) and speckle still leave a run of bins
/// above it.
pub const HEARD_PEAK: f64 = 100.0;

/// The echo model's mean peak for a centre ray meeting a wall `range_m` away at `incidence_deg`
/// (every ray of the beam on the same wall, the random factor at its mean of 1).
pub fn expected_peak(model: &EchoModel, gain: f64, range_m: f64, incidence_deg: f64) -> f64 {
    let rays = model.rays.max(1);
    let weights: f64 = (0..rays)
        .map(|k| {
            let f = if rays == 1 {
                0.0
            } else {
                k as f64 / (rays - 1) as f64 - 0.5
            };
            (-0.5 * (f / 0.3).powi(2)).exp()
        })
        .sum();
    let cos = incidence_deg.to_radians().cos().max(0.0);
    model.echo_peak * gain * weights / rays as f64
        * 2.2
        * cos.powf(0.7)
        * (1.0 - model.attenuation_per_m).powf(range_m)
}

/// Signed angle in (−180, 180].
fn signed_deg(a: f64) -> f64 {
    let a = a.rem_euclid(360.0);
    if a > 180.0 { a - 360.0 } else { a }
}

/// Whether an angle relative to the vehicle lies in the target sector (both edges in; a sector
/// whose minimum exceeds its maximum wraps through ±180°).
fn in_target_sector(a: f64, p: &TargetParams) -> bool {
    let (lo, hi) = (p.sector_min_deg, p.sector_max_deg);
    if lo <= hi {
        lo <= a && a <= hi
    } else {
        a >= lo || a <= hi
    }
}

/// The end of each revolution (the head has turned 360° since the last one ended) or sweep
/// (the head reversed after covering more than one and a half steps), from head angles alone.
#[derive(Default)]
struct Revolutions {
    last: Option<f64>,
    direction: f64,
    turned: f64,
}

impl Revolutions {
    /// True when this head angle ends a revolution or sweep.
    fn ends(&mut self, head_deg: f64) -> bool {
        let Some(last) = self.last.replace(head_deg) else {
            return false;
        };
        let d = signed_deg(head_deg - last);
        if d == 0.0 {
            return false;
        }
        let reversed =
            self.direction != 0.0 && d.signum() != self.direction && self.turned > 1.5 * d.abs();
        self.direction = d.signum();
        if reversed {
            self.turned = d.abs();
            return true;
        }
        self.turned += d.abs();
        if self.turned >= 360.0 - 1e-9 {
            self.turned -= 360.0;
            return true;
        }
        false
    }
}

/// The expected controller target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TruthTarget {
    /// ρ* (m).
    pub rho_m: f64,
    /// α* (deg).
    pub alpha_deg: f64,
    /// α* relative to the vehicle (deg).
    pub alpha_robot_deg: f64,
}

/// Truth at the end of one revolution or sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthRevolution {
    /// Time of the last ping (s).
    pub time_s: f64,
    /// Index of the last ping.
    pub ping: u64,
    /// Vehicle heading (deg).
    pub heading_deg: f64,
    /// Every wall segment.
    pub walls: Vec<TruthWallLine>,
    /// Nearest wall hit by at least [`MIN_BEAMS`] beams with its normal in the sector.
    pub target: Option<TruthTarget>,
}

/// One beam's wall: the segment it met first, from where, and whether it was heard.
#[derive(Debug, Clone, Copy)]
struct BeamHit {
    segment: usize,
    from_ne: [f64; 2],
    heard: bool,
}

/// Which side of the segment's line `p` lies on (positive left of a → b, zero on it).
fn side_of(seg: &super::scene::Segment, p: [f64; 2]) -> f64 {
    (seg.b[0] - seg.a[0]) * (p[1] - seg.a[1]) - (seg.b[1] - seg.a[1]) * (p[0] - seg.a[0])
}

/// Beams and heard beams per segment of one revolution's hits, counting only the beams that met
/// a wall from the side of it the vehicle is on at `end_ne`: a vehicle that has since crossed a
/// wall's line (past a side passage whose wall it saw through the opening) sees that face from
/// behind, and no wall is there to require.
fn count_hits(
    hits: &[BeamHit],
    segments: &[super::scene::Segment],
    end_ne: [f64; 2],
) -> (Vec<usize>, Vec<usize>) {
    let (mut counts, mut heard) = (vec![0; segments.len()], vec![0; segments.len()]);
    for h in hits {
        let seg = &segments[h.segment];
        if side_of(seg, h.from_ne) * side_of(seg, end_ne) > 0.0 {
            counts[h.segment] += 1;
            heard[h.segment] += usize::from(h.heard);
        }
    }
    (counts, heard)
}

/// Runs a scene, returning its events and the truth of every revolution (and of the end).
pub fn simulate_with_truth(
    scene: Scene,
    model: EchoModel,
    seed: u64,
    sector: &TargetParams,
) -> (Vec<Event>, Vec<TruthRevolution>) {
    let mut sim = Simulator::new(scene, model.clone(), seed);
    let segments = sim.scene().segments();
    let mut hits: Vec<BeamHit> = Vec::new();
    let mut tracker = Revolutions::default();
    let (mut events, mut truth) = (Vec::new(), Vec::new());
    let mut heading = 0.0;
    let mut ping = 0u64;
    let mut last_time = 0.0;
    let at = |sim: &Simulator, t: f64| {
        let pose = sim.scene().pose(t);
        [pose.north, pose.east]
    };
    while let Some(ev) = sim.next() {
        match &ev {
            Event::Skipped(_) | Event::Vehicle(_) | Event::Nav(_) => {}
            Event::Heading(h) => heading = h.degrees,
            Event::Ping(p) => {
                if let Some((range, incidence, s)) = sim.last_ray() {
                    // Heard: inside the profile, clear of the ringing, and loud enough.
                    let inside = range >= 2.0 * model.ringing_range_m
                        && range + 4.0 * model.echo_width_m <= sim.profile_range_m();
                    hits.push(BeamHit {
                        segment: s,
                        from_ne: at(&sim, p.time_s),
                        heard: inside
                            && expected_peak(&model, sim.gain(), range, incidence) >= HEARD_PEAK,
                    });
                }
                last_time = p.time_s;
                if tracker.ends(p.head_angle_deg) {
                    let (counts, heard) = count_hits(&hits, &segments, at(&sim, last_time));
                    truth.push(revolution(
                        sim.scene(),
                        (&counts, &heard),
                        last_time,
                        ping,
                        heading,
                        sector,
                    ));
                    hits.clear();
                }
                ping += 1;
            }
        }
        events.push(ev);
    }
    if !hits.is_empty() {
        let (counts, heard) = count_hits(&hits, &segments, at(&sim, last_time));
        truth.push(revolution(
            sim.scene(),
            (&counts, &heard),
            last_time,
            ping.saturating_sub(1),
            heading,
            sector,
        ));
    }
    (events, truth)
}

fn revolution(
    scene: &Scene,
    (counts, heard): (&[usize], &[usize]),
    t: f64,
    ping: u64,
    heading: f64,
    sector: &TargetParams,
) -> TruthRevolution {
    let walls: Vec<TruthWallLine> = scene
        .truth(t)
        .iter()
        .map(|w| TruthWallLine {
            rho_m: w.line.rho_m,
            alpha_deg: w.line.alpha_deg,
            ends_ne: w.ends_ne,
            segment: w.segment,
            beams: counts.get(w.segment).copied().unwrap_or(0),
            heard: heard.get(w.segment).copied().unwrap_or(0),
        })
        .collect();
    let target = walls
        .iter()
        .filter(|w| {
            w.beams >= MIN_BEAMS && in_target_sector(signed_deg(w.alpha_deg - heading), sector)
        })
        .min_by(|a, b| a.rho_m.total_cmp(&b.rho_m))
        .map(|w| TruthTarget {
            rho_m: w.rho_m,
            alpha_deg: w.alpha_deg,
            alpha_robot_deg: signed_deg(w.alpha_deg - heading),
        });
    TruthRevolution {
        time_s: t,
        ping,
        heading_deg: heading,
        walls,
        target,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::sim::scene::Segment;

    #[test]
    fn beams_count_only_from_the_side_the_vehicle_ends_on() {
        // A wall across north at 4 m (east 1–3); beams met it from the south, heard or not.
        let seg = Segment {
            a: [4.0, 1.0],
            b: [4.0, 3.0],
            roughness_m: 0.0,
            smooth: false,
            wall: Some(0),
        };
        let hits: Vec<BeamHit> = (0..20)
            .map(|k| BeamHit {
                segment: 0,
                from_ne: [1.0 + 0.1 * k as f64, 0.0],
                heard: k % 2 == 0,
            })
            .collect();
        assert_eq!(count_hits(&hits, &[seg], [3.9, 0.0]), (vec![20], vec![10]));
        // The vehicle has crossed the wall's line: its face is behind it.
        assert_eq!(count_hits(&hits, &[seg], [4.2, 0.0]), (vec![0], vec![0]));
    }
}
