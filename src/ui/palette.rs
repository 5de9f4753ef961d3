//! Colour maps for the sweep image and cluster colours for overlays.

use egui::Color32;
use serde::{Deserialize, Serialize};

/// How intensities become colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Palette {
    /// Black to white.
    Grey,
    /// Black, red, yellow, white.
    #[default]
    Thermal,
    /// Perceptually uniform purple–green–yellow.
    Viridis,
}

impl Palette {
    /// Every palette, for the picker.
    pub const ALL: [Palette; 3] = [Palette::Grey, Palette::Thermal, Palette::Viridis];

    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Grey => "grey",
            Self::Thermal => "thermal",
            Self::Viridis => "viridis",
        }
    }

    /// A 256-entry lookup table with display gain and contrast applied.
    pub fn table(&self, gain: f32, contrast: f32) -> [Color32; 256] {
        let mut t = [Color32::BLACK; 256];
        for (i, c) in t.iter_mut().enumerate() {
            let x = ((i as f32 / 255.0) * gain)
                .clamp(0.0, 1.0)
                .powf(1.0 / contrast.max(0.05));
            *c = self.color(x);
        }
        t
    }

    fn color(&self, x: f32) -> Color32 {
        let lerp = |stops: &[(f32, [f32; 3])]| {
            let i = stops
                .iter()
                .position(|s| s.0 >= x)
                .unwrap_or(stops.len() - 1)
                .max(1);
            let (a, b) = (stops[i - 1], stops[i]);
            let f = if b.0 > a.0 {
                ((x - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let ch = |k: usize| ((a.1[k] + (b.1[k] - a.1[k]) * f) * 255.0) as u8;
            Color32::from_rgb(ch(0), ch(1), ch(2))
        };
        match self {
            Self::Grey => {
                let v = (x * 255.0) as u8;
                Color32::from_rgb(v, v, v)
            }
            Self::Thermal => lerp(&[
                (0.0, [0.0, 0.0, 0.0]),
                (0.35, [0.55, 0.05, 0.05]),
                (0.65, [0.95, 0.45, 0.05]),
                (0.85, [1.0, 0.85, 0.2]),
                (1.0, [1.0, 1.0, 0.95]),
            ]),
            Self::Viridis => lerp(&[
                (0.0, [0.267, 0.005, 0.329]),
                (0.25, [0.229, 0.322, 0.546]),
                (0.5, [0.128, 0.567, 0.551]),
                (0.75, [0.369, 0.789, 0.383]),
                (1.0, [0.993, 0.906, 0.144]),
            ]),
        }
    }
}

/// A distinct colour per cluster.
pub fn cluster_color(i: usize) -> Color32 {
    const C: [Color32; 10] = [
        Color32::from_rgb(0x4e, 0xc9, 0xff),
        Color32::from_rgb(0x7c, 0xe3, 0x8b),
        Color32::from_rgb(0xff, 0xb3, 0x47),
        Color32::from_rgb(0xe0, 0x7b, 0xff),
        Color32::from_rgb(0xff, 0x6b, 0x8b),
        Color32::from_rgb(0x5e, 0xea, 0xd4),
        Color32::from_rgb(0xff, 0x5c, 0xc8),
        Color32::from_rgb(0x9f, 0xa8, 0xff),
        Color32::from_rgb(0xff, 0x8a, 0x65),
        Color32::from_rgb(0xb0, 0xbe, 0xc5),
    ];
    C[i % C.len()]
}

/// A steady colour per wall id, from the cluster palette (none of which is the wall-point
/// yellow), so a wall keeps its colour as long as it keeps its id.
pub fn wall_color(id: u64) -> Color32 {
    cluster_color((id % 10) as usize)
}
