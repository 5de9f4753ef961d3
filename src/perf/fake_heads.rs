//! Fakes for the latency benchmark and the tests: a Tritech head on a pseudo-terminal and a
//! Ping360 on a UDP port of loopback (as BlueOS bridges one), each answering the reader's
//! requests with the pings of a simulated scan and reporting when (Unix s) each answer left;
//! an ArduSub's datagrams.

use std::io::{Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::Sender;
use serialport::{SerialPort, TTYPort};

use crate::protocol::ping::{DeviceData, Framer as PingFramer, Transducer};
use crate::protocol::tritech::{Framer, HeadData, VersionData, mt};
use crate::source::Ping;
use crate::source::wire::{Ping360Ping, TritechPing};

/// A Tritech head on the master side of a pty: answers mtSendVersion and, after `delay`, each
/// mtSendData with the next ping; sends the instant each ping's last byte was written.
pub fn tritech_on_pty(
    mut master: TTYPort,
    pings: Vec<Ping>,
    delay: Duration,
    sent: Sender<f64>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let _ = master.set_timeout(Duration::from_millis(5));
        let mut f = Framer::new();
        let mut buf = [0u8; 256];
        let mut i = 0usize;
        while !stop.load(Ordering::Relaxed) {
            let Ok(k) = master.read(&mut buf) else {
                continue;
            };
            f.push(&buf[..k]);
            while let Some(p) = f.next_packet() {
                let reply = match p.msg_type() {
                    mt::SEND_VERSION => VersionData {
                        software: 1,
                        info_bits: 0,
                        serial: 1,
                        program_length: 0,
                        checksum: 0,
                        node_id: 2,
                    }
                    .encode(),
                    mt::SEND_DATA => {
                        if !delay.is_zero() {
                            std::thread::sleep(delay);
                        }
                        let ping = &pings[i % pings.len()];
                        i += 1;
                        HeadData::from_ping(ping, 1500.0).encode()
                    }
                    _ => continue,
                };
                // Stamped before the last byte goes out (see `ping360_on_udp`).
                let (body, last) = reply.split_at(reply.len().saturating_sub(1));
                if master.write_all(body).and_then(|_| master.flush()).is_err() {
                    return;
                }
                let at = crate::source::live::now_s();
                if master.write_all(last).and_then(|_| master.flush()).is_err() {
                    return;
                }
                if p.msg_type() == mt::SEND_DATA {
                    let _ = sent.send(at);
                }
            }
        }
    })
}

/// A Ping360 on a loopback UDP socket: answers each 2601 transducer command, after `delay`,
/// with the ping of the scan nearest the commanded angle in one device_data datagram, to the
/// peer that asked; sends the instant each datagram left.
pub fn ping360_on_udp(
    sock: UdpSocket,
    pings: Vec<Ping>,
    delay: Duration,
    sent: Sender<f64>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(5)));
        let mut f = PingFramer::new();
        let mut buf = [0u8; 2048];
        while !stop.load(Ordering::Relaxed) {
            let Ok((k, peer)) = sock.recv_from(&mut buf) else {
                continue;
            };
            f.push(&buf[..k]);
            while let Some(fr) = f.next_frame() {
                let Some(t) = Transducer::decode(&fr) else {
                    continue;
                };
                if !delay.is_zero() {
                    std::thread::sleep(delay);
                }
                // Stamped before the send: the reader may stamp the datagram's arrival before
                // `send_to` returns here, and a later stamp would pair it with the previous one.
                let at = crate::source::live::now_s();
                if !answer(&sock, peer, &pings, t.angle) {
                    return;
                }
                let _ = sent.send(at);
            }
        }
    })
}

/// One device_data for the commanded `angle` (gradians) to `peer`; false when the socket failed.
fn answer(sock: &UdpSocket, peer: SocketAddr, pings: &[Ping], angle: u16) -> bool {
    let want = f64::from(angle) * 0.9;
    let nearest = pings.iter().min_by(|a, b| {
        crate::geom::bearing_diff(a.head_angle_deg, want)
            .total_cmp(&crate::geom::bearing_diff(b.head_angle_deg, want))
    });
    let Some(p) = nearest else { return true };
    let mut p = p.clone();
    p.head_angle_deg = want;
    let mut d = DeviceData::from_ping(&p, 1500.0);
    d.angle = angle;
    sock.send_to(&d.encode(), peer).is_ok()
}

/// One datagram of a fake ArduSub (system 1, component 1): its HEARTBEAT (a submarine, the
/// ArduPilot autopilot, active) followed by `messages`, MAVLink 2 with sequence `seq`. The
/// tests' autopilots (a heading and attitude source, a position source) send these.
pub fn ardusub_datagram(
    seq: u8,
    messages: &[mavlink::dialects::ardupilotmega::MavMessage],
) -> Vec<u8> {
    use mavlink::dialects::ardupilotmega::{
        HEARTBEAT_DATA, MavAutopilot, MavMessage, MavModeFlag, MavState, MavType,
    };
    let h = mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: seq,
    };
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let mut out = Vec::new();
    for m in std::iter::once(&hb).chain(messages) {
        let _ = mavlink::write_v2_msg(&mut out, h, m);
    }
    out
}
