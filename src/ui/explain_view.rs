//! The inspector's "Why" section: what the engine did with the wall point picked on the sweep,
//! one line per stage, the deciding numbers in each.

use egui::Ui;

use crate::console::explain::PointStory;

/// Draws the story; returns true when the operator closed it.
pub fn show(ui: &mut Ui, story: &PointStory) -> bool {
    let mut close = false;
    ui.horizontal(|ui| {
        ui.strong("Why: the wall point picked");
        close = ui
            .small_button("Close")
            .on_hover_text("stop explaining this point (click another point to explain it)")
            .clicked();
    });
    for line in &story.lines {
        let rejected =
            line.contains("rejected") || line.contains("no cluster") || line.contains("in no wall");
        let text = egui::RichText::new(line);
        let text = if rejected {
            text.color(egui::Color32::from_rgb(255, 150, 120))
        } else {
            text
        };
        ui.add(egui::Label::new(text).wrap());
    }
    ui.separator();
    close
}
