//! Heading inputs: NMEA over UDP, NMEA over a serial line, MAVLink from the autopilot, a fixed
//! value, or none.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use super::channel::EventSender;
use super::heading_status::{HeadingStatus, SharedHeadingStatus, heard, update};
use super::now_s;
use crate::protocol::nmea::LineDecoder;
use crate::source::{Event, Heading};

/// Where headings come from (`--heading`).
#[derive(Debug, Clone, PartialEq)]
pub enum HeadingInput {
    /// No compass: heading 0.
    None,
    /// A constant heading (deg).
    Fixed(f64),
    /// NMEA sentences in UDP datagrams sent to this local address.
    Udp(String),
    /// NMEA sentences on a serial port (path, baud).
    Serial(String, u32),
    /// MAVLink from the autopilot: `mavlink:udpout:HOST:PORT` or `mavlink:udpin:HOST:PORT`.
    Mavlink(super::mavlink_heading::Mode, String),
}

impl HeadingInput {
    /// Parses `none`, `fixed:DEG`, `udp://HOST:PORT` or `serial:PATH:BAUD`.
    pub fn parse(s: &str) -> Result<Self, String> {
        if s == "none" {
            return Ok(Self::None);
        }
        if let Some(d) = s.strip_prefix("fixed:") {
            return d
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Self::Fixed)
                .ok_or_else(|| format!("{s}: expected fixed:DEGREES"));
        }
        if let Some(a) = super::link::udp_peer(s) {
            return Ok(Self::Udp(a.to_string()));
        }
        if let Some(rest) = s.strip_prefix("serial:") {
            let (path, baud) = rest
                .rsplit_once(':')
                .ok_or_else(|| format!("{s}: expected serial:PATH:BAUD"))?;
            let baud = baud
                .parse()
                .map_err(|_| format!("{s}: expected a baud rate after the last ':'"))?;
            return Ok(Self::Serial(path.to_string(), baud));
        }
        if let Some(rest) = s.strip_prefix("mavlink:") {
            let (mode, addr) = super::mavlink_heading::parse(rest)?;
            return Ok(Self::Mavlink(mode, addr));
        }
        Err(format!(
            "{s}: expected none, fixed:DEG, udp://HOST:PORT, serial:PATH:BAUD or mavlink:udpout|udpin:HOST:PORT"
        ))
    }
}

/// A running heading input.
pub struct HeadingHandle {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    status: SharedHeadingStatus,
}

impl HeadingHandle {
    /// The status as the input keeps it, for a reader that needs the latest heading (a DVL
    /// integrating its velocities).
    pub fn shared_status(&self) -> SharedHeadingStatus {
        self.status.clone()
    }

    /// The input's counters and last heading, for the status line.
    pub fn status(&self) -> HeadingStatus {
        self.status
            .lock()
            .map(|s| s.clone())
            .unwrap_or_else(|p| p.into_inner().clone())
    }
}

impl Drop for HeadingHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// True when `h` comes from the talker followed: the first heard (its talker id and sentence);
/// the others are counted and reported, never mixed in (as one autopilot is followed on
/// MAVLink).
fn follows(status: &SharedHeadingStatus, h: &crate::protocol::nmea::HeadingFix) -> bool {
    let id = format!("{}{}", String::from_utf8_lossy(&h.talker), h.kind);
    let mut ok = true;
    update(status, |s| match &s.talker {
        Some(t) if *t != id => {
            s.other_talkers += 1;
            ok = false;
        }
        Some(_) => {}
        None => s.talker = Some(id.clone()),
    });
    ok
}

/// Starts the input; `Fixed` sends one heading now, `None` nothing.
pub fn spawn_heading(
    input: &HeadingInput,
    tx: EventSender,
) -> Result<Option<HeadingHandle>, String> {
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let status: SharedHeadingStatus = Arc::new(std::sync::Mutex::new(HeadingStatus::new(
        input.to_string(),
        matches!(input, HeadingInput::Mavlink(..)),
    )));
    let st = status.clone();
    let thread = match input.clone() {
        HeadingInput::None => return Ok(None),
        HeadingInput::Fixed(d) => {
            tx.send(Event::Heading(Heading {
                time_s: now_s(),
                degrees: d,
            }));
            return Ok(None);
        }
        HeadingInput::Udp(addr) => {
            let sock = UdpSocket::bind(&addr).map_err(|e| format!("udp://{addr}: {e}"))?;
            sock.set_read_timeout(Some(Duration::from_millis(50)))
                .map_err(|e| e.to_string())?;
            std::thread::spawn(move || {
                let mut buf = [0u8; 2048];
                let mut dec = LineDecoder::new();
                while !s2.load(Ordering::Relaxed) {
                    if let Ok(n) = sock.recv(&mut buf) {
                        let t = now_s();
                        let mut emit = |h: crate::protocol::nmea::HeadingFix| {
                            if follows(&st, &h) {
                                heard(&st, t, h.degrees);
                                tx.send(Event::Heading(Heading {
                                    time_s: t,
                                    degrees: h.degrees,
                                }));
                            }
                        };
                        dec.push(&buf[..n], &mut emit);
                        dec.finish(&mut emit);
                    }
                }
            })
        }
        HeadingInput::Mavlink(mode, addr) => {
            super::mavlink_heading::spawn(mode, &addr, tx, s2, st)?
        }
        HeadingInput::Serial(path, baud) => std::thread::spawn(move || {
            let mut buf = [0u8; 512];
            while !s2.load(Ordering::Relaxed) {
                let mut port = match serialport::new(&path, baud)
                    .timeout(Duration::from_millis(50))
                    .open()
                {
                    Ok(p) => p,
                    Err(e) => {
                        update(&st, |s| s.last_error = Some(format!("{path}: {e}")));
                        std::thread::sleep(Duration::from_millis(500));
                        continue;
                    }
                };
                let mut dec = LineDecoder::new();
                while !s2.load(Ordering::Relaxed) {
                    match port.read(&mut buf) {
                        Ok(n) => {
                            let t = now_s();
                            dec.push(&buf[..n], |h| {
                                if follows(&st, &h) {
                                    heard(&st, t, h.degrees);
                                    tx.send(Event::Heading(Heading {
                                        time_s: t,
                                        degrees: h.degrees,
                                    }));
                                }
                            });
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                        Err(_) => break,
                    }
                }
            }
        }),
    };
    Ok(Some(HeadingHandle {
        stop,
        thread: Some(thread),
        status,
    }))
}

impl std::fmt::Display for HeadingInput {
    /// The input as it is written on the command line.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HeadingInput::None => write!(f, "none"),
            HeadingInput::Fixed(d) => write!(f, "fixed:{d}"),
            HeadingInput::Udp(a) => write!(f, "udp://{a}"),
            HeadingInput::Serial(p, b) => write!(f, "serial:{p}:{b}"),
            HeadingInput::Mavlink(super::mavlink_heading::Mode::UdpOut, a) => {
                write!(f, "mavlink:udpout:{a}")
            }
            HeadingInput::Mavlink(super::mavlink_heading::Mode::UdpIn, a) => {
                write!(f, "mavlink:udpin:{a}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_inputs_parse() {
        assert_eq!(HeadingInput::parse("none"), Ok(HeadingInput::None));
        assert_eq!(
            HeadingInput::parse("fixed:12.5"),
            Ok(HeadingInput::Fixed(12.5))
        );
        assert_eq!(
            HeadingInput::parse("udp://127.0.0.1:10110"),
            Ok(HeadingInput::Udp("127.0.0.1:10110".into()))
        );
        assert_eq!(
            HeadingInput::parse("serial:/dev/ttyUSB1:4800"),
            Ok(HeadingInput::Serial("/dev/ttyUSB1".into(), 4800))
        );
        assert_eq!(
            HeadingInput::parse("mavlink:udpout:192.168.2.2:14660"),
            Ok(HeadingInput::Mavlink(
                super::super::mavlink_heading::Mode::UdpOut,
                "192.168.2.2:14660".into()
            ))
        );
        for s in [
            "none",
            "fixed:12.5",
            "udp://127.0.0.1:10110",
            "serial:/dev/ttyUSB1:4800",
            "mavlink:udpin:0.0.0.0:14550",
        ] {
            let parsed = HeadingInput::parse(s).expect("parses");
            assert_eq!(parsed.to_string(), s, "written back as given");
        }
        assert!(HeadingInput::parse("mavlink:tcp:1.2.3.4:5").is_err());
        assert!(HeadingInput::parse("fixed:north").is_err());
        assert!(HeadingInput::parse("tcp://x").is_err());
    }
}
