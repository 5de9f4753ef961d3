//! The command line's names for the crate's enumerations (formats, protocols, nibble orders,
//! when to write a line), each with its help text: the one place those names are spelled, so
//! that the layers below know nothing of clap.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use sonarwall::engine::params::MotionChoice;
use sonarwall::protocol::tritech::NibbleOrder;
use sonarwall::report::Every;
use sonarwall::source::WireProtocol;
use sonarwall::source::file::Format;

/// One accepted value: its name on the command line, what it means, and the help line.
pub type Choice<T> = (&'static str, T, &'static str);

/// Recording formats (`--input-format`).
pub const FORMATS: &[Choice<Format>] = &[
    ("v4log", Format::V4log, "SeaNet Pro .V4LOG"),
    (
        "tritech",
        Format::Tritech,
        "Raw Tritech SeaNet serial bytes",
    ),
    ("ping", Format::Ping, "Raw Ping protocol bytes (Ping360)"),
    ("ping-viewer", Format::PingViewer, "Ping Viewer .bin log"),
    (
        "girona",
        Format::Girona,
        "University of Girona MSIS dataset (…IS.log with …SETUP.log and …MTI.log)",
    ),
    (
        "udphub",
        Format::UdpHub,
        "A serial-to-UDP hub log, `time;ip;port;hex bytes` per line",
    ),
    (
        "mcap",
        Format::Mcap,
        "An MCAP recording (sonarwall's own, or unchunked/uncompressed from other tools)",
    ),
];

/// Wire protocols (`--protocol`).
pub const PROTOCOLS: &[Choice<WireProtocol>] = &[
    (
        "tritech",
        WireProtocol::Tritech,
        "Tritech SeaNet (mtHeadData)",
    ),
    (
        "ping360",
        WireProtocol::Ping360,
        "Blue Robotics Ping protocol (Ping360 device_data)",
    ),
];

/// Tritech 4-bit nibble orders (`--nibbles`).
pub const NIBBLES: &[Choice<NibbleOrder>] = &[
    (
        "high-first",
        NibbleOrder::HighFirst,
        "High nibble is the nearer bin",
    ),
    (
        "low-first",
        NibbleOrder::LowFirst,
        "Low nibble is the nearer bin",
    ),
];

/// When a line is written (`--every`).
pub const EVERY: &[Choice<Every>] = &[
    (
        "scan",
        Every::Scan,
        "After each revolution or sector sweep, and once at the end",
    ),
    ("ping", Every::Ping, "After every ping"),
];

/// `--motion`.
pub const MOTIONS: &[Choice<MotionChoice>] = &[
    (
        "auto",
        MotionChoice::Auto,
        "The navigation when the input has one, else the sweep's own estimate",
    ),
    (
        "sweep",
        MotionChoice::Sweep,
        "The velocity estimated from the sweep; navigation ignored",
    ),
    (
        "nav",
        MotionChoice::Nav,
        "The navigation only; still without it",
    ),
    (
        "none",
        MotionChoice::None,
        "The vehicle stands still, as the paper assumes",
    ),
];

/// A clap parser accepting exactly the names of `table` (listed, with their help, in `--help`)
/// and giving the value each stands for.
pub fn choice<T: Clone + Send + Sync + 'static>(
    table: &'static [Choice<T>],
) -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(
        table
            .iter()
            .map(|(name, _, help)| PossibleValue::new(*name).help(*help)),
    )
    .try_map(move |s: String| {
        table
            .iter()
            .find(|(name, _, _)| *name == s)
            .map(|(_, v, _)| v.clone())
            .ok_or_else(|| format!("{s}: not one of the accepted values"))
    })
}

/// `--side` (wall following).
pub const SIDES: &[Choice<sonarwall::control::wall_follow::Side>] = &[
    (
        "right",
        sonarwall::control::wall_follow::Side::Right,
        "The wall on the right (the paper's front-right quadrant)",
    ),
    (
        "left",
        sonarwall::control::wall_follow::Side::Left,
        "The wall on the left",
    ),
];

/// `--drive-mode`.
pub const DRIVE_MODES: &[Choice<sonarwall::runtime::drive::DriveMode>] = &[
    (
        "velocity",
        sonarwall::runtime::drive::DriveMode::Velocity,
        "SET_POSITION_TARGET_LOCAL_NED velocities in GUIDED (needs a position estimate)",
    ),
    (
        "sticks",
        sonarwall::runtime::drive::DriveMode::Sticks,
        "MANUAL_CONTROL sticks in ALT_HOLD or STABILIZE",
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_has_the_name_the_crate_gives_it() {
        for (name, f, _) in FORMATS {
            assert_eq!(*name, f.name());
        }
        for (name, p, _) in PROTOCOLS {
            assert_eq!(*name, p.name());
        }
    }
}
