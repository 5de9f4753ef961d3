//! Scenes built for wall following (`sonarwall follow --scene NAME`): tunnels from a centre
//! line with bends, a corner, a side opening, a narrowing, boulders and a dead end, and a pool
//! to lap. Each starts the vehicle 1 m from its right wall, facing along the tunnel, and says
//! how long a run at 0.3 m/s takes to its end.

use super::{NavSpec, Rock, Scene, SonarSetup, WallSpec, Waypoint};
use crate::source::WireProtocol;

/// The follow scenes: (name, what it tests).
pub const FOLLOW_SCENES: [(&str, &str); 7] = [
    (
        "bends",
        "a 100 m tunnel, 3 m wide, with bends of 5 to 20 m radius either way",
    ),
    (
        "corner",
        "a 3 m tunnel that turns 90 degrees left at a sharp corner",
    ),
    (
        "opening",
        "a 3 m tunnel with a 2 m side chamber opening on the right",
    ),
    (
        "narrowing",
        "a 3 m tunnel narrowing to 1.6 m and widening again",
    ),
    (
        "boulders",
        "a 3 m tunnel with boulders of 0.2 to 0.4 m against the right wall",
    ),
    ("dead-end", "a 2 m tunnel closed 20 m ahead"),
    ("pool", "a 10 m by 8 m pool to lap along its walls"),
];

/// A follow scene by name, mirrored east–west when `mirror` (a scene for the left wall).
pub fn follow_scene(name: &str, mirror: bool) -> Option<Scene> {
    let mut s = match name {
        "bends" => tunnel(name, &bends(), 3.0),
        "corner" => corner(),
        "opening" => opening(),
        "narrowing" => narrowing(),
        "boulders" => boulders(),
        "dead-end" => dead_end(),
        "pool" => pool(),
        _ => return None,
    };
    if mirror {
        mirror_east(&mut s);
    }
    Some(s)
}

/// The names, for messages.
pub fn follow_scene_names() -> Vec<&'static str> {
    FOLLOW_SCENES.iter().map(|(n, _)| *n).collect()
}

/// A Micron-like head scanning all round: 1.8° steps at 25 pings a second, 10 m range.
fn sonar() -> SonarSetup {
    SonarSetup {
        protocol: WireProtocol::Tritech,
        range_m: 10.0,
        bins: 400,
        step_deg: 1.8,
        sector_deg: None,
        ping_rate_hz: 25.0,
        gain: 1.0,
        beam_width_deg: 3.0,
    }
}

/// A scene with `walls`, the vehicle at `start` (north, east, heading) and a run of `seconds`.
fn scene(name: &str, walls: Vec<WallSpec>, start: [f64; 3], seconds: f64) -> Scene {
    Scene {
        name: name.into(),
        sonar: sonar(),
        walls,
        rocks: Vec::new(),
        trajectory: vec![Waypoint {
            t_s: 0.0,
            ne: [start[0], start[1]],
            heading_deg: start[2],
        }],
        duration_s: seconds,
        nav: Some(NavSpec {
            rate_hz: 5.0,
            noise_m: 0.01,
            scale_error: 0.0,
            origin_ne: [0.0; 2],
        }),
        current_ne: [0.0; 2],
    }
}

fn open_wall(points: Vec<[f64; 2]>) -> WallSpec {
    WallSpec {
        points,
        closed: false,
        roughness_m: 0.02,
        smooth: false,
    }
}

/// A centre line: straight runs and arcs, as (length m, turn deg; + = right) pieces.
fn bends() -> Vec<(f64, f64)> {
    vec![
        (8.0, 0.0),
        // R = 10 m, 45° right.
        (10.0 * 45f64.to_radians(), 45.0),
        (10.0, 0.0),
        // R = 5 m, 90° left.
        (5.0 * 90f64.to_radians(), -90.0),
        (12.0, 0.0),
        // R = 20 m, 60° right.
        (20.0 * 60f64.to_radians(), 60.0),
        (8.0, 0.0),
        // R = 8 m, 15° left.
        (8.0 * 15f64.to_radians(), -15.0),
        // On to 108 m: a run covers 100 m and stays inside.
        (31.0, 0.0),
    ]
}

/// The centre line's points every ≤ 0.5 m from the origin heading north, with their headings.
fn centre_line(pieces: &[(f64, f64)]) -> Vec<([f64; 2], f64)> {
    let mut p = [-4.0, 0.0];
    let mut h = 0.0_f64;
    let mut out = vec![(p, h)];
    // Straight back past the start, so the vehicle sees a wall behind it too.
    p = [0.0, 0.0];
    out.push((p, h));
    for &(len, turn) in pieces {
        let n = (len / 0.5).ceil().max(1.0) as usize;
        for _ in 0..n {
            let step = len / n as f64;
            let dh = turn / n as f64;
            // The chord of the arc, at its mid heading.
            let mid = (h + dh / 2.0).to_radians();
            p = [p[0] + step * mid.cos(), p[1] + step * mid.sin()];
            h += dh;
            out.push((p, h));
        }
    }
    out
}

/// A tunnel `width` wide along `pieces`, the vehicle 1 m from its right wall; the run lasts
/// until 8 m short of its open far end at 0.3 m/s, with 10 s to get going.
fn tunnel(name: &str, pieces: &[(f64, f64)], width: f64) -> Scene {
    let line = centre_line(pieces);
    let side = |sign: f64| -> Vec<[f64; 2]> {
        line.iter()
            .map(|(c, h)| {
                let r = (h + 90.0).to_radians();
                [
                    c[0] + sign * width / 2.0 * r.cos(),
                    c[1] + sign * width / 2.0 * r.sin(),
                ]
            })
            .collect()
    };
    let length: f64 = pieces.iter().map(|p| p.0).sum();
    let start = [0.0, width / 2.0 - 1.0, 0.0];
    scene(
        name,
        vec![open_wall(side(1.0)), open_wall(side(-1.0))],
        start,
        (length - 8.0) / 0.3 + 10.0,
    )
}

fn corner() -> Scene {
    let right = vec![[-5.0, 1.5], [16.5, 1.5], [16.5, -25.0]];
    let left = vec![[-5.0, -1.5], [13.5, -1.5], [13.5, -25.0]];
    scene(
        "corner",
        vec![open_wall(right), open_wall(left)],
        [0.0, 0.5, 0.0],
        // 16 m north, the turn, then 15 m west.
        110.0,
    )
}

fn opening() -> Scene {
    let right = vec![
        [-5.0, 1.5],
        [10.0, 1.5],
        [10.0, 3.5],
        [12.0, 3.5],
        [12.0, 1.5],
        [30.0, 1.5],
    ];
    let left = vec![[-5.0, -1.5], [30.0, -1.5]];
    scene(
        "opening",
        vec![open_wall(right), open_wall(left)],
        [0.0, 0.5, 0.0],
        80.0,
    )
}

fn narrowing() -> Scene {
    // 3 m wide, then over 3 m down to 1.6 m (the right wall steps in 0.7 m, the left 0.7 m),
    // 6 m narrow, and back out.
    let right = vec![
        [-5.0, 1.5],
        [8.0, 1.5],
        [11.0, 0.8],
        [17.0, 0.8],
        [20.0, 1.5],
        [32.0, 1.5],
    ];
    let left = vec![
        [-5.0, -1.5],
        [8.0, -1.5],
        [11.0, -0.8],
        [17.0, -0.8],
        [20.0, -1.5],
        [32.0, -1.5],
    ];
    scene(
        "narrowing",
        vec![open_wall(right), open_wall(left)],
        [0.0, 0.5, 0.0],
        85.0,
    )
}

fn boulders() -> Scene {
    let mut s = tunnel("boulders", &[(34.0, 0.0)], 3.0);
    s.rocks = [(6.0, 0.2), (11.0, 0.3), (17.0, 0.4), (24.0, 0.25)]
        .iter()
        .map(|&(n, r)| Rock {
            center: [n, 1.5 - r],
            radius_m: r,
        })
        .collect();
    s
}

fn dead_end() -> Scene {
    let wall = vec![[-5.0, 1.0], [20.0, 1.0], [20.0, -1.0], [-5.0, -1.0]];
    // 20 m at 0.3 m/s and time to stop and wait.
    scene("dead-end", vec![open_wall(wall)], [0.0, 0.0, 0.0], 90.0)
}

fn pool() -> Scene {
    let wall = WallSpec {
        points: vec![[5.0, -4.0], [5.0, 4.0], [-5.0, 4.0], [-5.0, -4.0]],
        closed: true,
        roughness_m: 0.015,
        smooth: true,
    };
    // Three laps of 36 m less the corners cut at 1 m: about 3 × 24 m at 0.3 m/s, and the
    // corners' turns.
    scene("pool", vec![wall], [-2.0, 3.0, 0.0], 450.0)
}

/// The scene mirrored east–west: its right wall becomes its left.
fn mirror_east(s: &mut Scene) {
    for w in &mut s.walls {
        for p in &mut w.points {
            p[1] = -p[1];
        }
    }
    for r in &mut s.rocks {
        r.center[1] = -r.center[1];
    }
    for w in &mut s.trajectory {
        w.ne[1] = -w.ne[1];
        w.heading_deg = (360.0 - w.heading_deg).rem_euclid(360.0);
    }
    s.current_ne[1] = -s.current_ne[1];
    s.name = format!("{} (mirrored)", s.name);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_follow_scene_is_valid_and_starts_a_metre_from_its_right_wall() {
        for (name, _) in FOLLOW_SCENES {
            for mirror in [false, true] {
                let s = follow_scene(name, mirror).expect(name);
                s.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
                let p = s.pose(0.0);
                let segs = s.segments();
                let side = if mirror { -90.0 } else { 90.0 };
                let (d, _, _) = s
                    .ray(&segs, p.north, p.east, p.heading_deg + side)
                    .unwrap_or_else(|| panic!("{name}: no wall beside"));
                assert!((d - 1.0).abs() < 1e-6, "{name} mirror {mirror}: {d}");
            }
        }
    }

    #[test]
    fn the_bending_tunnel_is_a_hundred_metres_long_and_bends_both_ways() {
        let pieces = bends();
        let length: f64 = pieces.iter().map(|p| p.0).sum();
        assert!((105.0..110.0).contains(&length), "{length}");
        assert!(pieces.iter().any(|p| p.1 > 0.0) && pieces.iter().any(|p| p.1 < 0.0));
    }
}
