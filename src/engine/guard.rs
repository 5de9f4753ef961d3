//! The engine's second line of defence. A parameter set the table accepts must never crash the
//! extraction (the first line: every stage handles every accepted value), but a dive must not
//! end if one does: a panic inside a stage is caught where the engine is driven, the set that
//! did it is reported with the ping it failed on, and the engine goes on with the set in force
//! before it (or the defaults), so reading, recording, serving and the controller carry on.
//! When no set works, extraction stays off until the parameters change; pings are still
//! buffered, so the next set extracts the whole scan.

use std::fmt;

use super::param_table;
use super::params::Params;

/// One extraction that failed, for the operator: which parameters did it and what now runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineFault {
    /// Pings taken in when it failed (the failing ping is the last of them).
    pub ping: u64,
    /// That ping's time (s, the sources' clock).
    pub time_s: f64,
    /// The stage's panic message.
    pub message: String,
    /// The parameters it failed with.
    pub failed: Box<Params>,
    /// The parameters now in force; `None`: extraction is off until the parameters change.
    pub restored: Option<Box<Params>>,
}

impl EngineFault {
    /// The keys whose values the restore changed, `key: failed -> restored`.
    pub fn changes(&self) -> Vec<String> {
        let to = self.restored.as_deref().cloned().unwrap_or_default();
        param_table::diff(&self.failed, &to)
            .into_iter()
            .map(|(k, a, b)| format!("{k}: {a} -> {b}"))
            .collect()
    }
}

impl fmt::Display for EngineFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "extraction failed at ping {} ({})",
            self.ping,
            self.message.lines().next().unwrap_or("panic")
        )?;
        match &self.restored {
            Some(_) => {
                let changes = self.changes();
                if changes.is_empty() {
                    write!(f, "; restarted with the same parameters")
                } else {
                    write!(f, "; parameters restored ({})", changes.join(", "))
                }
            }
            None => write!(
                f,
                "; no parameter set works on this data, extraction is off until the parameters change"
            ),
        }
    }
}

/// The message of a caught panic.
pub fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "panic".into())
}

/// What the engine keeps for its defence: the set to go back to and the faults not yet taken.
#[derive(Debug, Clone, Default)]
pub struct Guard {
    /// The set in force before the latest change (what a fault goes back to first).
    pub previous: Option<Params>,
    /// Faults since the last [`Guard::take`], oldest first (at most [`MAX_FAULTS`]).
    pub faults: Vec<EngineFault>,
    /// No set worked: stages 3–7 are skipped until the parameters change.
    pub off: bool,
    /// Fault injection: the first extraction once this many pings are in fails as a failing
    /// stage would (tests of the defence end to end; never set by the program itself).
    pub fail_at_ping: Option<u64>,
}

/// Most faults kept untaken.
pub const MAX_FAULTS: usize = 64;

impl Guard {
    /// The set to go on with after `failed` failed: the one before it, else the defaults, else
    /// none (extraction off).
    pub fn fallback(&mut self, failed: &Params) -> Option<Params> {
        let previous = self.previous.take().filter(|p| p != failed);
        previous.or_else(|| Some(Params::default()).filter(|d| d != failed))
    }

    /// Keeps a fault for the caller to take.
    pub fn record(&mut self, fault: EngineFault) {
        if self.faults.len() >= MAX_FAULTS {
            self.faults.remove(0);
        }
        self.faults.push(fault);
    }

    /// The faults since the last call.
    pub fn take(&mut self) -> Vec<EngineFault> {
        std::mem::take(&mut self.faults)
    }
}
