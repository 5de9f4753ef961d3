//! What the operator has set up beside the source, kept from one source to the next: the
//! parameters' undo history and change log, B's parameter set while comparing, the pool
//! calibration, the serving request. Console state without egui; the window renders it.

use super::calibrating::Calibration;
use super::param_history::ParamHistory;
use crate::engine::Params;

/// A request to serve every source opened over the Foxglove WebSocket protocol.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServeRequest {
    /// `ws://HOST:PORT`.
    pub spec: String,
    /// Clients may change the parameters.
    pub control: bool,
}

/// The operator's set-up, across sources.
#[derive(Default)]
pub struct Workbench {
    /// Undo, redo and the change log of the parameters.
    pub history: ParamHistory,
    /// Pool calibration: the truth, the scores, the Tune search.
    pub calibration: Calibration,
    /// The second parameter set while comparing (A/B).
    pub b_params: Option<Params>,
    /// Serve every source opened (kept across opens, like the menu's fields).
    pub serve: Option<ServeRequest>,
    /// Change-log entries from before the open source was opened (not marked on its timeline).
    pub marks_from: usize,
    /// Sources opened so far: each starts with fresh plot views.
    pub opened: u64,
}
