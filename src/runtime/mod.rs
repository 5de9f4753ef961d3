//! Live pipeline glue: the engine on its own thread, taking events and parameter commands and
//! publishing extraction lines, snapshots for a UI, controller datagrams and a recording.

pub mod closed_loop;
pub mod controller;
pub mod controller_status;
pub mod drive;
pub mod engine_thread;
pub mod headless;
pub mod live;
pub mod obstacle_distance;
pub mod recording;
pub mod serve;

pub use controller::{Controller, ControllerMessage};
pub use controller_status::ControllerStatus;
pub use engine_thread::{EngineCommand, EngineHandle, Forwarded, LiveOptions, spawn_engine};
pub use live::{LiveConfig, LivePipeline};
