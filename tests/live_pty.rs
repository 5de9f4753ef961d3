//! End to end over a pseudo-terminal pair: a fake Tritech head (the crate's encoder fed by the
//! simulator) answers mtSendVersion and mtSendData on one end; the live pipeline (serial reader
//! thread, engine thread) on the other end extracts the walls. The head then vanishes and comes
//! back on a new terminal behind the same path: the reader reconnects and goes on. Garbage on the
//! line between packets loses no ping.

#![cfg(unix)]

use std::io::{Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};
use sonarwall::engine::angle::bearing_diff;
use sonarwall::protocol::tritech::{self, Framer, HeadData, VersionData, mt};
use sonarwall::report::extract::Every;
use sonarwall::runtime::{LiveOptions, spawn_engine};
use sonarwall::source::live::{
    LiveProtocol, SerialConfig, SourceState, event_channel, spawn_serial,
};
use sonarwall::source::sim::wire::load_scene;
use sonarwall::source::sim::{EchoModel, Simulator};
use sonarwall::source::{Event, Ping};

mod common;

fn pool_pings() -> (Vec<Ping>, Vec<sonarwall::source::sim::TruthWall>) {
    let mut scene = load_scene("pool").expect("scene");
    for w in &mut scene.trajectory {
        w.heading_deg = 0.0; // no compass on this line: keep the vehicle pointing north
        w.ne = [0.0, 0.0];
    }
    scene.duration_s = 10.0;
    let truth = scene.truth(0.0);
    let pings = Simulator::new(scene, EchoModel::default(), 4)
        .filter_map(|e| {
            if let Event::Ping(p) = e {
                Some(p)
            } else {
                None
            }
        })
        .collect();
    (pings, truth)
}

/// A fake head on the master side: answers the host's commands until `stop`.
fn fake_head(
    mut master: TTYPort,
    pings: Arc<Vec<Ping>>,
    next: Arc<AtomicUsize>,
    garbage: bool,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let _ = master.set_timeout(Duration::from_millis(10));
        let mut f = Framer::new();
        let mut buf = [0u8; 512];
        let mut seed = 17u64;
        while !stop.load(Ordering::Relaxed) {
            let n = match master.read(&mut buf) {
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => continue,
                Err(_) => break,
            };
            f.push(&buf[..n]);
            while let Some(p) = f.next_packet() {
                let reply = match p.msg_type() {
                    mt::SEND_VERSION => VersionData {
                        software: 1,
                        info_bits: 0,
                        serial: 7,
                        program_length: 0,
                        checksum: 0,
                        node_id: 2,
                    }
                    .encode(),
                    mt::SEND_DATA => {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let mut out = Vec::new();
                        if garbage {
                            for _ in 0..(i % 7) * 5 {
                                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                                out.push((seed >> 56) as u8 & 0x3F); // no '@' (0x40) in the garbage
                            }
                        }
                        out.extend(HeadData::from_ping(&pings[i % pings.len()], 1500.0).encode());
                        out
                    }
                    _ => Vec::new(),
                };
                if master.write_all(&reply).is_err() {
                    return;
                }
            }
        }
    })
}

fn wait_for(what: &str, secs: f64, mut f: impl FnMut() -> bool) {
    let t = Instant::now();
    while !f() {
        assert!(
            t.elapsed().as_secs_f64() < secs,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_fake_tritech_head_over_a_pty_gives_the_walls_and_survives_a_reconnect() {
    let (pings, truth) = pool_pings();
    let pings = Arc::new(pings);
    let dir = common::temp_dir("pty");
    let link = dir.join("sonar");
    let (master, slave) = TTYPort::pair().expect("pty pair");
    std::os::unix::fs::symlink(slave.name().expect("slave name"), &link).expect("symlink");

    let next = Arc::new(AtomicUsize::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let head = fake_head(master, pings.clone(), next.clone(), true, stop.clone());

    let (tx, rx) = event_channel(100_000);
    let (line_tx, line_rx) = crossbeam_channel::unbounded();
    let engine = spawn_engine(
        rx,
        Default::default(),
        LiveOptions {
            every: Every::Scan,
            ..Default::default()
        },
        line_tx,
    )
    .expect("engine");
    let cfg = SerialConfig {
        port: link.display().to_string(),
        baud: 115_200,
        protocol: LiveProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let serial = spawn_serial(cfg, tx.clone());
    wait_for("two revolutions of pings", 60.0, || {
        serial.status().pings >= 400
    });
    let st = serial.status();
    assert_eq!(st.state, SourceState::Streaming);
    assert_eq!(st.decode.checksum_errors, 0);
    assert!(
        st.decode.bytes_skipped > 0,
        "the garbage was seen and skipped"
    );
    // Every scan line the head sent arrived (garbage between them lost none), give or take the
    // one in flight.
    let sent = next.load(Ordering::Relaxed) as u64;
    assert!(
        st.pings + 2 >= sent && st.pings <= sent,
        "{} pings of {sent} sent",
        st.pings
    );

    // The head vanishes …
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    drop(slave);
    wait_for("the reader to notice", 20.0, || {
        matches!(serial.status().state, SourceState::Reconnecting { .. })
    });
    // … and comes back on a new terminal behind the same path.
    let (master2, slave2) = TTYPort::pair().expect("pty pair");
    std::fs::remove_file(&link).expect("unlink");
    std::os::unix::fs::symlink(slave2.name().expect("slave name"), &link).expect("symlink");
    let stop2 = Arc::new(AtomicBool::new(false));
    let head2 = fake_head(master2, pings.clone(), next.clone(), false, stop2.clone());
    let before = serial.status().pings;
    wait_for("pings after the reconnect", 60.0, || {
        serial.status().pings >= before + 250
    });
    let st = serial.status();
    assert!(st.connections >= 2, "{st:?}");
    assert_eq!(st.state, SourceState::Streaming);

    serial.stop();
    stop2.store(true, Ordering::Relaxed);
    let _ = head2.join();
    drop(slave2);
    drop(tx);
    engine.stop().expect("engine");
    let lines: Vec<_> = line_rx.try_iter().collect();
    assert!(lines.len() >= 3, "{} lines", lines.len());
    let last = lines.last().expect("a line");
    for t in &truth {
        assert!(
            last.walls
                .iter()
                .any(|w| (w.rho_m - t.line.rho_m).abs() <= 0.10
                    && bearing_diff(w.alpha_deg, t.line.alpha_deg) <= 2.0),
            "wall {:?} missing from {:?}",
            t.line,
            last.walls
        );
    }
    // The pool's east wall (α 90°) is the front-right target for a vehicle heading north.
    let target = last.target.as_ref().expect("a target");
    assert!(
        bearing_diff(target.alpha_deg, 90.0) <= 2.0 && (target.rho_m - 7.0).abs() <= 0.10,
        "{target:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = tritech::mt_send_version();
}
