//! The console's state, apart from its drawing: which source is open, where playback stands,
//! the engine and what it produced, and the sweep image being painted. `src/ui` renders this
//! and sends it commands; nothing here knows about egui.

pub mod ab;
pub mod bookmarks;
pub mod calibrating;
pub mod explain;
pub mod exporting;
pub mod file_browser;
pub mod head_state;
pub mod history_pass;
pub mod live_follower;
pub mod markers;
pub mod motion_status;
pub mod param_history;
pub mod playback;
pub mod presets;
pub mod serving;
pub mod session;
pub mod sweep_image;
pub mod wall_ids;
pub mod workbench;

pub use session::{Command, LiveStart, Mode, Session, SourceInfo};
pub use sweep_image::SweepImage;

/// The controller output's state and the address check, for the console's Controller panel
/// (the engine thread owns the output).
pub use crate::runtime::ControllerStatus;
pub use crate::runtime::controller::check_spec as check_controller_spec;
pub use crate::runtime::drive::{DriveCommand, DriveStatus};
