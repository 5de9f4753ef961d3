//! Safe live tuning: every parameter change is kept, so it can be undone and redone, and
//! listed in a change log (when, which key, old → new). A slider dragged through many values
//! is one step: changes of the same keys in quick succession fold into the step before.

use std::time::{Duration, Instant};

use crate::engine::Params;
use crate::engine::param_table::diff;

/// Changes of the same keys closer together than this are one undo step.
const FOLD: Duration = Duration::from_millis(800);
/// Steps kept.
const DEPTH: usize = 200;

/// One entry of the change log.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Dive time of the ping shown when the change was made (s since the first ping).
    pub time_s: f64,
    /// The parameter's key (`filter.threshold`).
    pub key: &'static str,
    /// Its value before.
    pub old: serde_json::Value,
    /// Its value after.
    pub new: serde_json::Value,
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.1} s  {}: {} -> {}",
            self.time_s, self.key, self.old, self.new
        )
    }
}

/// One undo step: the parameters before it, the keys it changed and when it was last touched.
#[derive(Debug, Clone)]
struct Step {
    before: Params,
    keys: Vec<&'static str>,
    at: Instant,
}

/// Undo, redo and the change log.
#[derive(Debug, Clone, Default)]
pub struct ParamHistory {
    undo: Vec<Step>,
    redo: Vec<Params>,
    /// Every change, oldest first.
    pub log: Vec<Change>,
}

impl ParamHistory {
    /// The operator changed `old` into `new` while ping time `time_s` was shown.
    pub fn changed(&mut self, old: &Params, new: &Params, time_s: f64) {
        let d = diff(old, new);
        if d.is_empty() {
            return;
        }
        let keys: Vec<&'static str> = d.iter().map(|c| c.0).collect();
        let now = Instant::now();
        match self.undo.last_mut() {
            // Still the same drag: the step keeps its "before", the log entry its old value.
            Some(s)
                if s.keys == keys && now.duration_since(s.at) < FOLD && self.redo.is_empty() =>
            {
                s.at = now;
                for (key, _, v) in d {
                    if let Some(c) = self.log.iter_mut().rev().find(|c| c.key == key) {
                        c.new = v;
                    }
                }
            }
            _ => {
                self.undo.push(Step {
                    before: old.clone(),
                    keys,
                    at: now,
                });
                if self.undo.len() > DEPTH {
                    self.undo.remove(0);
                }
                for (key, o, v) in d {
                    self.log.push(Change {
                        time_s,
                        key,
                        old: o,
                        new: v,
                    });
                }
            }
        }
        self.redo.clear();
    }

    /// The parameters before the last step (None when there is nothing to undo); `current` is
    /// what is in force, kept for redo.
    pub fn undo(&mut self, current: &Params, time_s: f64) -> Option<Params> {
        let s = self.undo.pop()?;
        self.log_jump(current, &s.before, time_s);
        self.redo.push(current.clone());
        Some(s.before)
    }

    /// The parameters the last undo left (None when there is nothing to redo).
    pub fn redo(&mut self, current: &Params, time_s: f64) -> Option<Params> {
        let next = self.redo.pop()?;
        self.log_jump(current, &next, time_s);
        self.undo.push(Step {
            before: current.clone(),
            keys: diff(current, &next).iter().map(|c| c.0).collect(),
            // An undone step is never folded into.
            at: Instant::now() - FOLD,
        });
        Some(next)
    }

    fn log_jump(&mut self, from: &Params, to: &Params, time_s: f64) {
        for (key, o, v) in diff(from, to) {
            self.log.push(Change {
                time_s,
                key,
                old: o,
                new: v,
            });
        }
    }

    /// Steps that can be undone and redone.
    pub fn depth(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::param_table::set;

    fn with(p: &Params, key: &str, v: serde_json::Value) -> Params {
        set(p, key, v).expect("valid")
    }

    #[test]
    fn three_changes_undo_to_the_first_values_and_redo_back() {
        let p0 = Params::default();
        let mut h = ParamHistory::default();
        let p1 = with(&p0, "filter.threshold", 70.into());
        h.changed(&p0, &p1, 1.0);
        let p2 = with(&p1, "filter.run_length", 5.into());
        h.changed(&p1, &p2, 2.0);
        let p3 = with(&p2, "target.switch_margin_m", 0.2.into());
        h.changed(&p2, &p3, 3.0);
        assert_eq!(h.depth(), (3, 0));
        assert_eq!(h.log.len(), 3);
        assert_eq!(h.log[0].to_string(), "1.0 s  filter.threshold: 50 -> 70");
        let mut cur = p3.clone();
        for _ in 0..3 {
            cur = h.undo(&cur, 4.0).expect("a step");
        }
        assert_eq!(cur, p0);
        assert!(h.undo(&cur, 4.0).is_none());
        for _ in 0..3 {
            cur = h.redo(&cur, 5.0).expect("a step");
        }
        assert_eq!(cur, p3);
        // A new change after an undo drops what could have been redone.
        let back = h.undo(&cur, 6.0).expect("a step");
        let other = with(&back, "filter.threshold", 90.into());
        h.changed(&back, &other, 6.0);
        assert!(h.redo(&other, 6.0).is_none());
    }

    #[test]
    fn a_drag_through_many_values_is_one_step() {
        let p0 = Params::default();
        let mut h = ParamHistory::default();
        let mut cur = p0.clone();
        for v in 51..60 {
            let next = with(&cur, "filter.threshold", v.into());
            h.changed(&cur, &next, 1.0);
            cur = next;
        }
        assert_eq!(h.depth(), (1, 0));
        assert_eq!(h.log.len(), 1);
        assert_eq!(h.log[0].to_string(), "1.0 s  filter.threshold: 50 -> 59");
        assert_eq!(h.undo(&cur, 2.0), Some(p0));
    }
}
