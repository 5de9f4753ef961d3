//! The Follow panel: the engaged state named, Engage only on a confirming second click, Abort
//! at once, and Space or Esc abort a drive anywhere in the console.

use std::time::Instant;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sonarwall::console::{Command, DriveCommand, DriveStatus};
use sonarwall::ui::follow_panel::FollowPanel;

struct State {
    panel: FollowPanel,
    status: DriveStatus,
    sent: Vec<Command>,
}

fn harness(engaged: bool, state: &str) -> Harness<'static, State> {
    let st = State {
        panel: FollowPanel::default(),
        status: DriveStatus {
            spec: "mavlink:udpout:127.0.0.1:14770".into(),
            engaged,
            state: state.into(),
            ..DriveStatus::default()
        },
        sent: Vec::new(),
    };
    Harness::new_ui_state(
        |ui, s: &mut State| {
            if let Some(c) = s.panel.show(ui, &s.status, Instant::now()) {
                s.sent.push(c);
            }
        },
        st,
    )
}

#[test]
fn engage_needs_a_second_click_and_abort_goes_at_once() {
    let mut h = harness(false, "drive held: not engaged");
    h.run();
    assert!(h.query_by_label_contains("NOT ENGAGED").is_some());
    h.get_by_label("Engage…").click();
    h.run();
    assert!(
        h.state().sent.is_empty(),
        "engaged on one click: {:?}",
        h.state().sent
    );
    h.get_by_label("Confirm: engage").click();
    h.run();
    assert_eq!(h.state().sent, vec![Command::Drive(DriveCommand::Engage)]);
    h.get_by_label("ABORT").click();
    h.run();
    assert_eq!(
        h.state().sent.last(),
        Some(&Command::Drive(DriveCommand::Abort))
    );
}

#[test]
fn an_engaged_drive_says_so_and_why_it_is_held() {
    let mut h = harness(true, "drive held: target 1.2 s old");
    h.run();
    assert!(h.query_by_label_contains("ENGAGED · HELD").is_some());
    assert!(h.query_by_label_contains("target 1.2 s old").is_some());
    assert!(h.query_by_label("Disengage").is_some());
    h.get_by_label("Disengage").click();
    h.run();
    assert_eq!(
        h.state().sent,
        vec![Command::Drive(DriveCommand::Disengage)]
    );
}
