//! Wall following in the loop, in the debug suite: a corner turned and a dead end stopped
//! short of, with sonar noise, heading noise and a cross current, judged from the scene's own
//! polylines; and the same corner failed when the target comes a revolution late or with α*'s
//! sign flipped, so the judging can see a broken loop. The sweeps over 20 seeds per scene are in
//! `tests/release_checks.rs`.

use sonarwall::control::wall_follow::Side;
use sonarwall::runtime::closed_loop::Faults;

use crate::common::follow::{Judged, judge, scene};

/// Held: the distance within 0.10 m RMS and 0.30 m at worst, never within 0.5 m of a wall.
fn held(j: &Judged) -> bool {
    j.rms_m <= 0.10 && j.max_m <= 0.30 && j.closest_m >= 0.5
}

/// The corner done: held all the way, turned 90° left and on 10 m past it.
fn turned_the_corner(j: &Judged) -> bool {
    held(j) && (j.turned_deg + 90.0).abs() < 15.0 && j.travelled_m > 25.0
}

#[test]
fn the_vehicle_turns_the_corner_holding_a_metre_from_the_right_wall() {
    let j = judge(
        scene("corner", Side::Right, [0.0, 0.1]),
        Side::Right,
        3,
        Faults::default(),
        true,
    );
    assert!(turned_the_corner(&j), "{j:?}");
}

#[test]
fn at_a_dead_end_the_vehicle_stops_at_least_0_8_m_short_and_says_why() {
    let j = judge(
        scene("dead-end", Side::Left, [0.0, 0.1]),
        Side::Left,
        4,
        Faults::default(),
        true,
    );
    let ahead = j.ahead_at_end_m.expect("the end wall ahead");
    assert!((0.8..1.3).contains(&ahead), "{ahead} {j:?}");
    assert!(j.closest_m >= 0.5, "{j:?}");
    assert!(
        j.stops.iter().any(|(_, why)| why.contains("wall ahead")),
        "{j:?}"
    );
}

#[test]
fn a_target_a_revolution_late_or_with_alpha_flipped_fails_the_corner() {
    let base = |faults| {
        judge(
            scene("corner", Side::Right, [0.0, 0.1]),
            Side::Right,
            3,
            faults,
            true,
        )
    };
    let late = base(Faults {
        target_delay_s: 8.0,
        ..Faults::default()
    });
    eprintln!("late by a revolution: {late:?}");
    assert!(
        !turned_the_corner(&late),
        "late by a revolution and still turned: {late:?}"
    );
    let flipped = base(Faults {
        flip_alpha: true,
        ..Faults::default()
    });
    assert!(
        !turned_the_corner(&flipped),
        "alpha flipped and still turned: {flipped:?}"
    );
}

#[test]
fn through_mavlink_over_loopback_udp_to_a_fake_ardusub_the_corner_is_turned_as_directly() {
    use sonarwall::control::wall_follow::FollowParams;
    use sonarwall::runtime::closed_loop::FollowRun;
    use sonarwall::runtime::drive::DriveMode;
    for mode in [DriveMode::Velocity, DriveMode::Sticks] {
        let mut run = FollowRun::new(
            scene("corner", Side::Right, [0.0, 0.1]),
            FollowParams::default(),
        );
        run.seed = 3;
        run.mavlink = Some(mode);
        let j = crate::common::follow::judge_run(&run);
        assert!(turned_the_corner(&j), "{mode:?}: {j:?}");
    }
}
