//! `follow`: wall following in a closed-loop simulation ([`sonarwall::runtime::closed_loop`]),
//! its summary as text or one JSON object, and the run recorded with its commands and the true
//! track.

use std::path::Path;

use sonarwall::control::wall_follow::{FollowParams, Side};
use sonarwall::engine::params::MotionChoice;
use sonarwall::runtime::closed_loop::{FollowRun, FollowStep, FollowSummary, run_follow};
use sonarwall::source::record::Recorder;
use sonarwall::source::sim::follow_scenes::{follow_scene, follow_scene_names};
use sonarwall::source::sim::wire::{SCENES, encode, load_scene};
use sonarwall::source::{Event, sim::Scene};
use sonarwall::ui::follow_png::FollowPlot;

use super::Failure;
pub use super::args::FollowArgs;

/// The scene for `name`: a follow scene (mirrored for the left wall, so the same turns are
/// made), else a shipped scene or a scene file.
fn scene_for(name: &str, side: Side) -> Result<Scene, Failure> {
    if let Some(s) = follow_scene(name, side == Side::Left) {
        return Ok(s);
    }
    load_scene(name).map_err(|e| {
        let shipped: Vec<&str> = SCENES.iter().map(|(n, _)| *n).collect();
        Failure::Input(format!(
            "{e}; follow scenes: {}; shipped scenes: {}",
            follow_scene_names().join(", "),
            shipped.join(", ")
        ))
    })
}

/// `follow`.
pub fn follow(a: &FollowArgs) -> Result<(), Failure> {
    let mut scene = scene_for(&a.scene, a.side)?;
    if let Some(c) = a.current {
        scene.current_ne = c;
    }
    if let Some(s) = a.seconds {
        if !(s.is_finite() && s > 0.0 && s <= 86_400.0) {
            return Err(Failure::Usage(format!("--seconds {s}: expected 0–86400")));
        }
        scene.duration_s = s;
    }
    scene
        .validate()
        .map_err(|e| Failure::Usage(e.to_string()))?;
    let follow = FollowParams {
        side: a.side,
        distance_m: a.distance,
        speed_mps: a.speed,
        ..FollowParams::default()
    };
    follow.validate().map_err(Failure::Usage)?;
    let mut run = FollowRun::new(scene, follow);
    run.seed = a.seed;
    run.params = super::inputs::load_params(a.params.as_deref(), None)?;
    let motion = a.motion.unwrap_or(MotionChoice::Nav);
    run.nav = matches!(motion, MotionChoice::Nav | MotionChoice::Auto);
    run.params.motion.source = match motion {
        MotionChoice::Auto => MotionChoice::Nav,
        m => m,
    };
    for p in [&a.out, &a.plot].into_iter().flatten() {
        if p.exists() {
            return Err(Failure::Usage(format!(
                "{}: exists; give another name (nothing is overwritten)",
                p.display()
            )));
        }
    }
    let mut plot = FollowPlot {
        walls: run.scene.walls.iter().map(wall_polyline).collect(),
        title: format!(
            "sonarwall follow {}: {:?} wall at {:.2} m, {:.2} m/s, seed {}",
            a.scene, a.side, a.distance, a.speed, a.seed
        ),
        ..FollowPlot::default()
    };
    let mut travelled = 0.0;
    let mut add = |step: &FollowStep| {
        if let Some(q) = plot.track.last() {
            travelled += (step.true_ne[0] - q[0]).hypot(step.true_ne[1] - q[1]);
        }
        plot.track.push(step.true_ne);
        let along = step.output.angle_error_deg.is_some_and(|e| e.abs() < 30.0);
        let err = step.true_distance_error_m.filter(|_| along);
        plot.errors.push((travelled, err));
    };
    let summary = match &a.out {
        Some(path) => record_run(&run, path, &mut add)?,
        None => run_follow(&run, |_, step| {
            add(step);
            Ok(())
        })
        .map_err(Failure::Input)?,
    };
    if let Some(path) = &a.plot {
        let img = sonarwall::ui::follow_png::render(&plot, 1200);
        sonarwall::ui::save_png(path, &img)
            .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    }
    if a.json {
        let text = serde_json::to_string(&summary).map_err(|e| Failure::Input(e.to_string()))?;
        println!("{text}");
    } else {
        print_summary(&a.scene, &run, &summary);
    }
    Ok(())
}

/// Runs and records: the sonar's frames, headings and fixes as any recording has them, and
/// `/follow` with every step's commands, the follower's state and the true track.
fn record_run(
    run: &FollowRun,
    path: &Path,
    add: &mut dyn FnMut(&FollowStep),
) -> Result<FollowSummary, Failure> {
    let io = |e: std::io::Error| Failure::Input(format!("{}: {e}", path.display()));
    let mut rec = Recorder::create(path).map_err(io)?;
    let channel = rec
        .json_channel("/follow", "sonarwall.FollowStep", FOLLOW_STEP_SCHEMA)
        .map_err(io)?;
    let protocol = run.scene.sonar.protocol;
    let summary = run_follow(run, |events, step| {
        for ev in events {
            match ev {
                Event::Ping(p) => rec.frame(protocol, p.time_s, &encode(p, protocol))?,
                other => rec.event(other)?,
            }
        }
        add(step);
        let data = serde_json::to_vec(step).map_err(std::io::Error::other)?;
        rec.json(channel, step.t_s, &data)
    })
    .map_err(Failure::Input)?;
    rec.finish().map_err(io)?;
    Ok(summary)
}

/// A wall's corner points, closed back to the first when the wall is.
fn wall_polyline(w: &sonarwall::source::sim::WallSpec) -> Vec<[f64; 2]> {
    let mut v = w.points.clone();
    if w.closed
        && let Some(&first) = w.points.first()
    {
        v.push(first);
    }
    v
}

/// JSON Schema of a `/follow` message.
const FOLLOW_STEP_SCHEMA: &str = r#"{
  "type": "object",
  "description": "One step of a closed-loop wall-following run",
  "properties": {
    "t_s": {"type": "number", "description": "time since the start (s)"},
    "true_ne": {"type": "array", "items": {"type": "number"}, "description": "true position (north, east; m)"},
    "true_heading_deg": {"type": "number"},
    "true_distance_error_m": {"type": ["number", "null"], "description": "true distance to the followed wall less the set distance (m)"},
    "output": {
      "type": "object",
      "properties": {
        "command": {"type": "object", "properties": {"surge_mps": {"type": "number"}, "sway_mps": {"type": "number"}, "yaw_rate_dps": {"type": "number"}}},
        "stopped": {"type": ["object", "null"], "description": "why the vehicle is held: {why: no_target|target_stale|heading_stale|wall_ahead, ...}"},
        "distance_error_m": {"type": ["number", "null"]},
        "angle_error_deg": {"type": ["number", "null"]},
        "clearance_ahead_m": {"type": ["number", "null"]}
      }
    }
  }
}"#;

fn print_summary(name: &str, run: &FollowRun, s: &FollowSummary) {
    let f = &run.follow;
    println!(
        "follow {name}: {:?} wall at {:.2} m, {:.2} m/s, {:.0} s ({} pings), motion {}",
        f.side,
        f.distance_m,
        f.speed_mps,
        s.seconds,
        s.pings,
        if run.nav { "nav" } else { "sweep/none" }
    );
    println!(
        "  distance error: RMS {:.3} m, max {:.3} m",
        s.distance_error_rms_m, s.distance_error_max_m
    );
    println!(
        "  closest approach {:.2} m{}; travelled {:.1} m; turned {:.0} deg",
        s.closest_approach_m,
        if s.collided { " (COLLIDED)" } else { "" },
        s.travelled_m,
        s.turned_deg
    );
    if s.stops.is_empty() {
        println!("  no stops");
    }
    for st in &s.stops {
        println!("  stop at {:.1} s: {}", st.t_s, st.why);
    }
}
