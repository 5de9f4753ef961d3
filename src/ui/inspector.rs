//! The inspector: why the extractor decided what it did. The A-scan of the selected bearing with
//! Algorithm 1's threshold and wall bin (the paper's Figure 7), the (ρ, α) scatter of window fits
//! by cluster with rejected fits greyed (Figures 11–12), and ρ*, α* over time.

use egui::{Color32, Ui};
use egui_plot::{Legend, Line, MarkerShape, Plot, PlotPoints, Points, VLine};

use super::palette::cluster_color;
use crate::console::Session;
use crate::console::explain::PointStory;
use crate::console::history_pass::HistorySample;
use crate::console::session::TargetSample;
use crate::engine::Snapshot;

/// Draws the three plots stacked in the available space; returns the ping to go to when the
/// target history was clicked.
/// `source` counts the sources opened: each starts with fresh plot views.
/// `story` is the explanation of the wall point picked: its window and cluster are marked in
/// the (ρ, α) plot.
pub fn show(
    ui: &mut Ui,
    session: &Session,
    selected_bearing: Option<f64>,
    source: u64,
    story: Option<&PointStory>,
) -> Option<usize> {
    let h = ((ui.available_height() - 90.0) / 3.0).max(120.0);
    a_scan(ui, session, selected_bearing, h, source);
    ui.strong("Window fits (ρ, α)");
    fits_plot(ui, session.snapshot(), h, source, story);
    history_header(ui, session);
    target_strips(ui, session, h, source)
}

/// The last drawn bounds of the inspector's plot `name` ("ascan", "rho_alpha"): x and y
/// ranges, kept in egui's memory for whoever checks what the operator sees (the layout tests).
pub fn plot_bounds(ctx: &egui::Context, name: &str) -> Option<[[f64; 2]; 2]> {
    ctx.data(|d| d.get_temp(bounds_id(name)))
}

fn bounds_id(name: &str) -> egui::Id {
    egui::Id::unique(("inspector plot bounds", name))
}

fn remember_bounds(ui: &Ui, name: &str, t: &egui_plot::PlotTransform) {
    let b = t.bounds();
    let v = [[b.min()[0], b.max()[0]], [b.min()[1], b.max()[1]]];
    ui.ctx().data_mut(|d| d.insert_temp(bounds_id(name), v));
}

/// A plot of the inspector: the wheel scrolls the panel (it neither pans nor zooms the plot);
/// a drag pans, a double-click resets; its view is its own for each source opened.
fn plot(name: &'static str, source: u64) -> Plot<'static> {
    Plot::new((name, source))
        .allow_scroll(false)
        .allow_zoom(false)
}

/// A ping further than this from the bearing picked (deg) is not the picked line's: said so.
const FAR_FROM_PICK_DEG: f64 = 5.0;

/// The A-scan of the picked bearing, with the threshold trace and the wall bin.
fn a_scan(ui: &mut Ui, session: &Session, selected_bearing: Option<f64>, h: f32, source: u64) {
    ui.strong("A-scan");
    match selected_bearing.and_then(|b| session.a_scan(b).map(|a| (b, a))) {
        Some((picked, a)) => {
            // Pings are numbered from 1 on screen, as on the timeline.
            let off = crate::geom::bearing_diff(a.bearing_deg, picked);
            let header = format!(
                "ping {} at {:.1}°, {} bins of {:.1} mm",
                a.ping + 1,
                a.bearing_deg,
                a.intensities.len(),
                a.bin_length_m * 1000.0
            );
            if off > FAR_FROM_PICK_DEG {
                // One line either way (cut, whole on hover): the plot below never moves.
                let text = format!(
                    "no ping near {picked:.1}° in this scan; the nearest: {header} ({off:.1}° away)"
                );
                ui.add(
                    egui::Label::new(
                        egui::RichText::new(&text).color(Color32::from_rgb(255, 170, 60)),
                    )
                    .truncate(),
                )
                .on_hover_text(text);
            } else {
                ui.add(egui::Label::new(header).truncate());
            }
            let r = |k: usize| k as f64 * a.bin_length_m;
            let prof: Vec<[f64; 2]> = a
                .intensities
                .iter()
                .enumerate()
                .map(|(k, &v)| [r(k), f64::from(v)])
                .collect();
            let thr: Vec<[f64; 2]> = a
                .threshold
                .iter()
                .enumerate()
                .map(|(k, &v)| [r(k), f64::from(v)])
                .collect();
            let r = plot("ascan", source)
                .height(h)
                .legend(Legend::default())
                .x_axis_label("range (m)")
                .y_axis_label("intensity")
                .include_y(0.0)
                .include_y(255.0)
                .show(ui, |p| {
                    p.line(
                        Line::new("intensity", PlotPoints::from(prof))
                            .color(Color32::from_rgb(120, 200, 255)),
                    );
                    p.line(
                        Line::new("threshold", PlotPoints::from(thr))
                            .color(Color32::from_rgb(255, 160, 60)),
                    );
                    if let Some(b) = a.wall_bin {
                        p.vline(
                            VLine::new("wall bin", r(b)).color(Color32::from_rgb(255, 240, 120)),
                        );
                    }
                });
            remember_bounds(ui, "ascan", &r.transform);
        }
        None => {
            ui.label(
                "click the sweep to pick a bearing, a wall point to see why it went where it did",
            );
            ui.add_space(h);
        }
    }
}

/// The (ρ, α) scatter: rejected fits, fits no cluster took, each cluster with its centre, and
/// the refitted walls.
fn fits_plot(ui: &mut Ui, snap: &Snapshot, h: f32, source: u64, story: Option<&PointStory>) {
    let r = plot("rho_alpha", source)
        .height(h)
        .x_axis_label("α (°)")
        .y_axis_label("ρ (m)")
        .include_x(0.0)
        .include_x(360.0)
        .include_y(0.0)
        .show(ui, |p| {
            // Fits and centres as the vehicle sees them now, like the walls.
            let seen = |l: &crate::engine::Line| {
                let l = snap.line_seen(l);
                [l.alpha_deg, l.rho_m]
            };
            let rejected: Vec<[f64; 2]> = snap
                .fits
                .iter()
                .filter(|f| f.rejected.is_some())
                .map(|f| seen(&f.line))
                .collect();
            p.points(
                Points::new("rejected", PlotPoints::from(rejected))
                    .color(Color32::from_gray(90))
                    .radius(1.5),
            );
            let unclustered: Vec<[f64; 2]> = snap
                .fits
                .iter()
                .enumerate()
                .filter(|(i, f)| {
                    f.rejected.is_none() && snap.fit_cluster.get(*i).copied().flatten().is_none()
                })
                .map(|(_, f)| seen(&f.line))
                .collect();
            p.points(
                Points::new("no cluster", PlotPoints::from(unclustered))
                    .color(Color32::from_gray(200))
                    .radius(1.5),
            );
            for (ci, c) in snap.clusters.iter().enumerate() {
                let pts: Vec<[f64; 2]> = c
                    .members
                    .iter()
                    .map(|&m| seen(&snap.fits[m].line))
                    .collect();
                p.points(
                    Points::new(format!("cluster {ci}"), PlotPoints::from(pts))
                        .color(cluster_color(ci))
                        .radius(2.0),
                );
                p.points(
                    Points::new(
                        format!("centre {ci}"),
                        PlotPoints::from(vec![seen(&c.center_line)]),
                    )
                    .shape(MarkerShape::Cross)
                    .radius(6.0)
                    .color(Color32::WHITE),
                );
            }
            if let Some(story) = story {
                mark_story(p, snap, story);
            }
            let walls: Vec<[f64; 2]> = snap
                .walls
                .iter()
                .map(|w| [w.line.alpha_deg, w.line.rho_m])
                .collect();
            p.points(
                Points::new("refitted walls", PlotPoints::from(walls))
                    .shape(MarkerShape::Diamond)
                    .radius(5.0)
                    .color(Color32::from_rgb(255, 80, 80)),
            );
        });
    remember_bounds(ui, "rho_alpha", &r.transform);
}

/// The explained point's window (a ring) and its cluster's lines (bold) in the (ρ, α) plot.
fn mark_story(p: &mut egui_plot::PlotUi<'_>, snap: &Snapshot, story: &PointStory) {
    let seen = |l: &crate::engine::Line| {
        let l = snap.line_seen(l);
        [l.alpha_deg, l.rho_m]
    };
    if let Some(c) = story.cluster
        && let Some(cl) = snap.clusters.get(c)
    {
        let pts: Vec<[f64; 2]> = cl
            .members
            .iter()
            .filter_map(|&m| snap.fits.get(m).map(|f| seen(&f.line)))
            .collect();
        p.points(
            Points::new("explained cluster", PlotPoints::from(pts))
                .color(cluster_color(c))
                .radius(4.0),
        );
    }
    if let Some(f) = story.window.as_ref().and_then(|w| snap.fits.get(w.fit)) {
        p.points(
            Points::new("explained window", PlotPoints::from(vec![seen(&f.line)]))
                .shape(MarkerShape::Circle)
                .filled(false)
                .radius(8.0)
                .color(Color32::from_rgb(120, 220, 255)),
        );
    }
}

/// The title of the target strips, with the whole-recording pass's progress.
fn history_header(ui: &mut Ui, session: &Session) {
    ui.horizontal(|ui| {
        ui.strong("Target over time");
        match session.whole_history() {
            Some((_, Some(done))) => {
                ui.add(
                    egui::ProgressBar::new(done as f32)
                        .desired_width(120.0)
                        .text(format!("whole recording {:.0} %", done * 100.0)),
                );
            }
            Some((samples, None)) => {
                ui.weak(format!("whole recording: {} samples", samples.len()))
                    .on_hover_text(
                        "ρ* and α* over the whole recording (dim), computed in the background \
                         with the parameters in force; bright: what has been played. Click to \
                         go there.",
                    );
            }
            None => {}
        }
    });
}

/// ρ* and α* over time on two time-linked strips; returns the ping clicked.
fn target_strips(ui: &mut Ui, session: &Session, h: f32, source: u64) -> Option<usize> {
    // At most ~600 points per series (every sample without a target kept: it is a gap): enough
    // for the eye, cheap to draw every frame. Two plots with their own units, time linked and
    // the same width, the cursor as a vertical line; no legend over the data.
    let hist = session.history();
    let step = (hist.len() / 600).max(1);
    let current = session.params_generation();
    let whole = session.whole_history().map(|(s, _)| s);
    let played: Vec<&TargetSample> = hist
        .values()
        .enumerate()
        .filter(|(k, t)| k % step == 0 || t.target.is_none())
        .map(|(_, t)| t)
        // Made with other parameters: kept apart, and left out where the whole recording is
        // recomputed with the parameters in force.
        .filter(|t| t.params == current || whole.is_none())
        .collect();
    let whole = whole.unwrap_or(&[]);
    let view = StripView {
        now: session.index().map(|i| session.time_of(i)),
        duration_s: session.duration_s(),
        current,
        group: ui.scope_id().with(("target-time", source)),
    };
    let rho_strip = Strip {
        id: "target-rho",
        title: "ρ* (m)",
        of: |t| t.0,
        colour: Color32::from_rgb(120, 255, 160),
        x_axis: false,
    };
    let alpha_strip = Strip {
        id: "target-alpha",
        title: "α* robot (°)",
        of: |t| t.1,
        colour: Color32::from_rgb(255, 120, 200),
        x_axis: true,
    };
    let a = rho_strip.show(ui, h, &played, whole, &view, source);
    let b = alpha_strip.show(ui, h, &played, whole, &view, source);
    a.or(b).map(|t| session.ping_at_time(t))
}

/// Samples further apart than this (s), or than three times their usual spacing, are not
/// joined: no ping in between is a gap.
const MAX_JOIN_S: f64 = 2.0;

/// One point of a strip: time (s), the value if there was a target, the parameter set.
type StripPoint = (f64, Option<f64>, u32);

/// Splits a series into the lines to draw: broken where there was no target, where the
/// parameters changed, and where samples lie further apart than [`MAX_JOIN_S`] or three times
/// their median spacing.
fn runs(pts: &[StripPoint]) -> Vec<(u32, Vec<[f64; 2]>)> {
    let mut gaps: Vec<f64> = pts.windows(2).map(|w| w[1].0 - w[0].0).collect();
    gaps.sort_by(f64::total_cmp);
    let usual = gaps.get(gaps.len() / 2).copied().unwrap_or(0.0);
    let join = MAX_JOIN_S.max(3.0 * usual);
    let mut out: Vec<(u32, Vec<[f64; 2]>)> = Vec::new();
    let mut last: Option<StripPoint> = None;
    for &(t, v, g) in pts {
        let joined = last.is_some_and(|(lt, lv, lg)| lv.is_some() && lg == g && t - lt <= join);
        if let Some(v) = v {
            if !joined {
                out.push((g, Vec::new()));
            }
            if let Some(run) = out.last_mut() {
                run.1.push([t, v]);
            }
        }
        last = Some((t, v, g));
    }
    out
}

/// The time spans (first and last sample, s) of the lines a strip drew in the last frame: of
/// the whole recording, and of what was played with the parameters in force.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StripSpans {
    /// Lines of the whole-recording pass.
    pub whole: Vec<[f64; 2]>,
    /// Lines of the played history made with the parameters in force.
    pub played: Vec<[f64; 2]>,
}

/// The spans the strip `id` ("target-rho" or "target-alpha") drew in the last frame (for the
/// tests that check gaps are drawn as gaps).
pub fn strip_spans(ctx: &egui::Context, id: &str) -> Option<StripSpans> {
    ctx.data(|d| d.get_temp(spans_id(id)))
}

fn spans_id(id: &str) -> egui::Id {
    egui::Id::unique(("target strip spans", id))
}

/// What both strips share: the cursor, the recording's length, the parameter set in force and
/// the id linking their time axes.
struct StripView {
    now: Option<f64>,
    duration_s: f64,
    current: u32,
    group: egui::Id,
}

/// One strip of the target history.
struct Strip {
    id: &'static str,
    title: &'static str,
    of: fn((f64, f64)) -> f64,
    colour: Color32,
    x_axis: bool,
}

/// Width of the strips' y axes (px): the same for both, so their time axes line up.
const Y_AXIS_PX: f32 = 44.0;

impl Strip {
    /// Draws the whole recording (dim), what was played (bright; what earlier parameters made,
    /// grey), each broken at gaps, and the cursor; returns the time clicked.
    fn show(
        &self,
        ui: &mut Ui,
        h: f32,
        played: &[&TargetSample],
        whole: &[HistorySample],
        view: &StripView,
        source: u64,
    ) -> Option<f64> {
        let (of, colour) = (self.of, self.colour);
        ui.small(self.title);
        let mut plot = plot(self.id, source)
            .height((h / 2.0).max(80.0))
            .link_axis(view.group, [true, false])
            .link_cursor(view.group, [true, false])
            .y_axis_min_width(Y_AXIS_PX)
            .include_x(0.0)
            .include_x(view.duration_s)
            .show_axes([self.x_axis, true]);
        if self.x_axis {
            plot = plot.x_axis_label("time (s)");
        }
        let whole: Vec<StripPoint> = whole
            .iter()
            .map(|s| (s.time_s, s.target.map(|t| of((t.0, t.1))), 0))
            .collect();
        let played: Vec<StripPoint> = played
            .iter()
            .map(|s| (s.time_s, s.target.map(of), s.params))
            .collect();
        let whole_runs = runs(&whole);
        let played_runs = runs(&played);
        let spans = |r: &[(u32, Vec<[f64; 2]>)]| -> Vec<[f64; 2]> {
            r.iter()
                .filter_map(|(_, l)| Some([l.first()?[0], l.last()?[0]]))
                .collect()
        };
        let current: Vec<(u32, Vec<[f64; 2]>)> = played_runs
            .iter()
            .filter(|(g, _)| *g == view.current)
            .cloned()
            .collect();
        let drawn = StripSpans {
            whole: spans(&whole_runs),
            played: spans(&current),
        };
        ui.ctx()
            .data_mut(|d| d.insert_temp(spans_id(self.id), drawn));
        let r = plot.show(ui, |p| {
            for (_, line) in whole_runs {
                p.line(
                    Line::new("whole recording", PlotPoints::from(line))
                        .color(colour.gamma_multiply(0.35)),
                );
            }
            for (g, line) in played_runs {
                let (name, c) = if g == view.current {
                    (self.title, colour)
                } else {
                    ("earlier parameters", Color32::from_gray(110))
                };
                p.line(Line::new(name, PlotPoints::from(line)).color(c));
            }
            if let Some(t) = view.now {
                p.vline(egui_plot::VLine::new("cursor", t).color(Color32::from_gray(160)));
            }
            p.pointer_coordinate()
        });
        if r.response.clicked() {
            return r.inner.map(|at| at.x);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_in_the_played_history_is_drawn_as_a_gap() {
        let at = |t: f64, v: Option<f64>, g: u32| (t, v, g);
        let pts = [
            at(0.0, Some(1.0), 0),
            at(0.5, Some(1.0), 0),
            at(1.0, Some(1.1), 0),
            // 8 s without a ping
            at(9.0, Some(2.0), 0),
            at(9.5, None, 0),
            at(10.0, Some(2.0), 0),
            at(10.5, Some(2.1), 1),
            at(11.0, Some(2.1), 1),
        ];
        let r: Vec<usize> = runs(&pts).iter().map(|(_, l)| l.len()).collect();
        assert_eq!(
            r,
            [3, 1, 1, 2],
            "split by the 8 s without pings, the ping without a target, the new parameters"
        );
    }
}
