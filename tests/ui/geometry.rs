//! Where the sweep draws the walls, judged from the shapes the console painted, with this
//! file's own few lines of geometry (not the view's transform): the demo's walls lie on their
//! (ρ, α) lines within 2 px, north up and head up, and head up puts the vehicle's forward at the
//! top. The disc's centre and scale are read from the bearing ticks it drew at 0.97–1.0 of the
//! range every 30°.

use egui::epaint::Shape;
use egui::{Color32, Pos2};
use egui_kittest::Harness;
use sonarwall::console::Command;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Every shape painted in the last frame, nested lists flattened.
fn shapes(h: &Harness<'static, ConsoleApp>) -> Vec<Shape> {
    fn flatten(s: &Shape, out: &mut Vec<Shape>) {
        match s {
            Shape::Vec(v) => v.iter().for_each(|x| flatten(x, out)),
            other => out.push(other.clone()),
        }
    }
    let mut out = Vec::new();
    for c in &h.output().shapes {
        flatten(&c.shape, &mut out);
    }
    out
}

/// The disc as drawn: centre and pixels per metre, from the twelve bearing ticks (a tick runs
/// from 0.97 to 1.0 of the range `range_m`), and the ticks' outer ends.
fn disc(all: &[Shape], range_m: f64) -> (Pos2, f64, Vec<Pos2>) {
    let tick_colour = Color32::from_rgb(150, 180, 210);
    let ticks: Vec<[Pos2; 2]> = all
        .iter()
        .filter_map(|s| match s {
            Shape::LineSegment { points, stroke }
                if stroke.width == 1.5 && stroke.color == tick_colour =>
            {
                Some(*points)
            }
            _ => None,
        })
        .collect();
    assert_eq!(ticks.len(), 12, "twelve bearing ticks drawn");
    // a = c + 0.97 (z − c)  ⇒  c = z − (z − a) / 0.03.
    let centres: Vec<Pos2> = ticks.iter().map(|[a, z]| *z - (*z - *a) / 0.03).collect();
    let n = centres.len() as f32;
    let c = Pos2::new(
        centres.iter().map(|p| p.x).sum::<f32>() / n,
        centres.iter().map(|p| p.y).sum::<f32>() / n,
    );
    let r_px = ticks
        .iter()
        .map(|[_, z]| f64::from((*z - c).length()))
        .sum::<f64>()
        / 12.0;
    (c, r_px / range_m, ticks.iter().map(|t| t[1]).collect())
}

/// Screen angle (deg, clockwise from up) of `p` seen from `c`.
fn screen_angle(c: Pos2, p: Pos2) -> f64 {
    f64::from(p.x - c.x)
        .atan2(f64::from(c.y - p.y))
        .to_degrees()
}

/// Screen point → (north, east) of the sonar (m), with `top_deg` the bearing drawn straight up.
fn world(c: Pos2, k: f64, top_deg: f64, p: Pos2) -> [f64; 2] {
    let r = f64::from((p - c).length()) / k;
    let bearing = (screen_angle(c, p) + top_deg).to_radians();
    [r * bearing.cos(), r * bearing.sin()]
}

/// Angle difference folded into [0, 180].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The last frame's shapes and its disc (centre, px per metre, tick ends), at the range shown.
fn drawn_disc(h: &mut Harness<'static, ConsoleApp>) -> (Vec<Shape>, Pos2, f64, Vec<Pos2>) {
    let range_m = h
        .state_mut()
        .session
        .as_mut()
        .expect("demo")
        .image_mut()
        .range_m;
    let all = shapes(h);
    let (c, k, ends) = disc(&all, range_m);
    (all, c, k, ends)
}

/// Checks the drawn walls against the snapshot's, with the bearing `top_deg` at the top.
fn check_walls(h: &mut Harness<'static, ConsoleApp>, top_deg: f64, label: &str) {
    let snap = h.state().session.as_ref().expect("demo").snapshot().clone();
    let (all, c, k, ends) = drawn_disc(h);
    // One tick is the bearing 0 (north): at screen angle −top_deg.
    assert!(
        ends.iter()
            .any(|&z| angle_diff(screen_angle(c, z), -top_deg) < 0.5),
        "{label}: no tick where north belongs"
    );
    let drawn: Vec<[Pos2; 2]> = all
        .iter()
        .filter_map(|s| match s {
            Shape::LineSegment { points, stroke }
                if stroke.width == 3.0 && stroke.color != Color32::WHITE =>
            {
                Some(*points)
            }
            _ => None,
        })
        .collect();
    assert!(snap.walls.len() >= 3, "{label}: the demo shows its walls");
    let tol_m = 2.0 / k;
    let mut checked = 0;
    for w in &snap.walls {
        let (s, co) = w.line.alpha_deg.to_radians().sin_cos();
        for seg in &w.segments {
            // The drawn piece whose ends, read back, lie on this wall's line and at the
            // segment's ends.
            let on_line = |p: Pos2| {
                let [n, e] = world(c, k, top_deg, p);
                (n * co + e * s - w.line.rho_m).abs()
            };
            let at = |p: Pos2, q: [f64; 2]| {
                let [n, e] = world(c, k, top_deg, p);
                (n - q[0]).hypot(e - q[1])
            };
            let found = drawn.iter().any(|&[a, b]| {
                on_line(a) <= tol_m
                    && on_line(b) <= tol_m
                    && at(a, seg.start_ne) <= tol_m
                    && at(b, seg.end_ne) <= tol_m
            });
            assert!(
                found,
                "{label}: wall {} ({:.2} m, {:.1}°) piece {:?}–{:?} not drawn within 2 px",
                w.id, w.line.rho_m, w.line.alpha_deg, seg.start_ne, seg.end_ne
            );
            checked += 1;
        }
    }
    assert!(checked >= 3, "{label}: {checked} pieces checked");
}

/// The vehicle glyph's tip (the vertex of the small polygon at the centre farthest from it).
fn vehicle_tip(h: &mut Harness<'static, ConsoleApp>) -> (Pos2, Pos2) {
    let (all, c, _, _) = drawn_disc(h);
    let tip = all
        .iter()
        .filter_map(|s| match s {
            Shape::Path(p) if p.closed && p.points.iter().all(|q| (*q - c).length() < 40.0) => p
                .points
                .iter()
                .copied()
                .max_by(|a, b| (*a - c).length().total_cmp(&(*b - c).length())),
            _ => None,
        })
        .next()
        .expect("the vehicle glyph at the disc's centre");
    (c, tip)
}

#[test]
fn the_demo_walls_are_drawn_on_their_lines_north_up_and_head_up() {
    let mut h = common::console(StartSource::Demo, 1366.0, 900.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.state_mut().command(Command::StepRevolution(1));
    h.state_mut().settings.north_up = true;
    h.run_steps(6);
    let heading = h
        .state()
        .session
        .as_ref()
        .expect("demo")
        .snapshot()
        .heading_deg;
    check_walls(&mut h, 0.0, "north up");
    let (c, tip) = vehicle_tip(&mut h);
    assert!(
        angle_diff(screen_angle(c, tip), heading) < 3.0,
        "north up: the bow points at the heading {heading:.1}°, drawn at {:.1}°",
        screen_angle(c, tip)
    );
    h.state_mut().settings.north_up = false;
    h.run_steps(6);
    check_walls(&mut h, heading, "head up");
    let (c, tip) = vehicle_tip(&mut h);
    assert!(
        (tip.x - c.x).abs() <= 2.0 && tip.y < c.y,
        "head up: the bow points up, tip {tip:?} from centre {c:?}"
    );
}
