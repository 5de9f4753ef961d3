//! Live latency: from the last byte (pty) or datagram (UDP) of a ping to the controller's UDP
//! datagram, through the real reader, engine thread and controller output.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::{SerialPort, TTYPort};

use super::fake_heads::{ping360_on_udp, tritech_on_pty};
use crate::report::extract::Every;
use crate::runtime::{LiveOptions, spawn_engine};
use crate::source::WireProtocol;
use crate::source::live::{ScanConfig, SerialConfig, event_channel, now_s, spawn_serial};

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

/// The link the fake head sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatencyLink {
    /// A Tritech head on a pseudo-terminal (the serial path).
    Pty,
    /// A Ping360 on a loopback UDP port (the BlueOS path), stepped by 2601 transducer commands.
    Udp,
}

impl LatencyLink {
    /// What the figure measures, for the report.
    pub fn describe(self) -> &'static str {
        match self {
            LatencyLink::Pty => "Tritech on a pty, last byte",
            LatencyLink::Udp => "Ping360 on UDP, last datagram",
        }
    }
}

/// Runs `n` pings through a fake head on `link` and measures the time from the head's answer
/// to the controller's datagram. The head answers each request after `interval` (so the
/// pipeline is not queueing: a real head sends at most ~21 pings/s of 500 bins at 115200 baud);
/// with a zero interval it answers at once and the figure that matters is the sustained rate.
pub fn measure_latency(
    n: usize,
    interval: Duration,
    link: LatencyLink,
    with_viewer: bool,
) -> Result<LatencyReport, String> {
    let pings: Vec<_> = super::scan_pings(200, 500)
        .into_iter()
        .map(|(p, _)| p)
        .collect();
    let rx_sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
    rx_sock
        .set_read_timeout(Some(Duration::from_secs(2)))
        .map_err(|e| e.to_string())?;
    let ctrl = format!("udp://{}", rx_sock.local_addr().map_err(|e| e.to_string())?);
    let stop = Arc::new(AtomicBool::new(false));
    let (sent_tx, sent_rx) = crossbeam_channel::unbounded::<f64>();
    // The head, and what must live as long as it (the pty's slave side).
    let (port, protocol, configure, head, slave) = match link {
        LatencyLink::Pty => {
            let (master, slave) = TTYPort::pair().map_err(|e| e.to_string())?;
            let port = slave.name().ok_or("pty without a name")?;
            let head = tritech_on_pty(master, pings, interval, sent_tx, stop.clone());
            (port, WireProtocol::Tritech, None, head, Some(slave))
        }
        LatencyLink::Udp => {
            let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
            let port = format!("udp://{}", sock.local_addr().map_err(|e| e.to_string())?);
            let head = ping360_on_udp(sock, pings, interval, sent_tx, stop.clone());
            let scan = ScanConfig {
                range_m: 10.0,
                bins: 500,
                gain: 0,
                step_deg: 1.8,
                sector_deg: None,
                eight_bit: true,
                auto_transmit: false,
                frequency_khz: 750,
                // The fake answers at its own interval: no ceiling between it and the reader.
                max_pings_per_s: f64::INFINITY,
            };
            (port, WireProtocol::Ping360, Some(scan), head, None)
        }
    };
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
            serve: with_viewer.then(|| "ws://127.0.0.1:0".to_string()),
            serve_control: false,
            fail_at_ping: None,
            drive: None,
            heading_status: None,
        },
        line_tx,
    )?;
    // A Foxglove viewer subscribed to every channel, reading all along.
    let viewer = match engine.serve_port {
        Some(port) => Some(super::ws_viewer::Viewer::connect(&format!(
            "ws://127.0.0.1:{port}"
        ))?),
        None => None,
    };
    let serial = spawn_serial(
        SerialConfig {
            port,
            baud: crate::source::live::serial::DEFAULT_BAUD,
            protocol,
            configure,
            options: Default::default(),
        },
        tx,
    );
    let mut lat = Vec::with_capacity(n);
    let mut buf = [0u8; 2048];
    // Each datagram carries its ping's receive time: it belongs to the head's last answer sent
    // before then (the head waits for the next request, so answers do not overtake each other).
    let mut sends = std::collections::VecDeque::new();
    let start = Instant::now();
    while lat.len() < n {
        let Ok(k) = rx_sock.recv(&mut buf) else {
            break;
        };
        let now = now_s();
        sends.extend(sent_rx.try_iter());
        let Some(received) = serde_json::from_slice::<serde_json::Value>(&buf[..k])
            .ok()
            .and_then(|v| v["time_s"].as_f64())
        else {
            continue;
        };
        let mut sent = None;
        while sends.front().is_some_and(|&t| t <= received) {
            sent = sends.pop_front();
        }
        if let Some(sent) = sent {
            lat.push((now - sent) * 1e3);
        }
    }
    let elapsed = start.elapsed().as_secs_f64();
    let viewed = viewer
        .as_ref()
        .map_or(0, |v| v.received.load(std::sync::atomic::Ordering::Relaxed));
    drop(viewer);
    stop.store(true, Ordering::Relaxed);
    serial.stop();
    let _ = head.join();
    drop(slave);
    engine.stop()?;
    if with_viewer && viewed == 0 {
        return Err("the Foxglove viewer received nothing".into());
    }
    if lat.is_empty() {
        return Err(format!("{}: no datagrams arrived", link.describe()));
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
