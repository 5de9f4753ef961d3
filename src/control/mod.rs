//! Steering from the walls: the wall-following controller that turns the engine's target
//! (ρ*, α*) into velocity set-points ([`wall_follow`]) and the clear way along a direction
//! ([`clearance`]). Pure and deterministic: no I/O, no threads, no clock of its own.

pub mod clearance;
pub mod local_wall;
pub mod wall_follow;
