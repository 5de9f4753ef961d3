//! Live latency: from the last byte of a scan line on a pseudo-terminal to the controller's UDP
//! datagram, through the real serial reader, engine thread and controller output.

use crate::source::wire::TritechPing;
use std::io::{Read, Write};
use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};

use crate::protocol::tritech::{Framer, HeadData, VersionData, mt};
use crate::report::extract::Every;
use crate::runtime::{LiveOptions, spawn_engine};
use crate::source::WireProtocol;
use crate::source::live::{SerialConfig, event_channel, spawn_serial};

/// Latency figures.
#[derive(Debug, Clone, Copy)]
pub struct LatencyReport {
    /// Pings measured.
    pub pings: usize,
    /// Median (ms).
    pub p50_ms: f64,
    /// 99th percentile (ms).
    pub p99_ms: f64,
    /// Pings per second sustained over the run.
    pub pings_per_s: f64,
}

/// Runs `n` pings through a fake head on a pty and measures byte-to-datagram latency. The head
/// answers each mtSendData after `interval` (so the pipeline is not queueing: a real head sends at
/// most ~21 pings/s of 500 bins at 115200 baud); with a zero interval it answers at once and the
/// figure that matters is the sustained rate.
pub fn measure_latency(n: usize, interval: Duration) -> Result<LatencyReport, String> {
    let pings = super::scan_pings(200, 500);
    let (mut master, slave) = TTYPort::pair().map_err(|e| e.to_string())?;
    let port = slave.name().ok_or("pty without a name")?;
    let rx_sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    rx_sock
        .set_read_timeout(Some(Duration::from_secs(2)))
        .map_err(|e| e.to_string())?;
    let ctrl = format!("udp://{}", rx_sock.local_addr().map_err(|e| e.to_string())?);
    let (tx, rx) = event_channel(10_000);
    let (line_tx, _line_rx) = crossbeam_channel::unbounded();
    let engine = spawn_engine(
        rx,
        Default::default(),
        LiveOptions {
            every: Every::Scan,
            controller: Some(ctrl),
            record: None,
            forward: None,
        },
        line_tx,
    )?;
    let serial = spawn_serial(
        SerialConfig {
            port,
            baud: 115_200,
            protocol: WireProtocol::Tritech,
            configure: None,
            options: Default::default(),
        },
        tx,
    );
    let stop = Arc::new(AtomicBool::new(false));
    let (sent_tx, sent_rx) = crossbeam_channel::unbounded::<Instant>();
    let s2 = stop.clone();
    let head = std::thread::spawn(move || {
        let _ = master.set_timeout(Duration::from_millis(5));
        let mut f = Framer::new();
        let mut buf = [0u8; 256];
        let mut i = 0usize;
        while !s2.load(Ordering::Relaxed) {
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
                        if !interval.is_zero() {
                            std::thread::sleep(interval);
                        }
                        let (ping, _) = &pings[i % pings.len()];
                        i += 1;
                        HeadData::from_ping(ping, 1500.0).encode()
                    }
                    _ => continue,
                };
                if master
                    .write_all(&reply)
                    .and_then(|_| master.flush())
                    .is_err()
                {
                    return;
                }
                if p.msg_type() == mt::SEND_DATA {
                    let _ = sent_tx.send(Instant::now());
                }
            }
        }
    });
    let mut lat = Vec::with_capacity(n);
    let mut buf = [0u8; 2048];
    let start = Instant::now();
    while lat.len() < n {
        if rx_sock.recv(&mut buf).is_err() {
            break;
        }
        let now = Instant::now();
        if let Ok(sent) = sent_rx.try_recv() {
            lat.push((now - sent).as_secs_f64() * 1e3);
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    serial.stop();
    let _ = head.join();
    drop(slave);
    engine.stop()?;
    if lat.is_empty() {
        return Err("no datagrams arrived".into());
    }
    let count = lat.len();
    lat.sort_by(f64::total_cmp);
    let q = |p: f64| lat[((count as f64 - 1.0) * p).round() as usize];
    Ok(LatencyReport {
        pings: count,
        p50_ms: q(0.5),
        p99_ms: q(0.99),
        pings_per_s: count as f64 / elapsed,
    })
}
