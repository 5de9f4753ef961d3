//! Controls the operator can find and trust (issue 27, items 8, 9 and 12): a shortcut list on
//! F1 or ?, every tooltip in glyphs the bundled fonts have, one change-log entry per preset,
//! Enter in the bookmark note bookmarks.

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use sonarwall::console::Command;
use sonarwall::ui::shortcuts::SHORTCUTS;
use sonarwall::ui::{ConsoleApp, StartSource};

use crate::common;

fn demo() -> Harness<'static, ConsoleApp> {
    let mut h = common::console(StartSource::Demo, 1366.0, 900.0);
    h.state_mut().command(Command::Pause);
    h.state_mut().command(Command::StepRevolution(1));
    h.run_steps(5);
    h
}

#[test]
fn f1_and_the_question_mark_open_the_shortcut_list_and_escape_closes_it() {
    let mut h = demo();
    assert!(h.query_by_label("Keyboard shortcuts").is_none());
    for key in [egui::Key::F1, egui::Key::Questionmark] {
        h.key_press(key);
        h.run_steps(3);
        assert!(
            h.query_by_label("Keyboard shortcuts").is_some(),
            "{key:?} opens the list"
        );
        for s in SHORTCUTS {
            assert!(
                h.query_all_by_label(s.action).next().is_some(),
                "the list names '{}'",
                s.action
            );
        }
        h.key_press(egui::Key::Escape);
        h.run_steps(3);
        assert!(
            h.query_by_label("Keyboard shortcuts").is_none(),
            "Esc closes it"
        );
    }
    // And from the button.
    h.get_by_label("Keys").click();
    h.run_steps(3);
    assert!(h.query_by_label("Keyboard shortcuts").is_some());
}

/// Every text of the tree now: labels, values (a label's text) and descriptions (tooltips:
/// egui gives a widget's hover text to the accessibility tree as its description).
fn texts(h: &Harness<'static, ConsoleApp>) -> (Vec<String>, usize) {
    let mut out = Vec::new();
    let mut tips = 0;
    for n in h.root().children_recursive() {
        let node = n.accesskit_node();
        out.extend(node.label());
        out.extend(node.value());
        if let Some(d) = node.description() {
            tips += 1;
            out.push(d);
        }
    }
    out.retain(|t| !t.is_empty());
    (out, tips)
}

#[test]
fn every_text_and_every_tooltip_is_drawn_in_glyphs_the_fonts_have() {
    let mut h = demo();
    let (mut all, mut tips) = texts(&h);
    // The shortcut list, the compact layout's tabs and the inspector's side too.
    h.key_press(egui::Key::F1);
    h.run_steps(3);
    let (more, t) = texts(&h);
    all.extend(more);
    tips += t;
    h.key_press(egui::Key::Escape);
    h.set_size(egui::vec2(1024.0, 700.0));
    h.run_steps(3);
    for tab in ["Tuning", "Inspector"] {
        h.get_by_label(tab).click();
        h.run_steps(3);
        let (more, t) = texts(&h);
        all.extend(more);
        tips += t;
    }
    assert!(tips > 40, "only {tips} tooltips were seen");
    assert!(
        all.iter().any(|t| t.contains("(Shift+Left)")),
        "the transport's tooltips name their keys"
    );
    let font = egui::FontId::proportional(14.0);
    all.sort();
    all.dedup();
    let missing: Vec<String> = all
        .iter()
        // A line break is layout, not a glyph.
        .filter(|t| {
            !h.ctx
                .fonts_mut(|f| f.has_glyphs(&font, &t.replace('\n', "")))
        })
        .map(|t| {
            let bad: String = t
                .chars()
                .filter(|&c| c != '\n' && !h.ctx.fonts_mut(|f| f.has_glyph(&font, c)))
                .collect();
            format!("{t:?} lacks {bad:?}")
        })
        .collect();
    assert!(
        missing.is_empty(),
        "texts with missing glyphs: {missing:#?}"
    );
}

#[test]
fn one_preset_choice_is_one_entry_in_the_change_log() {
    let mut h = demo();
    h.get_by_label("preset").click();
    h.run_steps(2);
    h.get_by_label("paper").click();
    h.run_steps(3);
    assert_eq!(
        h.state().settings.params,
        sonarwall::engine::Params::paper()
    );
    let log = &h.state().work.history.log;
    assert_eq!(log.len(), 1, "{log:?}");
    let n = log[0].keys.len();
    assert!(n > 1, "the paper preset changes {n} parameters");
    h.get_by_label_contains("change log (1)").click();
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains(&format!("preset \"paper\" ({n} parameters)"))
            .next()
            .is_some()
    );
    // Undo is an entry that says so.
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(3);
    assert_eq!(h.state().work.history.log.len(), 2);
    assert!(h.query_all_by_label_contains("undo: ").next().is_some());
}

#[test]
fn enter_in_the_bookmark_note_bookmarks_the_ping_with_it() {
    let mut h = demo();
    let at = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.index())
        .expect("a ping");
    h.get_by_label("note").focus();
    h.get_by_label("note").type_text("doorway");
    h.run_steps(2);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    let s = h.state().session.as_ref().expect("demo");
    let marks: Vec<_> = s
        .markers()
        .into_iter()
        .filter(|m| m.kind == sonarwall::console::markers::MarkerKind::Bookmark)
        .collect();
    assert_eq!(marks.len(), 1, "{marks:?}");
    assert_eq!(marks[0].ping, at);
    assert!(marks[0].text.contains("doorway"), "{}", marks[0].text);
}

#[test]
fn a_refused_value_is_flagged_beside_its_slider_by_its_label_and_cleared_by_a_new_source() {
    use egui::accesskit::Role;
    let mut h = demo();
    // "3 · Window fits" opens with a click; "min points" above "window" is refused.
    h.get_by_label_contains("3 · Window fits").click();
    h.run_steps(3);
    let before = h.state().settings.params.clone();
    h.get_by_role_and_label(Role::Slider, "min points")
        .set_value_accesskit(40.0);
    h.run_steps(3);
    assert_eq!(
        h.state().settings.params,
        before,
        "the refused value is not applied"
    );
    let flag = h.get_by_label("refused");
    let slider = h.get_by_role_and_label(Role::Slider, "min points").rect();
    assert!(
        (flag.rect().center().y - slider.center().y).abs() < 12.0,
        "the flag is on the slider's row: {:?} vs {slider:?}",
        flag.rect()
    );
    let why = h
        .state()
        .toasts
        .texts()
        .map(str::to_string)
        .collect::<Vec<_>>();
    assert!(
        why.iter()
            .any(|t| t.contains("min points: refused") && t.contains("\"window\"")),
        "the message names the labels, not the TOML keys: {why:?}"
    );
    assert!(
        why.iter().all(|t| !t.contains("fit.window_points")),
        "{why:?}"
    );
    h.state_mut().open(StartSource::Demo);
    h.run_steps(3);
    assert!(
        h.query_by_label("refused").is_none(),
        "cleared on a new source"
    );
}

#[test]
fn export_asks_before_writing_over_a_file() {
    let dir = common::temp_dir("export-overwrite");
    let out = dir.join("walls.csv");
    std::fs::write(&out, "kept\n").expect("write");
    let mut h = demo();
    h.state_mut().export_menu.path = out.display().to_string();
    h.get_by_label("Export").click();
    h.run_steps(2);
    h.get_by_label("Export walls").click();
    h.run_steps(3);
    assert!(
        h.query_by_label_contains(&format!("{} exists", out.display()))
            .is_some()
    );
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert_eq!(
        std::fs::read_to_string(&out).expect("read"),
        "kept\n",
        "not written over"
    );
    h.get_by_label("Cancel").click();
    h.run_steps(2);
    assert_eq!(std::fs::read_to_string(&out).expect("read"), "kept\n");
    h.get_by_label("Export walls").click();
    h.run_steps(2);
    h.get_by_label("Overwrite").click();
    let mut t = 0;
    while h.query_by_label_contains("wall segments to").is_none() {
        h.run_steps(1);
        std::thread::sleep(std::time::Duration::from_millis(10));
        t += 1;
        assert!(t < 1000, "the export did not finish");
    }
    let text = std::fs::read_to_string(&out).expect("read");
    assert!(text.lines().count() > 10, "written on the operator's word");
    let _ = std::fs::remove_dir_all(&dir);
}
