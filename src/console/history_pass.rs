//! The whole-recording target history: on opening a recording (and after every parameter
//! change) a background thread runs the engine over every ping, extracting after each as
//! `extract` does (so its wall ids are the ones `extract` and `export` give), and samples it, so
//! the strip chart shows ρ*, α*, the target's id and the wall count over the whole dive, not just
//! what has been played; at each revolution's end it also adds the walls to the tunnel's map
//! (`report::tunnel_map`). A newer pass replaces (and cancels) an older one; frames never wait
//! for it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, TryRecvError};

use super::wall_ids::WallIds;
use crate::engine::{Engine, Line, Params};
use crate::report::tunnel_map::TunnelMap;
use crate::source::Ping;

/// One sample of the whole-recording history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistorySample {
    /// Index of the ping it was taken at.
    pub ping: usize,
    /// Time since the first ping (s).
    pub time_s: f64,
    /// The target, if a wall was in the sector: (ρ* m, α* robot-relative deg, wall id).
    pub target: Option<(f64, f64, u64)>,
    /// Walls extracted.
    pub walls: usize,
}

/// Samples per revolution at most (besides each revolution's end), for a smooth chart.
const SAMPLES_PER_REVOLUTION: usize = 8;

/// The pings a pass reads: a copy, so the thread needs nothing of the console.
#[derive(Debug, Clone, Default)]
pub struct PassInput {
    /// Pings in order.
    pub pings: Vec<Ping>,
    /// The heading paired with each.
    pub heading_at: Vec<f64>,
    /// The position paired with each, when the dive has navigation.
    pub position_at: Vec<Option<[f64; 2]>>,
    /// First ping of each revolution.
    pub revolutions: Vec<usize>,
}

impl PassInput {
    /// The pings after which a sample is taken: every revolution's last ping, a few evenly
    /// spaced ones within each revolution, and the last ping.
    pub fn sample_points(&self) -> Vec<usize> {
        let n = self.pings.len();
        let mut ends: Vec<usize> = self
            .revolutions
            .iter()
            .skip(1)
            .map(|&r| r.saturating_sub(1))
            .collect();
        if n > 0 {
            ends.push(n - 1);
        }
        let per_rev = if self.revolutions.len() > 1 {
            n / self.revolutions.len()
        } else {
            n
        };
        let stride = (per_rev / SAMPLES_PER_REVOLUTION).max(1);
        let mut at: Vec<usize> = (stride - 1..n).step_by(stride).chain(ends).collect();
        at.sort_unstable();
        at.dedup();
        at
    }
}

/// What the pass sends per sample: the sample, its walls (line, id) and, at a revolution's
/// end, its update of the map.
struct PassItem {
    sample: HistorySample,
    walls: Vec<(Line, u64)>,
    map: Option<TunnelMap>,
}

/// A background pass and what it has found so far.
pub struct HistoryPass {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: usize,
    rx: Receiver<PassItem>,
    samples: Vec<HistorySample>,
    /// The tunnel's map so far (one update per revolution).
    map: TunnelMap,
    /// The walls (line, id) of every sample: the canonical ids of the recording with these
    /// parameters, handed on once the pass has finished.
    ids: Option<WallIds>,
    started: Instant,
    finished: Option<Duration>,
}

impl std::fmt::Debug for HistoryPass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HistoryPass")
            .field("total", &self.total)
            .field("samples", &self.samples.len())
            .field("finished", &self.finished)
            .finish()
    }
}

impl HistoryPass {
    /// Starts a pass over `input` with `params` on its own thread (passes with other parameters
    /// share the same copy of the pings).
    pub fn start(input: Arc<PassInput>, params: Params) -> Result<Self, String> {
        let engine = Engine::new(params).map_err(|e| e.to_string())?;
        let cancel = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let total = input.pings.len();
        let (tx, rx) = crossbeam_channel::unbounded();
        let (c, d) = (cancel.clone(), done.clone());
        std::thread::Builder::new()
            .name("history-pass".into())
            .spawn(move || run(&input, engine, &c, &d, &tx))
            .map_err(|e| format!("cannot start the history pass: {e}"))?;
        Ok(Self {
            cancel,
            done,
            total,
            rx,
            samples: Vec::new(),
            map: TunnelMap::default(),
            ids: Some(WallIds::new()),
            started: Instant::now(),
            finished: None,
        })
    }

    /// Takes in what the thread found since the last call.
    pub fn poll(&mut self) {
        loop {
            match self.rx.try_recv() {
                Ok(item) => {
                    self.samples.push(item.sample);
                    if let Some(ids) = self.ids.as_mut() {
                        ids.record(item.sample.ping, item.walls);
                    }
                    if let Some(m) = item.map {
                        self.map.extend(m);
                    }
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if self.finished.is_none() {
                        self.finished = Some(self.started.elapsed());
                    }
                    break;
                }
            }
        }
    }

    /// Once the pass has finished (and only once): the ids it gave every wall of the recording,
    /// by ping — the canonical ids with these parameters.
    pub fn take_finished_ids(&mut self) -> Option<WallIds> {
        if self.finished.is_some() {
            self.ids.take()
        } else {
            None
        }
    }

    /// Samples so far, in ping order.
    pub fn samples(&self) -> &[HistorySample] {
        &self.samples
    }

    /// The tunnel's map of the revolutions done so far.
    pub fn map(&self) -> &TunnelMap {
        &self.map
    }

    /// Share of the pings done, 0–1.
    pub fn progress(&self) -> f64 {
        if self.total == 0 {
            return 1.0;
        }
        self.done.load(Ordering::Relaxed) as f64 / self.total as f64
    }

    /// How long the whole pass took, once it has finished.
    pub fn finished(&self) -> Option<Duration> {
        self.finished
    }
}

impl Drop for HistoryPass {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// The pass itself: every ping into the engine and extracted, a sample sent at each sample point.
fn run(
    input: &PassInput,
    mut engine: Engine,
    cancel: &AtomicBool,
    done: &AtomicUsize,
    tx: &crossbeam_channel::Sender<PassItem>,
) {
    let t0 = input.pings.first().map_or(0.0, |p| p.time_s);
    let points = input.sample_points();
    let mut next = points.iter().copied().peekable();
    let ends: std::collections::BTreeSet<usize> = input
        .revolutions
        .iter()
        .skip(1)
        .map(|&r| r.saturating_sub(1))
        .chain(input.pings.len().checked_sub(1))
        .collect();
    for (i, (p, &h)) in input.pings.iter().zip(&input.heading_at).enumerate() {
        if cancel.load(Ordering::Relaxed) {
            return;
        }
        let paired = crate::source::feeder::Paired {
            heading_deg: h,
            position_ne: input.position_at.get(i).copied().flatten(),
        };
        if engine.insert(&paired.ping_in(p)).is_ok() {
            engine.refresh();
        }
        if next.peek() == Some(&i) {
            next.next();
            let s = engine.snapshot();
            let sample = HistorySample {
                ping: i,
                time_s: p.time_s - t0,
                target: s.target.map(|t| (t.rho_m, t.alpha_robot_deg, t.id)),
                walls: s.walls.len(),
            };
            let walls = s.walls.iter().map(|w| (w.line, w.id)).collect();
            let map = ends.contains(&i).then(|| {
                let mut m = TunnelMap::default();
                m.add(s);
                m
            });
            if tx.send(PassItem { sample, walls, map }).is_err() {
                return;
            }
        }
        if i % 64 == 63 {
            done.store(i + 1, Ordering::Relaxed);
        }
    }
    done.store(input.pings.len(), Ordering::Relaxed);
}
