//! The console's UI tests in one binary: egui_kittest on the real app state (widgets, layout,
//! plots, controls, the explanation panel, geometry of what is painted, review and calibration)
//! and the real window's screenshot check under Xvfb (`scripts/screenshot`).

#[path = "../common/mod.rs"]
mod common;

mod calibration;
mod controls;
mod explain;
mod follow_panel;
mod geometry;
mod layout;
mod plots;
mod review;
mod screenshot;
mod widgets;
