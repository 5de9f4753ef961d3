//! Boulders are not walls: a tunnel whose floor has boulders lying against both walls (strong,
//! short returns, 0.15–0.2 m radius), the vehicle following the east wall 0.8 m off it, standing
//! and moving. No wall may be built from a boulder (a controller would steer round an obstacle
//! that is not a wall, or follow a wall that is not there); every real wall is found.

use crate::common;

use common::sweep::{self, Disturb};
use sonarwall::engine::Params;
use sonarwall::source::sim::{Rock, Scene, SonarSetup, WallSpec, Waypoint};

/// The tunnel of the sweeps without its side opening (walls at east ±2 m, the south end at
/// −9 m), with boulders against both walls every 1.7–2.3 m.
fn boulder_tunnel(start_ne: [f64; 2], velocity_ne: [f64; 2], revs: f64) -> Scene {
    let rate = 20.0;
    let duration = revs * 10.0 + 0.5 / rate;
    let mut rocks = Vec::new();
    let mut north = -8.0;
    let mut k = 0;
    while north < 11.0 {
        let r = [0.15, 0.2, 0.17][k % 3];
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        rocks.push(Rock {
            center: [north, side * (2.0 - r)],
            radius_m: r,
        });
        north += [1.7, 2.3, 2.0][k % 3];
        k += 1;
    }
    let end = duration + 1.0;
    Scene {
        name: "boulder tunnel".into(),
        sonar: SonarSetup {
            range_m: 10.0,
            bins: 500,
            step_deg: 1.8,
            ping_rate_hz: rate,
            ..SonarSetup::default()
        },
        walls: vec![WallSpec {
            points: vec![[12.0, -2.0], [-9.0, -2.0], [-9.0, 2.0], [12.0, 2.0]],
            closed: false,
            roughness_m: 0.01,
            smooth: false,
        }],
        rocks,
        trajectory: vec![
            Waypoint {
                t_s: 0.0,
                ne: start_ne,
                heading_deg: 10.0,
            },
            Waypoint {
                t_s: end,
                ne: [
                    start_ne[0] + velocity_ne[0] * end,
                    start_ne[1] + velocity_ne[1] * end,
                ],
                heading_deg: 10.0,
            },
        ],
        duration_s: duration,
        nav: Some(sweep::rough_nav()),
        current_ne: [0.0; 2],
    }
}

fn check(label: &str, scene: Scene, seeds: std::ops::Range<u64>) -> Vec<String> {
    let p = Params::default();
    let mut fails = Vec::new();
    for seed in seeds {
        let r = sweep::run(scene.clone(), &p, Disturb::default(), seed);
        fails.extend(sweep::check(
            &format!("{label}, seed {seed}"),
            &r,
            &[0, 1, 2],
            &p.target,
        ));
    }
    fails
}

#[test]
fn no_wall_is_built_from_a_boulder_standing_or_moving() {
    let mut fails = check(
        "standing",
        boulder_tunnel([-1.0, 1.2], [0.0, 0.0], 3.0),
        500..503,
    );
    fails.extend(check(
        "at 0.2 m/s",
        boulder_tunnel([-4.0, 1.2], [0.2, 0.0], 3.0),
        510..513,
    ));
    fails.extend(check(
        "at 0.4 m/s",
        boulder_tunnel([-6.0, 1.2], [0.4, 0.0], 3.0),
        520..522,
    ));
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

/// The length rule is what keeps the boulders out: without it they become walls.
#[test]
fn without_the_length_minimum_boulders_become_walls() {
    let mut p = Params::default();
    p.refit.min_length_m = 0.0;
    let r = sweep::run(
        boulder_tunnel([-1.0, 1.2], [0.0, 0.0], 3.0),
        &p,
        Disturb::default(),
        500,
    );
    let fails = sweep::check("without the length minimum", &r, &[0, 1, 2], &p.target);
    assert!(
        fails.iter().any(|f| f.contains("false wall")),
        "no boulder became a wall: {fails:?}"
    );
}
