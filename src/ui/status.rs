//! The status bar: source and state, rates, decoder counters, data age, heading and timings.

use egui::{Color32, RichText, Ui};

use crate::console::Session;
use crate::source::live::heading_status::HeadingState;
use crate::source::live::{SourceState, now_s};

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
    // One line whatever the file name: the name is cut, in full on hover.
    ui.horizontal(|ui| {
        let Some(s) = session else {
            ui.label("no source");
            return;
        };
        let live = s.live_status();
        let mode = if s.playing { "following" } else { "paused" };
        let state = match &live {
            // A head that never sent a ping is waiting, not stale.
            Some((st, _)) if st.last_ping_s.is_none() => match st.state {
                SourceState::Reconnecting { .. } | SourceState::Stopped => {
                    format!("{} · no ping yet · {mode}", st.state)
                }
                _ => format!("waiting for the head — no ping yet · {mode}"),
            },
            Some((st, _)) => format!("{} · {mode}", st.state),
            None if s.playing => "playing".to_string(),
            None if s.at_end() => "end of recording".to_string(),
            None => "paused".to_string(),
        };
        let full = format!("{} ({}) · {state}", s.info.name, s.info.format);
        let name = super::display_bar::elide(&s.info.name, 40);
        let source = ui
            .label(format!("{name} ({}) · {state}", s.info.format))
            .on_hover_text(&full);
        if let Some(d) = live.as_ref().and_then(|(st, _)| st.device.as_deref()) {
            source.on_hover_text(d);
        }
        ui.separator();
        let (pps, rev) = s.rates();
        ui.label(format!("{pps:.1} pings/s · revolution {rev:.1} s"));
        ui.separator();
        let d = s.info.stats.decode;
        let dropped = live.as_ref().map_or(0, |l| l.1);
        ui.label(format!(
            "skipped {} B · crc {} · bad {} · dropped {dropped}",
            d.bytes_skipped, d.checksum_errors, d.bad_messages
        ))
        .on_hover_text(
            "bytes skipped by the decoders · frames with a checksum error · well-framed but \
             inconsistent messages · events dropped because the engine fell behind",
        );
        ui.separator();
        // Live: the age of the last ping received, paused or not; a recording: while playing.
        let age_s = match &live {
            Some((st, _)) => st.last_ping_s.map(|t| (now_s() - t).max(0.0)),
            None => age_s,
        };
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
        match s.heading_status() {
            Some(h) => {
                let now = now_s();
                let text = h.describe(now);
                let label = match h.state(now) {
                    HeadingState::Streaming => RichText::new(text),
                    _ => RichText::new(text).color(Color32::from_rgb(255, 170, 60)),
                };
                ui.label(label);
            }
            None => {
                ui.label(format!("heading {:.1}°", s.snapshot().heading_deg));
            }
        }
        ui.separator();
        ui.label(format!(
            "engine {:.0} µs · frame {:.1} ms",
            s.engine_us(),
            frames.last_ms
        ))
        .on_hover_text(format!(
            "engine time per ping {:.1} µs; frame build {:.1} ms, p95 {:.1} ms over recent frames",
            s.engine_us(),
            frames.last_ms,
            frames.p95_ms
        ));
    });
}
