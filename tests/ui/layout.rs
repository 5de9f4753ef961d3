//! The console's layout holds still for the operator's hands: messages, alarms and refusals come
//! and go without moving a control (issue 27, item 1).

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use sonarwall::console::Command;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

/// Every control on screen (buttons, sliders, check boxes, text fields, combo boxes) with its
/// label and rectangle, in tree order.
fn control_rects(h: &Harness<'static, ConsoleApp>) -> Vec<(String, egui::Rect)> {
    use egui::accesskit::Role;
    h.root()
        .children_recursive()
        .filter(|n| {
            matches!(
                n.accesskit_node().role(),
                Role::Button
                    | Role::Slider
                    | Role::CheckBox
                    | Role::TextInput
                    | Role::ComboBox
                    | Role::SpinButton
            )
        })
        .map(|n| {
            let label = n.accesskit_node().label().unwrap_or_default();
            (format!("{:?} {label}", n.accesskit_node().role()), n.rect())
        })
        .collect()
}

/// Plays the demo one ping at a time from the start until an alarm has been raised and is
/// still fresh; the index of the ping it was raised on.
fn play_to_an_alarm(h: &mut Harness<'static, ConsoleApp>) -> usize {
    for _ in 0..4000 {
        h.state_mut().command(Command::Step(1));
        h.run_steps(1);
        let s = h.state().session.as_ref().expect("demo");
        if let Some((i, _)) = s.alarms().last() {
            return *i;
        }
    }
    panic!("the demo raised no alarm");
}

#[test]
fn no_control_moves_while_an_alarm_messages_and_a_refusal_come_and_go() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::Home);
    // The demo swims 0.1 m east of the tunnel's axis mid-dive: within 1.45 m of its east wall.
    let mut p = sonarwall::engine::Params::default();
    p.alarms.near_m = 1.45;
    h.state_mut().command(Command::Params(Box::new(p)));
    h.run_steps(10);
    let alarm_at = play_to_an_alarm(&mut h);
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("ALARM").is_some(),
        "the alarm of ping {alarm_at} is shown"
    );
    let with_alarm = control_rects(&h);
    // Messages of every kind at once: an error, a saved preset, a refused parameter.
    h.state_mut()
        .toasts
        .error("cannot serve on 127.0.0.1:1: permission denied");
    h.get_by_label("save as").focus();
    h.get_by_label("save as").type_text("pool");
    h.run_steps(2);
    h.get_by_label("Save preset").click();
    h.run_steps(3);
    // A value the rules refuse (a threshold over 255), flagged beside its slider.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "threshold")
        .set_value_accesskit(300.0);
    h.run_steps(3);
    assert!(
        h.query_by_label("refused").is_some(),
        "the refusal is flagged"
    );
    assert!(h.query_by_label_contains("preset \"pool\" saved").is_some());
    assert!(h.query_by_label_contains("permission denied").is_some());
    let with_messages = control_rects(&h);
    // 5.5 s on (the alarm is older than its 5 s): the banner is gone, the walls the same.
    h.state_mut().command(Command::Seek(alarm_at + 110));
    h.run_steps(3);
    assert!(h.query_by_label_contains("ALARM").is_none());
    let without = control_rects(&h);
    assert!(without.len() > 40, "{} controls", without.len());
    for (name, other) in [("alarm", &with_alarm), ("messages", &with_messages)] {
        let moved: Vec<String> = without
            .iter()
            .zip(other.iter())
            // By role and place: the wall table's rows may hold other walls 5.5 s on.
            .filter(|(a, b)| {
                a.0.split(' ').next() != b.0.split(' ').next()
                    || (a.1.min - b.1.min).length() > 0.5
                    || (a.1.height() - b.1.height()).abs() > 0.5
            })
            .map(|(a, b)| format!("{} at {:?} / {} at {:?}", a.0, a.1.min, b.0, b.1.min))
            .take(5)
            .collect();
        assert!(
            moved.is_empty() && without.len() == other.len(),
            "with the {name} shown, controls moved or changed ({} vs {}): {moved:#?}",
            without.len(),
            other.len()
        );
    }
}

/// `r` lies wholly inside a `w`×`h` window.
fn inside(r: egui::Rect, w: f32, h: f32) -> bool {
    r.min.x >= 0.0 && r.min.y >= 0.0 && r.max.x <= w && r.max.y <= h
}

#[test]
fn at_1024_by_700_the_sweep_gets_the_room_and_the_scrub_bar_is_whole_at_the_end() {
    let (w, hgt) = (1024.0, 700.0);
    let mut h = common::console(StartSource::Demo, w, hgt);
    h.state_mut().command(Command::Pause);
    h.run_steps(5);
    h.state_mut().command(Command::End);
    h.run_steps(5);
    let disc = h.state().sweep.disc_px;
    eprintln!(
        "disc at 1024×700: {disc:.0} px ({:.0} % of the height)",
        100.0 * disc / hgt
    );
    assert!(
        disc >= 0.45 * hgt,
        "the sweep's disc is {disc:.0} px, under 45 % of {hgt} px"
    );
    // The side panels share one, as tabs: both are reachable.
    h.get_by_label("Inspector").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("A-scan").is_some());
    h.get_by_label("Tuning").click();
    h.run_steps(3);
    assert!(h.query_all_by_label("threshold").next().is_some());
    let len = h.state().session.as_ref().map_or(0, |s| s.len());
    let slider = h.get_by_label("position").rect();
    let readout = h
        .get_by_label_contains(&format!("ping {len} / {len}"))
        .rect();
    assert!(inside(slider, w, hgt), "the scrub bar at {slider:?}");
    assert!(inside(readout, w, hgt), "the readout at {readout:?}");
    assert!(
        readout.min.x >= slider.max.x,
        "the readout lies beside the bar"
    );
}

#[test]
fn a_seven_digit_ping_count_keeps_the_scrub_bar_and_its_readout_whole() {
    use sonarwall::ui::timeline::{Position, scrub_row};
    for w in [1024.0, 1366.0] {
        for index in [0, 1_234_566] {
            let at = Position {
                index: Some(index),
                len: 1_234_567,
                t_s: 61_728.35 * index as f64 / 1_234_566.0,
                duration_s: 61_728.35,
                revolution: (3086 * index / 1_234_566, 3087),
            };
            let mut h = Harness::builder()
                .with_size(egui::vec2(w, 60.0))
                .build_ui(move |ui| {
                    let mut out = Vec::new();
                    scrub_row(ui, &at, &[], &[], &mut out);
                });
            h.run();
            let slider = h.get_by_label("position").rect();
            let text = format!("ping {} / 1234567", index + 1);
            let readout = h.get_by_label_contains(&text).rect();
            assert!(inside(slider, w, 60.0), "{w}: the bar at {slider:?}");
            assert!(inside(readout, w, 60.0), "{w}: '{text}' at {readout:?}");
            // The handle is drawn at the bar's value, inside the bar.
            assert!(
                slider.width() > 0.4 * w,
                "{w}: a bar of {:.0} px",
                slider.width()
            );
        }
    }
}

#[test]
fn play_pause_and_the_speed_leave_the_timeline_s_controls_where_they_are() {
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::Speed(1.0));
    h.run_steps(4);
    let at = |h: &Harness<'static, ConsoleApp>, label: &str| h.get_by_label(label).rect().min;
    let (ping, mark, bookmark) = (at(&h, "Ping >"), at(&h, "< Mark"), at(&h, "Bookmark"));
    // Playing: the button reads Pause; faster: the speed reads 35.00×.
    h.state_mut().command(Command::Play);
    h.state_mut().command(Command::Speed(35.0));
    h.run_steps(4);
    assert!(h.query_by_label("Pause").is_some());
    for (label, before) in [("Ping >", ping), ("< Mark", mark), ("Bookmark", bookmark)] {
        let now = at(&h, label);
        assert!(
            (now.x - before.x).abs() < 0.5 && (now.y - before.y).abs() < 0.5,
            "{label} moved from {before:?} to {now:?}"
        );
    }
}
