//! A reader thread per serial port: opens the port, keeps the head talking, decodes what it
//! sends and forwards pings as events. When the port disappears (cable pulled, USB adapter
//! re-enumerating) it reports the state and retries with back-off until the port returns.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::channel::EventSender;
use super::link::{Link, Transport, is_timeout};
use super::now_s;
use super::sonar_control::{Ping360Control, ScanConfig, TritechControl};
use crate::protocol::DecodeStats;
use crate::protocol::{ping, tritech};
use crate::source::WireProtocol;
use crate::source::file::ReadOptions;
use crate::source::file::ping_stream::PingPings;
use crate::source::file::tritech_raw::TritechPings;

/// Where a live source stands.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SourceState {
    /// Opening the port.
    #[default]
    Connecting,
    /// Pings arriving.
    Streaming,
    /// Port open, the head silent for over 2 s.
    Stalled,
    /// The port is gone; the next attempt is after `wait_s`.
    Reconnecting {
        /// Attempt number.
        attempt: u32,
        /// Back-off before it (s).
        wait_s: f64,
    },
    /// Stopped by the operator.
    Stopped,
}

impl std::fmt::Display for SourceState {
    /// The state as an operator reads it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Connecting => write!(f, "connecting"),
            Self::Streaming => write!(f, "streaming"),
            Self::Stalled => write!(f, "stalled: the head is silent"),
            Self::Reconnecting { attempt, wait_s } => {
                write!(f, "reconnecting in {wait_s:.2} s (attempt {attempt})")
            }
            Self::Stopped => write!(f, "stopped"),
        }
    }
}

/// What a reader reports.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceStatus {
    /// State.
    pub state: SourceState,
    /// Pings forwarded.
    pub pings: u64,
    /// Bytes read.
    pub bytes: u64,
    /// Decoder counters (current connection and earlier ones).
    pub decode: DecodeStats,
    /// Receive time of the last ping (Unix s).
    pub last_ping_s: Option<f64>,
    /// Last error message (open or read failure).
    pub last_error: Option<String>,
    /// Times the port was (re)opened.
    pub connections: u32,
    /// What the head said it is (Tritech mtVersionData; Ping device_information and
    /// protocol_version), once it answered.
    pub device: Option<String>,
    /// Ping360 transducer commands whose profile never came (asked again after a quiet
    /// second): replies lost on the way, a dropped datagram among them.
    pub unanswered: u64,
    /// Ping360 profiles that came unasked (a bridge that duplicates datagrams): kept as pings,
    /// asking for nothing.
    pub unasked: u64,
}

/// The baud rate both heads use out of the box (Micron and Ping360 at their defaults), the
/// command line's and the console's default.
pub const DEFAULT_BAUD: u32 = 115_200;

/// How to run a serial source.
#[derive(Debug, Clone)]
pub struct SerialConfig {
    /// Port path, e.g. /dev/ttyUSB0 (a stable /dev/serial/by-id link survives re-enumeration).
    pub port: String,
    /// Baud rate.
    pub baud: u32,
    /// Protocol.
    pub protocol: WireProtocol,
    /// Scan configuration to send (Tritech: mtHeadCommand; Ping360: always used for stepping).
    pub configure: Option<ScanConfig>,
    /// Decoding options.
    pub options: ReadOptions,
}

/// A running reader.
pub struct SerialHandle {
    stop: Arc<AtomicBool>,
    /// Shared status.
    pub status: Arc<Mutex<SourceStatus>>,
    configure: crossbeam_channel::Sender<ScanConfig>,
    thread: Option<JoinHandle<()>>,
}

impl SerialHandle {
    /// A copy of the status.
    pub fn status(&self) -> SourceStatus {
        self.status
            .lock()
            .map(|s| s.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    /// Changes the scan while the head runs (range, gain, step, sector, frequency): sent at once
    /// (Tritech mtHeadCommand) or used from the next transmission (Ping360), and kept for
    /// reconnections.
    pub fn configure(&self, c: ScanConfig) {
        let _ = self.configure.send(c);
    }

    /// Stops the thread and waits for it.
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for SerialHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

enum Driver {
    Tritech {
        framer: tritech::Framer,
        control: TritechControl,
        conv: TritechPings,
    },
    Ping360 {
        framer: ping::Framer,
        control: Ping360Control,
        conv: PingPings,
        /// device_information and protocol_version as they came.
        info: (Option<String>, Option<String>),
    },
}

/// A Tritech head's mtVersionData in words.
fn tritech_device(v: &tritech::VersionData) -> String {
    format!(
        "Tritech head, node {}, software {}, serial {}",
        v.node_id, v.software, v.serial
    )
}

/// A Ping device's answers in words (device type 2 is a Ping360, 1 a Ping1D).
fn ping_device(info: &(Option<String>, Option<String>)) -> Option<String> {
    match info {
        (None, None) => None,
        (Some(d), None) => Some(d.clone()),
        (None, Some(p)) => Some(format!("Ping protocol {p}")),
        (Some(d), Some(p)) => Some(format!("{d}, protocol {p}")),
    }
}

impl Driver {
    fn new(cfg: &SerialConfig) -> Self {
        match cfg.protocol {
            WireProtocol::Tritech => Driver::Tritech {
                framer: kept(tritech::Framer::new()),
                control: TritechControl::new(cfg.configure),
                conv: TritechPings::new(&cfg.options),
            },
            WireProtocol::Ping360 => Driver::Ping360 {
                framer: kept_ping(ping::Framer::new()),
                control: Ping360Control::new(cfg.configure.unwrap_or_default()),
                conv: PingPings::new(&cfg.options),
                info: (None, None),
            },
        }
    }
    fn on_connect(&mut self) -> Vec<u8> {
        match self {
            Driver::Tritech {
                control, framer, ..
            } => {
                *framer = kept(tritech::Framer::new());
                control.on_connect()
            }
            Driver::Ping360 {
                control, framer, ..
            } => {
                *framer = kept_ping(ping::Framer::new());
                control.on_connect()
            }
        }
    }
    fn reconfigure(&mut self, c: ScanConfig) -> Vec<u8> {
        match self {
            Driver::Tritech { control, .. } => control.reconfigure(c),
            Driver::Ping360 { control, .. } => control.reconfigure(c),
        }
    }
    fn on_quiet(&mut self) -> Vec<u8> {
        match self {
            Driver::Tritech { control, .. } => control.on_quiet(),
            Driver::Ping360 { control, .. } => control.on_quiet(),
        }
    }
    /// When a reply may go out: a Ping360's next transmission waits for its rate ceiling (a
    /// Tritech head paces itself: it answers mtSendData when it has pinged). The reader goes on
    /// reading meanwhile, so the socket is drained while the transmission waits.
    fn transmit_at(&self, now: Instant) -> Instant {
        match self {
            Driver::Ping360 { control, .. } => now + control.wait_before_transmit(now),
            Driver::Tritech { .. } => now,
        }
    }
    /// A reply went out at `now`.
    fn transmitted(&mut self, now: Instant) {
        if let Driver::Ping360 { control, .. } = self {
            control.transmitted(now);
        }
    }
    /// Ping360 commands unanswered and profiles unasked (0 for a Tritech head).
    fn replies(&self) -> (u64, u64) {
        match self {
            Driver::Ping360 { control, .. } => (control.unanswered, control.unasked),
            Driver::Tritech { .. } => (0, 0),
        }
    }
    /// A harmless message that keeps a UDP bridge's client entry alive: a request for the
    /// protocol version (Ping360), mtSendVersion (Tritech).
    fn keepalive(&self) -> Vec<u8> {
        match self {
            Driver::Tritech { .. } => tritech::mt_send_version(),
            Driver::Ping360 { .. } => ping::general_request(ping::id::PROTOCOL_VERSION, 0, 2),
        }
    }
    fn stats(&self) -> DecodeStats {
        match self {
            Driver::Tritech { framer, conv, .. } => {
                framer.stats().with_bad(conv.stats.decode.bad_messages)
            }
            Driver::Ping360 { framer, conv, .. } => {
                framer.stats().with_bad(conv.stats.decode.bad_messages)
            }
        }
    }
    /// Feeds bytes; returns (replies to send, pings forwarded, any frame seen, what the head
    /// said it is when it just said so).
    fn feed(&mut self, bytes: &[u8], tx: &EventSender) -> (Vec<u8>, u64, bool, Option<String>) {
        let mut reply = Vec::new();
        let mut pings = 0;
        let mut frames = false;
        let mut device = None;
        let t = now_s();
        match self {
            Driver::Tritech {
                framer,
                control,
                conv,
            } => {
                framer.push(bytes);
                while let Some(p) = framer.next_packet() {
                    frames = true;
                    if let Some(v) = tritech::VersionData::decode(&p) {
                        device = Some(tritech_device(&v));
                    }
                    reply.extend(control.on_packet(&p));
                    if let Some(e) = conv.event(&p, Some(t)) {
                        pings += 1;
                        tx.send(e);
                    }
                }
            }
            Driver::Ping360 {
                framer,
                control,
                conv,
                info,
            } => {
                framer.push(bytes);
                while let Some(f) = framer.next_frame() {
                    frames = true;
                    match ping::Common::decode(&f) {
                        Some(ping::Common::DeviceInformation {
                            device_type,
                            revision,
                            firmware: (a, b, c),
                        }) => {
                            let kind = match device_type {
                                2 => "Ping360".to_string(),
                                1 => "Ping1D".to_string(),
                                t => format!("Ping device type {t}"),
                            };
                            info.0 = Some(format!("{kind} rev {revision}, firmware {a}.{b}.{c}"));
                            device = ping_device(info);
                        }
                        Some(ping::Common::ProtocolVersion(a, b, c)) => {
                            info.1 = Some(format!("{a}.{b}.{c}"));
                            device = ping_device(info);
                        }
                        _ => {}
                    }
                    reply.extend(control.on_frame(&f));
                    if let Some(e) = conv.event(&f, Some(t), 0) {
                        pings += 1;
                        tx.send(e);
                    }
                }
            }
        }
        let skipped = match self {
            Driver::Tritech { framer, .. } => framer.take_skipped(),
            Driver::Ping360 { framer, .. } => framer.take_skipped(),
        };
        if !skipped.is_empty() {
            tx.send(crate::source::Event::Skipped(crate::source::SkippedBytes {
                time_ns: crate::source::record::to_ns(t),
                bytes: skipped,
            }));
        }
        (reply, pings, frames, device)
    }
}

fn kept(mut f: tritech::Framer) -> tritech::Framer {
    f.keep_skipped(true);
    f
}

fn kept_ping(mut f: ping::Framer) -> ping::Framer {
    f.keep_skipped(true);
    f
}

/// Starts a reader thread for `cfg`, sending pings on `tx`.
pub fn spawn_serial(cfg: SerialConfig, tx: EventSender) -> SerialHandle {
    let stop = Arc::new(AtomicBool::new(false));
    let status = Arc::new(Mutex::new(SourceStatus {
        state: SourceState::Connecting,
        pings: 0,
        bytes: 0,
        decode: DecodeStats::default(),
        last_ping_s: None,
        last_error: None,
        connections: 0,
        device: None,
        unanswered: 0,
        unasked: 0,
    }));
    let (s2, st2) = (stop.clone(), status.clone());
    let (configure, changes) = crossbeam_channel::unbounded();
    let thread = std::thread::Builder::new()
        .name(format!("serial {}", cfg.port))
        .spawn(move || run(cfg, tx, s2, st2, changes))
        .ok();
    SerialHandle {
        stop,
        status,
        configure,
        thread,
    }
}

fn status_of(status: &Mutex<SourceStatus>) -> SourceStatus {
    status.lock().map(|s| s.clone()).unwrap_or_default()
}

fn set(status: &Mutex<SourceStatus>, f: impl FnOnce(&mut SourceStatus)) {
    match status.lock() {
        Ok(mut s) => f(&mut s),
        Err(e) => f(&mut e.into_inner()),
    }
}

fn run(
    mut cfg: SerialConfig,
    tx: EventSender,
    stop: Arc<AtomicBool>,
    status: Arc<Mutex<SourceStatus>>,
    changes: crossbeam_channel::Receiver<ScanConfig>,
) {
    // Waits double while the link gives no ping (a port that fails to open, a server that
    // accepts and hangs up), back to the shortest once it streams.
    let mut backoff = super::backoff::Backoff::new(0.25, 4.0);
    let mut earlier = DecodeStats::default();
    let mut buf = vec![0u8; 4096];
    while !stop.load(Ordering::Relaxed) {
        set(&status, |s| s.state = SourceState::Connecting);
        let mut port = match Link::open(&cfg.port, cfg.baud) {
            Ok(p) => p,
            Err(e) => {
                let wait = backoff.failed().as_secs_f64();
                set(&status, |s| {
                    s.state = SourceState::Reconnecting {
                        attempt: backoff.attempt,
                        wait_s: wait,
                    };
                    s.last_error = Some(format!("{}: {e}", cfg.port));
                });
                sleep_unless_stopped(&stop, wait);
                continue;
            }
        };
        let pings_before = status_of(&status).pings;
        let udp = Transport::parse(&cfg.port).is_udp();
        // Open again: an error from the attempts before is history, not what a silent head
        // now says ("stalled" must not repeat an old "No such file or directory").
        set(&status, |s| {
            s.connections += 1;
            s.last_error = None;
        });
        let mut driver = Driver::new(&cfg);
        let link = OpenLink {
            port: &mut port,
            udp,
            stop: &stop,
            status: &status,
            changes: &changes,
            tx: &tx,
        };
        if talk(link, &mut cfg, &mut driver, earlier, &mut buf) {
            set(&status, |s| s.state = SourceState::Stopped);
            return;
        }
        earlier.add(&driver.stats());
        if status_of(&status).pings > pings_before {
            backoff.delivered();
        }
        let wait = backoff.failed().as_secs_f64();
        set(&status, |s| {
            s.state = SourceState::Reconnecting {
                attempt: backoff.attempt,
                wait_s: wait,
            }
        });
        sleep_unless_stopped(&stop, wait);
    }
    set(&status, |s| s.state = SourceState::Stopped);
}

/// What one connection's talk needs from the reader: the open link and its kind, the stop
/// flag, the shared status, the operator's scan changes and where events go.
struct OpenLink<'a> {
    port: &'a mut Link,
    udp: bool,
    stop: &'a AtomicBool,
    status: &'a Mutex<SourceStatus>,
    changes: &'a crossbeam_channel::Receiver<ScanConfig>,
    tx: &'a EventSender,
}

/// Keeps one open connection talking until it fails (false: reconnect) or the reader is
/// stopped (true): reads and decodes, sends the driver's replies (a Ping360's transmission
/// waits for its rate ceiling while the reader goes on draining the link), keep-alives and
/// pokes to a quiet head, and keeps the status. `earlier` holds the decoder counts of the
/// connections before this one.
fn talk(
    link: OpenLink<'_>,
    cfg: &mut SerialConfig,
    driver: &mut Driver,
    earlier: DecodeStats,
    buf: &mut [u8],
) -> bool {
    let OpenLink {
        port,
        udp,
        stop,
        status,
        changes,
        tx,
    } = link;
    let _ = port.write_all(&driver.on_connect());
    let mut last_frame = Instant::now();
    let mut last_poke = Instant::now();
    let mut last_keepalive = Instant::now();
    // A reply waiting for the rate ceiling, and when it may go.
    let mut pending: Option<(Vec<u8>, Instant)> = None;
    let replies_before = (status_of(status).unanswered, status_of(status).unasked);
    loop {
        if stop.load(Ordering::Relaxed) {
            return true;
        }
        if let Some((bytes, at)) = &pending {
            let now = Instant::now();
            if now >= *at {
                driver.transmitted(now);
                let sent = port.write_all(bytes);
                pending = None;
                if sent.is_err() {
                    break;
                }
            }
        }
        // While a reply waits, a read waits no longer than until it is due.
        let _ = port.set_read_timeout(match &pending {
            Some((_, at)) => at
                .saturating_duration_since(Instant::now())
                .clamp(Duration::from_millis(1), super::link::READ_TIMEOUT),
            None => super::link::READ_TIMEOUT,
        });
        if let Some(c) = changes.try_iter().last() {
            cfg.configure = Some(c);
            let bytes = driver.reconfigure(c);
            if !bytes.is_empty() && port.write_all(&bytes).is_err() {
                break;
            }
        }
        match port.read(buf) {
            Ok(0) => {}
            Ok(n) => {
                let (reply, pings, frames, device) = driver.feed(&buf[..n], tx);
                if !reply.is_empty() {
                    let now = Instant::now();
                    let at = driver.transmit_at(now);
                    if at <= now && pending.is_none() {
                        driver.transmitted(now);
                        if port.write_all(&reply).is_err() {
                            break;
                        }
                    } else {
                        // The newest command replaces one still waiting: a Ping360 is
                        // asked for one transmission at a time.
                        pending = Some((reply, at));
                    }
                }
                if frames {
                    last_frame = Instant::now();
                }
                let d = driver.stats();
                let (unanswered, unasked) = driver.replies();
                set(status, |s| {
                    s.unanswered = replies_before.0 + unanswered;
                    s.unasked = replies_before.1 + unasked;
                    s.bytes += n as u64;
                    s.pings += pings;
                    if device.is_some() {
                        s.device = device;
                    }
                    let mut total = earlier;
                    total.add(&d);
                    s.decode = total;
                    if pings > 0 {
                        s.state = SourceState::Streaming;
                        s.last_error = None;
                        s.last_ping_s = Some(now_s());
                    }
                });
            }
            Err(e) if is_timeout(&e) => {}
            Err(e) => {
                set(status, |s| {
                    s.last_error = Some(format!("{}: {e}", cfg.port))
                });
                break;
            }
        }
        // A UDP bridge forgets a client that has been silent for 10 s (only BlueOS's does
        // not): a head that streams by itself still hears from us every few seconds.
        if udp && last_keepalive.elapsed() > UDP_KEEPALIVE {
            last_keepalive = Instant::now();
            if port.write_all(&driver.keepalive()).is_err() {
                break;
            }
        }
        // A quiet head is asked again; after 2 s it is reported stalled.
        let quiet = last_frame.elapsed();
        if quiet > Duration::from_millis(1000) && last_poke.elapsed() > Duration::from_millis(1000)
        {
            last_poke = Instant::now();
            if port.write_all(&driver.on_quiet()).is_err() {
                break;
            }
            if quiet > Duration::from_secs(2) {
                set(status, |s| s.state = SourceState::Stalled);
            }
        }
    }
    false
}

/// Longest a UDP link goes without a datagram from us.
const UDP_KEEPALIVE: Duration = Duration::from_secs(3);

fn sleep_unless_stopped(stop: &AtomicBool, secs: f64) {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    while Instant::now() < end && !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A serial port the system reports, with its USB identity when it has one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PortInfo {
    /// Device path, e.g. /dev/ttyUSB0.
    pub name: String,
    /// `USB vendor:product product-name`, for USB adapters.
    pub usb: Option<String>,
}

impl std::fmt::Display for PortInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.usb {
            Some(u) => write!(f, "{}\t{u}", self.name),
            None => write!(f, "{}", self.name),
        }
    }
}

/// The serial ports present, with USB vendor and product from sysfs where known.
pub fn ports() -> Vec<PortInfo> {
    let mut out = Vec::new();
    for p in serialport::available_ports().unwrap_or_default() {
        let name = p.port_name;
        let dev = name.rsplit('/').next().unwrap_or("").to_string();
        // USB ids from sysfs: /sys/class/tty/<dev>/device/../idVendor (and ../../ for some).
        let base = std::path::PathBuf::from(format!("/sys/class/tty/{dev}/device"));
        let read = |f: &str| -> Option<String> {
            for up in ["..", "../.."] {
                if let Ok(s) = std::fs::read_to_string(base.join(up).join(f)) {
                    return Some(s.trim().to_string());
                }
            }
            None
        };
        let usb = match (read("idVendor"), read("idProduct")) {
            (Some(v), Some(pr)) => {
                let product = read("product").unwrap_or_default();
                Some(format!("USB {v}:{pr} {product}"))
            }
            _ => None,
        };
        out.push(PortInfo { name, usb });
    }
    out
}

/// The serial ports as `sonarwall ports` prints them, one per line.
pub fn list_ports() -> Vec<String> {
    ports().iter().map(PortInfo::to_string).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ping360_bridge_that_sends_each_profile_twice_is_drained_and_never_asked_twice() {
        use crate::protocol::ping::{DeviceData, Framer as PingFramer, Transducer};
        use crate::source::wire::Ping360Ping;
        let head = std::net::UdpSocket::bind("127.0.0.1:0").expect("bind");
        head.set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
        let port = format!("udp://{}", head.local_addr().expect("addr"));
        let stop = Arc::new(AtomicBool::new(false));
        let fake = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let (mut commands, mut sent) = (0u64, 0u64);
                let mut buf = [0u8; 2048];
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, from)) = head.recv_from(&mut buf) else {
                        continue;
                    };
                    let mut f = PingFramer::new();
                    f.push(&buf[..n]);
                    while let Some(fr) = f.next_frame() {
                        let Some(t) = Transducer::decode(&fr) else {
                            continue;
                        };
                        commands += 1;
                        let p = crate::source::Ping {
                            time_s: 0.0,
                            head_angle_deg: f64::from(t.angle) * 0.9,
                            bin_length_m: 0.01,
                            intensities: vec![7; 600],
                            device: Default::default(),
                        };
                        let d = DeviceData::from_ping(&p, 1500.0).encode();
                        for _ in 0..2 {
                            let _ = head.send_to(&d, from);
                            sent += 1;
                        }
                    }
                }
                (commands, sent)
            })
        };
        let (tx, rx) = crate::source::live::event_channel(100_000);
        let h = spawn_serial(
            SerialConfig {
                port,
                baud: DEFAULT_BAUD,
                protocol: WireProtocol::Ping360,
                configure: Some(ScanConfig::default()),
                options: Default::default(),
            },
            tx,
        );
        std::thread::sleep(Duration::from_millis(2500));
        let st = h.status();
        h.stop();
        stop.store(true, Ordering::Relaxed);
        let (commands, sent) = fake.join().expect("fake head");
        let pings = rx
            .try_iter()
            .filter(|e| matches!(e, crate::source::Event::Ping(_)))
            .count();
        // One command per answered command, at the rate ceiling (50 a second): a copy asks
        // for nothing, so requests never multiply and the socket never overflows.
        assert!(
            (60..=140).contains(&commands),
            "{commands} commands in 2.5 s"
        );
        assert!(
            st.unasked + 2 >= commands && st.unasked <= commands,
            "{} unasked of {commands}",
            st.unasked
        );
        assert!(
            pings as u64 + 4 >= sent,
            "{pings} pings of {sent} datagrams"
        );
        assert_eq!(st.pings as usize, pings);
    }

    #[test]
    fn a_tcp_server_that_accepts_and_hangs_up_is_tried_again_after_a_growing_wait() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let port = format!("tcp://{}", listener.local_addr().expect("addr"));
        let (tx, _rx) = crate::source::live::event_channel(16);
        let h = spawn_serial(
            SerialConfig {
                port,
                baud: DEFAULT_BAUD,
                protocol: WireProtocol::Tritech,
                configure: None,
                options: Default::default(),
            },
            tx,
        );
        let accepted = crate::source::live::backoff::hang_up_on_every_connection(
            &listener,
            Duration::from_millis(2500),
        );
        let st = h.status();
        h.stop();
        // Waits of 0.25, 0.5, 1 and 2 s: at most five connections in 2.5 s (ten at a fixed
        // quarter second, thousands with no wait).
        assert!(
            (2..=5).contains(&accepted),
            "{accepted} connections in 2.5 s"
        );
        assert!(
            matches!(st.state, SourceState::Reconnecting { attempt, .. } if attempt >= 2),
            "{:?}",
            st.state
        );
    }
}
