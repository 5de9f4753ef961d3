//! Safe live tuning: every parameter change is kept, so it can be undone and redone, and
//! listed in a change log, one entry per step (when, how, which keys, old → new): a preset is
//! one entry, an undo says it is one. A slider pressed and dragged through many values is one
//! step: changes of the same keys while the pointer is held, or in quick succession, fold into
//! the step before.

use std::time::{Duration, Instant};

use crate::engine::Params;
use crate::engine::param_table::diff;

/// Changes of the same keys closer together than this are one undo step.
const FOLD: Duration = Duration::from_millis(800);
/// Steps kept.
const DEPTH: usize = 200;

/// How a change was made.
#[derive(Debug, Clone, PartialEq)]
pub enum How {
    /// A control moved (a slider, a box, a choice).
    Edit,
    /// A preset chosen, by its name.
    Preset(String),
    /// A parameter file loaded, by its path.
    Loaded(String),
    /// The last step undone.
    Undo,
    /// An undone step redone.
    Redo,
}

/// One parameter's change.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyChange {
    /// The parameter's key (`filter.threshold`).
    pub key: &'static str,
    /// Its value before.
    pub old: serde_json::Value,
    /// Its value after.
    pub new: serde_json::Value,
}

impl std::fmt::Display for KeyChange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} -> {}", self.key, self.old, self.new)
    }
}

/// One entry of the change log: one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Dive time of the ping shown when the change was made (s since the first ping).
    pub time_s: f64,
    /// How it was made.
    pub how: How,
    /// The parameters it changed.
    pub keys: Vec<KeyChange>,
}

impl std::fmt::Display for Change {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.1} s  ", self.time_s)?;
        let what = match self.keys.as_slice() {
            [one] => one.to_string(),
            many => format!("{} parameters", many.len()),
        };
        match &self.how {
            How::Edit => write!(f, "{what}"),
            How::Preset(name) => write!(f, "preset \"{name}\" ({what})"),
            How::Loaded(path) => write!(f, "loaded {path} ({what})"),
            How::Undo => write!(f, "undo: {what}"),
            How::Redo => write!(f, "redo: {what}"),
        }
    }
}

impl Change {
    /// Every parameter it changed, one per line (the entry's hover text).
    pub fn details(&self) -> String {
        self.keys
            .iter()
            .map(KeyChange::to_string)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The changes from `old` to `new`.
fn key_changes(old: &Params, new: &Params) -> Vec<KeyChange> {
    diff(old, new)
        .into_iter()
        .map(|(key, old, new)| KeyChange { key, old, new })
        .collect()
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
    /// The operator changed `old` into `new` (`how`) while ping time `time_s` was shown;
    /// `held`: the pointer is still down on the control (a press, then a drag).
    pub fn changed(&mut self, old: &Params, new: &Params, time_s: f64, how: How, held: bool) {
        let d = key_changes(old, new);
        if d.is_empty() {
            return;
        }
        let keys: Vec<&'static str> = d.iter().map(|c| c.key).collect();
        let now = Instant::now();
        let edit = how == How::Edit;
        match (self.undo.last_mut(), self.log.last_mut()) {
            // Still the same press or drag: the step keeps its "before", the entry its old
            // values.
            (Some(s), Some(entry))
                if edit
                    && entry.how == How::Edit
                    && s.keys == keys
                    && (held || now.duration_since(s.at) < FOLD)
                    && self.redo.is_empty() =>
            {
                s.at = now;
                for (k, c) in entry.keys.iter_mut().zip(d) {
                    k.new = c.new;
                }
            }
            _ => {
                self.undo.push(Step {
                    before: old.clone(),
                    keys,
                    // Only an edit is folded into.
                    at: if edit { now } else { now - FOLD },
                });
                if self.undo.len() > DEPTH {
                    self.undo.remove(0);
                }
                self.log.push(Change {
                    time_s,
                    how,
                    keys: d,
                });
            }
        }
        self.redo.clear();
    }

    /// The parameters before the last step (None when there is nothing to undo); `current` is
    /// what is in force, kept for redo.
    pub fn undo(&mut self, current: &Params, time_s: f64) -> Option<Params> {
        let s = self.undo.pop()?;
        self.log_jump(current, &s.before, time_s, How::Undo);
        self.redo.push(current.clone());
        Some(s.before)
    }

    /// The parameters the last undo left (None when there is nothing to redo).
    pub fn redo(&mut self, current: &Params, time_s: f64) -> Option<Params> {
        let next = self.redo.pop()?;
        self.log_jump(current, &next, time_s, How::Redo);
        self.undo.push(Step {
            before: current.clone(),
            keys: diff(current, &next).iter().map(|c| c.0).collect(),
            // An undone step is never folded into.
            at: Instant::now() - FOLD,
        });
        Some(next)
    }

    fn log_jump(&mut self, from: &Params, to: &Params, time_s: f64, how: How) {
        let keys = key_changes(from, to);
        if !keys.is_empty() {
            self.log.push(Change { time_s, how, keys });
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
        h.changed(&p0, &p1, 1.0, How::Edit, false);
        let p2 = with(&p1, "filter.run_length", 5.into());
        h.changed(&p1, &p2, 2.0, How::Edit, false);
        let p3 = with(&p2, "target.switch_margin_m", 0.2.into());
        h.changed(&p2, &p3, 3.0, How::Edit, false);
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
        h.changed(&back, &other, 6.0, How::Edit, false);
        assert!(h.redo(&other, 6.0).is_none());
    }

    #[test]
    fn a_drag_through_many_values_is_one_step() {
        let p0 = Params::default();
        let mut h = ParamHistory::default();
        let mut cur = p0.clone();
        for v in 51..60 {
            let next = with(&cur, "filter.threshold", v.into());
            h.changed(&cur, &next, 1.0, How::Edit, true);
            cur = next;
        }
        assert_eq!(h.depth(), (1, 0));
        assert_eq!(h.log.len(), 1);
        assert_eq!(h.log[0].to_string(), "1.0 s  filter.threshold: 50 -> 59");
        assert_eq!(h.undo(&cur, 2.0), Some(p0.clone()));
        assert_eq!(
            h.log.last().map(ToString::to_string).as_deref(),
            Some("2.0 s  undo: filter.threshold: 59 -> 50")
        );
    }

    #[test]
    fn a_preset_is_one_entry_named_and_undo_says_it_is_one() {
        let p0 = Params::default();
        let paper = Params::paper();
        let mut h = ParamHistory::default();
        h.changed(&p0, &paper, 3.0, How::Preset("paper".into()), false);
        assert_eq!(h.log.len(), 1);
        let n = h.log[0].keys.len();
        assert!(n >= 2, "the paper preset differs in {n} keys");
        assert_eq!(
            h.log[0].to_string(),
            format!("3.0 s  preset \"paper\" ({n} parameters)")
        );
        assert_eq!(h.log[0].details().lines().count(), n);
        // An edit right after a preset is its own step.
        let e = with(&paper, "filter.threshold", 77.into());
        h.changed(&paper, &e, 3.1, How::Edit, true);
        assert_eq!(h.depth(), (2, 0));
        let back = h.undo(&e, 4.0).expect("undo the edit");
        assert_eq!(back, paper);
        assert!(h.log.last().is_some_and(|c| c.how == How::Undo));
        assert_eq!(h.log.len(), 3);
    }
}
