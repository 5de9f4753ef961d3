//! Live operation: serial reader threads that keep the heads talking, heading inputs, and the
//! bounded event channel that never blocks a reader (the oldest events are dropped and counted
//! when the consumer falls behind).

pub mod backoff;
pub mod channel;
pub mod discovery;
pub mod dvl;
pub mod heading;
pub mod heading_status;
pub mod link;
pub mod mavlink_heading;
pub mod remote;
pub mod serial;
pub mod sonar_control;

pub use channel::{DropOldestSender, EventSender, drop_oldest_channel, event_channel};
pub use serial::{SerialConfig, SerialHandle, SourceState, SourceStatus, spawn_serial};
pub use sonar_control::ScanConfig;

/// Receive time now, Unix seconds.
pub fn now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}
