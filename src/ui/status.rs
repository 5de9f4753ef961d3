//! The status bar: source and state, rates, decoder counters, data age, heading and timings.

use egui::{Color32, RichText, Ui};

use crate::console::Session;

/// Frame-time statistics the app keeps (ms).
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameStats {
    /// Latest frame build time.
    pub last_ms: f32,
    /// 95th percentile over the recent frames.
    pub p95_ms: f32,
}

/// Draws the bar.
pub fn show(ui: &mut Ui, session: Option<&Session>, frames: FrameStats, age_s: Option<f64>) {
    ui.horizontal_wrapped(|ui| {
        let Some(s) = session else {
            ui.label("no source");
            return;
        };
        let state = match s.live_status() {
            Some((st, _)) => format!(
                "{:?}{}",
                st.state,
                if s.playing {
                    " · following"
                } else {
                    " · paused"
                }
            ),
            None => (if s.playing { "playing" } else { "paused" }).to_string(),
        };
        ui.label(format!("{} ({}) · {state}", s.info.name, s.info.format));
        ui.separator();
        let (pps, rev) = s.rates();
        ui.label(format!("{pps:.1} pings/s · revolution {rev:.1} s"));
        ui.separator();
        let d = s.info.stats.decode;
        ui.label(format!(
            "skipped {} B · checksum errors {} · bad {} · dropped 0",
            d.bytes_skipped, d.checksum_errors, d.bad_messages
        ));
        ui.separator();
        match age_s {
            Some(a) if a > 2.0 => {
                ui.label(
                    RichText::new(format!("STALE: last ping {a:.1} s ago"))
                        .color(Color32::from_rgb(255, 170, 60)),
                );
            }
            Some(a) => {
                ui.label(format!("last ping {a:.1} s ago"));
            }
            None => {
                ui.label("last ping —");
            }
        }
        ui.separator();
        ui.label(format!("heading {:.1}°", s.snapshot().heading_deg));
        ui.separator();
        ui.label(format!(
            "engine {:.1} µs/ping · frame {:.1} ms (p95 {:.1} ms)",
            s.engine_us(),
            frames.last_ms,
            frames.p95_ms
        ));
    });
}
