//! Frame build times: the last few hundred for the status bar, and those built during playback
//! for the figure the README reports and the screenshot message gives.

use std::collections::VecDeque;

use super::status::FrameStats;

/// Frames kept for the status bar.
const RECENT: usize = 300;
/// Frames of playback kept for the p95 figure.
const PLAYING: usize = 2000;

/// Recent frame build times (ms).
#[derive(Debug, Default)]
pub struct FrameHistory {
    recent: VecDeque<f32>,
    playing: VecDeque<f32>,
}

fn p95(v: &VecDeque<f32>) -> f32 {
    let mut v: Vec<f32> = v.iter().copied().collect();
    v.sort_by(f32::total_cmp);
    v.get(((v.len() as f32 - 1.0) * 0.95).round() as usize)
        .copied()
        .unwrap_or(0.0)
}

impl FrameHistory {
    /// Records one frame's build time; `playing` frames also count for the playback figure.
    pub fn push(&mut self, ms: f32, playing: bool) {
        self.recent.push_back(ms);
        while self.recent.len() > RECENT {
            self.recent.pop_front();
        }
        if playing {
            self.playing.push_back(ms);
            while self.playing.len() > PLAYING {
                self.playing.pop_front();
            }
        }
    }

    /// The last frame and the 95th percentile of recent ones.
    pub fn stats(&self) -> FrameStats {
        FrameStats {
            last_ms: self.recent.back().copied().unwrap_or(0.0),
            p95_ms: p95(&self.recent),
        }
    }

    /// The 95th-percentile build time during playback (ms), and how many frames it covers.
    pub fn playing_p95_ms(&self) -> (f32, usize) {
        (p95(&self.playing), self.playing.len())
    }
}
