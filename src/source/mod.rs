//! Where pings come from. Every source produces the same [`event::Event`]s.

pub mod event;
pub mod feeder;
pub mod sim;
pub mod user_files;
pub mod wire;

pub use event::{
    DeviceMeta, Event, Heading, Nav, Ping, SkippedBytes, Vehicle, WireFrame, WireProtocol,
};
pub mod file;
pub mod heading_track;
pub mod input;
pub mod live;
pub mod nav_track;
pub mod record;
pub mod replay;
pub mod scan_tracker;
