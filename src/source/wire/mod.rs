//! Wire frames ↔ [`super::Ping`]: the application side of the codecs in `protocol/`, which know
//! nothing of pings, mounting or the engine.

pub mod ping360;
pub mod tritech;

pub use ping360::Ping360Ping;
pub use tritech::{HeadGeometry, PingOptions, TritechPing, head_angle_of};
