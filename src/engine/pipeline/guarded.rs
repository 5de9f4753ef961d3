//! The engine's entry points under its guard ([`crate::engine::guard`]): a stage that panics
//! is caught here, the fault kept for the caller, and the engine goes on with the set in force
//! before (or the defaults) from the buffered pings, or with extraction off when no set works.
//! A broken cache invariant (a debug check's panic, [`INVARIANT_BROKEN`]) is a bug, not a
//! parameter problem: it is never caught.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};

use super::Engine;
use crate::engine::guard::{EngineFault, panic_message};
use crate::engine::snapshot::Snapshot;

/// How the message of a debug check that found a cache differing from its recompute starts.
pub const INVARIANT_BROKEN: &str = "engine invariant broken: ";

/// Fails a debug check with a message the guard lets through.
#[cfg(debug_assertions)]
pub(super) fn invariant_broken(what: String) -> ! {
    panic!("{INVARIANT_BROKEN}{what}")
}

/// True when a caught panic is a broken invariant.
fn is_invariant(e: &(dyn std::any::Any + Send)) -> bool {
    panic_message(e).starts_with(INVARIANT_BROKEN)
}

impl Engine {
    /// Stages 3–7 over the current wall points. A stage that fails is reported through
    /// [`Engine::take_faults`] and the scan is extracted again with the set restored.
    pub fn refresh(&mut self) -> &Snapshot {
        if !self.guard.off {
            self.guarded(|e| {
                if e.guard.fail_at_ping.is_some_and(|n| e.snapshot.pings >= n) {
                    e.guard.fail_at_ping = None;
                    panic!("injected failure at ping {}", e.snapshot.pings);
                }
                e.refresh_stages();
            });
        }
        &self.snapshot
    }

    /// Fault injection for tests of the defence end to end: the first extraction once `ping`
    /// pings are in fails as a failing stage would, once.
    pub fn fail_at_ping(&mut self, ping: Option<u64>) {
        self.guard.fail_at_ping = ping;
    }

    /// The faults since the last call, oldest first: which parameters failed on which ping,
    /// and what runs now. A caller showing the parameters takes the engine's afterwards.
    pub fn take_faults(&mut self) -> Vec<EngineFault> {
        self.guard.take()
    }

    /// True when no parameter set worked on this data: pings are buffered, nothing is
    /// extracted until the parameters change.
    pub fn extraction_off(&self) -> bool {
        self.guard.off
    }

    /// Runs `f`; a panic in it is a fault ([`Engine::recover`]).
    pub(super) fn guarded(&mut self, f: impl FnOnce(&mut Self)) {
        if let Err(e) = catch_unwind(AssertUnwindSafe(|| f(self))) {
            if is_invariant(&*e) {
                resume_unwind(e);
            }
            let message = panic_message(&*e);
            self.recover(message);
        }
    }

    /// After a stage failed with `message`: keeps the fault and goes on with the fallback set
    /// ([`crate::engine::guard::Guard::fallback`]), rebuilt from the buffered pings; when that
    /// fails too, with the next fallback; with none left, extraction is off. When off
    /// already, a failure (of Algorithm 1 on a ping) is not reported again.
    fn recover(&mut self, mut message: String) {
        if self.guard.off {
            self.clear_extraction();
            return;
        }
        loop {
            let failed = self.params.clone();
            let restored = self.guard.fallback(&failed);
            self.guard.record(EngineFault {
                ping: self.snapshot.pings,
                time_s: self.snapshot.time_s,
                message,
                failed: Box::new(failed),
                restored: restored.clone().map(Box::new),
            });
            let Some(p) = restored else {
                self.guard.off = true;
                self.clear_extraction();
                return;
            };
            self.params = p;
            let restart = catch_unwind(AssertUnwindSafe(|| {
                self.clear_extraction();
                self.rebuild();
                self.refresh_stages();
            }));
            match restart {
                Ok(()) => return,
                Err(e) if is_invariant(&*e) => resume_unwind(e),
                Err(e) => message = panic_message(&*e),
            }
        }
    }

    /// Forgets every result and cache (a failed stage may have left them half made); the
    /// buffered pings stay.
    fn clear_extraction(&mut self) {
        self.invalidate_fits();
        self.fits.clear();
        self.points.clear_collected();
        self.ids.reset();
        self.scratch.labels.clear();
        let s = &mut self.snapshot;
        s.walls.clear();
        s.fits.clear();
        s.clusters.clear();
        s.fit_cluster.clear();
        s.points.clear();
        s.target = None;
    }
}
