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
use sonarwall::geom::bearing_diff;
use sonarwall::protocol::tritech::{self, Framer, HeadData, VersionData, mt};
use sonarwall::report::extract::Every;
use sonarwall::runtime::{LiveOptions, spawn_engine};
use sonarwall::source::live::{SerialConfig, SourceState, event_channel, spawn_serial};
use sonarwall::source::sim::wire::load_scene;
use sonarwall::source::sim::{EchoModel, Simulator};
use sonarwall::source::wire::{Ping360Ping, TritechPing};
use sonarwall::source::{Event, Ping, WireProtocol};

use crate::common;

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
    master: TTYPort,
    pings: Arc<Vec<Ping>>,
    next: Arc<AtomicUsize>,
    garbage: bool,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    fake_head_paced(
        pty_master(master),
        pings,
        next,
        garbage,
        stop,
        Duration::ZERO,
    )
}

/// As [`fake_head`], waiting `pace` before each scan line (a head's real ping rate).
fn fake_head_paced(
    master: impl Read + Write + Send + 'static,
    pings: Arc<Vec<Ping>>,
    next: Arc<AtomicUsize>,
    garbage: bool,
    stop: Arc<AtomicBool>,
    pace: Duration,
) -> std::thread::JoinHandle<()> {
    fake_head_with(master, pings, next, garbage, stop, pace, None)
}

/// The fake head; with `commands` (a sink, the head's own range and gain, and whether it takes
/// what it is asked), it also reads mtHeadCommand: its pings have the head's own settings until
/// one asks for others (a head that does not take commands keeps them), and every command it
/// receives goes to the sink.
fn fake_head_with(
    mut master: impl Read + Write + Send + 'static,
    pings: Arc<Vec<Ping>>,
    next: Arc<AtomicUsize>,
    garbage: bool,
    stop: Arc<AtomicBool>,
    pace: Duration,
    commands: Option<(
        crossbeam_channel::Sender<tritech::HeadCommand>,
        (f64, u8),
        bool,
    )>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut asked: Option<(f64, u8)> = commands.as_ref().map(|c| c.1);
        let mut f = Framer::new();
        let mut buf = [0u8; 512];
        let mut seed = 17u64;
        while !stop.load(Ordering::Relaxed) {
            let n = match master.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if timed_out(&e) => continue,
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
                    mt::HEAD_COMMAND => {
                        if let (Some((tx, _, takes)), Some(hc)) =
                            (commands.as_ref(), tritech::HeadCommand::decode(&p))
                        {
                            if *takes {
                                asked = Some((f64::from(hc.range_scale) / 10.0, hc.gain));
                            }
                            let _ = tx.send(hc);
                        }
                        Vec::new()
                    }
                    mt::SEND_DATA => {
                        if !pace.is_zero() {
                            std::thread::sleep(pace);
                        }
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let mut out = Vec::new();
                        if garbage {
                            for _ in 0..(i % 7) * 5 {
                                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                                out.push((seed >> 56) as u8 & 0x3F); // no '@' (0x40) in the garbage
                            }
                        }
                        let mut ping = pings[i % pings.len()].clone();
                        if let Some((range, gain)) = asked {
                            ping.bin_length_m = range / ping.intensities.len() as f64;
                            ping.device.range_m = Some(range);
                            ping.device.gain = Some(f64::from(gain));
                        }
                        out.extend(HeadData::from_ping(&ping, 1500.0).encode());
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

/// A read timeout, whichever kind the link reports.
fn timed_out(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock
    )
}

/// A pty master that times out reads after 10 ms, as the fakes expect.
fn pty_master(mut m: TTYPort) -> TTYPort {
    let _ = m.set_timeout(Duration::from_millis(10));
    m
}

/// The sonar end of a UDP link: answers whoever wrote last (the reader under test).
struct UdpPeer {
    sock: std::net::UdpSocket,
    peer: Option<std::net::SocketAddr>,
}

impl Read for UdpPeer {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let (n, from) = self.sock.recv_from(buf)?;
        self.peer = Some(from);
        Ok(n)
    }
}

impl Write for UdpPeer {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.peer {
            Some(p) => self.sock.send_to(buf, p),
            None => Ok(buf.len()),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Every true wall appears among `walls` within 0.10 m and 2°.
fn assert_walls(
    walls: &[sonarwall::report::json::WallLine],
    truth: &[sonarwall::source::sim::TruthWall],
    what: &str,
) {
    for t in truth {
        assert!(
            walls.iter().any(|w| (w.rho_m - t.line.rho_m).abs() <= 0.10
                && bearing_diff(w.alpha_deg, t.line.alpha_deg) <= 2.0),
            "{what}: wall {:?} not in {walls:?}",
            t.line
        );
    }
}

/// The live pipeline of `live --headless`: a serial reader on `port` feeding an engine thread.
fn pipeline(
    port: String,
    protocol: WireProtocol,
    configure: Option<sonarwall::source::live::ScanConfig>,
) -> (
    sonarwall::source::live::SerialHandle,
    sonarwall::runtime::EngineHandle,
    crossbeam_channel::Receiver<sonarwall::report::json::ExtractLine>,
    sonarwall::source::live::EventSender,
) {
    pipeline_recording(port, protocol, None, configure)
}

/// [`pipeline`], recording everything into `record` when given.
fn pipeline_recording(
    port: String,
    protocol: WireProtocol,
    record: Option<std::path::PathBuf>,
    configure: Option<sonarwall::source::live::ScanConfig>,
) -> (
    sonarwall::source::live::SerialHandle,
    sonarwall::runtime::EngineHandle,
    crossbeam_channel::Receiver<sonarwall::report::json::ExtractLine>,
    sonarwall::source::live::EventSender,
) {
    let (tx, rx) = event_channel(100_000);
    let (line_tx, line_rx) = crossbeam_channel::unbounded();
    let opts = LiveOptions {
        every: Every::Scan,
        record,
        ..Default::default()
    };
    let engine = spawn_engine(rx, Default::default(), opts, line_tx).expect("engine");
    let serial = spawn_serial(
        SerialConfig {
            port,
            baud: 115_200,
            protocol,
            configure,
            options: Default::default(),
        },
        tx.clone(),
    );
    (serial, engine, line_rx, tx)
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

    let (serial, engine, line_rx, tx) =
        pipeline(link.display().to_string(), WireProtocol::Tritech, None);
    wait_for("two revolutions of pings", 60.0, || {
        serial.status().pings >= 400
    });
    let st = serial.status();
    assert_eq!(st.state, SourceState::Streaming);
    assert!(
        st.device
            .as_deref()
            .is_some_and(|d| d.starts_with("Tritech head, node 2")),
        "{:?}",
        st.device
    );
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
    assert_walls(&last.walls, &truth, "tritech over a pty");
    // The pool's east wall (α 90°) is the front-right target for a vehicle heading north.
    let target = last.target.as_ref().expect("a target");
    assert!(
        bearing_diff(target.alpha_deg, 90.0) <= 2.0 && (target.rho_m - 7.0).abs() <= 0.10,
        "{target:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = tritech::mt_send_version();
}

/// A fake Ping360 on the master side: answers each 2601 transducer command with a device_data
/// profile at the commanded angle (from the simulated pool, rendered per angle), and general
/// requests as the real one does: device_information, protocol_version, and device_data (the
/// last profile again).
fn fake_ping360(
    mut master: impl Read + Write + Send + 'static,
    profiles: Arc<Vec<Ping>>,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<usize> {
    use sonarwall::protocol::ping::{
        AutoTransmit, Common, DeviceData, Framer as PingFramer, Transducer, id,
    };
    std::thread::spawn(move || {
        let mut f = PingFramer::new();
        let mut buf = [0u8; 512];
        let mut answered = 0;
        // Auto-transmit: (next angle, step), sweeping by itself until told otherwise.
        let mut auto: Option<(u16, u16, AutoTransmit)> = None;
        let mut last: Option<Vec<u8>> = None;
        while !stop.load(Ordering::Relaxed) {
            if let Some((angle, step, at)) = auto.as_mut() {
                let want = f64::from(*angle) * 0.9;
                if let Some(p) = profiles.iter().min_by(|a, b| {
                    bearing_diff(a.head_angle_deg, want)
                        .total_cmp(&bearing_diff(b.head_angle_deg, want))
                }) {
                    let mut p = p.clone();
                    p.head_angle_deg = want;
                    let mut d = DeviceData::from_ping(&p, 1500.0);
                    d.id = id::AUTO_DEVICE_DATA;
                    d.angle = *angle;
                    d.auto = Some(at.sweep);
                    if master.write_all(&d.encode()).is_err() {
                        return answered;
                    }
                    answered += 1;
                }
                *angle = (*angle + *step) % 400;
                std::thread::sleep(Duration::from_millis(1));
            }
            let n = match master.read(&mut buf) {
                Ok(n) => n,
                Err(e) if timed_out(&e) => continue,
                Err(_) => break,
            };
            f.push(&buf[..n]);
            while let Some(fr) = f.next_frame() {
                if let Some(Common::GeneralRequest(what)) = Common::decode(&fr) {
                    let answer = match what {
                        id::DEVICE_INFORMATION => Some(
                            Common::DeviceInformation {
                                device_type: 2,
                                revision: 1,
                                firmware: (3, 3, 8),
                            }
                            .encode(2, 0),
                        ),
                        id::PROTOCOL_VERSION => Some(Common::ProtocolVersion(1, 0, 0).encode(2, 0)),
                        id::DEVICE_DATA => last.clone(),
                        _ => Some(Common::Nack(what, "unknown request".into()).encode(2, 0)),
                    };
                    if let Some(a) = answer
                        && master.write_all(&a).is_err()
                    {
                        return answered;
                    }
                    continue;
                }
                if let Some(at) = AutoTransmit::decode(&fr) {
                    auto = Some((
                        at.sweep.start_angle,
                        u16::from(at.sweep.num_steps.max(1)),
                        at,
                    ));
                    continue;
                }
                let Some(t) = Transducer::decode(&fr) else {
                    continue;
                };
                // The profile of the simulated ping nearest the commanded angle.
                let want = f64::from(t.angle) * 0.9;
                let p = profiles.iter().min_by(|a, b| {
                    bearing_diff(a.head_angle_deg, want)
                        .total_cmp(&bearing_diff(b.head_angle_deg, want))
                });
                let Some(p) = p else { continue };
                let mut p = p.clone();
                p.head_angle_deg = want;
                let mut d = DeviceData::from_ping(&p, 1500.0);
                d.angle = t.angle;
                let bytes = d.encode();
                if master.write_all(&bytes).is_err() {
                    return answered;
                }
                last = Some(bytes);
                answered += 1;
            }
        }
        answered
    })
}

#[test]
fn a_fake_ping360_over_a_pty_is_stepped_round_and_gives_the_walls() {
    ping360_over(false, false, None);
}

#[test]
fn a_ping360_on_udp_as_behind_blueos_is_stepped_round_and_gives_the_walls() {
    ping360_over(false, true, None);
}

#[test]
fn a_ping360_on_udp_with_heading_from_a_router_endpoint_gives_the_walls_where_they_are() {
    ping360_over(false, true, Some(false));
}

#[test]
fn a_ping360_on_udp_with_heading_from_a_sending_router_gives_the_walls_where_they_are() {
    ping360_over(false, true, Some(true));
}

#[test]
fn a_fake_ping360_in_auto_transmit_gives_the_walls() {
    ping360_over(true, false, None);
}

/// A Ping360 on a pty or UDP, stepped or auto-transmitting; with `mavlink` (Some(udpin)) the
/// vehicle holds 40° and the heading comes from a fake autopilot (we listen, or we send to its
/// router endpoint), and the run is recorded: `/vehicle` must hold its roll, pitch and depth.
fn ping360_over(auto_transmit: bool, udp: bool, mavlink: Option<bool>) {
    use sonarwall::source::WireProtocol;
    use sonarwall::source::live::ScanConfig;
    use sonarwall::source::live::heading::{HeadingInput, spawn_heading};
    let heading_deg = if mavlink.is_some() { 40.0 } else { 0.0 };
    let (profiles, truth) = ping360_pool(heading_deg);
    let stop = Arc::new(AtomicBool::new(false));
    // The sonar on a pty, or on a UDP port of loopback (as BlueOS bridges a Ping360).
    let (port, head, slave) = if udp {
        let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
        sock.set_read_timeout(Some(Duration::from_millis(10)))
            .expect("timeout");
        let port = format!("udp://{}", sock.local_addr().expect("addr"));
        let peer = UdpPeer { sock, peer: None };
        (
            port,
            fake_ping360(peer, Arc::new(profiles), stop.clone()),
            None,
        )
    } else {
        let (master, slave) = TTYPort::pair().expect("pty pair");
        let port = slave.name().expect("name");
        let head = fake_ping360(pty_master(master), Arc::new(profiles), stop.clone());
        (port, head, Some(slave))
    };
    // The autopilot and its heading input first, so every ping has the vehicle's heading.
    let ap_stop = Arc::new(AtomicBool::new(false));
    let (heading_tx, heading_rx) = event_channel(100_000);
    let autopilot = mavlink.map(|udpin| {
        let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("autopilot");
        let (spec, fake) = if udpin {
            let probe = std::net::UdpSocket::bind("127.0.0.1:0").expect("probe");
            let listen = probe.local_addr().expect("addr");
            drop(probe);
            let spec = format!("mavlink:udpin:{listen}");
            (spec, Some(listen))
        } else {
            (
                format!("mavlink:udpout:{}", sock.local_addr().expect("addr")),
                None,
            )
        };
        let input = HeadingInput::parse(&spec).expect("spec");
        let handle = spawn_heading(&input, heading_tx.clone()).expect("heading");
        let fake = fake_autopilot(sock, fake, heading_deg as f32, ap_stop.clone());
        wait_for("the first heading", 10.0, || {
            handle.as_ref().is_some_and(|h| h.status().headings > 0)
        });
        (handle, fake)
    });
    let dir =
        std::env::temp_dir().join(format!("sw-p360-{}-{udp}-{mavlink:?}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let recording = dir.join("dive.mcap");
    let (serial, engine, line_rx, tx) = pipeline_recording(
        port,
        WireProtocol::Ping360,
        mavlink.is_some().then(|| recording.clone()),
        Some(ScanConfig {
            range_m: 10.0,
            bins: 600,
            gain: 0,
            step_deg: 1.8,
            sector_deg: None,
            eight_bit: true,
            auto_transmit,
            frequency_khz: 750,
            // Above the default ceiling, so that two revolutions take a second or two.
            max_pings_per_s: 400.0,
        }),
    );
    // The headings (and attitudes) join the sonar's events on their way to the engine.
    let relay_stop = Arc::new(AtomicBool::new(false));
    let relay = {
        let (tx, stop) = (tx.clone(), relay_stop.clone());
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                if let Ok(e) = heading_rx.recv_timeout(Duration::from_millis(20)) {
                    tx.send(e);
                }
            }
        })
    };
    wait_for("two revolutions", 60.0, || serial.status().pings >= 420);
    assert_eq!(
        serial.status().device.as_deref(),
        Some("Ping360 rev 1, firmware 3.3.8, protocol 1.0.0"),
        "the reader asked what the device is"
    );
    serial.stop();
    stop.store(true, Ordering::Relaxed);
    let answered = head.join().unwrap_or(0);
    assert!(answered >= 420);
    if let Some((handle, fake)) = autopilot {
        let st = handle.as_ref().map(|h| h.status()).expect("a handle");
        assert_eq!(
            st.autopilot,
            Some((1, 1)),
            "follows the autopilot's HEARTBEAT"
        );
        assert!(st.headings >= 2, "{st:?}");
        drop(handle);
        ap_stop.store(true, Ordering::Relaxed);
        let _ = fake.join();
    }
    relay_stop.store(true, Ordering::Relaxed);
    let _ = relay.join();
    drop(slave);
    drop(tx);
    engine.stop().expect("engine");
    let lines: Vec<_> = line_rx.try_iter().collect();
    let last = lines
        .iter()
        .rev()
        .find(|l| l.walls.len() >= 4)
        .expect("a line with the four walls");
    assert_walls(&last.walls, &truth, "ping360 over a pty or UDP");
    if mavlink.is_some() {
        let t = last.target.as_ref().expect("a target");
        assert_front_right_target(t, &truth, heading_deg);
        assert_recorded_attitude(&recording);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ten seconds of the pool from a Ping360 on a vehicle holding still at `heading_deg`: the
/// profiles and the pool's walls.
fn ping360_pool(heading_deg: f64) -> (Vec<Ping>, Vec<sonarwall::source::sim::TruthWall>) {
    use sonarwall::source::WireProtocol;
    let mut scene = load_scene("pool").expect("scene");
    for w in &mut scene.trajectory {
        w.heading_deg = heading_deg;
        w.ne = [0.0, 0.0];
    }
    scene.sonar.protocol = WireProtocol::Ping360;
    scene.sonar.step_deg = 1.8;
    scene.duration_s = 10.0;
    let truth = scene.truth(0.0);
    let profiles = Simulator::new(scene, EchoModel::default(), 5)
        .filter_map(|e| {
            if let Event::Ping(p) = e {
                Some(p)
            } else {
                None
            }
        })
        .collect();
    (profiles, truth)
}

/// The target is the nearest truth wall whose normal lies front-right of `heading_deg`.
fn assert_front_right_target(
    t: &sonarwall::report::json::TargetLine,
    truth: &[sonarwall::source::sim::TruthWall],
    heading_deg: f64,
) {
    let want = truth
        .iter()
        .filter(|w| {
            let rel = sonarwall::geom::wrap180(w.line.alpha_deg - heading_deg);
            (0.0..=90.0).contains(&rel)
        })
        .min_by(|a, b| a.line.rho_m.total_cmp(&b.line.rho_m))
        .expect("a wall front-right");
    assert!(
        (t.rho_m - want.line.rho_m).abs() <= 0.10
            && bearing_diff(t.alpha_deg, want.line.alpha_deg) <= 2.0,
        "target {t:?} vs {want:?}"
    );
}

/// The recording holds the vehicle's attitude and depth (the fake autopilot's), read back as
/// events.
fn assert_recorded_attitude(recording: &std::path::Path) {
    let mut rec =
        sonarwall::source::file::open(recording, None, &Default::default()).expect("open");
    let vehicles: Vec<_> = rec
        .by_ref()
        .filter_map(|e| match e {
            Ok(Event::Vehicle(v)) => Some(v),
            _ => None,
        })
        .collect();
    assert!(vehicles.len() >= 2, "{} /vehicle messages", vehicles.len());
    let v = vehicles[vehicles.len() - 1];
    assert!(
        (v.roll_deg - 3.0).abs() < 1e-3 && (v.pitch_deg + 1.5).abs() < 1e-3,
        "{v:?}"
    );
    assert_eq!(v.depth_m.map(|d| (d * 100.0).round()), Some(250.0), "{v:?}");
}

#[test]
fn a_ping360_that_answers_at_once_is_asked_no_faster_than_its_ceiling() {
    use sonarwall::source::live::ScanConfig;
    let (pings, _) = pool_pings();
    let stop = Arc::new(AtomicBool::new(false));
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
    sock.set_read_timeout(Some(Duration::from_millis(10)))
        .expect("timeout");
    let port = format!("udp://{}", sock.local_addr().expect("addr"));
    let head = fake_ping360(UdpPeer { sock, peer: None }, Arc::new(pings), stop.clone());
    let ceiling = 20.0;
    let (serial, engine, _lines, tx) = pipeline(
        port,
        WireProtocol::Ping360,
        Some(ScanConfig {
            range_m: 10.0,
            gain: 0,
            max_pings_per_s: ceiling,
            ..ScanConfig::default()
        }),
    );
    wait_for("the first ping", 30.0, || serial.status().pings > 0);
    let (n0, t0) = (serial.status().pings, Instant::now());
    std::thread::sleep(Duration::from_secs(3));
    let (n1, dt) = (serial.status().pings, t0.elapsed().as_secs_f64());
    serial.stop();
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    drop(tx);
    engine.stop().expect("engine");
    let rate = (n1 - n0) as f64 / dt;
    // The fake answers within microseconds: without the ceiling it streams thousands a second.
    assert!(
        rate <= ceiling * 1.1,
        "{rate:.1} pings/s asked of a {ceiling}/s ceiling"
    );
    assert!(
        rate >= ceiling * 0.7,
        "{rate:.1} pings/s: the ceiling is a ceiling, not a brake"
    );
}

#[test]
fn headings_over_udp_keep_the_walls_put_while_the_vehicle_turns() {
    use sonarwall::protocol::nmea::encode_hdt;
    use sonarwall::source::live::heading::{HeadingInput, spawn_heading};
    // A turning vehicle: each ping's head angle is relative to a heading that changes 20°/s,
    // sent as NMEA HDT over UDP just before the ping.
    let mut scene = load_scene("pool").expect("scene");
    scene.duration_s = 12.0;
    scene.trajectory = vec![
        sonarwall::source::sim::Waypoint {
            t_s: 0.0,
            ne: [0.0, 0.0],
            heading_deg: 0.0,
        },
        sonarwall::source::sim::Waypoint {
            t_s: 12.0,
            ne: [0.0, 0.0],
            heading_deg: 240.0,
        },
    ];
    let truth = scene.truth(0.0);
    let events: Vec<Event> = Simulator::new(scene, EchoModel::default(), 6).collect();
    let port = 20_000 + (std::process::id() % 20_000) as u16;
    let addr = format!("127.0.0.1:{port}");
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
    // The heading thread gets its own channel so the test can wait for each heading to come
    // out of it before sending the next ping: on a loaded machine a fixed sleep is not enough,
    // and the order of heading and ping is what this test is about.
    let (heading_tx, heading_rx) = event_channel(1_000);
    let _h = spawn_heading(&HeadingInput::Udp(addr.clone()), heading_tx)
        .expect("udp heading")
        .expect("a thread");
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
    let mut sent_headings = 0;
    let mut last_heading_time = sonarwall::source::live::now_s();
    for ev in events {
        match ev {
            Event::Heading(h) => {
                sock.send_to(encode_hdt(h.degrees).as_bytes(), &addr)
                    .expect("send");
                sent_headings += 1;
                match heading_rx.recv_timeout(Duration::from_secs(5)) {
                    Ok(Event::Heading(got)) => {
                        assert!(
                            (got.degrees - h.degrees).abs() < 0.05,
                            "sent {} got {}",
                            h.degrees,
                            got.degrees
                        );
                        last_heading_time = got.time_s;
                        tx.send(Event::Heading(got));
                    }
                    other => panic!("expected the heading from UDP, got {other:?}"),
                }
            }
            Event::Ping(mut p) => {
                // Stamped with the receive time of the heading just before it, so that the live
                // extrapolation (tested on its own in heading_track) cannot turn a scheduling
                // stall of this thread into a heading error.
                p.time_s = last_heading_time;
                tx.send(Event::Ping(p));
            }
            Event::Skipped(_) | Event::Vehicle(_) | Event::Nav(_) => {}
        }
    }
    drop(tx);
    engine.stop().expect("engine");
    assert!(sent_headings > 200);
    let lines: Vec<_> = line_rx.try_iter().collect();
    let last = lines.last().expect("lines");
    assert!(
        last.heading_deg > 200.0,
        "the vehicle turned: heading {}",
        last.heading_deg
    );
    assert_walls(&last.walls, &truth, "turning with UDP headings");
}

#[test]
fn the_console_follows_a_live_head() {
    use sonarwall::source::live::heading::HeadingInput;

    use sonarwall::ui::StartSource;
    let (pings, _) = pool_pings();
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let stop = Arc::new(AtomicBool::new(false));
    // 200 pings/s: ten times a real head, slow enough for the unoptimised test build.
    let head = fake_head_paced(
        pty_master(master),
        Arc::new(pings),
        Arc::new(AtomicUsize::new(0)),
        false,
        stop.clone(),
        Duration::from_millis(5),
    );
    let dir = common::temp_dir("live-console");
    let rec = dir.join("live.mcap");
    let cfg = SerialConfig {
        port: slave.name().expect("name"),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let mut h = common::console(
        StartSource::Live(Box::new(sonarwall::console::LiveStart {
            record: Some(rec.clone()),
            ..sonarwall::console::LiveStart::new(cfg, HeadingInput::None)
        })),
        1366.0,
        768.0,
    );
    let t = Instant::now();
    while h.state().session.as_ref().map(|s| s.len()).unwrap_or(0) < 300 {
        assert!(t.elapsed().as_secs() < 60, "no live pings in the console");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    let (st, dropped) = s.live_status().expect("live");
    assert_eq!(st.state, SourceState::Streaming);
    assert_eq!(dropped, 0);
    assert!(
        s.index().is_some_and(|i| i + 50 > s.len()),
        "following the newest ping"
    );
    assert!(
        !s.snapshot().walls.is_empty(),
        "the engine thread's snapshot is shown"
    );
    // Pausing hands the picture to the console's own engine at the same ping.
    let at = s.index();
    h.state_mut().command(sonarwall::console::Command::Pause);
    let s = h.state().session.as_ref().expect("session");
    assert_eq!(s.index(), at);
    assert!(!s.snapshot().walls.is_empty());
    drop(h);
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    drop(slave);
    // What the console recorded replays.
    let replayed = common::read_all(&rec).0.len();
    assert!(replayed >= 300, "{replayed} pings recorded");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_silent_port_waits_for_the_head_and_disconnects() {
    use egui_kittest::kittest::Queryable;
    use sonarwall::source::live::heading::HeadingInput;

    use sonarwall::ui::StartSource;
    // A pty whose other end never answers: a port with no head on it.
    let (_master, slave) = TTYPort::pair().expect("pty pair");
    let cfg = SerialConfig {
        port: slave.name().expect("name"),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let mut h = common::console(
        StartSource::Live(Box::new(sonarwall::console::LiveStart::new(
            cfg,
            HeadingInput::None,
        ))),
        1366.0,
        768.0,
    );
    // Past the 2 s after which a stream that had pings would be stale.
    let t = Instant::now();
    while t.elapsed() < Duration::from_millis(2600) {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        h.query_by_label_contains("no ping yet").is_some(),
        "the status says the head has not sent anything"
    );
    assert!(h.query_by_label_contains("STALE").is_none());
    assert!(h.query_by_label_contains("Reconnecting {").is_none());
    h.get_by_label("Disconnect").click();
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("the timeline is kept");
    assert!(
        s.live_status().is_none(),
        "Disconnect closes the live source"
    );
    assert!(s.info.name.contains("disconnected"), "{}", s.info.name);
    assert!(h.query_by_label("Disconnect").is_none());
}

/// A fake Tritech head behind a TCP server on loopback: serves `pings` (`pace` apart), drops
/// the client after `drop_after` scan lines, then serves the next client until `stop` (or 60 s).
fn tcp_head_that_drops(
    pings: Arc<Vec<Ping>>,
    drop_after: usize,
    pace: Duration,
) -> (
    std::net::SocketAddr,
    Arc<AtomicBool>,
    std::thread::JoinHandle<()>,
) {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("listen");
    let addr = listener.local_addr().expect("addr");
    let next = Arc::new(AtomicUsize::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            for round in 0..2 {
                let Ok((conn, _)) = listener.accept() else {
                    return;
                };
                conn.set_read_timeout(Some(Duration::from_millis(10)))
                    .expect("timeout");
                let this = Arc::new(AtomicBool::new(false));
                let head = fake_head_paced(
                    conn.try_clone().expect("clone"),
                    pings.clone(),
                    next.clone(),
                    false,
                    this.clone(),
                    pace,
                );
                let t = Instant::now();
                while !stop.load(Ordering::Relaxed)
                    && (round == 1 || next.load(Ordering::Relaxed) < drop_after)
                    && t.elapsed() < Duration::from_secs(60)
                {
                    std::thread::sleep(Duration::from_millis(5));
                }
                this.store(true, Ordering::Relaxed);
                let _ = head.join();
                let _ = conn.shutdown(std::net::Shutdown::Both);
            }
        })
    };
    (addr, stop, server)
}

#[test]
fn a_dropped_connection_leaves_source_markers_on_the_console_timeline() {
    let (pings, _) = pool_pings();
    let pings = Arc::new(pings);
    let (addr, stop, server) = tcp_head_that_drops(pings, 150, Duration::from_millis(2));
    let cfg = SerialConfig {
        port: format!("tcp://{addr}"),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let none = sonarwall::source::live::heading::HeadingInput::None;
    let start = sonarwall::console::LiveStart::new(cfg, none);
    let mut s = sonarwall::console::Session::live(&start, Default::default()).expect("live");
    let t = Instant::now();
    loop {
        s.tick(0.02);
        let reconnected = s.live_status().is_some_and(|(st, _)| st.connections >= 2);
        if reconnected && s.len() > 250 {
            break;
        }
        assert!(t.elapsed() < Duration::from_secs(60), "no reconnect");
        std::thread::sleep(Duration::from_millis(5));
    }
    stop.store(true, Ordering::Relaxed);
    let marks: Vec<String> = s
        .markers()
        .into_iter()
        .filter(|m| m.kind == sonarwall::console::markers::MarkerKind::Source)
        .map(|m| m.text)
        .collect();
    drop(s);
    let _ = server.join();
    assert!(
        marks.iter().any(|m| m.contains("reconnecting")),
        "a marker where the link dropped: {marks:?}"
    );
    assert!(
        marks.iter().any(|m| m.contains("streaming")),
        "and one where pings came back: {marks:?}"
    );
}

#[test]
fn a_tritech_head_behind_a_tcp_server_survives_a_dropped_connection() {
    let (pings, truth) = pool_pings();
    let pings = Arc::new(pings);
    // The serial server: serves the head, drops the client after 300 scan lines, serves again.
    let (addr, stop, server) = tcp_head_that_drops(pings.clone(), 300, Duration::ZERO);
    let (serial, engine, line_rx, tx) =
        pipeline(format!("tcp://{addr}"), WireProtocol::Tritech, None);
    wait_for("pings after the reconnect", 60.0, || {
        let st = serial.status();
        st.connections >= 2 && st.pings >= 700
    });
    let st = serial.status();
    serial.stop();
    stop.store(true, Ordering::Relaxed);
    let _ = server.join();
    drop(tx);
    engine.stop().expect("engine");
    assert!(st.connections >= 2, "{st:?}");
    assert_eq!(st.decode.checksum_errors, 0);
    assert_eq!(st.state, SourceState::Streaming);
    assert!(
        st.last_error.is_none(),
        "a stale error outlived the reconnect: {st:?}"
    );
    let lines: Vec<_> = line_rx.try_iter().collect();
    let last = lines
        .iter()
        .rev()
        .find(|l| l.walls.len() >= 4)
        .expect("a line with the four walls");
    assert_walls(&last.walls, &truth, "tritech over TCP");
}

/// A fake ArduSub on loopback: HEARTBEAT as an autopilot, then ATTITUDE with `yaw_deg` every
/// 20 ms, to `to` (udpout side) or, when `to` is None, to whoever sent it a HEARTBEAT first
/// (a BlueOS router udpin endpoint).
fn fake_autopilot(
    sock: std::net::UdpSocket,
    to: Option<std::net::SocketAddr>,
    yaw_deg: f32,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    use mavlink::dialects::ardupilotmega::{ATTITUDE_DATA, MavMessage, VFR_HUD_DATA};
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(20)));
        let mut client = to;
        let mut buf = [0u8; 512];
        let mut seq = 0u8;
        while !stop.load(Ordering::Relaxed) {
            if let Ok((n, from)) = sock.recv_from(&mut buf) {
                // Our client's HEARTBEAT, checked with the crate's own parser.
                let mut r = mavlink::MavlinkReader::new(&buf[..n]);
                if let Ok((_, MavMessage::HEARTBEAT(_))) = r.read_any_message::<MavMessage>() {
                    client.get_or_insert(from);
                }
            }
            let Some(c) = client else { continue };
            let att = MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: yaw_deg.to_radians(),
                roll: 3f32.to_radians(),
                pitch: (-1.5f32).to_radians(),
                ..Default::default()
            });
            // ArduSub's VFR_HUD: heading in whole degrees, altitude = minus the depth.
            let hud = MavMessage::VFR_HUD(VFR_HUD_DATA {
                heading: yaw_deg.rem_euclid(360.0).round() as i16,
                alt: -2.5,
                ..Default::default()
            });
            let out = sonarwall::perf::fake_heads::ardusub_datagram(seq, &[att, hud]);
            seq = seq.wrapping_add(1);
            let _ = sock.send_to(&out, c);
        }
    })
}

#[test]
fn mavlink_headings_arrive_from_a_router_endpoint_and_from_a_sending_router() {
    use sonarwall::source::live::heading::{HeadingInput, spawn_heading};
    // udpout: we send HEARTBEATs to the router's endpoint, which streams back.
    let router = std::net::UdpSocket::bind("127.0.0.1:0").expect("router");
    let addr = router.local_addr().expect("addr");
    let stop = Arc::new(AtomicBool::new(false));
    let fake = fake_autopilot(router, None, -30.0, stop.clone());
    let (tx, rx) = event_channel(1000);
    let input = HeadingInput::parse(&format!("mavlink:udpout:{addr}")).expect("spec");
    let handle = spawn_heading(&input, tx).expect("spawn");
    let first = rx.recv_timeout(Duration::from_secs(5)).expect("a heading");
    let Event::Heading(h) = first else {
        panic!("{first:?}")
    };
    assert!((h.degrees - 330.0).abs() < 1e-3, "{h:?}");
    drop(handle);
    stop.store(true, Ordering::Relaxed);
    let _ = fake.join();

    // udpin: we listen; the router sends to us.
    let probe = std::net::UdpSocket::bind("127.0.0.1:0").expect("probe");
    let listen = probe.local_addr().expect("addr");
    drop(probe);
    let (tx, rx) = event_channel(1000);
    let input = HeadingInput::parse(&format!("mavlink:udpin:{listen}")).expect("spec");
    let handle = spawn_heading(&input, tx).expect("spawn");
    let stop = Arc::new(AtomicBool::new(false));
    let sender = std::net::UdpSocket::bind("127.0.0.1:0").expect("sender");
    let fake = fake_autopilot(sender, Some(listen), 95.5, stop.clone());
    let first = rx.recv_timeout(Duration::from_secs(5)).expect("a heading");
    let Event::Heading(h) = first else {
        panic!("{first:?}")
    };
    assert!((h.degrees - 95.5).abs() < 1e-3, "{h:?}");
    drop(handle);
    stop.store(true, Ordering::Relaxed);
    let _ = fake.join();
}

#[test]
fn obstacle_distance_reaches_the_autopilot_with_the_room_s_distances() {
    use mavlink::dialects::ardupilotmega::MavMessage;
    use sonarwall::engine::{Engine, Params};
    use sonarwall::runtime::Controller;
    // A known room: the simulated pool, one revolution, extracted.
    let mut engine = Engine::new(Params::default()).expect("engine");
    sonarwall::perf::feed(&mut engine, &sonarwall::perf::scan_pings(200, 500));
    let snap = engine.snapshot().clone();
    assert_eq!(snap.walls.len(), 4);
    // Sent over loopback as the autopilot would receive it.
    let ap = std::net::UdpSocket::bind("127.0.0.1:0").expect("autopilot");
    ap.set_read_timeout(Some(Duration::from_secs(2)))
        .expect("timeout");
    let mut c = Controller::open(&format!(
        "mavlink:udpout:{}",
        ap.local_addr().expect("addr")
    ))
    .expect("controller");
    c.send(&snap, &[]).expect("sent");
    let mut buf = [0u8; 512];
    let n = ap.recv(&mut buf).expect("a datagram");
    let mut r = mavlink::MavlinkReader::new(&buf[..n]);
    let (h, msg) = r
        .read_any_message::<MavMessage>()
        .expect("CRC and length right");
    assert_eq!((h.system_id, h.component_id), (255, 191));
    let MavMessage::OBSTACLE_DISTANCE(od) = msg else {
        panic!("{msg:?}")
    };
    assert_eq!((od.increment, od.min_distance), (5, 30));
    // Along each wall's normal the distance is its ρ: the sector nearest α − heading.
    for w in &snap.walls {
        let rel = (w.line.alpha_deg - snap.heading_deg).rem_euclid(360.0);
        let k = ((rel / 5.0).round() as usize) % 72;
        let d = f64::from(od.distances[k]) / 100.0;
        let want = w.line.rho_m / ((rel - k as f64 * 5.0).to_radians().cos());
        assert!(
            (d - want).abs() < 0.03,
            "wall {}: sector {k} reads {d} m, ρ path {want} m",
            w.id
        );
    }
    // Every direction meets a wall in a closed room.
    assert!(
        od.distances
            .iter()
            .all(|&d| d >= 30 && d <= od.max_distance),
        "{:?}",
        od.distances
    );
}

#[test]
fn headless_live_reports_states_in_words_and_the_dropped_count() {
    use sonarwall::source::live::heading::HeadingInput;
    let (_master, slave) = TTYPort::pair().expect("pty pair");
    let pipeline = sonarwall::runtime::live::start(sonarwall::runtime::LiveConfig {
        serial: SerialConfig {
            port: slave.name().expect("name"),
            baud: 115_200,
            protocol: WireProtocol::Tritech,
            configure: None,
            options: Default::default(),
        },
        heading: HeadingInput::None,
        dvl: None,
        params: Default::default(),
        every: Every::Scan,
        controller: None,
        serve: None,
        serve_control: false,
        record: None,
        forward: false,
        drive: None,
    })
    .expect("start");
    let (mut out, mut log) = (Vec::new(), Vec::new());
    sonarwall::runtime::headless::run(pipeline, Some(0.5), &mut out, &mut log).expect("run");
    let log = String::from_utf8(log).expect("text");
    assert!(log.contains("events dropped 0"), "{log}");
    assert!(
        log.lines()
            .any(|l| l == "sonarwall: connecting" || l == "sonarwall: streaming"),
        "{log}"
    );
    assert!(!log.contains('{'), "no debug text: {log}");
}

#[test]
fn the_console_discovers_a_ping360_and_follows_one_on_udp_with_mavlink_heading() {
    use egui_kittest::kittest::Queryable;
    use sonarwall::source::live::heading_status::HeadingState;

    use sonarwall::ui::StartSource;
    // Discovery answered by a loopback fake (never a broadcast on these machines).
    let responder = std::net::UdpSocket::bind("127.0.0.1:0").expect("responder");
    let responder_addr = responder.local_addr().expect("addr");
    let answered = common::discovery_responder(responder);
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.run_steps(5);
    h.state_mut().source_bar.discover_addr = responder_addr.to_string();
    h.get_by_label("Discover").click();
    h.run_steps(2);
    h.get_by_label("Send").click();
    let t = Instant::now();
    while h.state().source_bar.found.is_empty() {
        assert!(t.elapsed().as_secs() < 10, "no discovery reply");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(answered.join().unwrap_or(false));
    assert_eq!(
        h.state().source_bar.found[0].source(),
        "udp://127.0.0.1:12345"
    );
    h.get_by_label("use udp://127.0.0.1:12345").click();
    h.run_steps(2);
    assert_eq!(h.state().source_bar.port, "udp://127.0.0.1:12345");

    // A Ping360 on another loopback port, typed; heading from a fake autopilot's endpoint.
    let mut scene = load_scene("pool").expect("scene");
    for w in &mut scene.trajectory {
        w.heading_deg = 40.0;
        w.ne = [0.0, 0.0];
    }
    scene.sonar.protocol = WireProtocol::Ping360;
    scene.sonar.step_deg = 1.8;
    scene.duration_s = 10.0;
    let truth = scene.truth(0.0);
    let profiles: Vec<Ping> = Simulator::new(scene, EchoModel::default(), 5)
        .filter_map(|e| match e {
            Event::Ping(p) => Some(p),
            _ => None,
        })
        .collect();
    let stop = Arc::new(AtomicBool::new(false));
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("sonar");
    sock.set_read_timeout(Some(Duration::from_millis(10)))
        .expect("timeout");
    let sonar = format!("udp://{}", sock.local_addr().expect("addr"));
    let head = fake_ping360(
        UdpPeer { sock, peer: None },
        Arc::new(profiles),
        stop.clone(),
    );
    let router = std::net::UdpSocket::bind("127.0.0.1:0").expect("router");
    let heading = format!("mavlink:udpout:{}", router.local_addr().expect("addr"));
    let ap = fake_autopilot(router, None, 40.0, stop.clone());
    h.state_mut().source_bar.port = sonar;
    h.state_mut().source_bar.heading = heading;
    h.run_steps(2);
    h.get_by_label("protocol").click();
    h.run_steps(2);
    h.get_by_label("ping360").click();
    h.run_steps(2);
    h.get_by_label("Connect").click();
    // Until every true wall is shown where it is in the world (on a loaded machine the first
    // revolutions may still hold looks from before the first heading arrived).
    let all_walls = |s: &sonarwall::console::Session| {
        truth.iter().all(|t| {
            s.snapshot().walls.iter().any(|w| {
                (w.line.rho_m - t.line.rho_m).abs() <= 0.10
                    && bearing_diff(w.line.alpha_deg, t.line.alpha_deg) <= 2.0
            })
        })
    };
    let t = Instant::now();
    while !h
        .state()
        .session
        .as_ref()
        .is_some_and(|s| s.len() >= 450 && all_walls(s))
    {
        if t.elapsed().as_secs() > 90 {
            break;
        }
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    assert!(s.len() >= 450, "{} live pings in the console", s.len());
    let hs = s.heading_status().expect("a heading input");
    assert_eq!(
        hs.state(sonarwall::source::live::now_s()),
        HeadingState::Streaming
    );
    assert_eq!(hs.autopilot, Some((1, 1)));
    // Every wall where it is in the world: the heading came through.
    for t in &truth {
        assert!(
            s.snapshot()
                .walls
                .iter()
                .any(|w| (w.line.rho_m - t.line.rho_m).abs() <= 0.10
                    && bearing_diff(w.line.alpha_deg, t.line.alpha_deg) <= 2.0),
            "wall {:?} not in {:?}",
            t.line,
            s.snapshot().walls
        );
    }
    assert!(
        h.query_by_label_contains("heading mavlink:udpout")
            .is_some(),
        "the status bar names the heading input and its state"
    );
    drop(h);
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    let _ = ap.join();
}

#[test]
fn the_console_changes_the_range_of_a_live_head() {
    use egui_kittest::kittest::{NodeT, Queryable};
    use sonarwall::source::live::heading::HeadingInput;

    use sonarwall::ui::{ConsoleApp, StartSource};
    let (pings, _) = pool_pings();
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let stop = Arc::new(AtomicBool::new(false));
    let (cmd_tx, cmd_rx) = crossbeam_channel::unbounded();
    // The head's own settings: 20 m, gain 60, until a command arrives.
    let head = fake_head_with(
        pty_master(master),
        Arc::new(pings),
        Arc::new(AtomicUsize::new(0)),
        false,
        stop.clone(),
        Duration::from_millis(5),
        Some((cmd_tx, (20.0, 60), true)),
    );
    let cfg = SerialConfig {
        port: slave.name().expect("name"),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None, // the head keeps its own settings (20 m) until the operator picks one
        options: Default::default(),
    };
    let mut h = common::console(
        StartSource::Live(Box::new(sonarwall::console::LiveStart::new(
            cfg,
            HeadingInput::None,
        ))),
        1366.0,
        768.0,
    );
    let newest_range = |h: &egui_kittest::Harness<'static, ConsoleApp>| {
        h.state()
            .session
            .as_ref()
            .and_then(|s| s.head_reports())
            .and_then(|d| d.range_m)
    };
    wait_for("pings at the head's own range", 30.0, || {
        h.run_steps(1);
        newest_range(&h).is_some_and(|r| (r - 20.0).abs() < 0.5)
    });
    h.run_steps(2);
    // The controls start from what the head reports.
    let control = format!("{:?}", h.get_by_label("range").accesskit_node());
    assert!(
        control.contains("20 m"),
        "the range control reads 20 m: {control}"
    );
    assert!(cmd_rx.try_recv().is_err(), "nothing configured yet");
    assert!(
        h.query_by_label_contains("head reports: range 20 m")
            .is_some()
    );
    // The operator picks 10 m in the sonar panel.
    h.get_by_label("range").click();
    h.run_steps(2);
    h.get_by_label("10 m").click();
    h.run_steps(2);
    let hc = cmd_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the head received an mtHeadCommand");
    assert_eq!(hc.range_scale, 100, "10 m");
    wait_for("pings at the new range", 30.0, || {
        h.run_steps(1);
        newest_range(&h).is_some_and(|r| (r - 10.0).abs() < 0.2)
    });
    // The sweep follows: its image now spans the head's new range.
    let image_range = h
        .state_mut()
        .session
        .as_mut()
        .expect("session")
        .image_mut()
        .range_m;
    assert!((image_range - 10.0).abs() < 0.2, "{image_range} m");
    assert!(
        h.query_by_label_contains("head reports: range 10 m")
            .is_some()
    );
    assert!(h.query_by_label_contains("not taken").is_none());
    drop(h);
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
}

#[test]
fn the_sonar_panel_starts_from_the_head_s_settings_and_flags_one_it_did_not_take() {
    use egui_kittest::kittest::{NodeT, Queryable};
    use sonarwall::source::live::heading::HeadingInput;
    use sonarwall::ui::StartSource;
    let (pings, _) = pool_pings();
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let stop = Arc::new(AtomicBool::new(false));
    let (cmd_tx, cmd_rx) = crossbeam_channel::unbounded();
    // A head at 12 m, gain 58, that does not take commands.
    let head = fake_head_with(
        pty_master(master),
        Arc::new(pings),
        Arc::new(AtomicUsize::new(0)),
        false,
        stop.clone(),
        Duration::from_millis(5),
        Some((cmd_tx, (12.0, 58), false)),
    );
    let cfg = SerialConfig {
        port: slave.name().expect("name"),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let mut h = common::console(
        StartSource::Live(Box::new(sonarwall::console::LiveStart::new(
            cfg,
            HeadingInput::None,
        ))),
        1366.0,
        1000.0,
    );
    wait_for("pings from the head", 30.0, || {
        h.run_steps(1);
        h.state()
            .session
            .as_ref()
            .and_then(|s| s.head_reports())
            .is_some_and(|d| d.range_m.is_some())
    });
    h.run_steps(2);
    let shown = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.head_state())
        .expect("a live head")
        .shown;
    assert_eq!(
        (shown.range_m, shown.gain),
        (12.0, 58),
        "the head's own settings"
    );
    let control = format!("{:?}", h.get_by_label("range").accesskit_node());
    assert!(
        control.contains("12 m"),
        "the range control reads 12 m: {control}"
    );
    assert!(
        h.query_by_label_contains("head reports: range 12 m")
            .is_some()
    );
    // The operator asks for 10 m; the head keeps 12 m.
    h.get_by_label("range").click();
    h.run_steps(2);
    h.get_by_label("10 m").click();
    h.run_steps(2);
    let hc = cmd_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the head received an mtHeadCommand");
    assert_eq!(
        (hc.range_scale, hc.gain),
        (100, 58),
        "10 m at the head's own gain"
    );
    wait_for("the refusal flagged", 30.0, || {
        h.run_steps(1);
        h.query_by_label_contains("not taken: range 10 m (the head reports 12 m)")
            .is_some()
    });
    // Sent again on request.
    h.get_by_label("Send again").click();
    h.run_steps(2);
    let again = cmd_rx
        .recv_timeout(Duration::from_secs(10))
        .expect("sent again");
    assert_eq!(again.range_scale, 100);
    drop(h);
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
}

#[test]
fn two_heading_talkers_on_one_port_give_one_talker_s_headings_and_the_other_is_reported() {
    use sonarwall::protocol::nmea::checksum;
    use sonarwall::source::heading_track::HeadingTrack;
    use sonarwall::source::live::heading::{HeadingInput, spawn_heading};
    let port = 20_000 + (std::process::id() % 20_000) as u16 + 7;
    let addr = format!("127.0.0.1:{port}");
    let (tx, rx) = event_channel(10_000);
    let h = spawn_heading(&HeadingInput::Udp(addr.clone()), tx)
        .expect("udp heading")
        .expect("a thread");
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
    let line = |body: &str| format!("${body}*{:02X}\r\n", checksum(body));
    // A compass and a gyro every 100 ms, 0.1 ms apart, and an absurd line now and then.
    for k in 0..20 {
        sock.send_to(line("HCHDT,10.0,T").as_bytes(), &addr)
            .expect("send");
        std::thread::sleep(Duration::from_micros(100));
        sock.send_to(line("HEHDT,12.0,T").as_bytes(), &addr)
            .expect("send");
        if k % 5 == 0 {
            sock.send_to(line("HCHDT,999999,T").as_bytes(), &addr)
                .expect("send");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let t = Instant::now();
    let mut got = Vec::new();
    while t.elapsed() < Duration::from_secs(5) && got.len() < 20 {
        if let Ok(Event::Heading(x)) = rx.recv_timeout(Duration::from_millis(100)) {
            got.push(x);
        }
    }
    assert_eq!(got.len(), 20, "one heading per compass line: {got:?}");
    assert!(got.iter().all(|x| x.degrees == 10.0), "{got:?}");
    let status = h.status();
    assert_eq!(status.talker.as_deref(), Some("HCHDT"));
    assert_eq!(status.other_talkers, 20);
    assert!(
        status
            .describe(status.last_heading_s.unwrap_or(0.0))
            .contains("20 from other talkers ignored")
    );
    // Paired with pings between the readings (extrapolated as live), every heading is 10°.
    let mut track = HeadingTrack::default();
    track.extrapolate = true;
    for x in &got {
        track.update(*x);
    }
    let last = got.last().map_or(0.0, |x| x.time_s);
    for dt in [0.0, 0.01, 0.05, 0.2] {
        let p = track.at(last + dt);
        assert!((p - 10.0).abs() < 1e-9, "{p}");
    }
    drop(h);
}

#[test]
fn a_silent_head_reads_stalled_without_an_old_open_error() {
    // The port appears only after a first failed open (a USB adapter plugged in late); the head
    // behind it says nothing.
    let dir = common::temp_dir("stalled-error");
    let link = dir.join("ttyLATE");
    let (_master, slave) = TTYPort::pair().expect("pty pair");
    let cfg = SerialConfig {
        port: link.display().to_string(),
        baud: 115_200,
        protocol: WireProtocol::Tritech,
        configure: None,
        options: Default::default(),
    };
    let (tx, _rx) = event_channel(1000);
    let h = spawn_serial(cfg, tx);
    wait_for("the first open to fail", 10.0, || {
        h.status().last_error.is_some()
    });
    std::os::unix::fs::symlink(slave.name().expect("name"), &link).expect("link");
    wait_for("a stalled head", 20.0, || {
        matches!(h.status().state, SourceState::Stalled)
    });
    let s = h.status();
    assert_eq!(
        s.last_error, None,
        "the old open error is history: {:?}",
        s.last_error
    );
    drop(h);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_device_data_datagrams_are_counted_as_bad_messages_live_and_never_become_pings() {
    use sonarwall::protocol::ping::DeviceData;
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
    sock.set_read_timeout(Some(Duration::from_millis(10)))
        .expect("timeout");
    let port = format!("udp://{}", sock.local_addr().expect("addr"));
    let stop = Arc::new(AtomicBool::new(false));
    // A head that answers the reader's first datagram with 50 rounds of one valid profile and
    // three that cannot be one: an angle past 400 gradians, no sample period, a sample count
    // that is not the data's.
    let head = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 2048];
            let mut peer = None;
            let ping = Ping {
                time_s: 1.0,
                head_angle_deg: 90.0,
                bin_length_m: 0.01,
                intensities: vec![40; 200],
                device: Default::default(),
            };
            let valid = DeviceData::from_ping(&ping, 1500.0);
            let mut sent = 0usize;
            let mut k = 0u16;
            // Until stopped: the socket stays open (a closed one refuses the reader's writes).
            while !stop.load(Ordering::Relaxed) {
                if let Ok((_, from)) = sock.recv_from(&mut buf) {
                    peer = Some(from);
                }
                let Some(peer) = peer.filter(|_| k < 50) else {
                    continue;
                };
                let mut good = valid.clone();
                good.angle = k * 8 % 400;
                let mut far = valid.clone();
                far.angle = 401 + k;
                let mut no_period = valid.clone();
                no_period.sample_period = 0;
                let mut miscounted = valid.clone();
                miscounted.number_of_samples = 199;
                // One datagram with the four: lost or taken whole.
                let datagram: Vec<u8> = [good, far, no_period, miscounted]
                    .iter()
                    .flat_map(|d| d.encode())
                    .collect();
                if sock.send_to(&datagram, peer).is_ok() {
                    sent += 1;
                }
                k += 1;
                std::thread::sleep(Duration::from_millis(2));
            }
            sent
        })
    };
    let (tx, rx) = event_channel(100_000);
    let serial = spawn_serial(
        SerialConfig {
            port,
            baud: 115_200,
            protocol: WireProtocol::Ping360,
            configure: None,
            options: Default::default(),
        },
        tx,
    );
    // Until every datagram is in, or the head has been silent for a second (one was lost).
    let t = Instant::now();
    let mut last = (0, Instant::now());
    loop {
        let frames = serial.status().decode.frames;
        if frames != last.0 {
            last = (frames, Instant::now());
        }
        if frames >= 200 || (frames > 0 && last.1.elapsed() > Duration::from_secs(1)) {
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "timed out waiting for the head's datagrams: {:?}",
            serial.status()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let st = serial.status();
    serial.stop();
    stop.store(true, Ordering::Relaxed);
    assert_eq!(head.join().unwrap_or(0), 50);
    let pings = rx
        .try_iter()
        .filter(|e| matches!(e, Event::Ping(_)))
        .count() as u64;
    assert!(st.pings >= 40, "most datagrams arrive on loopback: {st:?}");
    assert_eq!(
        st.decode.bad_messages,
        3 * st.pings,
        "each datagram's three invalid profiles are counted: {st:?}"
    );
    assert_eq!(pings, st.pings, "only the valid profiles reach the engine");
}
