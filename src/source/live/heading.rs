//! Heading inputs: NMEA over UDP, NMEA over a serial line, MAVLink from the autopilot, a fixed
//! value, or none.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use super::channel::EventSender;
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
        if let Some(a) = s.strip_prefix("udp://") {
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
}

impl Drop for HeadingHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Starts the input; `Fixed` sends one heading now, `None` nothing.
pub fn spawn_heading(
    input: &HeadingInput,
    tx: EventSender,
) -> Result<Option<HeadingHandle>, String> {
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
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
                            tx.send(Event::Heading(Heading {
                                time_s: t,
                                degrees: h.degrees,
                            }));
                        };
                        dec.push(&buf[..n], &mut emit);
                        dec.finish(&mut emit);
                    }
                }
            })
        }
        HeadingInput::Mavlink(mode, addr) => super::mavlink_heading::spawn(mode, &addr, tx, s2)?,
        HeadingInput::Serial(path, baud) => std::thread::spawn(move || {
            let mut buf = [0u8; 512];
            while !s2.load(Ordering::Relaxed) {
                let Ok(mut port) = serialport::new(&path, baud)
                    .timeout(Duration::from_millis(50))
                    .open()
                else {
                    std::thread::sleep(Duration::from_millis(500));
                    continue;
                };
                let mut dec = LineDecoder::new();
                while !s2.load(Ordering::Relaxed) {
                    match port.read(&mut buf) {
                        Ok(n) => {
                            let t = now_s();
                            dec.push(&buf[..n], |h| {
                                tx.send(Event::Heading(Heading {
                                    time_s: t,
                                    degrees: h.degrees,
                                }));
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
    }))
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
        assert!(HeadingInput::parse("mavlink:tcp:1.2.3.4:5").is_err());
        assert!(HeadingInput::parse("fixed:north").is_err());
        assert!(HeadingInput::parse("tcp://x").is_err());
    }
}
