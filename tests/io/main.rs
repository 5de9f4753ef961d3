//! Input and output tests in one binary: the command line, pool calibration (score, tune), decoders under fuzzing, format round
//! trips, MCAP recording and replay, and the real recordings in ../shared/data.

#[path = "../common/mod.rs"]
mod common;

mod calibration;
mod cli;
mod decoder_fuzz;
mod format_round_trip;
mod foxglove_channels;
mod mcap_replay;
mod mcap_resync;
mod nav_input;
mod real_data;
mod reliability;
mod structured_damage;
