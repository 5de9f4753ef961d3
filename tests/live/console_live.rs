//! The console in a live dive, against a fake Tritech head behind a loopback TCP server: it
//! records only when asked and never over an earlier dive; it feeds the controller the
//! datagrams `live --headless` sends; it says NO DATA when the head goes quiet; a bookmark
//! made live is in the recording; a server keeps serving across changes of source.

#![cfg(unix)]

use std::net::UdpSocket;
use std::path::Path;
use std::time::{Duration, Instant};

use sonarwall::console::markers::MarkerKind;
use sonarwall::console::{Command, LiveStart, Session};
use sonarwall::engine::Params;
use sonarwall::source::live::heading::HeadingInput;

use crate::common;
use common::tcp_head::{TcpHead, pool_pings, tritech_at};

/// Ticks the session until `done` holds; fails after `secs`.
fn tick_until(s: &mut Session, what: &str, secs: f64, mut done: impl FnMut(&Session) -> bool) {
    let t = Instant::now();
    while !done(s) {
        assert!(
            t.elapsed().as_secs_f64() < secs,
            "timed out waiting for {what}"
        );
        s.tick(0.02);
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A console session on the head, with neither recording nor controller output.
fn connect(head: &TcpHead) -> Session {
    let start = LiveStart::new(tritech_at(head.addr), HeadingInput::None);
    Session::live(&start, Params::default()).expect("live")
}

/// Every file in `dir`, by name.
fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The file being recorded, when one is.
fn recording_file(s: &Session) -> Option<std::path::PathBuf> {
    s.recording()?.file.map(|(p, _, _)| p)
}

#[test]
fn connect_never_records_and_a_taken_name_keeps_the_earlier_dive() {
    let dir = common::temp_dir("console-record");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(2));
    let mut s = connect(&head);
    tick_until(&mut s, "live pings", 60.0, |s| s.len() >= 100);
    assert_eq!(recording_file(&s), None, "Connect started a recording");

    // Record, Stop: the first dive.
    let asked = dir.join("dive.mcap");
    s.command(Command::Record(Some(asked.clone())));
    tick_until(&mut s, "the recording", 30.0, |s| {
        recording_file(s).is_some()
    });
    // The timeline trails the engine thread by a few events: ones it shows after the recording
    // began may have passed the engine before it did, so wait with a margin.
    let n0 = s.len();
    tick_until(&mut s, "pings recorded", 60.0, |s| s.len() >= n0 + 170);
    s.command(Command::Record(None));
    tick_until(&mut s, "the recording to stop", 30.0, |s| {
        recording_file(s).is_none()
    });
    let first = std::fs::read(&asked).expect("the first dive");
    let first_pings = common::read_all(&asked).0.len();
    assert!(first_pings >= 150, "{first_pings} pings in the first dive");

    // The same name typed again: the second dive goes beside the first.
    s.command(Command::Record(Some(asked.clone())));
    tick_until(&mut s, "the second recording", 30.0, |s| {
        recording_file(s).is_some()
    });
    let second = recording_file(&s).expect("recording");
    assert_ne!(
        second, asked,
        "the second recording took the first one's name"
    );
    assert_eq!(
        s.recording().and_then(|r| r.renamed_from),
        Some(asked.clone()),
        "the operator is told the name was taken"
    );
    let n1 = s.len();
    tick_until(&mut s, "pings recorded", 60.0, |s| s.len() >= n1 + 120);
    drop(s); // Disconnect by closing: the recording is finished, not lost

    // Another source connected afterwards records nothing and touches neither dive.
    let other = TcpHead::start(pool_pings(), Duration::from_millis(2));
    let mut s = connect(&other);
    tick_until(&mut s, "pings from the other head", 60.0, |s| {
        s.len() >= 100
    });
    assert_eq!(recording_file(&s), None);
    drop(s);

    assert_eq!(files_in(&dir), ["dive-2.mcap", "dive.mcap"]);
    assert_eq!(
        std::fs::read(&asked).expect("first"),
        first,
        "the first dive changed"
    );
    let second_pings = common::read_all(&second).0.len();
    assert!(second_pings >= 100, "{second_pings} pings in the second");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Receives every datagram on `sock` until `quiet` passes without one.
fn datagrams(sock: &UdpSocket, quiet: Duration) -> Vec<serde_json::Value> {
    sock.set_read_timeout(Some(Duration::from_millis(20)))
        .expect("timeout");
    let mut out = Vec::new();
    let mut buf = [0u8; 65536];
    let mut last = Instant::now();
    while last.elapsed() < quiet {
        if let Ok(n) = sock.recv(&mut buf) {
            out.push(serde_json::from_slice(&buf[..n]).expect("a JSON datagram"));
            last = Instant::now();
        }
    }
    out
}

/// Reads the datagrams waiting on `sock` (each to `f`) for at most 50 ms: a sender faster than
/// the socket's timeout must not keep the caller from ticking the console.
fn drain(sock: &UdpSocket, mut f: impl FnMut(&[u8])) {
    let mut buf = [0u8; 65536];
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(50) {
        match sock.recv(&mut buf) {
            Ok(n) => f(&buf[..n]),
            Err(_) => break,
        }
    }
}

/// What a datagram says of the walls, without its receive time and the target wall's age (the
/// time since its newest point's receive time): no two runs share a clock. The age's presence
/// is kept.
fn content(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(o) = v.as_object_mut() {
        o.remove("time_s");
        if let Some(a) = o.get_mut("age_s") {
            *a = serde_json::Value::Bool(a.is_number());
        }
    }
    v
}

#[test]
fn the_console_feeds_the_controller_what_headless_sends_and_pauses_it() {
    // Headless on its own head: `live --headless --controller udp://…` for six seconds.
    let headless_rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args([
            "live",
            "--headless",
            "--protocol",
            "tritech",
            "--seconds",
            "6",
        ])
        .arg("--sonar")
        .arg(format!("tcp://{}", head.addr))
        .arg("--controller")
        .arg(format!("udp://{}", headless_rx.local_addr().expect("addr")))
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("sonarwall live --headless");
    // Read while it sends: a socket's buffer holds only a couple of hundred datagrams.
    let reader = {
        let sock = headless_rx.try_clone().expect("clone");
        std::thread::spawn(move || datagrams(&sock, Duration::from_secs(5)))
    };
    let status = child.wait().expect("exit");
    assert!(status.success());
    let headless: Vec<_> = reader
        .join()
        .expect("reader")
        .into_iter()
        .map(content)
        .collect();
    drop(head);

    // The console on a head of its own serving the same pings.
    let console_rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let spec = format!("udp://{}", console_rx.local_addr().expect("addr"));
    let start = LiveStart {
        controller: Some(spec.clone()),
        ..LiveStart::new(tritech_at(head.addr), HeadingInput::None)
    };
    let mut s = Session::live(&start, Params::default()).expect("live");
    console_rx
        .set_read_timeout(Some(Duration::from_millis(5)))
        .expect("timeout");
    let mut console = Vec::new();
    let t = Instant::now();
    while console.len() < headless.len().min(600) {
        assert!(t.elapsed().as_secs() < 90, "{} datagrams", console.len());
        s.tick(0.02);
        drain(&console_rx, |d| {
            let v: serde_json::Value = serde_json::from_slice(d).expect("JSON");
            console.push(content(v));
        });
    }
    let c = s.controller().expect("a controller output");
    assert_eq!(c.spec.as_deref(), Some(spec.as_str()));
    assert!(
        c.rate(Instant::now()) > 5.0,
        "rate {}",
        c.rate(Instant::now())
    );

    let n = console.len().min(headless.len());
    assert!(n >= 200, "only {n} datagrams to compare");
    let with_target = headless[..n].iter().filter(|v| v["valid"] == true).count();
    assert!(with_target > n / 2, "{with_target} of {n} with a target");
    for i in 0..n {
        assert_eq!(console[i], headless[i], "datagram {i} differs");
    }

    // Paused: pings go on, datagrams stop; resumed: they come again.
    s.command(Command::PauseController(true));
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(300) {
        s.tick(0.02); // what was on its way when the pause came
        drain(&console_rx, |_| {});
    }
    let before = s.len();
    let mut during = 0;
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(1) {
        s.tick(0.02);
        drain(&console_rx, |_| during += 1);
    }
    assert!(s.len() > before + 20, "the dive went on while paused");
    assert_eq!(during, 0, "datagrams while paused");
    assert!(s.controller().is_some_and(|c| c.paused));
    s.command(Command::PauseController(false));
    let t = Instant::now();
    let mut after = 0;
    while after < 10 {
        assert!(t.elapsed().as_secs() < 30, "no datagrams after resuming");
        s.tick(0.02);
        drain(&console_rx, |_| after += 1);
    }
}

#[test]
fn an_unplugged_head_reads_no_data_once_stale_and_its_rate_falls_to_zero() {
    use egui_kittest::kittest::Queryable;
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let start = LiveStart::new(tritech_at(head.addr), HeadingInput::None);
    let mut h = common::console(
        sonarwall::ui::StartSource::Live(Box::new(start)),
        1366.0,
        768.0,
    );
    let t = Instant::now();
    let walls = |h: &egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp>| {
        h.state()
            .session
            .as_ref()
            .is_some_and(|s| s.len() > 300 && s.snapshot().target.is_some())
    };
    while !walls(&h) {
        assert!(t.elapsed().as_secs() < 60, "no walls from the live head");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    h.run_steps(2);
    assert!(h.query_by_label_contains("NO DATA").is_none());
    assert!(h.state().session.as_ref().expect("s").rates().0 > 10.0);

    head.unplug();
    let unplugged = Instant::now();
    // Judged by the data's age as the console keeps it, not by this test's clock (two loaded
    // cores can hold a frame for seconds): a frame drawn once the data is older than the
    // threshold says NO DATA, and none says it before.
    let threshold = sonarwall::console::session::STALE_AFTER_S;
    let age = |h: &egui_kittest::Harness<'_, sonarwall::ui::ConsoleApp>| {
        h.state().session.as_ref().and_then(|s| s.data_age_s())
    };
    loop {
        assert!(
            unplugged.elapsed() < Duration::from_secs(60),
            "no NO DATA a minute after the head went quiet"
        );
        let before = age(&h);
        h.run_steps(1);
        let shown = h.query_by_label_contains("NO DATA").is_some();
        let after = age(&h);
        assert!(
            !shown || after.is_some_and(|a| a > threshold),
            "NO DATA at an age of {after:?} s, under {threshold} s"
        );
        assert!(
            shown || before.is_none_or(|a| a <= threshold),
            "no NO DATA in a frame drawn at an age over {before:?} s"
        );
        if shown {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The target readout and the status bar say how old the data is.
    h.run_steps(1);
    let stale_marks = h.query_all_by_label_contains("STALE").count();
    assert!(stale_marks >= 2, "{stale_marks} stale marks on screen");
    let s = h.state().session.as_ref().expect("session");
    assert!(s.stale_age_s().is_some());
    assert!(
        !s.snapshot().walls.is_empty(),
        "the last walls stay, marked"
    );
    // The rate decays to nothing once the window holds no ping: judged by the data's age.
    loop {
        let before = age(&h);
        let rate = h.state().session.as_ref().expect("s").rates().0;
        assert!(
            rate == 0.0 || before.is_none_or(|a| a <= sonarwall::console::session::RATE_WINDOW_S),
            "the rate reads {rate} with the newest ping {before:?} s old"
        );
        if rate == 0.0 {
            break;
        }
        assert!(
            unplugged.elapsed() < Duration::from_secs(60),
            "the rate still reads {rate} a minute after the head went quiet"
        );
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
    h.run_steps(1);
    assert!(
        h.query_by_label_contains("0.0 pings/s").is_some(),
        "the status bar shows the rate at 0"
    );
}

#[test]
fn a_bookmark_and_a_parameter_change_made_live_are_in_the_recording_and_show_on_replay() {
    let dir = common::temp_dir("console-bookmark");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(2));
    let mut s = connect(&head);
    tick_until(&mut s, "live pings", 60.0, |s| s.len() >= 50);
    let path = dir.join("marked.mcap");
    s.command(Command::Record(Some(path.clone())));
    tick_until(&mut s, "the recording", 30.0, |s| {
        recording_file(s).is_some()
    });
    let n0 = s.len();
    tick_until(&mut s, "pings recorded", 60.0, |s| s.len() >= n0 + 100);
    // A parameter change made live is kept too.
    let mut p = s.params().clone();
    p.filter.threshold += 7;
    let changed = format!(
        "filter.threshold: {} -> {}",
        p.filter.threshold - 7,
        p.filter.threshold
    );
    s.command(Command::Params(Box::new(p)));
    let n0 = s.len();
    tick_until(&mut s, "pings after the change", 60.0, |s| {
        s.len() >= n0 + 50
    });
    s.command(Command::Pause);
    s.command(Command::Bookmark("the pillar".into()));
    let marked = s.index().expect("a ping shown");
    let marked_t = s.snapshot().time_s;
    s.command(Command::Play);
    let n1 = s.len();
    tick_until(&mut s, "pings after the bookmark", 60.0, |s| {
        s.len() >= n1 + 100
    });
    s.command(Command::Record(None));
    tick_until(&mut s, "the recording to stop", 30.0, |s| {
        recording_file(s).is_none()
    });
    assert!(marked > 0);
    drop(s);

    let replay = Session::open(&path, Params::default()).expect("the recording");
    let marks: Vec<_> = replay
        .markers()
        .into_iter()
        .filter(|m| m.kind == MarkerKind::Bookmark && m.text.contains("the pillar"))
        .collect();
    assert_eq!(marks.len(), 1, "{:?}", replay.markers());
    assert!(
        replay
            .markers()
            .iter()
            .any(|m| m.kind == MarkerKind::Params && m.text.contains(&changed)),
        "the live parameter change ({changed}) in {:?}",
        replay.markers()
    );
    // It marks the ping it was made on: the recording's ping at that receive time.
    let at = marks[0].ping;
    let mut replay = replay;
    replay.command(Command::Seek(at));
    assert!(
        (replay.snapshot().time_s - marked_t).abs() < 0.05,
        "the bookmark is at {} s, was made at {marked_t} s",
        replay.snapshot().time_s
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_console_shows_the_alarms_the_controller_was_sent() {
    let rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(2));
    let mut params = Params::default();
    params.alarms.near_m = 4.0; // the pool's nearest wall (3.5 m) is too close
    let start = LiveStart {
        controller: Some(format!("udp://{}", rx.local_addr().expect("addr"))),
        ..LiveStart::new(tritech_at(head.addr), HeadingInput::None)
    };
    let mut s = Session::live(&start, params).expect("live");
    rx.set_read_timeout(Some(Duration::from_millis(5)))
        .expect("timeout");
    let mut sent = Vec::new();
    let t = Instant::now();
    while s.len() < 600 {
        assert!(t.elapsed().as_secs() < 60, "{} pings", s.len());
        s.tick(0.02);
        drain(&rx, |d| {
            let v: serde_json::Value = serde_json::from_slice(d).expect("JSON");
            sent.extend(v["alarms"].as_array().into_iter().flatten().cloned());
        });
    }
    drop(head); // the head goes: no alarm after this
    tick_until(&mut s, "the head to go quiet", 30.0, |s| {
        s.stale_age_s().is_some()
    });
    drain(&rx, |d| {
        let v: serde_json::Value = serde_json::from_slice(d).expect("JSON");
        sent.extend(v["alarms"].as_array().into_iter().flatten().cloned());
    });
    let shown: Vec<serde_json::Value> = s
        .alarms()
        .iter()
        .map(|(_, a)| serde_json::to_value(a).expect("an alarm"))
        .collect();
    assert!(!sent.is_empty(), "no alarm raised: the test sees nothing");
    assert_eq!(shown, sent, "the console's alarms are the controller's");
    // An alarm names a wall by the id the console shows it with.
    let ids: Vec<u64> = s.snapshot().walls.iter().map(|w| w.id).collect();
    assert!(
        sent.iter()
            .filter_map(|a| a["id"].as_u64())
            .any(|id| ids.contains(&id)),
        "{sent:?} vs walls {ids:?}"
    );
}

#[test]
fn record_and_stop_from_the_recording_row_say_where_the_dive_was_kept() {
    use egui_kittest::kittest::Queryable;
    let dir = common::temp_dir("console-stop");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(2));
    let start = LiveStart::new(tritech_at(head.addr), HeadingInput::None);
    let mut h = common::console(
        sonarwall::ui::StartSource::Live(Box::new(start)),
        1366.0,
        768.0,
    );
    h.state_mut().settings.recordings_dir = dir.display().to_string();
    h.run_steps(3);
    h.get_by_label("Record").click();
    let t = Instant::now();
    while h.query_by_label("Stop recording").is_none() {
        assert!(t.elapsed().as_secs() < 30, "the recording did not start");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    h.run_steps(2);
    h.get_by_label("Stop recording").click();
    h.run_steps(3);
    let files = files_in(&dir);
    assert_eq!(files.len(), 1, "{files:?}");
    let kept = std::path::absolute(dir.join(&files[0])).expect("absolute");
    let said = format!("recording stopped and kept: {}", kept.display());
    assert!(
        h.query_by_label_contains(&said).is_some(),
        "the operator is told: {said}; messages: {:?}",
        h.state().toasts.texts().collect::<Vec<_>>()
    );
    drop(h);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_stage_on_the_engine_thread_loses_no_ping_and_the_controller_resumes() {
    use sonarwall::runtime::{LiveOptions, spawn_engine};
    use sonarwall::source::Event;
    let rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    let dir = common::temp_dir("engine-fault");
    let record = dir.join("dive.mcap");
    let pings = pool_pings();
    let mut start = Params::default();
    start.filter.threshold = 45;
    let (tx, events) = sonarwall::source::live::event_channel(100_000);
    let (line_tx, _lines) = crossbeam_channel::unbounded();
    let engine = spawn_engine(
        events,
        start.clone(),
        LiveOptions {
            controller: Some(format!("udp://{}", rx.local_addr().expect("addr"))),
            record: Some(record.clone()),
            fail_at_ping: Some(120),
            ..Default::default()
        },
        line_tx,
    )
    .expect("engine");
    let faults = engine.faults.clone();
    assert!(pings.len() > 200, "{} pings", pings.len());
    for p in &pings {
        tx.send(Event::Ping(p.clone()));
    }
    drop(tx);
    engine.stop().expect("the thread ends cleanly");
    let sent = datagrams(&rx, Duration::from_millis(300));
    let faults = std::mem::take(&mut *faults.lock().expect("faults"));
    assert_eq!(faults.len(), 1, "{faults:?}");
    let f = &faults[0];
    assert_eq!(
        (f.ping, f.restored.as_deref()),
        (120, Some(&Params::default()))
    );
    // The controller heard every ping, and targets again after the fault.
    assert_eq!(sent.len(), pings.len(), "one datagram a ping");
    let after = sent
        .iter()
        .filter(|d| d["time_s"].as_f64().is_some_and(|t| t > f.time_s))
        .filter(|d| d["valid"] == serde_json::Value::Bool(true))
        .count();
    assert!(after > 60, "{after} targets after the fault");
    // The recording holds every ping, the fault as a marker and the restored set.
    let (recorded, _, _) = common::read_all(&record);
    assert_eq!(recorded.len(), pings.len());
    let mut rec = sonarwall::source::file::open(&record, None, &Default::default()).expect("open");
    for ev in &mut *rec {
        ev.expect("a whole recording");
    }
    assert!(
        rec.markers()
            .iter()
            .any(|m| m.text.starts_with("extraction failed at ping 120")),
        "{:?}",
        rec.markers()
    );
    let sets: Vec<&Params> = rec.recorded_params().iter().map(|(_, p)| p).collect();
    assert_eq!(sets.first(), Some(&&start));
    assert_eq!(sets.last(), Some(&&Params::default()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_console_started_on_a_live_link_shows_that_link_in_its_source_row() {
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let start = LiveStart::new(tritech_at(head.addr), HeadingInput::Fixed(30.0));
    let h = common::console(
        sonarwall::ui::StartSource::Live(Box::new(start)),
        1366.0,
        768.0,
    );
    // Connect would open what is open now, not a default port.
    let bar = &h.state().source_bar;
    assert_eq!(bar.port, format!("tcp://{}", head.addr));
    assert_eq!(bar.heading, "fixed:30");
}

#[test]
fn connecting_again_to_the_same_link_closes_the_old_one_first() {
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    // A heading input on a local UDP port: the second connection needs the same port.
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port");
    let start = || {
        sonarwall::ui::StartSource::Live(Box::new(LiveStart::new(
            tritech_at(head.addr),
            HeadingInput::Udp(port.to_string()),
        )))
    };
    let mut h = common::console(start(), 1366.0, 768.0);
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    h.state_mut().open(start());
    assert!(
        h.state().error().is_none(),
        "the second connection: {:?}",
        h.state().error()
    );
    let t = Instant::now();
    while h.state().session.as_ref().is_none_or(|s| s.len() < 50) {
        assert!(t.elapsed().as_secs() < 60, "no pings on the new link");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(h.state().session.as_ref().is_some_and(|s| s.is_live()));
}

#[test]
fn live_the_a_b_table_names_the_target_the_readout_shows() {
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let mut s = connect(&head);
    s.command(Command::CompareWith(Some(Box::new(Params::default()))));
    tick_until(&mut s, "a live target", 60.0, |s| {
        s.len() > 300 && s.snapshot().target.is_some()
    });
    let shown = s.snapshot().target.expect("a target");
    let (_, d) = s.ab().expect("comparing");
    let a = d.target_a.expect("the table's target A");
    assert!(
        (a.0 - shown.rho_m).abs() < 1e-9 && (a.1 - shown.alpha_robot_deg).abs() < 1e-9,
        "A/B says {a:?}, the readout {shown:?}"
    );
}
