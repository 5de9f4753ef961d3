//! A scanning-sonar simulator: a scene of wall segments, a turning vehicle and a ping model
//! with the artefacts that make real data hard (near-field ringing, speckle, echoes that weaken
//! at oblique incidence, multipath ghosts). It drives demos, benchmarks and ground-truth tests.

mod echo;
mod scene;

pub use echo::EchoModel;
pub use scene::{Scene, TruthWall};

use super::event::{DeviceMeta, Event, Heading, Ping};
use crate::engine::angle::wrap360;

/// Small deterministic generator, so a simulation repeats exactly from its seed.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Approximately standard normal (sum of 12 uniforms).
    pub fn gauss(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// Produces the events of a scene in time order: a heading, then a ping, at every step.
#[derive(Debug, Clone)]
pub struct Simulator {
    scene: Scene,
    model: EchoModel,
    rng: Rng,
    step: u64,
    head_deg: f64,
    direction: f64,
    pending: Option<Ping>,
}

impl Simulator {
    /// A simulator of `scene` with the given echo model and seed.
    pub fn new(scene: Scene, model: EchoModel, seed: u64) -> Self {
        let head = scene.sector_deg.map(|(a, _)| a).unwrap_or(0.0);
        Self {
            scene,
            model,
            rng: Rng::new(seed),
            step: 0,
            head_deg: head,
            direction: 1.0,
            pending: None,
        }
    }

    /// The scene being simulated.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Time of the next ping (s).
    pub fn time_s(&self) -> f64 {
        self.step as f64 / self.scene.ping_rate_hz
    }

    fn next_ping(&mut self) -> (Heading, Ping) {
        let t = self.time_s();
        let pose = self.scene.pose(t);
        let head = self.head_deg;
        let bearing = wrap360(pose.heading_deg + head);
        let intensities =
            self.model
                .profile(&self.scene, pose.north, pose.east, bearing, &mut self.rng);
        let s = &self.scene;
        let ping = Ping {
            time_s: t,
            head_angle_deg: wrap360(head),
            bin_length_m: s.bin_length_m,
            intensities,
            device: DeviceMeta {
                raw_bearing: Some((wrap360(head + 180.0) / 360.0 * 6400.0).round() as u32 % 6400),
                step_deg: Some(s.step_deg),
                range_m: Some(s.bin_length_m * s.bins as f64),
                gain: None,
                sector_deg: s.sector_deg,
            },
        };
        // Advance the head: continuous rotation, or back and forth across a sector.
        match s.sector_deg {
            None => self.head_deg = wrap360(self.head_deg + s.step_deg),
            Some((lo, hi)) => {
                let next = self.head_deg + self.direction * s.step_deg;
                if next > hi + 1e-9 || next < lo - 1e-9 {
                    self.direction = -self.direction;
                }
                self.head_deg += self.direction * s.step_deg;
            }
        }
        self.step += 1;
        (
            Heading {
                time_s: t,
                degrees: wrap360(pose.heading_deg),
            },
            ping,
        )
    }
}

impl Iterator for Simulator {
    type Item = Event;
    fn next(&mut self) -> Option<Event> {
        if let Some(p) = self.pending.take() {
            return Some(Event::Ping(p));
        }
        if self.time_s() > self.scene.duration_s {
            return None;
        }
        let (h, p) = self.next_ping();
        self.pending = Some(p);
        Some(Event::Heading(h))
    }
}
