//! What the console opens and how an automated run drives it: shared by the app, the source bar
//! and the command line.

use std::path::PathBuf;

/// What to open at start.
#[derive(Debug, Clone)]
pub enum StartSource {
    /// The bundled demo dive.
    Demo,
    /// A recording.
    File(PathBuf),
    /// A shipped scene in the simulator.
    Simulator(String),
    /// A live sonar.
    Live(Box<crate::console::LiveStart>),
    /// A remote sonarwall serving at `ws://HOST:PORT`, watched as a pure viewer.
    Remote(String),
}

/// Publish the console over the Foxglove WebSocket protocol (`--serve`, `--serve-control`).
pub use crate::console::workbench::ServeRequest;

/// Options for automated runs (CI screenshots).
#[derive(Debug, Clone, Default)]
pub struct AutoRun {
    /// Save a screenshot here once the picture is up…
    pub screenshot: Option<PathBuf>,
    /// …after this many frames, then quit.
    pub frames: u32,
    /// Start playing at this speed.
    pub play_speed: Option<f64>,
    /// Turn every overlay on (for measuring the frame time).
    pub all_overlays: bool,
    /// Window size (logical points) instead of 1366×768.
    pub window: Option<(f32, f32)>,
    /// Open the Map window.
    pub show_map: bool,
    /// Open the pool calibration section.
    pub show_calibration: bool,
    /// A navigation log to open the recording with.
    pub nav: Option<PathBuf>,
    /// Where the vehicle's motion comes from (`view --motion`), over the saved parameters'.
    pub motion: Option<crate::engine::params::MotionChoice>,
}
