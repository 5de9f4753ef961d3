//! Tritech SeaNet serial protocol (Micron, SeaKing and relatives).
//!
//! A packet is `'@'`, four ASCII hex digits L, L again as u16 LE, tx node, rx node, byte count,
//! message type, sequence byte, node, payload, 0x0A: L + 6 bytes in all. Byte offsets below are
//! from the `'@'`, as in Tritech's documentation and the public drivers.

mod framer;
pub(crate) mod head_data;
mod messages;

pub use framer::{Framer, Packet};
pub use head_data::{HeadData, HeadDataError, NibbleOrder, hd_ctrl};
pub use messages::{
    Alive, BbUserData, HeadCommand, VersionData, encode_packet, mt_reboot, mt_send_bb_user,
    mt_send_data, mt_send_version,
};

/// Message types (byte 10).
pub mod mt {
    /// Reply to mtSendVersion.
    pub const VERSION_DATA: u8 = 1;
    /// One scan line.
    pub const HEAD_DATA: u8 = 2;
    /// Sent about once a second by an idle head.
    pub const ALIVE: u8 = 4;
    /// Reply to mtSendBBUser.
    pub const BB_USER_DATA: u8 = 6;
    /// Reboot the head.
    pub const REBOOT: u8 = 16;
    /// Configure the head.
    pub const HEAD_COMMAND: u8 = 19;
    /// Ask for version data.
    pub const SEND_VERSION: u8 = 23;
    /// Ask for the user (BBUser) block.
    pub const SEND_BB_USER: u8 = 24;
    /// Ask for the next scan line(s).
    pub const SEND_DATA: u8 = 25;
}

/// Node number of a sonar head on the serial line.
pub const SONAR_NODE: u8 = 2;
/// Node number of the controlling computer.
pub const HOST_NODE: u8 = 0xFF;
/// Head bearings per circle (1/16 gradian).
pub const STEPS_PER_CIRCLE: f64 = 6400.0;
