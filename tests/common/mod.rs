//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use sonarwall::source::file::{self, ReadOptions, ReadStats};
use sonarwall::source::{Event, Heading, Ping};

pub mod follow;
pub mod param_draw;

/// The recordings in `../shared/data` that sonarwall reads (its README lists them; the
/// `brping` decodes and the test vectors are reference text, the nav log a heading source).
pub const SHARED_RECORDINGS: &[&str] = &[
    "ping360_tank_A_reconstructed_pingviewer.bin",
    "ping360_tank_A_reencoded.pingstream",
    "ping360_tank_B_reencoded.pingstream",
    "tritech_seanet_90deg_target_moving_in.V4LOG",
    "tritech_udphub_2017-11-02.csv",
    "tritech_udphub_2017-11-02_port4002_serial.bin",
];

/// `../shared/data`, or `None` when this checkout has no copy of it. Every call is logged
/// (test name, ran or skipped) to `real-data.log` in Cargo's test temporary folder, which
/// `scripts/test` counts and prints after the run, so a skip shows in the summary; with `CI`
/// set, a missing folder fails the test that needed it, naming the folder.
pub fn shared_data() -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let found = p.is_dir();
    let test = std::thread::current()
        .name()
        .unwrap_or("(unnamed test)")
        .to_string();
    let log = Path::new(env!("CARGO_TARGET_TMPDIR")).join("real-data.log");
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log)
    {
        use std::io::Write;
        let what = if found { "ran" } else { "SKIPPED" };
        let _ = writeln!(f, "{what} {}::{test}", env!("CARGO_CRATE_NAME"));
    }
    if found {
        return Some(p);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI is set and {} is absent: the real-data tests must run in CI",
        p.display()
    );
    eprintln!(
        "SKIPPED: {} is absent, so the real recordings cannot be checked here",
        p.display()
    );
    None
}

/// Reads a whole recording: pings, headings and the reader's counters.
pub fn read_all(path: &Path) -> (Vec<Ping>, Vec<Heading>, ReadStats) {
    let mut rec = file::open(path, None, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let (mut pings, mut headings) = (Vec::new(), Vec::new());
    for ev in &mut *rec {
        match ev.unwrap_or_else(|e| panic!("{e}")) {
            Event::Ping(p) => pings.push(p),
            Event::Heading(h) => headings.push(h),
            Event::Skipped(_) | Event::Vehicle(_) | Event::Nav(_) => {}
        }
    }
    (pings, headings, rec.stats())
}

/// A fresh, empty directory under the system temp dir for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sonarwall-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}

/// Signed head angle in (−180, 180].
pub fn signed(a: f64) -> f64 {
    sonarwall::geom::wrap180(a)
}

pub mod sweep;
pub mod tcp_head;

/// A fake Ethernet Ping360 on `sock` (loopback): waits up to 10 s for one discovery request and
/// answers it with the reply of a sonar at 127.0.0.1 (MAC 54-10-EC-79-7D-C5); true when the
/// request was the discovery datagram and the answer went out.
#[allow(dead_code)]
pub fn discovery_responder(sock: std::net::UdpSocket) -> std::thread::JoinHandle<bool> {
    use sonarwall::protocol::ping360_discovery::DiscoveryReply;
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(std::time::Duration::from_secs(10)));
        let mut buf = [0u8; 64];
        let Ok((n, from)) = sock.recv_from(&mut buf) else {
            return false;
        };
        let reply = DiscoveryReply {
            device: "SONAR PING360".into(),
            organization: "Blue Robotics".into(),
            mac: "54-10-EC-79-7D-C5".into(),
            ip: std::net::Ipv4Addr::new(127, 0, 0, 1),
        };
        &buf[..n] == b"Discovery" && sock.send_to(&reply.encode(), from).is_ok()
    })
}

/// The console app with default settings opening `start`, driven by egui_kittest at `w`×`h`
/// with 1/60 s per frame: how every console test builds it.
pub fn console(
    start: sonarwall::ui::StartSource,
    w: f32,
    h: f32,
) -> egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp> {
    use sonarwall::ui::{AutoRun, ConsoleApp};
    let app = ConsoleApp::new(
        sonarwall::ui::settings::Settings::default(),
        start,
        AutoRun::default(),
    );
    egui_kittest::Harness::builder()
        .with_size(egui::vec2(w, h))
        .build_ui_state(
            |ui, app: &mut ConsoleApp| app.show_with_dt(ui, 1.0 / 60.0),
            app,
        )
}

/// Runs the `sonarwall` binary with `args`: exit status, stdout and stderr.
pub fn sonarwall(args: &[&str]) -> (i32, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args(args)
        .output()
        .expect("runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Simulates `scene` into an MCAP recording at `path` with the result channels (seed `seed`).
pub fn simulate_mcap(scene: sonarwall::source::sim::Scene, seed: u64, path: &Path) {
    use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
    let mut results = sonarwall::report::results::ResultsAnnotator::new(
        sonarwall::engine::Params::default(),
        sonarwall::report::Every::Scan,
    )
    .expect("params");
    simulate_to_file(scene, None, seed, SimOutput::Mcap, path, None, &mut results)
        .expect("simulate");
}

/// The pool with the vehicle moving 3 m east over 30 s while turning, and a navigation source
/// whose frame puts the pool's origin at 40 N, 70 E; `seconds` long.
pub fn moving_pool(seconds: f64) -> sonarwall::source::sim::Scene {
    use sonarwall::source::sim::{NavSpec, Scene, Waypoint};
    let mut scene = Scene::rectangular_pool();
    scene.duration_s = seconds;
    scene.trajectory = vec![
        Waypoint {
            t_s: 0.0,
            ne: [0.0, -1.0],
            heading_deg: 20.0,
        },
        Waypoint {
            t_s: 30.0,
            ne: [0.0, 2.0],
            heading_deg: 50.0,
        },
    ];
    scene.nav = Some(NavSpec {
        origin_ne: [40.0, 70.0],
        ..NavSpec::default()
    });
    scene
}
