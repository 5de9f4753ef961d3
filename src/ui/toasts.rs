//! Messages to the operator that never move a control: "preset saved", "screenshot saved", a
//! refused parameter, a serve error. They float over the sweep's lower right corner on their own
//! layer, so a message coming or going changes no widget's place (a click aimed at one control
//! cannot land on another). Information fades after a few seconds, errors stay longer and go
//! with a click; the newest is at the bottom.

use std::collections::VecDeque;

use egui::{Color32, RichText};

/// How long a message stays (s of wall time).
const INFO_S: f64 = 6.0;
/// How long an error stays unless clicked away (s).
const ERROR_S: f64 = 20.0;
/// At most this many messages at once (the oldest goes first).
const MAX_SHOWN: usize = 4;

/// One message.
#[derive(Debug, Clone)]
struct Toast {
    text: String,
    error: bool,
    /// When it was first drawn (egui time, s); `None` until then.
    since: Option<f64>,
}

/// The messages on screen, and the last error (kept after it fades, for the status and tests).
#[derive(Debug, Default)]
pub struct Toasts {
    items: VecDeque<Toast>,
    last_error: Option<String>,
}

impl Toasts {
    /// Shows `text` as information.
    pub fn info(&mut self, text: impl Into<String>) {
        self.push(text.into(), false);
    }

    /// Shows `text` as an error (it names the file and the line where it can).
    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.last_error = Some(text.clone());
        self.push(text, true);
    }

    /// Shows the outcome of an action: `Ok` as information, `Err` as an error.
    pub fn outcome(&mut self, r: Result<String, String>) {
        match r {
            Ok(m) => self.info(m),
            Err(e) => self.error(e),
        }
    }

    fn push(&mut self, text: String, error: bool) {
        // The same message again (a click repeated) restarts its clock instead of stacking.
        self.items.retain(|t| t.text != text);
        self.items.push_back(Toast {
            text,
            error,
            since: None,
        });
        while self.items.len() > MAX_SHOWN {
            self.items.pop_front();
        }
    }

    /// The last error shown, even after it faded; `None` after [`Toasts::forget_error`].
    pub fn last_error(&self) -> Option<&str> {
        self.last_error.as_deref()
    }

    /// Forgets the last error (a new source opened fine).
    pub fn forget_error(&mut self) {
        self.last_error = None;
    }

    /// The texts on screen, oldest first.
    pub fn texts(&self) -> impl Iterator<Item = &str> {
        self.items.iter().map(|t| t.text.as_str())
    }

    /// Draws the messages at the lower right of `over` (the sweep's rectangle), each one a
    /// click to dismiss; drops the expired ones.
    pub fn show(&mut self, ctx: &egui::Context, over: egui::Rect) {
        let now = ctx.input(|i| i.time);
        self.items.retain(|t| {
            let life = if t.error { ERROR_S } else { INFO_S };
            t.since.is_none_or(|s| now - s < life)
        });
        if self.items.is_empty() {
            return;
        }
        let mut gone = None;
        let width = (over.width() - 24.0).clamp(160.0, 520.0);
        egui::Area::new(egui::Id::unique("toasts"))
            .order(egui::Order::Foreground)
            .fixed_pos(over.right_bottom() - egui::vec2(width + 12.0, 12.0))
            .pivot(egui::Align2::LEFT_BOTTOM)
            .interactable(true)
            .show(ctx, |ui| {
                ui.set_width(width);
                for (k, t) in self.items.iter_mut().enumerate() {
                    t.since.get_or_insert(now);
                    let colour = if t.error {
                        Color32::from_rgb(255, 120, 110)
                    } else {
                        Color32::from_gray(230)
                    };
                    let r = egui::Frame::popup(ui.style())
                        .show(ui, |ui| {
                            ui.add(
                                egui::Label::new(RichText::new(&t.text).color(colour))
                                    .wrap()
                                    .selectable(false),
                            )
                        })
                        .response
                        .interact(egui::Sense::click())
                        .on_hover_text("click to dismiss");
                    if r.clicked() {
                        gone = Some(k);
                    }
                }
            });
        if let Some(k) = gone {
            self.items.remove(k);
        }
        // Repainted while a message waits to fade, even when nothing plays.
        ctx.request_repaint_after(std::time::Duration::from_millis(250));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_message_is_shown_once_and_the_oldest_goes_first() {
        let mut t = Toasts::default();
        t.info("saved");
        t.info("saved");
        assert_eq!(t.texts().count(), 1);
        for k in 0..6 {
            t.info(format!("m{k}"));
        }
        let shown: Vec<&str> = t.texts().collect();
        assert_eq!(shown, ["m2", "m3", "m4", "m5"]);
        t.error("bad.toml line 3: expected a number");
        assert_eq!(t.last_error(), Some("bad.toml line 3: expected a number"));
    }
}
