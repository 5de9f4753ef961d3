//! The timeline bar: transport buttons, speed, and a scrub slider over the whole recording.

use egui::{Slider, Ui};

use super::shortcuts::tip;
use crate::console::markers::{Marker, MarkerKind};
use crate::console::{Command, Mode, Session};

/// The colour of a kind of marker.
pub fn marker_colour(kind: MarkerKind) -> egui::Color32 {
    match kind {
        MarkerKind::Alarm => egui::Color32::from_rgb(255, 90, 70),
        MarkerKind::Params => egui::Color32::from_rgb(110, 170, 255),
        MarkerKind::Bookmark => egui::Color32::from_rgb(255, 210, 80),
        MarkerKind::Source => egui::Color32::from_rgb(190, 190, 190),
        MarkerKind::Drive => egui::Color32::from_rgb(120, 230, 140),
    }
}

/// Draws the bar; returns the commands the operator gave. `note` is the bookmark note field.
/// `verdicts` are the pool calibration's revolutions (empty without a truth).
pub fn show(
    ui: &mut Ui,
    session: &Session,
    speed: &mut f64,
    note: &mut String,
    verdicts: &[Verdict],
) -> Vec<Command> {
    let mut out = Vec::new();
    // Wrapped by the window's width only: nothing on this row changes length with the ping.
    ui.horizontal_wrapped(|ui| {
        transport(ui, session, &mut out);
        ui.separator();
        speed_and_marks(ui, session, speed, note, &mut out);
    });
    scrub_row(
        ui,
        &Position::of(session),
        &session.markers(),
        verdicts,
        &mut out,
    );
    out
}

/// One scored revolution on the timeline: its pings, whether it passed, what to say on hover.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Its first ping (0-based).
    pub first: usize,
    /// Its last ping.
    pub last: usize,
    /// It passed.
    pub pass: bool,
    /// What it says on hover.
    pub text: String,
}

/// Home, a revolution or a ping back, play/pause (or follow live), forward, end.
fn transport(ui: &mut Ui, session: &Session, out: &mut Vec<Command>) {
    if ui
        .button("|< Home")
        .on_hover_text(tip("go to the first ping", "first ping"))
        .clicked()
    {
        out.push(Command::Home);
    }
    if ui
        .button("<< Rev")
        .on_hover_text(tip("one revolution back", "one revolution back"))
        .clicked()
    {
        out.push(Command::StepRevolution(-1));
    }
    if ui
        .button("< Ping")
        .on_hover_text(tip("one ping back", "one ping back"))
        .clicked()
    {
        out.push(Command::Step(-1));
    }
    // Paused on a live dive's history, the button goes back to the newest ping.
    let play = match session.mode() {
        Mode::Replay { playing: true }
        | Mode::Live { following: true }
        | Mode::Remote { following: true } => "Pause",
        Mode::Replay { playing: false } => "Play",
        Mode::Live { following: false } | Mode::Remote { following: false } => "Follow live",
    };
    // As wide as its widest label, so that the buttons after it never move under the pointer.
    let widest = ["Pause", "Play", "Follow live"]
        .iter()
        .map(|t| {
            ui.fonts_mut(|f| {
                f.layout_no_wrap(
                    (*t).to_string(),
                    egui::TextStyle::Button.resolve(ui.style()),
                    egui::Color32::WHITE,
                )
                .size()
                .x
            })
        })
        .fold(0.0f32, f32::max);
    let width = widest + 2.0 * ui.spacing().button_padding.x;
    if ui
        .add(egui::Button::new(play).min_size(egui::vec2(width, 0.0)))
        .on_hover_text(tip("play or pause", "play / pause (live: follow / hold)"))
        .clicked()
    {
        out.push(Command::TogglePlay);
    }
    if ui
        .button("Ping >")
        .on_hover_text(tip("one ping forward", "one ping forward"))
        .clicked()
    {
        out.push(Command::Step(1));
    }
    if ui
        .button("Rev >>")
        .on_hover_text(tip("one revolution forward", "one revolution forward"))
        .clicked()
    {
        out.push(Command::StepRevolution(1));
    }
    if ui
        .button("End >|")
        .on_hover_text(tip("go to the last ping", "last ping"))
        .clicked()
    {
        out.push(Command::End);
    }
}

/// The playback speed, the marker steps and the bookmark with its note.
fn speed_and_marks(
    ui: &mut Ui,
    session: &Session,
    speed: &mut f64,
    note: &mut String,
    out: &mut Vec<Command>,
) {
    let l = ui.label("speed");
    // The value's field keeps one width from 0.10× to 50.00×: what follows never moves.
    let changed = ui
        .scope(|ui| {
            ui.spacing_mut().interact_size.x = 56.0;
            ui.add(
                Slider::new(speed, 0.1..=50.0)
                    .logarithmic(true)
                    .fixed_decimals(2)
                    .suffix("×"),
            )
            .labelled_by(l.id)
            .changed()
        })
        .inner;
    if changed {
        out.push(Command::Speed(*speed));
    }
    ui.separator();
    if ui
        .button("< Mark")
        .on_hover_text(tip(
            "previous marker: alarm, parameter change or bookmark",
            "previous marker",
        ))
        .clicked()
    {
        out.push(Command::Marker(false));
    }
    if ui
        .button("Mark >")
        .on_hover_text(tip("next marker", "next marker"))
        .clicked()
    {
        out.push(Command::Marker(true));
    }
    let l = ui.label("note");
    let field = ui
        .add(
            egui::TextEdit::singleline(note)
                .desired_width(90.0)
                .hint_text("doorway…"),
        )
        .labelled_by(l.id)
        .on_hover_text("the next bookmark's note; Enter bookmarks this ping with it");
    // Enter in the note bookmarks, as the button does.
    let enter = field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    let saved = match session.bookmarks().path() {
        Some(p) => format!("saved in {}", p.display()),
        None => "kept for this session (the source has no file)".into(),
    };
    if ui
        .button("Bookmark")
        .on_hover_text(tip(
            &format!("bookmark this ping with the note; {saved}"),
            "bookmark this ping (with the note)",
        ))
        .clicked()
        || enter
    {
        out.push(Command::Bookmark(std::mem::take(note)));
    }
}

/// Where the cursor is in the recording, as the readout beside the scrub bar says it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// The ping shown (0-based), if any.
    pub index: Option<usize>,
    /// Pings in the recording.
    pub len: usize,
    /// Dive time of the ping shown (s).
    pub t_s: f64,
    /// Length of the recording (s).
    pub duration_s: f64,
    /// The revolution shown (0-based) and how many there are.
    pub revolution: (usize, usize),
}

impl Position {
    /// Where `session` is.
    pub fn of(session: &Session) -> Self {
        Self {
            index: session.index(),
            len: session.len(),
            t_s: session.time_of(session.index().unwrap_or(0)),
            duration_s: session.duration_s(),
            revolution: session.revolution(),
        }
    }

    /// The readout: ping and revolution 1-based (as everywhere on screen), time.
    fn text(&self) -> String {
        let rev = if self.len == 0 {
            0
        } else {
            self.revolution.0 + 1
        };
        let ping = self.index.map_or(0, |i| i + 1);
        Self::format(
            ping,
            self.len,
            self.t_s,
            self.duration_s,
            rev,
            self.revolution.1,
        )
    }

    fn format(ping: usize, len: usize, t: f64, dur: f64, rev: usize, revs: usize) -> String {
        format!("ping {ping} / {len}   t = {t:.2} s / {dur:.1} s   revolution {rev} / {revs}")
    }

    /// The readout's width: that of its longest text (every digit as wide as an 8), so the
    /// slider keeps its length while the numbers grow.
    fn width(&self, ui: &Ui) -> f32 {
        let (len, dur, revs) = (self.len, self.duration_s, self.revolution.1);
        let longest =
            Self::format(len, len, dur, dur, revs, revs).replace(|c: char| c.is_ascii_digit(), "8");
        let font = egui::TextStyle::Body.resolve(ui.style());
        let galley = ui
            .painter()
            .layout_no_wrap(longest, font, egui::Color32::WHITE);
        galley.size().x + 8.0
    }
}

/// The scrub row of a recording at `at` with its `markers` above the slider and the scored
/// revolutions' `verdicts` along its foot (public for the layout tests): hover for what
/// happened, click to go there; a right-click removes a bookmark.
pub fn scrub_row(
    ui: &mut Ui,
    at: &Position,
    markers: &[Marker],
    verdicts: &[Verdict],
    out: &mut Vec<Command>,
) {
    let n = at.len;
    let idx = at.index.unwrap_or(0);
    let mut pos = idx;
    // Room above the slider for the markers, clear of the buttons' row.
    ui.add_space(6.0);
    ui.horizontal(|ui| {
        let l = ui.label("position");
        let readout = at.width(ui);
        // Slider and readout both whole inside the window, however long the numbers get (the
        // slider's handle overhangs its rail by its radius at either end).
        let handle = ui.spacing().interact_size.y;
        ui.spacing_mut().slider_width =
            (ui.available_width() - readout - ui.spacing().item_spacing.x * 2.0 - handle).max(40.0);
        let r = ui.add_enabled(
            n > 0,
            Slider::new(&mut pos, 0..=n.saturating_sub(1)).show_value(false),
        );
        ui.allocate_ui_with_layout(
            egui::vec2(readout, ui.spacing().interact_size.y),
            egui::Layout::left_to_right(egui::Align::Center),
            |ui| ui.label(at.text()),
        );
        let r = r.labelled_by(l.id);
        if r.changed() && pos != idx {
            out.push(Command::Seek(pos));
        }
        // Markers above the slider: hover for what happened, click to go there; a
        // right-click removes a bookmark.
        let rail = r
            .rect
            .shrink2(egui::vec2(ui.spacing().interact_size.y / 2.0, 0.0));
        verdict_strip(ui, rail, n, verdicts, out);
        for (k, m) in markers.iter().enumerate() {
            let x = rail.left() + rail.width() * (m.ping as f32 / (n.max(2) - 1) as f32);
            let mark = egui::Rect::from_center_size(
                egui::pos2(x, r.rect.top() + 1.0),
                egui::vec2(7.0, 8.0),
            );
            let bookmark = m.kind == MarkerKind::Bookmark;
            let text = if bookmark {
                format!("{} (right-click to remove)", m.text)
            } else {
                m.text.clone()
            };
            let hit = ui.interact(
                mark,
                ui.scope_id().with(("marker", k)),
                egui::Sense::click(),
            );
            hit.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, &m.text));
            let hit = hit.on_hover_text(&text);
            let colour = marker_colour(m.kind);
            let shape = marker_shape(m.kind, mark, x);
            ui.painter().add(egui::Shape::convex_polygon(
                shape,
                colour,
                egui::Stroke::NONE,
            ));
            if hit.clicked() {
                out.push(Command::Seek(m.ping));
            }
            if bookmark && hit.secondary_clicked() {
                out.push(Command::Unbookmark(m.ping));
            }
        }
    });
}

/// The scored revolutions along the slider's foot, green passing, red failing; a failing one
/// is a click to go there.
fn verdict_strip(
    ui: &Ui,
    rail: egui::Rect,
    n: usize,
    verdicts: &[Verdict],
    out: &mut Vec<Command>,
) {
    let x_of = |i: usize| rail.left() + rail.width() * (i as f32 / (n.max(2) - 1) as f32);
    for (k, v) in verdicts.iter().enumerate() {
        let band = egui::Rect::from_x_y_ranges(
            x_of(v.first)..=x_of(v.last).max(x_of(v.first) + 2.0),
            rail.bottom() - 3.0..=rail.bottom(),
        );
        let colour = if v.pass {
            super::calibration_panel::PASS
        } else {
            super::calibration_panel::FAIL
        };
        ui.painter()
            .rect_filled(band, 0.0, colour.gamma_multiply(0.8));
        if !v.pass {
            let hit = ui.interact(
                band.expand2(egui::vec2(0.0, 3.0)),
                ui.scope_id().with(("verdict", k)),
                egui::Sense::click(),
            );
            hit.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, true, &v.text));
            if hit.on_hover_text(&v.text).clicked() {
                out.push(Command::Seek(v.first));
            }
        }
    }
}

/// A marker's outline: alarms point down at the slider, bookmarks are flags, parameter
/// changes diamonds, source changes squares.
fn marker_shape(kind: MarkerKind, mark: egui::Rect, x: f32) -> Vec<egui::Pos2> {
    match kind {
        MarkerKind::Alarm => vec![
            mark.left_top(),
            mark.right_top(),
            egui::pos2(x, mark.bottom()),
        ],
        MarkerKind::Bookmark => vec![
            egui::pos2(x - 1.0, mark.top() - 2.0),
            egui::pos2(x + 4.0, mark.top() + 1.0),
            egui::pos2(x - 1.0, mark.top() + 4.0),
            egui::pos2(x - 1.0, mark.bottom()),
        ],
        MarkerKind::Source | MarkerKind::Drive => vec![
            mark.left_top(),
            mark.right_top(),
            mark.right_bottom(),
            mark.left_bottom(),
        ],
        MarkerKind::Params => vec![
            egui::pos2(x, mark.top()),
            egui::pos2(mark.right(), mark.center().y),
            egui::pos2(x, mark.bottom()),
            egui::pos2(mark.left(), mark.center().y),
        ],
    }
}
