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
        // The picture arrives with the next frame: draw it now, not at the next input.
        ctx.request_repaint();
        let slot = self.slot.clone();
        ctx.request_screenshot(move |img| {
            if let Ok(mut s) = slot.lock() {
                *s = Some(img);
            }
        });
    }

    /// Saves a screenshot that has arrived: to `auto` when given (with `note`, the frame
    /// timings an automated run reports), else to `dir` with a time stamp. Returns the message
    /// for the operator (the absolute path, or why it failed) when one was saved.
    pub fn save_arrived(
        &mut self,
        auto: Option<&Path>,
        dir: &str,
        note: &str,
    ) -> Option<Result<String, String>> {
        let img = self.slot.lock().ok().and_then(|mut s| s.take())?;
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
        let path = std::path::absolute(&path).unwrap_or(path);
        let out = match super::save_png(&path, &img) {
            Ok(()) if auto.is_some() => {
                Ok(format!("screenshot saved: {} ({note})", path.display()))
            }
            Ok(()) => Ok(format!("screenshot saved: {}", path.display())),
            Err(e) => Err(format!("screenshot failed: {}: {e}", path.display())),
        };
        self.message = Some(match &out {
            Ok(m) | Err(m) => m.clone(),
        });
        Some(out)
    }
}
