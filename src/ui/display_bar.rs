//! The display rows of the top bar: palette, gain, contrast, orientation, overlays and which
//! side panels are open, all kept in the settings; plus the screenshot button.

use egui::Ui;

use super::palette;
use super::settings::Settings;

/// Draws the display and overlay rows, with `extra` at the end of the first row; returns true
/// when a screenshot was asked for. (Messages are not here: they float over the sweep.)
pub fn ui(ui: &mut Ui, settings: &mut Settings, extra: impl FnOnce(&mut Ui)) -> bool {
    let mut shot = false;
    ui.horizontal_wrapped(|ui| {
        ui.label("display:");
        let l = ui.label("palette");
        egui::ComboBox::from_id_salt("palette")
            .selected_text(settings.palette.name())
            .show_ui(ui, |ui| {
                for p in palette::Palette::ALL {
                    ui.selectable_value(&mut settings.palette, p, p.name());
                }
            })
            .response
            .labelled_by(l.id);
        let l = ui.label("gain");
        ui.add(egui::Slider::new(&mut settings.gain, 0.2..=5.0).logarithmic(true))
            .labelled_by(l.id);
        let l = ui.label("contrast");
        ui.add(egui::Slider::new(&mut settings.contrast, 0.3..=3.0))
            .labelled_by(l.id);
        ui.checkbox(&mut settings.north_up, "north up");
        shot = ui.button("Screenshot").clicked();
        extra(ui);
    });
    ui.horizontal_wrapped(|ui| {
        let o = &mut settings.overlays;
        ui.label("overlays:");
        ui.checkbox(&mut o.points, "wall points");
        ui.checkbox(&mut o.fits, "window fits");
        ui.checkbox(&mut o.rejected, "rejected fits");
        ui.checkbox(&mut o.walls, "walls");
        ui.checkbox(&mut o.target, "target");
        ui.checkbox(&mut o.grid, "rings");
        ui.separator();
        ui.checkbox(&mut settings.show_tuning, "tuning");
        ui.checkbox(&mut settings.show_inspector, "inspector");
        ui.checkbox(&mut settings.show_map, "map");
    });
    shot
}

/// `s` cut to `max` characters with an ellipsis (the whole text goes in a tooltip).
pub fn elide(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        return s.to_string();
    }
    let mut out: String = s.chars().take(max.saturating_sub(1)).collect();
    out.push('…');
    out
}

#[cfg(test)]
mod tests {
    use super::elide;

    #[test]
    fn long_texts_are_cut_to_their_length_with_an_ellipsis() {
        assert_eq!(elide("short", 10), "short");
        let e = elide("/very/long/path/to/a/recording/of/the/dive.mcap", 12);
        assert_eq!(e.chars().count(), 12);
        assert!(e.ends_with('…') && e.starts_with("/very/long/"), "{e}");
    }
}
