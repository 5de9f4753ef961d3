//! Controls the operator can find and trust (issue 27, items 8, 9 and 12): a shortcut list on
//! F1 or ?, every tooltip in glyphs the bundled fonts have, one change-log entry per preset,
//! Enter in the bookmark note bookmarks.

use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use sonarwall::console::Command;
use sonarwall::ui::shortcuts::SHORTCUTS;
use sonarwall::ui::{ConsoleApp, StartSource};

mod common;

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
        .filter(|t| !h.ctx.fonts_mut(|f| f.has_glyphs(&font, t)))
        .map(|t| {
            let bad: String = t
                .chars()
                .filter(|&c| !h.ctx.fonts_mut(|f| f.has_glyph(&font, c)))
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
    let log = &h.state().history.log;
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
    assert_eq!(h.state().history.log.len(), 2);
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
