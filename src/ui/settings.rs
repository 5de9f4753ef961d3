//! What the console remembers between runs (eframe persistence).

use serde::{Deserialize, Serialize};

use super::palette::Palette;
use crate::engine::Params;

/// Which overlays the sweep view draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Overlays {
    /// Wall point of every slot.
    pub points: bool,
    /// Window line fits (thin).
    pub fits: bool,
    /// Rejected window fits too.
    pub rejected: bool,
    /// Clustered walls as segments.
    pub walls: bool,
    /// The target wall and its perpendicular.
    pub target: bool,
    /// Range rings and bearing ticks.
    pub grid: bool,
}

impl Default for Overlays {
    fn default() -> Self {
        Self {
            points: true,
            fits: false,
            rejected: false,
            walls: true,
            target: true,
            grid: true,
        }
    }
}

/// Saved console state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// Engine parameters.
    pub params: Params,
    /// Sweep colour map.
    pub palette: Palette,
    /// Display gain (×).
    pub gain: f32,
    /// Display contrast (gamma).
    pub contrast: f32,
    /// North up (else head up).
    pub north_up: bool,
    /// Overlays.
    pub overlays: Overlays,
    /// Playback speed.
    pub speed: f64,
    /// Show the tuning panel.
    pub show_tuning: bool,
    /// Show the inspector.
    pub show_inspector: bool,
    /// Last file opened.
    pub last_path: String,
    /// Where screenshots go.
    pub screenshot_dir: String,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            params: Params::default(),
            palette: Palette::Thermal,
            gain: 1.4,
            contrast: 1.0,
            north_up: true,
            overlays: Overlays::default(),
            speed: 1.0,
            show_tuning: true,
            show_inspector: true,
            last_path: String::new(),
            screenshot_dir: ".".into(),
        }
    }
}
