//! Screenshots of the console window: asked for by the operator (saved under the settings'
//! directory with a time stamp) or by an automated run (saved to its path, then the app quits).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A pending screenshot and the message about the last one.
#[derive(Default)]
pub struct Screenshots {
    slot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    /// Where the last screenshot went, or why it failed.
    pub message: Option<String>,
}

impl Screenshots {
    /// Asks egui for a screenshot of the next frame.
    pub fn request(&self, ctx: &egui::Context) {
        let slot = self.slot.clone();
        ctx.request_screenshot(move |img| {
            if let Ok(mut s) = slot.lock() {
                *s = Some(img);
            }
        });
    }

    /// Saves a screenshot that has arrived: to `auto` when given, else to `dir` with a time
    /// stamp. `note` is added to the message. Returns true when one was saved to `auto`.
    pub fn save_arrived(&mut self, auto: Option<&Path>, dir: &str, note: &str) -> bool {
        let img = self.slot.lock().ok().and_then(|mut s| s.take());
        let Some(img) = img else { return false };
        let path = match auto {
            Some(p) => p.to_path_buf(),
            None => {
                let secs = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs())
                    .unwrap_or(0);
                PathBuf::from(dir).join(format!("sonarwall-{secs}.png"))
            }
        };
        self.message = Some(match super::save_png(&path, &img) {
            Ok(()) => format!("screenshot saved: {} ({note})", path.display()),
            Err(e) => format!("screenshot failed: {}: {e}", path.display()),
        });
        auto.is_some()
    }
}
