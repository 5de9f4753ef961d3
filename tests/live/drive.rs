//! Driving ArduSub, loopback only: `live --headless --drive mavlink:udpout:… --engage` on a fake
//! Tritech head of a tunnel (the wall 1.3 m to the right) with a fake ArduSub that gives the
//! heading and answers on the drive link. In GUIDED and armed it gets body-frame velocity
//! set-points towards the wall and the WALL_D/WALL_A values; when the head goes quiet a zero
//! command follows within a second of the last line, then only heartbeats; in ALT_HOLD it gets
//! no set-point at all and the drive says why.

use crate::common;

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::tcp_head::TcpHead;
use mavlink::MavlinkReader;
use mavlink::dialects::ardupilotmega::{ATTITUDE_DATA, MavMessage};
use sonarwall::runtime::drive::DriveMode;
use sonarwall::source::Event;
use sonarwall::source::sim::{EchoModel, Scene, Simulator, SonarSetup, WallSpec, Waypoint};

/// A 3 m tunnel north–south, the vehicle still 1.3 m from its east wall, heading north.
fn scene() -> Scene {
    let wall = |e: f64| WallSpec {
        points: vec![[-8.0, e], [8.0, e]],
        closed: false,
        roughness_m: 0.01,
        smooth: false,
    };
    Scene {
        sonar: SonarSetup {
            range_m: 6.0,
            bins: 300,
            ping_rate_hz: 100.0,
            ..SonarSetup::default()
        },
        walls: vec![wall(1.3), wall(-1.7)],
        trajectory: vec![Waypoint {
            t_s: 0.0,
            ne: [0.0, 0.0],
            heading_deg: 0.0,
        }],
        duration_s: 6.0,
        ..Scene::default()
    }
}

/// What the fake ArduSub got on the drive link: (when, message).
type Got = Arc<Mutex<Vec<(Instant, MavMessage)>>>;

/// The fake ArduSub's drive side: answers every datagram from sonarwall with a HEARTBEAT in
/// the mode `mode` is for (GUIDED for velocities, ALT_HOLD for sticks; armed) and keeps what came.
fn autopilot_drive_side(
    sock: UdpSocket,
    mode: DriveMode,
    got: Got,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        sock.set_read_timeout(Some(Duration::from_millis(50)))
            .expect("timeout");
        let t0 = Instant::now();
        let mut buf = [0u8; 2048];
        while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(30) {
            let Ok((n, from)) = sock.recv_from(&mut buf) else {
                continue;
            };
            let mut r = MavlinkReader::new(&buf[..n]);
            while let Ok((_, m)) = r.read_any_message::<MavMessage>() {
                got.lock().expect("lock").push((Instant::now(), m));
            }
            let out = sonarwall::runtime::drive::ardusub_heartbeat(mode);
            let _ = sock.send_to(&out, from);
        }
    })
}

/// The fake ArduSub's heading side: ATTITUDE (north) every 20 ms to `to`.
fn autopilot_heading_side(
    to: std::net::SocketAddr,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let sock = UdpSocket::bind("127.0.0.1:0").expect("socket");
        let t0 = Instant::now();
        let mut seq = 0u8;
        while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(30) {
            let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: 0.0,
                ..Default::default()
            });
            let _ = sock.send_to(
                &sonarwall::perf::fake_heads::ardusub_datagram(seq, &[att]),
                to,
            );
            seq = seq.wrapping_add(1);
            std::thread::sleep(Duration::from_millis(20));
        }
    })
}

/// Runs `live --headless --drive … --engage` for 7 s against an autopilot in `mode`; the head
/// goes quiet after `quiet_after`. Returns what the autopilot got, when the head went quiet,
/// and stderr.
fn drive_run(
    mode: DriveMode,
    quiet_after: Duration,
    record: &std::path::Path,
) -> (Vec<(Instant, MavMessage)>, Instant, String) {
    let pings: Vec<_> = Simulator::new(scene(), EchoModel::default(), 5)
        .filter_map(|e| match e {
            Event::Ping(p) => Some(p),
            _ => None,
        })
        .collect();
    let head = TcpHead::start(pings, Duration::from_millis(9));
    let stop = Arc::new(AtomicBool::new(false));
    let got: Got = Arc::default();
    let drive_sock = UdpSocket::bind("127.0.0.1:0").expect("drive socket");
    let drive_addr = drive_sock.local_addr().expect("addr");
    let drive = autopilot_drive_side(drive_sock, mode, got.clone(), stop.clone());
    let probe = UdpSocket::bind("127.0.0.1:0").expect("probe");
    let listen = probe.local_addr().expect("addr");
    drop(probe);
    let heading = autopilot_heading_side(listen, stop.clone());
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args([
            "live",
            "--headless",
            "--protocol",
            "tritech",
            "--seconds",
            "7",
            "--engage",
        ])
        .arg("--sonar")
        .arg(format!("tcp://{}", head.addr))
        .arg("--heading")
        .arg(format!("mavlink:udpin:{listen}"))
        .arg("--drive")
        .arg(format!("mavlink:udpout:{drive_addr}"))
        .arg("--record")
        .arg(record)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sonarwall live --headless --drive");
    std::thread::sleep(quiet_after);
    head.unplug();
    let quiet = Instant::now();
    let out = child.wait_with_output().expect("exit");
    stop.store(true, Ordering::Relaxed);
    let _ = drive.join();
    let _ = heading.join();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let got = got.lock().expect("lock").clone();
    (got, quiet, stderr)
}

fn velocity(m: &MavMessage) -> Option<(f32, f32, f32)> {
    match m {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => Some((s.vx, s.vy, s.yaw_rate)),
        _ => None,
    }
}

#[test]
fn in_guided_the_vehicle_is_driven_towards_the_wall_and_stopped_within_a_second_of_the_last_target()
{
    let dir = common::temp_dir("drive-guided");
    let record = dir.join("dive.mcap");
    let (got, quiet, stderr) = drive_run(DriveMode::Velocity, Duration::from_millis(4500), &record);
    let set_points: Vec<(Instant, (f32, f32, f32))> = got
        .iter()
        .filter_map(|(t, m)| velocity(m).map(|v| (*t, v)))
        .collect();
    // While the head streams: moving, with a sway to the right (the wall is 0.3 m too far).
    let moving: Vec<_> = set_points
        .iter()
        .filter(|(t, v)| *t < quiet && v.0 > 0.0)
        .collect();
    assert!(
        moving.len() >= 5,
        "{} moving set-points\n{stderr}",
        moving.len()
    );
    assert!(moving.iter().any(|(_, v)| v.1 > 0.02), "{moving:?}");
    // At least 5 Hz while driving: 10 in the 2 s before the head went quiet.
    let recent = set_points
        .iter()
        .filter(|(t, _)| *t < quiet && *t + Duration::from_secs(2) >= quiet)
        .count();
    assert!(
        recent >= 10,
        "{recent} set-points in the last 2 s\n{stderr}"
    );
    // After the head goes quiet: one zero within 1 s (plus the engine's last line), then none.
    let after: Vec<_> = set_points.iter().filter(|(t, _)| *t >= quiet).collect();
    let zero = after
        .iter()
        .find(|(_, v)| *v == (0.0, 0.0, 0.0))
        .expect("a zero command");
    assert!(
        zero.0 - quiet <= Duration::from_millis(1300),
        "zero after {:?}\n{stderr}",
        zero.0 - quiet
    );
    eprintln!(
        "{recent} set-points in the 2 s before the head went quiet; zero {:?} after",
        zero.0 - quiet
    );
    let later = after.iter().filter(|(t, _)| *t > zero.0).count();
    assert_eq!(later, 0, "set-points after the zero\n{stderr}");
    // The values for a ground station, and heartbeats to the end.
    assert!(
        got.iter()
            .any(|(_, m)| matches!(m, MavMessage::NAMED_VALUE_FLOAT(_)))
    );
    let last_hb = got
        .iter()
        .rev()
        .find(|(_, m)| matches!(m, MavMessage::HEARTBEAT(_)));
    assert!(last_hb.is_some_and(|(t, _)| *t > zero.0 + Duration::from_millis(500)));
    assert!(stderr.contains("drive held: target"), "{stderr}");
    // Said once, not once a tick as the age counts up, and kept in the recording.
    assert_eq!(stderr.matches("drive held: target").count(), 1, "{stderr}");
    let bytes = std::fs::read(&record).expect("recording");
    let text = String::from_utf8_lossy(&bytes);
    assert!(
        text.contains("driving along the wall") && text.contains("drive held: target"),
        "the drive's states are not in the recording"
    );
}

#[test]
fn in_alt_hold_a_velocity_drive_sends_only_heartbeats_and_says_why() {
    let dir = common::temp_dir("drive-alt-hold");
    let (got, _, stderr) = drive_run(
        DriveMode::Sticks,
        Duration::from_millis(4000),
        &dir.join("dive.mcap"),
    );
    assert!(
        got.iter().all(|(_, m)| velocity(m).is_none()),
        "a set-point went out"
    );
    assert!(
        got.iter()
            .any(|(_, m)| matches!(m, MavMessage::HEARTBEAT(_)))
    );
    assert!(
        stderr.contains("mode 2; the drive needs GUIDED"),
        "{stderr}"
    );
}

#[test]
fn in_the_console_engage_needs_its_confirmation_and_space_sends_the_zero_at_once() {
    use egui_kittest::kittest::Queryable;
    use sonarwall::runtime::drive::{DriveConfig, DriveRequest};
    use sonarwall::source::live::heading::HeadingInput;
    let pings: Vec<_> = Simulator::new(scene(), EchoModel::default(), 6)
        .filter_map(|e| match e {
            Event::Ping(p) => Some(p),
            _ => None,
        })
        .collect();
    let head = TcpHead::start(pings, Duration::from_millis(9));
    let stop = Arc::new(AtomicBool::new(false));
    let got: Got = Arc::default();
    let drive_sock = UdpSocket::bind("127.0.0.1:0").expect("drive socket");
    let drive_addr = drive_sock.local_addr().expect("addr");
    let drive = autopilot_drive_side(drive_sock, DriveMode::Velocity, got.clone(), stop.clone());
    let probe = UdpSocket::bind("127.0.0.1:0").expect("probe");
    let listen = probe.local_addr().expect("addr");
    drop(probe);
    let heading = autopilot_heading_side(listen, stop.clone());
    let start = sonarwall::console::LiveStart {
        drive: Some(DriveRequest {
            spec: format!("mavlink:udpout:{drive_addr}"),
            config: DriveConfig::default(),
            engage: false,
        }),
        ..sonarwall::console::LiveStart::new(
            common::tcp_head::tritech_at(head.addr),
            HeadingInput::parse(&format!("mavlink:udpin:{listen}")).expect("heading"),
        )
    };
    let mut h = common::console(
        sonarwall::ui::StartSource::Live(Box::new(start)),
        1366.0,
        900.0,
    );
    let driven = |got: &Got| {
        got.lock()
            .expect("lock")
            .iter()
            .filter(|(_, m)| velocity(m).is_some_and(|v| v.0 > 0.0))
            .count()
    };
    let t0 = Instant::now();
    while h.query_by_label("Engage…").is_none()
        || h.state()
            .session
            .as_ref()
            .is_none_or(|s| s.snapshot().target.is_none())
    {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no Follow panel with a target"
        );
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(h.query_by_label_contains("NOT ENGAGED").is_some());
    // One click engages nothing.
    h.get_by_label("Engage…").click();
    h.run_steps(3);
    std::thread::sleep(Duration::from_millis(400));
    assert_eq!(driven(&got), 0, "driven on one click");
    h.get_by_label("Confirm: engage").click();
    let t1 = Instant::now();
    while driven(&got) < 3 {
        assert!(
            t1.elapsed() < Duration::from_secs(20),
            "not driven after the confirmation"
        );
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(h.query_by_label_contains("ENGAGED").is_some());
    // Space: the zero goes out with the frame that took the key.
    h.key_press(egui::Key::Space);
    let pressed = Instant::now();
    h.run_steps(1);
    let t2 = Instant::now();
    let zero = loop {
        let z = got
            .lock()
            .expect("lock")
            .iter()
            .find(|(t, m)| *t >= pressed && velocity(m) == Some((0.0, 0.0, 0.0)))
            .map(|(t, _)| *t);
        if let Some(z) = z {
            break z;
        }
        assert!(t2.elapsed() < Duration::from_secs(5), "no zero after Space");
        std::thread::sleep(Duration::from_millis(5));
    };
    eprintln!("zero {:?} after the frame that took Space", zero - pressed);
    assert!(
        zero - pressed < Duration::from_millis(250),
        "{:?}",
        zero - pressed
    );
    std::thread::sleep(Duration::from_millis(500));
    h.run_steps(2);
    let after = got
        .lock()
        .expect("lock")
        .iter()
        .filter(|(t, m)| *t > zero && velocity(m).is_some())
        .count();
    assert_eq!(after, 0, "set-points after the abort");
    stop.store(true, Ordering::Relaxed);
    drop(h);
    let _ = drive.join();
    let _ = heading.join();
}
