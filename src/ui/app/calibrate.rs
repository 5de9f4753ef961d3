//! Pool calibration in the app: the truth a source comes with, the section's actions (a pool
//! entered, a truth file loaded or saved, Tune started or stopped, its best set compared as B
//! or kept as a preset).

use super::super::calibration_panel::CalibrationAction;
use super::super::timeline::Verdict;
use super::ConsoleApp;
use crate::calibration::{Truth, truth_path};
use crate::console::Session;
use crate::console::calibrating::{Calibration, TruthOrigin};

impl ConsoleApp {
    /// The calibration of a source just opened: its events and the truth it comes with (a
    /// damaged truth beside it is named, and left as it is).
    pub(super) fn calibration_for(&mut self, s: &Session) -> Calibration {
        let truth = match s.own_truth() {
            Some(Ok(t)) => Some(t.clone()),
            Some(Err(e)) => {
                self.toasts
                    .error(format!("{e} (the truth is left as it is)"));
                None
            }
            None => None,
        };
        if let Some((_, TruthOrigin::File(p))) = &truth {
            self.calibration_panel.path = p.display().to_string();
        } else {
            // Saved beside the recording unless the operator types another place.
            self.calibration_panel.path = s
                .recording_path()
                .map(|p| truth_path(p).display().to_string())
                .unwrap_or_default();
        }
        Calibration::for_source(s.event_source(), truth)
    }

    /// The truth's walls as the vehicle sees them at the ping shown (north, east of the sonar),
    /// for the sweep while the calibration section is open: the pool being entered while it is
    /// previewed, else the truth in force.
    pub(super) fn truth_overlay(&self) -> (Vec<[[f64; 2]; 2]>, bool) {
        let preview = self.calibration_panel.preview;
        if !self.calibration_panel.open && !preview {
            return (Vec::new(), false);
        }
        let pool;
        let truth = if preview {
            pool = self.calibration_panel.pool.truth();
            &pool
        } else {
            match self.work.calibration.truth() {
                Some((t, _)) => t,
                None => return (Vec::new(), false),
            }
        };
        let Some(s) = self.session.as_ref() else {
            return (Vec::new(), preview);
        };
        let at = match (s.snapshot().position_ne, s.index()) {
            (Some(p), _) => p,
            (None, Some(i)) => truth.sonar_at(s.time_of(i)),
            (None, None) => truth.sonar_ne,
        };
        let rel = |q: [f64; 2]| [q[0] - at[0], q[1] - at[1]];
        let walls = truth
            .walls
            .iter()
            .map(|w| [rel(w.a_ne), rel(w.b_ne)])
            .collect();
        (walls, preview)
    }

    /// A's scored revolutions, for the timeline.
    pub(super) fn verdicts(&self) -> Vec<Verdict> {
        let Some(Ok(score)) = self.work.calibration.score_a() else {
            return Vec::new();
        };
        let truth = self.work.calibration.truth().map(|(t, _)| t);
        let mut first = 0;
        score
            .revolutions
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let last = r.ping as usize;
                let text = if r.pass {
                    format!("revolution {} passes", k + 1)
                } else {
                    // The truth walls missed by name, as `score` names them.
                    let missed: Vec<String> = r
                        .expected
                        .iter()
                        .filter(|m| m.found.is_none())
                        .map(|m| {
                            truth.map_or(format!("wall {}", m.truth), |t| t.wall_name(m.truth))
                        })
                        .collect();
                    let missed = if missed.is_empty() {
                        "nothing missed".to_string()
                    } else {
                        format!("missed {}", missed.join(", "))
                    };
                    format!(
                        "revolution {} fails: {missed}, {} false, target {} (click to go there)",
                        k + 1,
                        r.false_walls.len(),
                        if r.target_ok { "right" } else { "wrong" }
                    )
                };
                let v = Verdict {
                    first: first.min(last),
                    last,
                    pass: r.pass,
                    text,
                };
                first = last + 1;
                v
            })
            .collect()
    }

    /// Carries out what the calibration section asked.
    pub(super) fn calibration_action(&mut self, a: CalibrationAction) {
        match a {
            CalibrationAction::UsePool(p) => {
                self.work
                    .calibration
                    .set_truth(Some((p.truth(), TruthOrigin::Pool(p))));
                self.calibration_panel.preview = false;
                self.toasts
                    .info("the pool is the truth: scoring the whole recording");
            }
            CalibrationAction::LoadTruth(path) => {
                let p = std::path::PathBuf::from(&path);
                match Truth::load(&p) {
                    Ok(t) => {
                        let n = t.walls.len();
                        self.work
                            .calibration
                            .set_truth(Some((t, TruthOrigin::File(p))));
                        self.toasts
                            .info(format!("truth loaded: {n} walls from {path}"));
                    }
                    Err(e) => self.toasts.error(e),
                }
            }
            CalibrationAction::SaveTruth(path) => {
                if let Some((t, _)) = self.work.calibration.truth() {
                    let p = std::path::absolute(&path).unwrap_or_else(|_| path.clone().into());
                    match t.save(&p) {
                        Ok(()) => self.toasts.info(format!("truth saved: {}", p.display())),
                        Err(e) => self.toasts.error(e),
                    }
                }
            }
            CalibrationAction::Tune(spec) => {
                let start = self.settings.params.clone();
                if let Err(e) = self.work.calibration.start_tune(&start, spec) {
                    self.toasts.error(e);
                }
            }
            CalibrationAction::StopTune => self.work.calibration.stop_tune(),
            CalibrationAction::BestAsB(p) => {
                self.ab_action(super::super::ab_panel::AbAction::SetB(p));
                self.toasts
                    .info("the best set is B: the A/B panel compares it with the set in force");
            }
            CalibrationAction::BestAsPreset(name, p) => {
                match crate::console::presets::check_name(&name) {
                    Ok(n) => {
                        self.settings.presets.insert(n.to_string(), *p);
                        self.toasts.info(format!("preset \"{n}\" saved"));
                    }
                    Err(e) => self.toasts.error(e),
                }
            }
        }
    }
}
