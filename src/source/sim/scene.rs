//! Scenes as data: wall polylines, rocks, a vehicle trajectory and the sonar set-up, loaded from
//! TOML (`assets/scenes/*.toml`) or built in code.

use serde::{Deserialize, Serialize};

use crate::engine::line_fit::Line;
use crate::geom::wrap360;
use crate::source::WireProtocol;

/// The simulated sonar's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SonarSetup {
    /// Protocol on the wire.
    pub protocol: WireProtocol,
    /// Range (m).
    pub range_m: f64,
    /// Bins per ping.
    pub bins: usize,
    /// Head step per ping (deg).
    pub step_deg: f64,
    /// Sector limits as head angles (deg, clockwise from forward); absent = continuous.
    pub sector_deg: Option<[f64; 2]>,
    /// Pings per second.
    pub ping_rate_hz: f64,
    /// Receiver gain (scales every return).
    pub gain: f64,
    /// Full beam width (deg).
    pub beam_width_deg: f64,
}

impl Default for SonarSetup {
    fn default() -> Self {
        Self {
            protocol: WireProtocol::Tritech,
            range_m: 10.0,
            bins: 500,
            step_deg: 1.8,
            sector_deg: None,
            ping_rate_hz: 20.0,
            gain: 1.0,
            beam_width_deg: 3.0,
        }
    }
}

impl SonarSetup {
    /// Range of one bin (m).
    pub fn bin_length_m(&self) -> f64 {
        self.range_m / self.bins.max(1) as f64
    }
}

/// A wall: a polyline (closed into a polygon when `closed`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WallSpec {
    /// Corner points as [north, east] (m).
    pub points: Vec<[f64; 2]>,
    /// Join the last point to the first.
    pub closed: bool,
    /// Surface roughness: standard deviation of the echo range (m).
    pub roughness_m: f64,
    /// Smooth walls reflect specularly and give multipath ghosts.
    pub smooth: bool,
}

impl Default for WallSpec {
    fn default() -> Self {
        Self {
            points: Vec::new(),
            closed: false,
            roughness_m: 0.01,
            smooth: false,
        }
    }
}

/// A rock or piece of debris in front of the walls.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rock {
    /// Centre [north, east] (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius_m: f64,
}

/// A trajectory point; the vehicle moves linearly between them. Headings are not wrapped, so
/// 0 → 400 turns 400° clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time (s).
    pub t_s: f64,
    /// Position [north, east] (m).
    pub ne: [f64; 2],
    /// Heading (deg).
    pub heading_deg: f64,
}

/// A simulated navigation source (a DVL-aided dead reckoning, say): fixes of the vehicle's
/// position at a fixed rate, with the errors real ones have.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavSpec {
    /// Fixes per second.
    pub rate_hz: f64,
    /// Standard deviation of each fix's error, per axis (m).
    pub noise_m: f64,
    /// Scale error of the distance travelled (0.005: 0.5 % too far).
    pub scale_error: f64,
    /// Where the navigation frame puts the scene's origin (north, east; m): only differences
    /// matter to the engine.
    pub origin_ne: [f64; 2],
}

impl Default for NavSpec {
    fn default() -> Self {
        Self {
            rate_hz: 5.0,
            noise_m: 0.0,
            scale_error: 0.0,
            origin_ne: [0.0; 2],
        }
    }
}

/// A simulated environment and sonar set-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    /// Human-readable name.
    pub name: String,
    /// Sonar settings.
    pub sonar: SonarSetup,
    /// Walls.
    pub walls: Vec<WallSpec>,
    /// Rocks and debris.
    pub rocks: Vec<Rock>,
    /// Vehicle trajectory (at least one point).
    pub trajectory: Vec<Waypoint>,
    /// Length of the simulation (s).
    pub duration_s: f64,
    /// A navigation source, when the simulation should give one.
    pub nav: Option<NavSpec>,
    /// The water current (north, east; m/s): it carries a vehicle that steers itself
    /// (`sonarwall follow`); a scene's fixed trajectory is what the vehicle did, current and all.
    pub current_ne: [f64; 2],
}

impl Default for Scene {
    fn default() -> Self {
        Self {
            name: String::new(),
            sonar: SonarSetup::default(),
            walls: Vec::new(),
            rocks: Vec::new(),
            trajectory: vec![Waypoint {
                t_s: 0.0,
                ne: [0.0, 0.0],
                heading_deg: 0.0,
            }],
            duration_s: 30.0,
            nav: None,
            current_ne: [0.0; 2],
        }
    }
}

/// Vehicle pose at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position north (m).
    pub north: f64,
    /// Position east (m).
    pub east: f64,
    /// Heading (deg, [0, 360)).
    pub heading_deg: f64,
}

/// One straight piece of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start [north, east].
    pub a: [f64; 2],
    /// End [north, east].
    pub b: [f64; 2],
    /// Echo range spread (m).
    pub roughness_m: f64,
    /// Gives multipath ghosts.
    pub smooth: bool,
    /// Index of the wall it belongs to, or `None` for a rock.
    pub wall: Option<usize>,
}

/// A wall segment as the vehicle sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthWall {
    /// The segment's line relative to the sonar position.
    pub line: Line,
    /// The segment's ends relative to the sonar position (north, east; m).
    pub ends_ne: [[f64; 2]; 2],
    /// Index of the segment in [`Scene::segments`].
    pub segment: usize,
}

/// A beam hit: range, incidence from the normal (deg) and segment index.
pub type Hit = (f64, f64, usize);

impl Scene {
    /// Parses a scene from TOML.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let s: Scene = toml::from_str(text).map_err(|e| e.to_string())?;
        s.validate()?;
        Ok(s)
    }

    /// Checks values that would make the simulation meaningless.
    pub fn validate(&self) -> Result<(), String> {
        let s = &self.sonar;
        if !(s.range_m > 0.0 && s.range_m <= 300.0) || s.bins == 0 || s.bins > 4000 {
            return Err("sonar: range_m must be in (0, 300] and bins in 1–4000".into());
        }
        if !(s.step_deg > 0.0
            && s.step_deg <= 45.0
            && s.ping_rate_hz > 0.0
            && s.ping_rate_hz <= 1000.0)
        {
            return Err("sonar: step_deg must be in (0, 45] and ping_rate_hz in (0, 1000]".into());
        }
        if self.trajectory.is_empty() || self.trajectory.windows(2).any(|w| w[1].t_s <= w[0].t_s) {
            return Err("trajectory: needs at least one point, in increasing time".into());
        }
        if !(self.duration_s > 0.0 && self.duration_s.is_finite()) {
            return Err("duration_s must be positive".into());
        }
        if let Some(n) = &self.nav
            && !(n.rate_hz > 0.0
                && n.rate_hz <= 1000.0
                && n.noise_m >= 0.0
                && n.scale_error.abs() < 0.5
                && n.origin_ne.iter().all(|x| x.is_finite()))
        {
            return Err("nav: rate_hz in (0, 1000], noise_m ≥ 0, |scale_error| < 0.5".into());
        }
        if !self
            .current_ne
            .iter()
            .all(|c| c.is_finite() && c.abs() <= 3.0)
        {
            return Err("current_ne: each component must be within ±3 m/s".into());
        }
        if self.walls.iter().any(|w| w.points.len() < 2) {
            return Err("walls: every wall needs at least two points".into());
        }
        Ok(())
    }

    /// A 10 m × 8 m pool with the vehicle off-centre, turning slowly: the built-in demo scan.
    pub fn rectangular_pool() -> Self {
        Self {
            name: "rectangular pool".into(),
            walls: vec![WallSpec {
                points: vec![[5.0, -4.0], [5.0, 6.0], [-3.0, 6.0], [-3.0, -4.0]],
                closed: true,
                roughness_m: 0.015,
                smooth: true,
            }],
            trajectory: vec![
                Waypoint {
                    t_s: 0.0,
                    ne: [0.0, 0.0],
                    heading_deg: 20.0,
                },
                Waypoint {
                    t_s: 30.0,
                    ne: [0.0, 0.0],
                    heading_deg: 80.0,
                },
            ],
            ..Self::default()
        }
    }

    /// Every straight piece: wall segments, then rocks as octagons.
    pub fn segments(&self) -> Vec<Segment> {
        let mut out = Vec::new();
        for (wi, w) in self.walls.iter().enumerate() {
            let n = w.points.len();
            let pairs = if w.closed { n } else { n.saturating_sub(1) };
            for i in 0..pairs {
                out.push(Segment {
                    a: w.points[i],
                    b: w.points[(i + 1) % n],
                    roughness_m: w.roughness_m,
                    smooth: w.smooth,
                    wall: Some(wi),
                });
            }
        }
        for r in &self.rocks {
            for k in 0..8 {
                let t = |k: usize| (k as f64) * std::f64::consts::TAU / 8.0;
                let p = |k: usize| {
                    [
                        r.center[0] + r.radius_m * t(k).cos(),
                        r.center[1] + r.radius_m * t(k).sin(),
                    ]
                };
                out.push(Segment {
                    a: p(k),
                    b: p(k + 1),
                    roughness_m: 0.02,
                    smooth: false,
                    wall: None,
                });
            }
        }
        out
    }

    /// Vehicle pose at time `t_s` (held before the first and after the last waypoint).
    pub fn pose(&self, t_s: f64) -> Pose {
        let tr = &self.trajectory;
        let (a, b) = match tr.iter().position(|w| w.t_s > t_s) {
            Some(0) | None => {
                let w = if tr.first().is_some_and(|w| w.t_s > t_s) {
                    tr[0]
                } else {
                    tr[tr.len() - 1]
                };
                (w, w)
            }
            Some(i) => (tr[i - 1], tr[i]),
        };
        let f = if b.t_s > a.t_s {
            ((t_s - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |x: f64, y: f64| x + (y - x) * f;
        Pose {
            north: lerp(a.ne[0], b.ne[0]),
            east: lerp(a.ne[1], b.ne[1]),
            heading_deg: wrap360(lerp(a.heading_deg, b.heading_deg)),
        }
    }

    /// Nearest segment along a beam from (n, e) at a global bearing.
    pub fn ray(&self, segs: &[Segment], n: f64, e: f64, bearing_deg: f64) -> Option<Hit> {
        let (s, c) = bearing_deg.to_radians().sin_cos();
        let mut best: Option<Hit> = None;
        for (i, sg) in segs.iter().enumerate() {
            let (dn, de) = (sg.b[0] - sg.a[0], sg.b[1] - sg.a[1]);
            let den = c * de - s * dn;
            if den.abs() < 1e-12 {
                continue;
            }
            let (qn, qe) = (sg.a[0] - n, sg.a[1] - e);
            let t = (qn * de - qe * dn) / den; // range along the beam
            let u = (qn * s - qe * c) / den; // position along the segment
            if t > 1e-6 && (0.0..=1.0).contains(&u) && best.is_none_or(|b| t < b.0) {
                let len = dn.hypot(de);
                let cos_inc = (den / len).abs();
                best = Some((t, cos_inc.clamp(0.0, 1.0).acos().to_degrees(), i));
            }
        }
        best
    }

    /// Every wall segment's line relative to the vehicle at time `t_s` (rocks excluded).
    pub fn truth(&self, t_s: f64) -> Vec<TruthWall> {
        let p = self.pose(t_s);
        self.segments()
            .iter()
            .enumerate()
            .filter(|(_, s)| s.wall.is_some())
            .map(|(i, s)| {
                let (dn, de) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
                let len = dn.hypot(de).max(1e-12);
                let (nn, ne) = (-de / len, dn / len);
                let rho = (s.a[0] - p.north) * nn + (s.a[1] - p.east) * ne;
                // The normal pointing away from the vehicle, written here rather than taken
                // from the engine's line type, so that truth and extraction share no code.
                let (rho, alpha_deg) = if rho < 0.0 {
                    (-rho, (-ne).atan2(-nn).to_degrees())
                } else {
                    (rho, ne.atan2(nn).to_degrees())
                };
                TruthWall {
                    line: Line {
                        rho_m: rho,
                        alpha_deg: match alpha_deg.rem_euclid(360.0) {
                            a if a >= 360.0 => 0.0,
                            a => a,
                        },
                    },
                    ends_ne: [
                        [s.a[0] - p.north, s.a[1] - p.east],
                        [s.b[0] - p.north, s.b[1] - p.east],
                    ],
                    segment: i,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_the_nearest_wall() {
        let s = Scene::rectangular_pool();
        let segs = s.segments();
        let (r, inc, seg) = s.ray(&segs, 0.0, 0.0, 0.0).expect("north wall");
        assert!((r - 5.0).abs() < 1e-12 && inc.abs() < 1e-9 && seg == 0);
        let (r, inc, seg) = s.ray(&segs, 0.0, 0.0, 90.0).expect("east wall");
        assert!((r - 6.0).abs() < 1e-12 && inc.abs() < 1e-9 && seg == 1);
        let (r, inc, _) = s.ray(&segs, 0.0, 0.0, 45.0).expect("north wall at 45°");
        assert!((r - 5.0 * 2f64.sqrt()).abs() < 1e-9 && (inc - 45.0).abs() < 1e-9);
    }

    #[test]
    fn truth_lines_follow_the_convention() {
        let s = Scene::rectangular_pool();
        let got: Vec<(f64, f64)> = s
            .truth(0.0)
            .iter()
            .map(|w| (w.line.rho_m, w.line.alpha_deg))
            .collect();
        let want = [(5.0, 0.0), (6.0, 90.0), (3.0, 180.0), (4.0, 270.0)];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && crate::geom::bearing_diff(g.1, w.1) < 1e-9,
                "{g:?} vs {w:?}"
            );
        }
    }

    #[test]
    fn trajectory_interpolates_and_turns_past_north() {
        let mut s = Scene::rectangular_pool();
        s.trajectory = vec![
            Waypoint {
                t_s: 0.0,
                ne: [0.0, 0.0],
                heading_deg: 350.0,
            },
            Waypoint {
                t_s: 10.0,
                ne: [1.0, 2.0],
                heading_deg: 370.0,
            },
        ];
        let p = s.pose(5.0);
        assert!((p.north - 0.5).abs() < 1e-12 && (p.east - 1.0).abs() < 1e-12);
        assert!(p.heading_deg.abs() < 1e-9);
        assert_eq!(s.pose(20.0).north, 1.0);
        assert_eq!(s.pose(-1.0).heading_deg, 350.0);
    }

    #[test]
    fn toml_scenes_parse_and_bad_ones_are_refused() {
        let s = Scene::from_toml(&toml::to_string(&Scene::rectangular_pool()).expect("ser"))
            .expect("parse");
        assert_eq!(s, Scene::rectangular_pool());
        assert!(Scene::from_toml("duration_s = -1").is_err());
        assert!(Scene::from_toml("[sonar]\nbins = 0").is_err());
    }
}
