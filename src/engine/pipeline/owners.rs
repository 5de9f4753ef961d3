//! What the engine remembers between pings, by owner. Each owner keeps one part, says what
//! stays true of it (its invariant) and has one way to be invalidated; the caches' invariants
//! are checked against a full recompute in debug builds (`fits.rs`: one window per refresh in
//! turn; `pipeline.rs`: every refit-cache hit), which the engine's property tests exercise
//! with random pings and parameter edits.

use std::time::Duration;

use super::{CachedRefit, EntryHit};
use crate::engine::clustering::ClusterScratch;
use crate::engine::ground_frame::GroundFrame;
use crate::engine::line_fit::Line;
use crate::engine::motion::{EchoHistory, MotionEstimate, MotionMemory, MotionSource};
use crate::engine::refit::RefitScratch;
use crate::engine::track::WallTracker;
use crate::engine::window_fit::{FitScratch, SeqPoint, WindowFit};

/// The scan step the head's angles show. Invariant: `estimated` is the step between the last
/// two head angles, `last_head` the latest of them; `reported` is the last ping's own step.
#[derive(Debug, Clone, Default)]
pub(super) struct StepEstimate {
    /// The step the last ping reported.
    pub(super) reported: Option<f64>,
    /// The step the last two head angles suggest.
    pub(super) estimated: Option<f64>,
    /// The latest head angle (deg).
    pub(super) last_head: Option<f64>,
}

impl StepEstimate {
    /// Forgets the head's steps (a new scan or a reset).
    pub(super) fn clear(&mut self) {
        *self = Self::default();
    }
}

/// The wall points. Invariant: `hits[k]` is Algorithm 1's result for buffer entry `k` with its
/// point placed about `frame.anchor`; `seq` holds the points of the last refresh in bearing
/// order and `pos_of[k]` entry `k`'s position in it; every entry whose point may differ from
/// what `seq` holds is in `touched`; `changed` holds every bearing where a point appeared or
/// vanished since the last refresh.
#[derive(Debug, Clone, Default)]
pub(super) struct PointStore {
    /// Algorithm 1's result and the wall point, per buffer entry.
    pub(super) hits: Vec<Option<EntryHit>>,
    /// The vehicle's latest position and the anchor every point in `hits` is placed about.
    pub(super) frame: GroundFrame,
    /// The wall points of the latest refresh in bearing order.
    pub(super) seq: Vec<SeqPoint>,
    /// Sequence position of each buffer entry in the latest refresh (`usize::MAX`: no point).
    pub(super) pos_of: Vec<usize>,
    /// Entries inserted, removed or given another wall point since the last refresh: the
    /// points of all others are as that refresh collected them.
    pub(super) touched: Vec<usize>,
    /// Sequence positions to drop, scratch of [`super::Engine::collect_points`].
    pub(super) drop_at: Vec<usize>,
    /// True when the latest collection of points left every point where it was (a ping
    /// replaced entries in place), so the fit list keeps its order; `moved` names the entries.
    pub(super) in_place: bool,
    /// The entries whose points the latest collection replaced in place.
    pub(super) moved: Vec<usize>,
    /// Entries dropped from the buffer since the last refresh, with their bearings.
    pub(super) removed: Vec<(usize, f64)>,
    /// Bearings where a wall point appeared or vanished since the last refresh.
    pub(super) changed: Vec<f64>,
    /// Algorithm 1's time spent since the last refresh.
    pub(super) filter_time: Duration,
}

impl PointStore {
    /// Forgets the points collected (the buffer's pings stay): the next refresh collects them
    /// all again.
    pub(super) fn clear_collected(&mut self) {
        self.changed.clear();
        self.touched.clear();
        self.pos_of.clear();
        self.seq.clear();
    }
}

/// The window fits kept from one refresh to the next. Invariant: unless `all_dirty`, `cache[c]`
/// is the fit of the window centred on entry `c` over the current points, except for windows
/// whose examined arc `arc[c]` holds a bearing of `PointStore::changed` (those are refitted
/// next); `accepted` lists the snapshot's accepted fits and `lines` their lines, in order.
#[derive(Debug, Clone)]
pub(super) struct FitCache {
    /// The step the cached fits were computed with.
    pub(super) step: f64,
    /// Every window must be refitted.
    pub(super) all_dirty: bool,
    /// Window fit per centre entry, valid except near `changed`.
    pub(super) cache: Vec<Option<WindowFit>>,
    /// Per centre entry, the bearings its window looked at (`window_fit::examined_arc`), as
    /// the arc's start and clockwise length; a change outside them leaves the cached fit
    /// valid. `None`: any change may affect it.
    pub(super) arc: Vec<Option<(f64, f64)>>,
    /// Per centre entry, a number new each time its window is fitted: a window with the same
    /// number holds the same points as when it was fitted (a change in its examined arc refits
    /// it), so clusters of the same windows refit the same points.
    pub(super) generation: Vec<u64>,
    /// The next generation number.
    pub(super) next_generation: u64,
    /// Generation of each snapshot fit.
    pub(super) gens: Vec<u64>,
    /// Buffer entry of each snapshot fit's centre.
    pub(super) entries: Vec<usize>,
    /// Sequence position of each snapshot fit's centre.
    pub(super) pos: Vec<usize>,
    /// Per buffer entry, where its fit stood in the snapshot's list when the list was last
    /// built (valid while `entries` there names the entry).
    pub(super) k: Vec<usize>,
    /// Entries refitted by the latest refresh.
    pub(super) refitted: Vec<usize>,
    /// An upper bound of every window's examined arc (deg), exact after each pass over all
    /// windows: a window can see a changed bearing only if its centre lies this close to it.
    pub(super) max_arc_deg: f64,
    /// No window has an open arc (`None`: it looked at nearly the whole sequence).
    pub(super) arcs_closed: bool,
    /// The fits rewritten in place by the latest refresh, with whether each was accepted
    /// before; valid when `patched` (else the fit list was built afresh).
    pub(super) patches: Vec<(usize, bool)>,
    /// The latest refresh patched the fit list instead of building it.
    pub(super) patched: bool,
    /// Snapshot index of each accepted fit.
    pub(super) accepted: Vec<usize>,
    /// The line of each accepted fit: the clustering's input.
    pub(super) lines: Vec<Line>,
}

impl FitCache {
    /// An empty cache for fits at `step` (deg).
    pub(super) fn new(step: f64) -> Self {
        Self {
            step,
            all_dirty: true,
            cache: Vec::new(),
            arc: Vec::new(),
            generation: Vec::new(),
            next_generation: 0,
            gens: Vec::new(),
            entries: Vec::new(),
            pos: Vec::new(),
            k: Vec::new(),
            refitted: Vec::new(),
            max_arc_deg: 360.0,
            arcs_closed: false,
            patches: Vec::new(),
            patched: false,
            accepted: Vec::new(),
            lines: Vec::new(),
        }
    }

    /// Every window is refitted at the next refresh (the points moved, the step or the
    /// parameters changed).
    pub(super) fn invalidate(&mut self) {
        self.all_dirty = true;
    }

    /// Forgets every fit (a failed stage may have left them half made).
    pub(super) fn clear(&mut self) {
        self.invalidate();
        self.cache.iter_mut().for_each(|f| *f = None);
        self.arc.iter_mut().for_each(|a| *a = None);
        self.entries.clear();
        self.gens.clear();
        self.pos.clear();
        self.accepted.clear();
        self.lines.clear();
    }
}

/// Refits of the previous refresh. Invariant: each entry's key (the generations of its
/// cluster's windows, then its centre's) refits to its wall, members as buffer entries
/// (checked on every hit in debug builds).
#[derive(Debug, Clone, Default)]
pub(super) struct RefitCache {
    /// The refits, by key.
    pub(super) entries: Vec<CachedRefit>,
    /// The key being looked up, scratch.
    pub(super) key: Vec<u64>,
}

impl RefitCache {
    /// Forgets every refit.
    pub(super) fn clear(&mut self) {
        self.entries.clear();
    }
}

/// Wall ids. Invariant: the tracker's lines are as seen from `at`, the vehicle's position at
/// the last extraction.
#[derive(Debug, Clone)]
pub(super) struct IdTracking {
    /// Matches walls from one extraction to the next and numbers new ones.
    pub(super) tracker: WallTracker,
    /// The vehicle's position when walls were last given ids.
    pub(super) at: [f64; 2],
}

impl IdTracking {
    /// Forgets every id (a reset, or a failed stage).
    pub(super) fn reset(&mut self) {
        self.tracker.reset();
        self.at = [0.0; 2];
    }
}

impl Default for IdTracking {
    fn default() -> Self {
        Self {
            tracker: WallTracker::new(),
            at: [0.0; 2],
        }
    }
}

/// Storage the stages reuse from one refresh to the next; holds nothing a refresh reads
/// before writing it.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    /// The window fits'.
    pub(super) fit: FitScratch,
    /// The clustering's.
    pub(super) cluster: ClusterScratch,
    /// The refits'.
    pub(super) refit: RefitScratch,
    /// Cluster label of each accepted line.
    pub(super) labels: Vec<Option<usize>>,
    /// The union of a cluster's windows' points.
    pub(super) union: Vec<usize>,
}

/// The vehicle's motion when the sweep is its only source (`motion.source` sweep, or auto with
/// pings without positions). Invariant: every buffered ping's position is where the track put it: the
/// constant-velocity track of `velocity` ending at the latest ping as of the last re-track,
/// continued by dead reckoning at `velocity` since; `history` holds the wall echoes of the
/// pings since the window's start, oldest first, as Algorithm 1 found them with the filter in
/// force (rebuilt from the buffer when the filter changes).
#[derive(Debug, Clone, Default)]
pub(super) struct MotionTrack {
    /// Wall echoes of the last window.
    pub(super) history: EchoHistory,
    /// The velocity the track follows (north, east; m/s).
    pub(super) velocity: [f64; 2],
    /// The latest solve, with `velocity` as its velocity.
    pub(super) estimate: Option<MotionEstimate>,
    /// What the still test remembers.
    pub(super) memory: MotionMemory,
    /// Time of the latest ping placed along the track (s).
    pub(super) last_time: Option<f64>,
    /// Time of the latest solve that found walls (s).
    pub(super) solved_at: Option<f64>,
    /// Pings since the last solve.
    pub(super) since_solve: usize,
    /// Where the positions come from.
    pub(super) source: MotionSource,
    /// Re-tracks since the engine started (for benchmarks and tests).
    pub(super) retracks: u64,
}

impl MotionTrack {
    /// Forgets the motion: still, no echoes (a reset or a gap in the pings).
    pub(super) fn clear(&mut self) {
        let retracks = self.retracks;
        *self = Self {
            retracks,
            ..Self::default()
        };
    }
}
