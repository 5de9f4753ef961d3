//! Every keyboard shortcut of the console, in one table: the keys handler, the buttons'
//! tooltips and the shortcut list (F1 or ?) all read it, so none can tell another story. Key
//! names are words ("Left", not an arrow glyph): the bundled fonts have every letter, not every
//! arrow.

/// One shortcut: its keys as the operator presses them, and what it does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shortcut {
    /// The keys ("Shift+Left").
    pub keys: &'static str,
    /// What it does.
    pub action: &'static str,
}

/// Every shortcut, in the order the list shows them.
pub const SHORTCUTS: &[Shortcut] = &[
    Shortcut {
        keys: "Space",
        action: "play / pause (live: follow / hold)",
    },
    Shortcut {
        keys: "Left",
        action: "one ping back",
    },
    Shortcut {
        keys: "Right",
        action: "one ping forward",
    },
    Shortcut {
        keys: "Shift+Left",
        action: "one revolution back",
    },
    Shortcut {
        keys: "Shift+Right",
        action: "one revolution forward",
    },
    Shortcut {
        keys: "Home",
        action: "first ping",
    },
    Shortcut {
        keys: "End",
        action: "last ping",
    },
    Shortcut {
        keys: "[",
        action: "previous marker",
    },
    Shortcut {
        keys: "]",
        action: "next marker",
    },
    Shortcut {
        keys: "B",
        action: "bookmark this ping (with the note)",
    },
    Shortcut {
        keys: "Ctrl+Z",
        action: "undo the last parameter change",
    },
    Shortcut {
        keys: "Ctrl+Shift+Z",
        action: "redo (also Ctrl+Y)",
    },
    Shortcut {
        keys: "PageUp",
        action: "live head: the next longer range",
    },
    Shortcut {
        keys: "PageDown",
        action: "live head: the next shorter range",
    },
    Shortcut {
        keys: "+",
        action: "live head: more gain",
    },
    Shortcut {
        keys: "-",
        action: "live head: less gain",
    },
    Shortcut {
        keys: "F1 or ?",
        action: "this list",
    },
    Shortcut {
        keys: "Esc",
        action: "close this list; clear the measurement",
    },
];

/// The keys of the shortcut doing `action` (exactly as in [`SHORTCUTS`]).
pub fn keys_of(action: &str) -> &'static str {
    SHORTCUTS
        .iter()
        .find(|s| s.action == action)
        .map_or("", |s| s.keys)
}

/// A tooltip: `text`, then the keys of `action` in parentheses.
pub fn tip(text: &str, action: &str) -> String {
    match keys_of(action) {
        "" => text.to_string(),
        k => format!("{text} ({k})"),
    }
}

/// The shortcut list, a window over everything; `open` is cleared when it is closed.
pub fn window(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Keyboard shortcuts")
        .open(open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            egui::Grid::new("shortcuts")
                .num_columns(2)
                .spacing([18.0, 4.0])
                .striped(true)
                .show(ui, |ui| {
                    for s in SHORTCUTS {
                        ui.strong(s.keys);
                        ui.label(s.action);
                        ui.end_row();
                    }
                });
            ui.weak(
                "the sweep: wheel to zoom, drag to pan, double-click to reset, right-drag to \
                 measure, click a wall point to see what each stage did with it",
            );
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_action_is_listed_once_and_tooltips_carry_its_keys() {
        for (k, s) in SHORTCUTS.iter().enumerate() {
            assert!(
                SHORTCUTS[k + 1..].iter().all(|o| o.action != s.action),
                "{} twice",
                s.action
            );
        }
        assert_eq!(tip("back", "one ping back"), "back (Left)");
        assert_eq!(tip("x", "no such action"), "x");
    }
}
