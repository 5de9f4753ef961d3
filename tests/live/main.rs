//! Live tests in one binary: fake Tritech and Ping360 heads over pseudo-terminals, TCP and UDP
//! on loopback, the console on a live source, navigation live, the WebSocket server and remote
//! viewers, and wall ids live and replayed.

#[path = "../common/mod.rs"]
mod common;

mod console_live;
mod console_nav;
mod drive;
mod foxglove_ws;
mod live_nav;
mod live_pty;
mod wall_ids;
