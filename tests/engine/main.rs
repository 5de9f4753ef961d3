//! Engine and scene tests in one binary (one link of the crate and its GUI dependencies):
//! accuracy sweeps, defaults' evidence, determinism, properties, shipped scenes.

#[path = "../common/mod.rs"]
mod common;

mod boulders;
mod defaults_evidence;
mod engine_determinism;
mod follow;
mod girona_scene;
mod motion;
mod motion_hard_cases;
mod param_crashes;
mod params_budget;
mod proptest_engine;
mod scan_geometry;
mod scenes;
mod sweep_motion;
mod synthetic_room;
