//! sonarwall: real-time wall extraction for mechanically scanning imaging sonars, and the
//! operator console around it.

pub mod calibration;
pub mod console;
pub mod control;
pub mod engine;
pub mod geom;
pub mod perf;
pub mod protocol;
pub mod report;
pub mod runtime;
pub mod source;
pub mod ui;

#[cfg(test)]
mod layering_test;
