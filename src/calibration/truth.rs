//! The truth of a pool: its walls as segments in a ground-fixed frame, and where the sonar was.
//! A pool's walls are known to the centimetre; given them once, every revolution can be scored
//! (`score`) and the parameters tuned to score best (`tune`).
//!
//! The file (`FILE.truth.json` beside a recording, or any path):
//!
//! ```json
//! { "format": "sonarwall-truth", "version": 1,
//!   "walls": [ { "name": "north", "a_ne": [4.5, -5.0], "b_ne": [4.5, 7.0] } ],
//!   "sonar_ne": [0.0, 0.0],
//!   "track": [ [0.0, 0.0, 0.0], [60.0, 0.2, 0.1] ] }
//! ```
//!
//! `walls`: segments, ends in metres north and east in the truth's frame. Where the sonar was in
//! that frame, by precedence: `track` (`[t_s, north, east]` rows, `t_s` seconds since the
//! recording's first ping, interpolated: the truth's own, so that a navigation error cannot
//! move the truth with the walls), else the recording's navigation (the truth is then in the
//! navigation frame), else the fixed `sonar_ne` (default the origin). Bearings are compass
//! bearings of the recording's heading (head angles when it has none) plus the head angle and
//! the mount offset.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Largest truth file read (bytes): a pool's walls and a day of track at 10 Hz.
const MAX_TRUTH_BYTES: usize = 64 << 20;

/// The `format` field every truth file carries.
pub const FORMAT: &str = "sonarwall-truth";

/// One wall of the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthSegment {
    /// What the operator calls it ("north wall"); may be empty.
    #[serde(default)]
    pub name: String,
    /// One end (north, east; m).
    pub a_ne: [f64; 2],
    /// The other end (north, east; m).
    pub b_ne: [f64; 2],
}

/// A pool's truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Always [`FORMAT`].
    pub format: String,
    /// 1.
    pub version: u32,
    /// The walls.
    pub walls: Vec<TruthSegment>,
    /// Where a still sonar is (north, east; m), when there is no navigation and no track.
    #[serde(default)]
    pub sonar_ne: [f64; 2],
    /// Where the sonar was: `[t_s, north, east]`, `t_s` since the recording's first ping.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub track: Vec<[f64; 3]>,
}

/// A rectangular pool as the console enters it: its size, the compass bearing of its length
/// and where the sonar is in it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RectPool {
    /// Length (m), along `bearing_deg`.
    pub length_m: f64,
    /// Width (m).
    pub width_m: f64,
    /// Compass bearing of the length (deg).
    pub bearing_deg: f64,
    /// The sonar's distance from the pool's centre along the length (m).
    pub along_m: f64,
    /// The sonar's distance from the centre across, to the right of the length (m).
    pub across_m: f64,
}

impl Default for RectPool {
    fn default() -> Self {
        Self {
            length_m: 12.0,
            width_m: 8.0,
            bearing_deg: 0.0,
            along_m: 0.0,
            across_m: 0.0,
        }
    }
}

impl RectPool {
    /// The pool's four walls, with the sonar at the origin.
    pub fn truth(&self) -> Truth {
        let (s, c) = self.bearing_deg.to_radians().sin_cos();
        // Unit vectors along the length and to its right, north/east.
        let (along, right) = ([c, s], [-s, c]);
        let at = |u: f64, v: f64| {
            let (u, v) = (u - self.along_m, v - self.across_m);
            [along[0] * u + right[0] * v, along[1] * u + right[1] * v]
        };
        let (l, w) = (self.length_m / 2.0, self.width_m / 2.0);
        let corners = [at(l, -w), at(l, w), at(-l, w), at(-l, -w)];
        let names = ["far end", "right side", "near end", "left side"];
        let walls = (0..4)
            .map(|k| TruthSegment {
                name: names[k].into(),
                a_ne: corners[k],
                b_ne: corners[(k + 1) % 4],
            })
            .collect();
        Truth::new(walls)
    }
}

impl Truth {
    /// How a wall of the truth is named to the operator: its name, else "wall N" (its index).
    pub fn wall_name(&self, i: usize) -> String {
        match self.walls.get(i).map(|w| w.name.as_str()) {
            Some(n) if !n.is_empty() => n.to_string(),
            _ => format!("wall {i}"),
        }
    }

    /// A truth of `walls` with a still sonar at the origin.
    pub fn new(walls: Vec<TruthSegment>) -> Self {
        Self {
            format: FORMAT.into(),
            version: 1,
            walls,
            sonar_ne: [0.0; 2],
            track: Vec::new(),
        }
    }

    /// The truth of a simulated scene: its walls (boulders are not walls) in the navigation
    /// frame when the scene has one, and the sonar's track every 0.25 s, `first_ping_s` being
    /// the time of the recording's first ping in the scene's clock.
    pub fn of_scene(scene: &crate::source::sim::Scene, first_ping_s: f64) -> Self {
        let shift = scene.nav.as_ref().map_or([0.0; 2], |n| n.origin_ne);
        let walls = scene
            .segments()
            .iter()
            .filter(|s| s.wall.is_some())
            .map(|s| TruthSegment {
                name: String::new(),
                a_ne: [s.a[0] + shift[0], s.a[1] + shift[1]],
                b_ne: [s.b[0] + shift[0], s.b[1] + shift[1]],
            })
            .collect();
        let mut truth = Truth::new(walls);
        let steps = (scene.duration_s / 0.25).ceil() as usize;
        truth.track = (0..=steps)
            .map(|k| {
                let t = (k as f64 * 0.25).min(scene.duration_s);
                let p = scene.pose(t);
                [t - first_ping_s, p.north + shift[0], p.east + shift[1]]
            })
            .collect();
        truth
    }

    /// Parses a truth file's text; `name` is used in the error.
    pub fn from_json(name: &str, text: &str) -> Result<Self, String> {
        let t: Truth = serde_json::from_str(text).map_err(|e| {
            format!(
                "{name}: line {} column {}: {e} (expected a sonarwall truth file, README \
                 \"Pool calibration\")",
                e.line(),
                e.column()
            )
        })?;
        if t.format != FORMAT {
            return Err(format!(
                "{name}: format is \"{}\", expected \"{FORMAT}\"",
                t.format
            ));
        }
        if t.version != 1 {
            return Err(format!(
                "{name}: version {} (this sonarwall reads 1)",
                t.version
            ));
        }
        let finite = |p: &[f64]| p.iter().all(|v| v.is_finite());
        for (k, w) in t.walls.iter().enumerate() {
            if !finite(&w.a_ne) || !finite(&w.b_ne) || w.a_ne == w.b_ne {
                return Err(format!(
                    "{name}: wall {k} (\"{}\"): its ends must be two different finite points",
                    w.name
                ));
            }
        }
        if !finite(&t.sonar_ne) || t.track.iter().any(|r| !finite(r)) {
            return Err(format!("{name}: sonar_ne and track must be finite numbers"));
        }
        if t.track.windows(2).any(|w| w[1][0] < w[0][0]) {
            return Err(format!("{name}: track times must not go back"));
        }
        Ok(t)
    }

    /// Reads a truth file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = crate::source::user_files::read_text(path, MAX_TRUTH_BYTES)?;
        Self::from_json(&path.display().to_string(), &text)
    }

    /// Writes the truth to `path`; a file that is there and is not a truth file is never
    /// written over.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        if path.exists()
            && let Err(e) = Self::load(path)
        {
            return Err(format!("{e}: not written over"));
        }
        let text = serde_json::to_string_pretty(self).map_err(|e| e.to_string())?;
        crate::source::user_files::replace(path, (text + "\n").as_bytes())
    }

    /// Where the sonar was at `t_s` (since the first ping) by the track, else `sonar_ne`.
    pub fn sonar_at(&self, t_s: f64) -> [f64; 2] {
        let tr = &self.track;
        match tr.iter().position(|r| r[0] >= t_s) {
            None => tr.last().map_or(self.sonar_ne, |r| [r[1], r[2]]),
            Some(0) => [tr[0][1], tr[0][2]],
            Some(k) => {
                let (a, b) = (tr[k - 1], tr[k]);
                let f = if b[0] > a[0] {
                    (t_s - a[0]) / (b[0] - a[0])
                } else {
                    1.0
                };
                [a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]
            }
        }
    }
}

/// Where the truth of `recording` is kept: `FILE.truth.json` beside it.
pub fn truth_path(recording: &Path) -> PathBuf {
    let mut s = recording.as_os_str().to_owned();
    s.push(".truth.json");
    PathBuf::from(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rectangular_pool_has_four_walls_about_the_sonar() {
        let t = RectPool {
            length_m: 12.0,
            width_m: 8.0,
            bearing_deg: 0.0,
            along_m: 1.0,
            across_m: -1.0,
        }
        .truth();
        assert_eq!(t.walls.len(), 4);
        // The far end 5 m ahead (6 − 1), the right side 5 m to the east (4 + 1).
        assert_eq!(t.walls[0].a_ne, [5.0, -3.0]);
        assert_eq!(t.walls[0].b_ne, [5.0, 5.0]);
        assert_eq!(t.walls[1].b_ne, [-7.0, 5.0]);
        let back = Truth::from_json("t", &serde_json::to_string(&t).expect("json")).expect("back");
        assert_eq!(back, t);
    }

    #[test]
    fn a_damaged_truth_is_reported_with_its_line_and_never_written_over() {
        let e = Truth::from_json(
            "pool.truth.json",
            "{\n \"format\": \"sonarwall-truth\",\n oops",
        )
        .unwrap_err();
        assert!(e.starts_with("pool.truth.json: line 3"), "{e}");
        let e = Truth::from_json("x", r#"{"format":"other","version":1,"walls":[]}"#).unwrap_err();
        assert!(e.contains("expected \"sonarwall-truth\""), "{e}");
        let dir = std::env::temp_dir().join(format!("sonarwall-truth-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let p = dir.join("bad.truth.json");
        std::fs::write(&p, "not json").expect("write");
        let e = RectPool::default().truth().save(&p).unwrap_err();
        assert!(e.contains("not written over"), "{e}");
        assert_eq!(std::fs::read_to_string(&p).expect("read"), "not json");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_track_is_interpolated_and_held_at_its_ends() {
        let mut t = Truth::new(Vec::new());
        t.track = vec![[0.0, 0.0, 0.0], [10.0, 1.0, 2.0]];
        assert_eq!(t.sonar_at(5.0), [0.5, 1.0]);
        assert_eq!(t.sonar_at(-1.0), [0.0, 0.0]);
        assert_eq!(t.sonar_at(20.0), [1.0, 2.0]);
    }
}
