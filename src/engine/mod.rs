//! Pure wall extraction after Simpson (2012), sections 2–7: no I/O, no threads, no UI.
//!
//! Stages, each its own module: [`wall_filter`] (Algorithm 1), [`scan_buffer`] (pings at their
//! exact global bearings, Figure 6), [`window_fit`] with [`line_fit`] (Algorithm 2, eqs. 3–4,
//! windows by angle), [`outlier`] (eq. 2 check), [`clustering`] (Algorithm 3, eqs. 5–6, run
//! group by group by [`cluster_groups`]), [`refit`], [`merge`] (one line, one wall), [`track`]
//! (wall ids) and [`target`]; [`ground_frame`] keeps points where they are on the ground while
//! the vehicle moves. The [`Engine`] strings them together and publishes a [`Snapshot`].

pub mod alarms;
pub mod cluster_groups;
pub mod cluster_space;
pub mod clustering;
pub mod ground_frame;
pub mod guard;
pub mod line_fit;
pub mod line_groups;
pub mod max_tree;
pub mod merge;
pub mod motion;
pub mod outlier;
pub mod param_table;
pub mod params;
pub mod pipeline;
pub mod potential;
pub mod refit;
pub mod scan_buffer;
pub mod snapshot;
pub mod target;
#[cfg(test)]
pub(crate) mod test_rng;
pub mod track;
pub mod wall_filter;
pub mod window_fit;

pub use line_fit::Line;
pub use params::Params;
pub use pipeline::{Engine, PingIn, PingRejected};
pub use snapshot::Snapshot;
