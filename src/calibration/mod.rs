//! Pool calibration: a pool's walls known to the centimetre turn tuning into measurement. The
//! truth (`truth`) is given once; every revolution is scored against it (`score`); the
//! parameters that score best are searched for (`tune`). No I/O but reading and writing the
//! truth file; no threads (the console runs `tune` on one of its own).

pub mod score;
pub mod truth;
pub mod tune;

pub use score::{RevolutionScore, Score, Scorer, Summary, Tolerances, score_events};
pub use truth::{RectPool, Truth, TruthSegment, truth_path};
pub use tune::{Progress, TuneResult, TuneSpec, tune};
