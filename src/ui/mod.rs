//! The operator console (egui/eframe): it renders the console state and sends commands.

pub mod ab_panel;
pub mod app;
pub mod calibration_panel;
pub mod change_log;
pub mod controller_panel;
pub mod display_bar;
pub mod explain_view;
pub mod export_menu;
pub mod file_picker;
pub mod follow_panel;
pub mod follow_png;
pub mod frame_history;
pub mod inspector;
pub mod map_png;
pub mod map_view;
pub mod palette;
pub mod raster_text;
pub mod recording_bar;
pub mod screenshots;
pub mod serve_menu;
pub mod settings;
pub mod shortcuts;
pub mod sonar_panel;
pub mod source_bar;
pub mod start;
pub mod status;
pub mod sweep;
pub mod sweep_png;
pub mod target_readout;
pub mod timeline;
pub mod toasts;
pub mod tuning;
pub mod wall_table;

pub use app::ConsoleApp;
pub use start::{AutoRun, ServeRequest, StartSource};

/// Writes an egui image as PNG.
pub fn save_png(path: &std::path::Path, img: &egui::ColorImage) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(
        std::io::BufWriter::new(f),
        img.size[0] as u32,
        img.size[1] as u32,
    );
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| e.to_string())?;
    let data: Vec<u8> = img
        .pixels
        .iter()
        .flat_map(|c| c.to_srgba_unmultiplied())
        .collect();
    w.write_image_data(&data).map_err(|e| e.to_string())
}

/// Largest settings file the console reads (bytes): the remembered paths, presets and
/// parameters are a few kilobytes.
const MAX_SETTINGS_BYTES: usize = 16 << 20;

/// The saved settings file checked before eframe reads it (eframe reads it whole, with no
/// bound): one longer than [`MAX_SETTINGS_BYTES`] by the bytes actually read, or not text
/// (a link to `/dev/zero`, a device, a binary), is moved aside, and the console starts on the
/// defaults and says so (the returned message).
fn guard_settings_file() -> Option<String> {
    let path = eframe::storage_dir("sonarwall")?.join("app.ron");
    if std::fs::symlink_metadata(&path).is_err() {
        return None;
    }
    let why = crate::source::user_files::read_text(&path, MAX_SETTINGS_BYTES).err()?;
    let aside = path.with_extension(format!(
        "ron.refused-{}",
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs())
    ));
    let moved = std::fs::rename(&path, &aside)
        .map(|()| format!("kept as {}", aside.display()))
        .unwrap_or_else(|e| format!("could not be moved aside: {e}"));
    let msg = format!("saved settings not read: {why}; starting on the defaults ({moved})");
    eprintln!("sonarwall: {msg}");
    Some(msg)
}

/// Opens the console window; `params` (a `--params` file) replace the saved parameters.
pub fn run(
    start: StartSource,
    auto: AutoRun,
    serve: Option<ServeRequest>,
    params: Option<crate::engine::Params>,
) -> Result<(), String> {
    let refused_settings = guard_settings_file();
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size(auto.window.map_or([1366.0, 768.0], |(w, h)| [w, h]))
            .with_min_inner_size([900.0, 600.0])
            .with_title("sonarwall"),
        // A size asked for (and an automated run) is not overridden by the last window's.
        persist_window: auto.window.is_none() && auto.screenshot.is_none(),
        ..Default::default()
    };
    eframe::run_native(
        "sonarwall",
        options,
        Box::new(move |cc| {
            cc.egui_ctx.set_visuals(egui::Visuals::dark());
            let mut settings: settings::Settings = if auto.screenshot.is_some() {
                settings::Settings::default()
            } else {
                cc.storage
                    .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                    .unwrap_or_default()
            };
            if let Some(p) = params {
                settings.params = p;
            }
            let mut app = ConsoleApp::new(settings, start, auto);
            if let Some(why) = refused_settings {
                app.toasts.error(why);
            }
            app.serve(serve);
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| format!("cannot open the console window ({e}); without a display use `sonarwall extract FILE` or `sonarwall live --headless`"))
}
