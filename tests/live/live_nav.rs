//! Live with a moving vehicle, loopback only: a fake Tritech head behind TCP sweeps a tunnel the
//! vehicle moves along at 0.5 m/s, and a fake ArduSub sends ATTITUDE and LOCAL_POSITION_NED for
//! the ping being served (in its own local frame, far from the scene's origin). `live
//! --headless` must report the walls and the target as seen from where the vehicle is; when the
//! position stops, the state says so and the walls go on in the last fix's frame.

use crate::common;

use std::io::BufRead;
use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::tcp_head::TcpHead;
use sonarwall::geom::{bearing_diff, wrap180};
use sonarwall::report::json::ExtractLine;
use sonarwall::source::Event;
use sonarwall::source::sim::{EchoModel, Scene, Simulator, SonarSetup, WallSpec, Waypoint};

/// Pings per second of the fake head's scene (a revolution at 1.8° takes 2 s).
const RATE_HZ: f64 = 100.0;
/// The vehicle's speed north (m/s) and heading (deg).
const SPEED: f64 = 0.5;
const HEADING: f64 = 20.0;
/// Where the autopilot's local frame puts the scene's origin.
const ORIGIN: [f64; 2] = [-250.0, 1_340.0];

/// A 4 m wide tunnel, north–south, closed at its south end; the vehicle 0.3 m east of its axis
/// moves north from 6 m before the end.
fn scene() -> Scene {
    let w = |points: Vec<[f64; 2]>| WallSpec {
        points,
        closed: false,
        roughness_m: 0.01,
        smooth: false,
    };
    Scene {
        name: "moving tunnel".into(),
        sonar: SonarSetup {
            range_m: 10.0,
            bins: 500,
            step_deg: 1.8,
            ping_rate_hz: RATE_HZ,
            ..SonarSetup::default()
        },
        walls: vec![w(vec![
            [12.0, -2.0],
            [-9.0, -2.0],
            [-9.0, 2.0],
            [12.0, 2.0],
        ])],
        trajectory: vec![
            Waypoint {
                t_s: 0.0,
                ne: [-3.0, 0.3],
                heading_deg: HEADING,
            },
            Waypoint {
                t_s: 20.0,
                ne: [-3.0 + 20.0 * SPEED, 0.3],
                heading_deg: HEADING,
            },
        ],
        duration_s: 12.0,
        ..Scene::default()
    }
}

/// A fake ArduSub sending, every 20 ms, its HEARTBEAT, ATTITUDE at the heading and (until
/// `position` is cleared) LOCAL_POSITION_NED where the vehicle is at the ping the head served
/// last, to `to`.
fn fake_ardusub(
    to: std::net::SocketAddr,
    head_served: impl Fn() -> usize + Send + 'static,
    position: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    use mavlink::dialects::ardupilotmega::{ATTITUDE_DATA, LOCAL_POSITION_NED_DATA, MavMessage};
    let scene = scene();
    std::thread::spawn(move || {
        let sock = UdpSocket::bind("127.0.0.1:0").expect("autopilot socket");
        let t0 = Instant::now();
        let mut seq = 0u8;
        while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(60) {
            let mut messages = vec![MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: (HEADING as f32).to_radians(),
                ..Default::default()
            })];
            if position.load(Ordering::Relaxed) {
                let k = head_served().saturating_sub(1);
                let p = scene.pose(k as f64 / RATE_HZ);
                messages.push(MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                    time_boot_ms: t0.elapsed().as_millis() as u32,
                    x: (ORIGIN[0] + p.north) as f32,
                    y: (ORIGIN[1] + p.east) as f32,
                    z: 3.0,
                    vx: SPEED as f32,
                    vy: 0.0,
                    vz: 0.0,
                }));
            }
            let out = sonarwall::perf::fake_heads::ardusub_datagram(seq, &messages);
            seq = seq.wrapping_add(1);
            let _ = sock.send_to(&out, to);
            std::thread::sleep(Duration::from_millis(20));
        }
    })
}

/// What is wrong with a line against the scene's truth at its ping: each of the three walls
/// within 0.10 m and 2°, nothing else, the target the east wall.
fn judge(line: &ExtractLine, scene: &Scene) -> Vec<String> {
    let truth = scene.truth(line.ping as f64 / RATE_HZ);
    let mut errs = Vec::new();
    let near = |rho: f64, alpha: f64, r: f64, a: f64, tol_r: f64, tol_a: f64| {
        (rho - r).abs() <= tol_r && bearing_diff(alpha, a) <= tol_a
    };
    for t in &truth {
        let (r, a) = (t.line.rho_m, t.line.alpha_deg);
        if r > 8.0 {
            continue;
        }
        if !line
            .walls
            .iter()
            .any(|w| near(w.rho_m, w.alpha_deg, r, a, 0.10, 2.0))
        {
            errs.push(format!("missing wall ({r:.2} m, {a:.1}°)"));
        }
    }
    for w in &line.walls {
        if !truth.iter().any(|t| {
            near(
                w.rho_m,
                w.alpha_deg,
                t.line.rho_m,
                t.line.alpha_deg,
                0.15,
                3.0,
            )
        }) {
            errs.push(format!(
                "false wall ({:.2} m, {:.1}°)",
                w.rho_m, w.alpha_deg
            ));
        }
    }
    match &line.target {
        Some(t) => {
            // The east wall: α 90°, 70° to the right of the bow.
            if !(bearing_diff(t.alpha_deg, 90.0) <= 2.0 && (t.rho_m - 1.7).abs() <= 0.10) {
                errs.push(format!(
                    "target ({:.2} m, {:.1}°) is not the east wall",
                    t.rho_m, t.alpha_deg
                ));
            }
            assert!((wrap180(t.alpha_deg - HEADING) - t.alpha_robot_deg).abs() < 1e-6);
        }
        None => errs.push("no target".into()),
    }
    errs
}

/// A fake Water Linked DVL on loopback: a TCP server sending, at 5 Hz, a dead-reckoning report
/// (`position_local`) where the vehicle is at the ping the head served last (until `position` is
/// cleared), with a velocity report and a line of garbage between them.
fn fake_dvl(
    head_served: impl Fn() -> usize + Send + 'static,
    position: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
) -> (std::net::SocketAddr, std::thread::JoinHandle<()>) {
    use std::io::Write;
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("listen");
    listener.set_nonblocking(true).expect("nonblocking");
    let addr = listener.local_addr().expect("addr");
    let scene = scene();
    let join = std::thread::spawn(move || {
        let t0 = Instant::now();
        let mut client = None;
        while !stop.load(Ordering::Relaxed) && t0.elapsed() < Duration::from_secs(60) {
            if client.is_none() {
                client = listener.accept().ok().map(|(c, _)| c);
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }
            let Some(c) = client.as_mut() else { continue };
            let k = head_served().saturating_sub(1);
            let p = scene.pose(k as f64 / RATE_HZ);
            let mut out = String::new();
            if position.load(Ordering::Relaxed) {
                out.push_str(&format!(
                    "{{\"ts\": {:.3}, \"x\": {}, \"y\": {}, \"z\": 3.0, \"std\": 0.002, \"roll\": 0.1, \"pitch\": 0.2, \"yaw\": {HEADING}, \"type\": \"position_local\", \"status\": 0, \"format\": \"json_v2\"}}\n",
                    t0.elapsed().as_secs_f64(),
                    ORIGIN[0] + p.north,
                    ORIGIN[1] + p.east
                ));
            }
            // A velocity report 90° off (ignored while dead reckoning speaks) and garbage.
            out.push_str("{\"vx\": 0.0, \"vy\": 3.0, \"vz\": 0.0, \"velocity_valid\": true, \"type\": \"velocity\", \"time_of_validity\": 1}\n");
            out.push_str("}{ not a report\n");
            if c.write_all(out.as_bytes()).is_err() {
                client = None;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    });
    (addr, join)
}

/// `live --headless` on a fake head of the moving scene for 9 s with `args`; the position source
/// (started by `nav` with the head's served counter) loses its position after 7 s. Returns the
/// lines printed and stderr.
fn headless_run(
    nav: impl FnOnce(
        Arc<TcpHead>,
        Arc<AtomicBool>,
        Arc<AtomicBool>,
    ) -> (Vec<String>, std::thread::JoinHandle<()>),
) -> (Vec<ExtractLine>, String) {
    let pings: Vec<_> = Simulator::new(scene(), EchoModel::default(), 11)
        .filter_map(|e| match e {
            Event::Ping(p) => Some(p),
            _ => None,
        })
        .collect();
    let head = Arc::new(TcpHead::start(pings, Duration::from_millis(9)));
    let (position, stop) = (
        Arc::new(AtomicBool::new(true)),
        Arc::new(AtomicBool::new(false)),
    );
    let (args, source) = nav(head.clone(), position.clone(), stop.clone());
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args([
            "live",
            "--headless",
            "--protocol",
            "tritech",
            "--seconds",
            "9",
        ])
        .arg("--sonar")
        .arg(format!("tcp://{}", head.addr))
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("sonarwall live --headless");
    let dropper = {
        let position = position.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(7));
            position.store(false, Ordering::Relaxed);
        })
    };
    let stdout = child.stdout.take().expect("stdout");
    let lines: Vec<ExtractLine> = std::io::BufReader::new(stdout)
        .lines()
        .map_while(Result::ok)
        .filter_map(|l| serde_json::from_str(&l).ok())
        .collect();
    let status = child.wait().expect("exit");
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut stderr);
    }
    stop.store(true, Ordering::Relaxed);
    let _ = source.join();
    let _ = dropper.join();
    assert!(status.success(), "{stderr}");
    (lines, stderr)
}

/// The lines judged while the position streams, the position in the source's frame, the
/// dropout reported and the lines going on after it.
fn check(lines: &[ExtractLine], stderr: &str) {
    let scene = scene();
    // Lines after the first revolution while the position streams (2–6.5 s of pings).
    let moving: Vec<&ExtractLine> = lines
        .iter()
        .filter(|l| l.position_ne.is_some() && (200..650).contains(&l.ping))
        .collect();
    assert!(
        moving.len() >= 2,
        "{} lines with a position:\n{stderr}",
        moving.len()
    );
    let mut errs = Vec::new();
    for l in &moving {
        for e in judge(l, &scene) {
            errs.push(format!("ping {}: {e}", l.ping));
        }
    }
    assert!(errs.is_empty(), "{}\n{stderr}", errs.join("\n"));
    // The position is in the source's frame: the scene's origin moved by ORIGIN.
    let l = moving[moving.len() - 1];
    let p = l.position_ne.expect("position");
    let truth = scene.pose(l.ping as f64 / RATE_HZ);
    assert!(
        (p[0] - ORIGIN[0] - truth.north).abs() < 0.05
            && (p[1] - ORIGIN[1] - truth.east).abs() < 0.05,
        "position {p:?} at ping {}",
        l.ping
    );
    // The dropout is reported, and the lines go on.
    assert!(stderr.contains("STALE: last fix"), "{stderr}");
    assert!(
        lines.iter().any(|l| l.ping >= 700),
        "lines stop at ping {:?}",
        lines.last().map(|l| l.ping)
    );
}

#[test]
fn live_walls_follow_a_vehicle_that_ardusub_says_is_moving() {
    let (lines, stderr) = headless_run(|head, position, stop| {
        let probe = UdpSocket::bind("127.0.0.1:0").expect("probe");
        let listen = probe.local_addr().expect("addr");
        drop(probe);
        let source = fake_ardusub(listen, move || head.served(), position, stop);
        (
            vec!["--heading".into(), format!("mavlink:udpin:{listen}")],
            source,
        )
    });
    check(&lines, &stderr);
}

#[test]
fn live_walls_follow_a_vehicle_that_a_water_linked_dvl_says_is_moving() {
    let (lines, stderr) = headless_run(|head, position, stop| {
        let (addr, source) = fake_dvl(move || head.served(), position, stop);
        (
            vec![
                "--heading".into(),
                format!("fixed:{HEADING}"),
                "--nav".into(),
                format!("dvl:tcp://{addr}"),
            ],
            source,
        )
    });
    check(&lines, &stderr);
    assert!(stderr.contains("navigation dvl"), "{stderr}");
}
