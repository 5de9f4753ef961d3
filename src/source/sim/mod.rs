//! A scanning-sonar simulator: a scene of walls and rocks, a vehicle trajectory and a ping model
//! with the artefacts that make real data hard. Its pings are quantised exactly as the chosen
//! wire protocol carries them, so encoding and decoding them is lossless and ground truth holds
//! for what a decoder sees. It drives the demo, benchmarks and ground-truth tests.

mod echo;
pub mod follow_scenes;
pub mod output;
mod scene;
pub mod truth;
pub mod vehicle;
pub mod wire;

pub use echo::EchoModel;
pub use scene::{
    Hit, NavSpec, Pose, Rock, Scene, Segment, SonarSetup, TruthWall, WallSpec, Waypoint,
};

use super::event::{DeviceMeta, Event, Heading, Nav, Ping, WireProtocol};
use crate::geom::wrap360;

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

/// Bin length and angle grid of a protocol: (bin length representable exactly, angle unit deg).
pub fn quantise(setup: &SonarSetup, speed_of_sound: f64) -> (f64, f64) {
    let want = setup.bin_length_m();
    match setup.protocol {
        WireProtocol::Tritech => {
            let unit = 640e-9 * speed_of_sound / 2.0;
            ((want / unit).round().max(1.0) * unit, 360.0 / 6400.0)
        }
        WireProtocol::Ping360 => {
            let unit = 25e-9 * speed_of_sound / 2.0;
            ((want / unit).round().max(1.0) * unit, 0.9)
        }
    }
}

/// Produces the events of a scene in time order: a heading, then a ping, at every step.
#[derive(Debug, Clone)]
pub struct Simulator {
    scene: Scene,
    segments: Vec<Segment>,
    model: EchoModel,
    rng: Rng,
    step: u64,
    head_deg: f64,
    direction: f64,
    bin_length_m: f64,
    angle_unit: f64,
    pending: Option<Ping>,
    /// Segment hit by the centre ray of the last ping, for ground truth.
    last_hit: Option<(f64, f64, usize)>,
    /// Fixes given so far, and the navigation's own noise (apart from the echoes', so a scene
    /// gives the same pings with and without navigation).
    nav_fixes: u64,
    nav_rng: Rng,
}

impl Simulator {
    /// A simulator of `scene` with the given echo model and seed (speed of sound 1500 m/s).
    pub fn new(scene: Scene, model: EchoModel, seed: u64) -> Self {
        let head = scene.sonar.sector_deg.map(|s| s[0]).unwrap_or(0.0);
        let (bl, unit) = quantise(&scene.sonar, 1500.0);
        Self {
            segments: scene.segments(),
            scene,
            model,
            rng: Rng::new(seed),
            step: 0,
            head_deg: head,
            direction: 1.0,
            bin_length_m: bl,
            angle_unit: unit,
            pending: None,
            last_hit: None,
            nav_fixes: 0,
            nav_rng: Rng::new(seed ^ 0x4E41_5600),
        }
    }

    /// The next navigation fix, when one is due by time `t_s`.
    fn nav_due(&mut self, t_s: f64) -> Option<Nav> {
        let spec = self.scene.nav?;
        let t = self.nav_fixes as f64 / spec.rate_hz;
        if t > t_s {
            return None;
        }
        self.nav_fixes += 1;
        let pose = self.scene.pose(t);
        let k = 1.0 + spec.scale_error;
        let mut noise = || spec.noise_m * self.nav_rng.gauss();
        Some(Nav {
            time_s: t,
            north_m: spec.origin_ne[0] + k * pose.north + noise(),
            east_m: spec.origin_ne[1] + k * pose.east + noise(),
            depth_m: None,
            velocity_ned: None,
        })
    }

    /// The scene being simulated.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Time of the next ping (s).
    pub fn time_s(&self) -> f64 {
        self.step as f64 / self.scene.sonar.ping_rate_hz
    }

    /// Segment the centre ray of the latest ping hit.
    pub fn last_hit(&self) -> Option<usize> {
        self.last_hit.map(|h| h.2)
    }

    /// The latest ping's centre ray where it first met a wall: (range m, incidence deg,
    /// segment).
    pub fn last_ray(&self) -> Option<(f64, f64, usize)> {
        self.last_hit
    }

    /// How far the profiles reach (m): bin length × bins.
    pub fn profile_range_m(&self) -> f64 {
        self.bin_length_m * self.scene.sonar.bins as f64
    }

    /// The scene's sonar gain (what the echo model scales echoes by).
    pub fn gain(&self) -> f64 {
        self.scene.sonar.gain
    }

    fn next_ping(&mut self) -> (Heading, Ping) {
        let pose = self.scene.pose(self.time_s());
        self.ping_from(pose)
    }

    /// The next ping taken from `pose` instead of the scene's trajectory, with the heading
    /// reading that goes with it: a closed loop ([`crate::source::sim::vehicle`]) steers the
    /// vehicle and the sonar pings from wherever it is.
    pub fn ping_from(&mut self, pose: Pose) -> (Heading, Ping) {
        let t = self.time_s();
        let head = wrap360((self.head_deg / self.angle_unit).round() * self.angle_unit);
        let bearing = wrap360(pose.heading_deg + head);
        self.last_hit = self
            .scene
            .ray(&self.segments, pose.north, pose.east, bearing);
        let mut scene_q = self.scene.clone();
        scene_q.sonar.range_m = self.bin_length_m * scene_q.sonar.bins as f64;
        let intensities = self.model.profile(
            &scene_q,
            &self.segments,
            pose.north,
            pose.east,
            bearing,
            &mut self.rng,
        );
        let s = &self.scene.sonar;
        let ping = Ping {
            time_s: t,
            head_angle_deg: head,
            bin_length_m: self.bin_length_m,
            intensities,
            device: DeviceMeta {
                raw_bearing: None,
                step_deg: Some(s.step_deg),
                range_m: Some((self.bin_length_m * s.bins as f64 * 10.0).round() / 10.0),
                gain: None,
                sector_deg: s.sector_deg.map(|x| (wrap360(x[0]), wrap360(x[1]))),
                frame: None,
            },
        };
        // Advance the head: continuous rotation, or back and forth across a sector.
        match s.sector_deg {
            None => self.head_deg = wrap360(self.head_deg + s.step_deg),
            Some([lo, hi]) => {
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
                degrees: pose.heading_deg,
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
        if let Some(n) = self.nav_due(self.time_s()) {
            return Some(Event::Nav(n));
        }
        let (h, p) = self.next_ping();
        self.pending = Some(p);
        Some(Event::Heading(h))
    }
}
