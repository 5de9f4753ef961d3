//! The one live pipeline: a serial sonar and an optional heading input feeding the engine thread,
//! which extracts, records and drives the controller. Headless `live` and the console both start
//! it with [`start`]; they differ only in what they read from it (lines, or forwarded events and
//! snapshots).

use std::path::PathBuf;

use crossbeam_channel::Receiver;

use super::engine_thread::{EngineHandle, Forwarded, LiveOptions, spawn_engine};
use crate::engine::Params;
use crate::report::extract::Every;
use crate::report::json::ExtractLine;
use crate::source::live::heading::{HeadingHandle, HeadingInput, spawn_heading};
use crate::source::live::{SerialConfig, SerialHandle, event_channel, spawn_serial};

/// Events queued between the readers and the engine thread.
const ENGINE_QUEUE: usize = 20_000;
/// Events queued between the engine thread and a console's timeline.
const FORWARD_QUEUE: usize = 50_000;

/// Everything a live run needs.
#[derive(Debug, Clone)]
pub struct LiveConfig {
    /// The sonar's serial port and how to keep it talking.
    pub serial: SerialConfig,
    /// Where headings come from.
    pub heading: HeadingInput,
    /// A navigation source besides the autopilot's: a Water Linked DVL (`HOST:PORT`, from
    /// `--nav dvl:tcp://HOST:PORT`).
    pub dvl: Option<String>,
    /// Engine parameters.
    pub params: Params,
    /// When an extraction line is due.
    pub every: Every,
    /// Controller address (`udp://HOST:PORT`).
    pub controller: Option<String>,
    /// Record everything here (MCAP).
    pub record: Option<PathBuf>,
    /// Pass every event on after extraction (a console keeps its timeline from them).
    pub forward: bool,
    /// Publish over the Foxglove WebSocket protocol (`ws://HOST:PORT`).
    pub serve: Option<String>,
    /// Let WebSocket clients change the parameters.
    pub serve_control: bool,
    /// Drive an ArduSub vehicle along the wall (`--drive`).
    pub drive: Option<super::drive::DriveRequest>,
}

/// A running live pipeline; dropping it stops the threads.
pub struct LivePipeline {
    /// The serial reader.
    pub serial: SerialHandle,
    /// The heading reader, when one was configured.
    pub heading: Option<HeadingHandle>,
    /// The DVL reader, when one was configured.
    pub dvl: Option<crate::source::live::dvl::DvlHandle>,
    /// The engine thread.
    pub engine: EngineHandle,
    /// Extraction lines as they become due.
    pub lines: Receiver<ExtractLine>,
    /// Every event after extraction, when `forward` was asked for.
    pub forwarded: Option<Receiver<Forwarded>>,
    /// Events the readers dropped because the engine queue was full.
    pub dropped: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

/// Starts the readers and the engine thread.
pub fn start(config: LiveConfig) -> Result<LivePipeline, String> {
    let (tx, rx) = event_channel(ENGINE_QUEUE);
    let (forward, forwarded) = if config.forward {
        let (t, r) = crate::source::live::drop_oldest_channel(FORWARD_QUEUE);
        (Some(t), Some(r))
    } else {
        (None, None)
    };
    // Headless runs read every line; a console reads snapshots, so its lines go nowhere.
    let (line_tx, lines) = crossbeam_channel::unbounded();
    let lines = if config.forward {
        drop(lines);
        crossbeam_channel::never()
    } else {
        lines
    };
    let heading = spawn_heading(&config.heading, tx.clone())?;
    let engine = spawn_engine(
        rx,
        config.params,
        LiveOptions {
            every: config.every,
            controller: config.controller,
            record: config.record,
            forward,
            serve: config.serve,
            serve_control: config.serve_control,
            fail_at_ping: None,
            drive: config.drive,
            heading_status: heading.as_ref().map(HeadingHandle::shared_status),
        },
        line_tx,
    )?;
    let dvl = match &config.dvl {
        Some(addr) => Some(crate::source::live::dvl::spawn_dvl(
            addr,
            tx.clone(),
            heading.as_ref().map(HeadingHandle::shared_status),
        )?),
        None => None,
    };
    let dropped = tx.dropped_counter();
    let serial = spawn_serial(config.serial, tx);
    Ok(LivePipeline {
        serial,
        heading,
        dvl,
        engine,
        lines,
        forwarded,
        dropped,
    })
}
