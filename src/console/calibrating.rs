//! The console's pool calibration: the truth of the open source (beside the recording, the
//! demo's own, a simulated scene's, or entered as a rectangular pool), the score of the whole
//! recording with A and with B (background threads, restarted when the parameters change), and
//! a Tune search on a thread of its own with its progress and best set so far. Frames never
//! wait for any of it.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crossbeam_channel::{Receiver, TryRecvError};

use crate::calibration::{Progress, RectPool, Score, Tolerances, Truth, TuneResult, TuneSpec};
use crate::engine::Params;
use crate::source::Event;
use crate::source::file::{self, ReadOptions};

/// Where a source's events come from, for a pass of its own: a recording re-read (with its
/// navigation log), or events already in memory (a simulation, a live dive so far).
#[derive(Clone)]
pub enum EventSource {
    /// A recording, read again.
    Input(file::Input, Option<PathBuf>),
    /// Events in order.
    Events(Arc<Vec<Event>>),
}

impl EventSource {
    /// Every event, in order.
    pub fn events(&self) -> Result<Arc<Vec<Event>>, String> {
        match self {
            Self::Events(e) => Ok(e.clone()),
            Self::Input(input, nav) => {
                use crate::source::file::nav_csv::{NavLog, WithNav};
                let opts = ReadOptions {
                    keep_frames: false,
                    ..ReadOptions::default()
                };
                let rec = file::open_input(input, None, &opts).map_err(|e| e.to_string())?;
                let mut rec = match nav {
                    Some(n) => {
                        let log = NavLog::open(n).map_err(|e| e.to_string())?;
                        Box::new(WithNav::new(rec, log)) as Box<dyn file::Recording + Send>
                    }
                    None => rec,
                };
                let mut out = Vec::new();
                for ev in rec.as_mut() {
                    out.push(ev.map_err(|e| e.to_string())?);
                }
                Ok(Arc::new(out))
            }
        }
    }
}

/// Where the truth came from.
#[derive(Debug, Clone, PartialEq)]
pub enum TruthOrigin {
    /// A truth file (beside the recording, or loaded).
    File(PathBuf),
    /// The source's own: the demo's, a simulated scene's.
    Shipped(String),
    /// Entered as a rectangular pool.
    Pool(RectPool),
}

/// A score being made on its own thread, and the parameters it is for.
struct ScoreJob {
    params: Params,
    rx: Receiver<Result<Score, String>>,
    result: Option<Result<Score, String>>,
}

impl ScoreJob {
    fn start(source: EventSource, params: Params, truth: Truth, tol: Tolerances) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(1);
        let p = params.clone();
        let spawned = std::thread::Builder::new()
            .name("score".into())
            .spawn(move || {
                let r = source
                    .events()
                    .and_then(|ev| crate::calibration::score_events(ev.iter(), &p, &truth, &tol));
                let _ = tx.send(r);
            });
        let result = spawned
            .err()
            .map(|e| Err(format!("cannot start the score: {e}")));
        Self { params, rx, result }
    }

    fn poll(&mut self) {
        if self.result.is_none() {
            match self.rx.try_recv() {
                Ok(r) => self.result = Some(r),
                Err(TryRecvError::Empty) => {}
                Err(TryRecvError::Disconnected) => {
                    self.result = Some(Err("the score stopped".into()));
                }
            }
        }
    }
}

/// Where a Tune search stands.
#[derive(Debug, Clone, PartialEq)]
pub enum TuneState {
    /// Searching: the best set so far.
    Running(Option<Box<Progress>>),
    /// Done.
    Done(Box<TuneResult>),
    /// It could not run.
    Failed(String),
}

/// A Tune search on its own thread.
struct TuneJob {
    cancel: Arc<AtomicBool>,
    rx: Receiver<TuneMessage>,
    state: TuneState,
}

enum TuneMessage {
    Progress(Progress),
    Done(Result<TuneResult, String>),
}

impl Drop for TuneJob {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// The console's calibration state.
#[derive(Default)]
pub struct Calibration {
    truth: Option<(Truth, TruthOrigin)>,
    source: Option<EventSource>,
    tol: Tolerances,
    a: Option<ScoreJob>,
    b: Option<ScoreJob>,
    tune: Option<TuneJob>,
}

impl Calibration {
    /// Calibration of a new source: its events and the truth it comes with, if any.
    pub fn for_source(source: Option<EventSource>, truth: Option<(Truth, TruthOrigin)>) -> Self {
        Self {
            truth,
            source,
            ..Self::default()
        }
    }

    /// The truth in force and where it came from.
    pub fn truth(&self) -> Option<&(Truth, TruthOrigin)> {
        self.truth.as_ref()
    }

    /// A new truth (or none): the scores start again.
    pub fn set_truth(&mut self, truth: Option<(Truth, TruthOrigin)>) {
        self.truth = truth;
        self.a = None;
        self.b = None;
    }

    /// The matching tolerances.
    pub fn tolerances(&self) -> Tolerances {
        self.tol
    }

    /// Keeps the scores for `a` and `b` (B: while comparing) current: a score with other
    /// parameters is started again.
    pub fn keep_scored(&mut self, a: &Params, b: Option<&Params>) {
        let (Some((truth, _)), Some(source)) = (&self.truth, &self.source) else {
            return;
        };
        for (slot, p) in [(&mut self.a, Some(a)), (&mut self.b, b)] {
            match p {
                None => *slot = None,
                Some(p) if slot.as_ref().is_some_and(|j| &j.params == p) => {}
                Some(p) => {
                    *slot = Some(ScoreJob::start(
                        source.clone(),
                        p.clone(),
                        truth.clone(),
                        self.tol,
                    ));
                }
            }
        }
    }

    /// Takes in what the threads found.
    pub fn poll(&mut self) {
        for j in [self.a.as_mut(), self.b.as_mut()].into_iter().flatten() {
            j.poll();
        }
        if let Some(t) = self.tune.as_mut() {
            loop {
                match t.rx.try_recv() {
                    Ok(TuneMessage::Progress(p)) => t.state = TuneState::Running(Some(Box::new(p))),
                    Ok(TuneMessage::Done(r)) => {
                        t.state = match r {
                            Ok(r) => TuneState::Done(Box::new(r)),
                            Err(e) => TuneState::Failed(e),
                        };
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        if matches!(t.state, TuneState::Running(_)) {
                            t.state = TuneState::Failed("the search stopped".into());
                        }
                        break;
                    }
                }
            }
        }
    }

    /// A's score (`None` while it is being made or without a truth), or why it failed.
    pub fn score_a(&self) -> Option<&Result<Score, String>> {
        self.a.as_ref().and_then(|j| j.result.as_ref())
    }

    /// B's score, while comparing.
    pub fn score_b(&self) -> Option<&Result<Score, String>> {
        self.b.as_ref().and_then(|j| j.result.as_ref())
    }

    /// B's score is being made.
    pub fn scoring_b(&self) -> bool {
        self.b.as_ref().is_some_and(|j| j.result.is_none())
    }

    /// A score is being made.
    pub fn scoring(&self) -> bool {
        [&self.a, &self.b]
            .iter()
            .any(|j| j.as_ref().is_some_and(|j| j.result.is_none()))
    }

    /// Starts a Tune search from `start` (a search running is stopped first).
    pub fn start_tune(&mut self, start: &Params, spec: TuneSpec) -> Result<(), String> {
        let (Some((truth, _)), Some(source)) = (&self.truth, &self.source) else {
            return Err("give the pool's truth first".into());
        };
        self.tune = None;
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = crossbeam_channel::unbounded();
        let (truth, source, start, tol, stop) = (
            truth.clone(),
            source.clone(),
            start.clone(),
            self.tol,
            cancel.clone(),
        );
        std::thread::Builder::new()
            .name("tune".into())
            .spawn(move || {
                let r = source.events().and_then(|ev| {
                    crate::calibration::tune(&ev, &truth, &tol, &start, &spec, |p| {
                        let _ = tx.send(TuneMessage::Progress(p.clone()));
                        !stop.load(Ordering::Relaxed)
                    })
                });
                let _ = tx.send(TuneMessage::Done(r));
            })
            .map_err(|e| format!("cannot start the search: {e}"))?;
        self.tune = Some(TuneJob {
            cancel,
            rx,
            state: TuneState::Running(None),
        });
        Ok(())
    }

    /// Stops the search: it ends with its best set so far.
    pub fn stop_tune(&mut self) {
        if let Some(t) = &self.tune {
            t.cancel.store(true, Ordering::Relaxed);
        }
    }

    /// Forgets the search and its result.
    pub fn forget_tune(&mut self) {
        self.tune = None;
    }

    /// Where the search stands, if one was started.
    pub fn tune_state(&self) -> Option<&TuneState> {
        self.tune.as_ref().map(|t| &t.state)
    }
}
