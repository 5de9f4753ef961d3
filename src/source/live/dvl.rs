//! A Water Linked DVL (A50, A125) over its TCP protocol (`--nav dvl:tcp://HOST:PORT`; the DVL
//! serves on port 16171): one JSON report per line. A dead-reckoning report
//! (`"type": "position_local"`: `x` north, `y` east, `z` down in metres, in the NED frame of
//! the DVL's last reset) is used directly. A velocity report (`"type": "velocity"`: `vx`, `vy`,
//! `vz` in the DVL's own frame, x forward, y right, z down; `velocity_valid`;
//! `time_of_validity` in Unix microseconds) is turned by the vehicle's heading and integrated,
//! but only while no dead-reckoning report has come for [`PREFER_POSITION_S`] (older firmware,
//! dead reckoning switched off). Invalid velocities (no bottom lock) are skipped; lines that are
//! not JSON are counted; reports no vehicle can make (a position or a velocity out of range,
//! [`Nav::implausible`]) are counted and refused. The connection is made again when it drops,
//! after a wait that doubles (to [`RECONNECT_CAP_S`]) while the DVL delivers nothing, so an
//! endpoint that accepts and hangs up costs a few attempts a second at most.

use std::io::{BufRead, BufReader, Read};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::channel::EventSender;
use super::heading_status::SharedHeadingStatus;
use super::now_s;
use crate::source::{Event, Nav};

/// The DVL's TCP port.
pub const DVL_PORT: u16 = 16171;
/// Velocity reports are integrated only while dead reckoning has been silent this long (s).
pub const PREFER_POSITION_S: f64 = 2.0;
/// Longest report line kept (bytes); a velocity report with four transducers is about 1.5 kB.
const MAX_LINE: usize = 64 * 1024;
/// Longest gap between velocity reports that is integrated (s); after a longer one the
/// integration restarts from where it stood.
const MAX_VELOCITY_GAP_S: f64 = 2.0;

/// The first wait before connecting again (s).
const RECONNECT_FIRST_S: f64 = 0.25;
/// The longest wait before connecting again (s).
pub const RECONNECT_CAP_S: f64 = 8.0;

/// Parses `dvl:tcp://HOST:PORT` (the port defaults to 16171) into `HOST:PORT`.
pub fn parse_spec(spec: &str) -> Result<String, String> {
    let rest = spec
        .strip_prefix("dvl:tcp://")
        .ok_or_else(|| format!("{spec}: expected dvl:tcp://HOST[:PORT] (a Water Linked DVL)"))?;
    if rest.is_empty() {
        return Err(format!("{spec}: no host"));
    }
    Ok(
        if rest
            .rsplit_once(':')
            .is_some_and(|(_, p)| p.parse::<u16>().is_ok())
        {
            rest.to_string()
        } else {
            format!("{rest}:{DVL_PORT}")
        },
    )
}

/// What the reader has seen, for the status bar and headless logs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DvlStatus {
    /// `HOST:PORT`.
    pub source: String,
    /// Connected now.
    pub connected: bool,
    /// Dead-reckoning reports used.
    pub positions: u64,
    /// Velocity reports integrated.
    pub velocities: u64,
    /// Velocity reports without bottom lock.
    pub invalid: u64,
    /// Lines that were not reports.
    pub bad: u64,
    /// Reports refused: no vehicle can make them ([`Nav::implausible`]).
    pub refused: u64,
    /// Connection attempts since the DVL last delivered a report (0 while it does).
    pub attempts: u32,
    /// Connections made.
    pub connections: u64,
    /// Receive time of the last fix sent on (Unix s).
    pub last_nav_s: Option<f64>,
    /// The last connection failure.
    pub last_error: Option<String>,
}

impl DvlStatus {
    /// One line: the source, streaming or stale with its age, counters.
    pub fn describe(&self, now_s: f64) -> String {
        let state = match self.last_nav_s {
            Some(t) if now_s - t > crate::source::nav_track::STALE_AFTER_S => format!(
                "STALE: last fix {:.1} s ago (walls keep its frame)",
                (now_s - t).max(0.0)
            ),
            Some(_) => "streaming".into(),
            None if self.connected => "connected, no fix yet".into(),
            None => "not connected".into(),
        };
        let mut s = format!(
            "navigation dvl {}: {state} · {} dead-reckoning, {} velocity reports",
            self.source, self.positions, self.velocities
        );
        if self.invalid > 0 {
            s.push_str(&format!(" · {} without bottom lock", self.invalid));
        }
        if self.bad > 0 {
            s.push_str(&format!(" · {} bad lines", self.bad));
        }
        if self.refused > 0 {
            s.push_str(&format!(" · {} refused (implausible)", self.refused));
        }
        if self.attempts > 1 {
            s.push_str(&format!(" · reconnecting (attempt {})", self.attempts));
        }
        if let Some(e) = &self.last_error {
            s.push_str(&format!(" · {e}"));
        }
        s
    }
}

/// Turns report lines into fixes.
#[derive(Debug, Default)]
pub struct DvlDecoder {
    /// Where the integrated velocity has brought the vehicle (north, east; m).
    integrated: [f64; 2],
    /// Time of validity of the last velocity integrated (s).
    last_velocity_s: Option<f64>,
    /// Receive time of the last dead-reckoning report (s).
    last_position_s: Option<f64>,
    /// Counters.
    pub status: DvlStatus,
}

fn num(v: &serde_json::Value, key: &str) -> Option<f64> {
    v.get(key)?.as_f64().filter(|x| x.is_finite())
}

impl DvlDecoder {
    /// One line received at `now_s`, with the vehicle's heading then (deg), if known.
    pub fn line(&mut self, line: &str, now_s: f64, heading_deg: Option<f64>) -> Option<Nav> {
        let line = line.trim();
        if line.is_empty() {
            return None;
        }
        let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
            self.status.bad += 1;
            return None;
        };
        match v.get("type").and_then(|t| t.as_str()) {
            Some("position_local") => self.position(&v, now_s),
            Some("velocity") => self.velocity(&v, now_s, heading_deg),
            // Command responses and anything newer firmware adds.
            _ => None,
        }
    }

    fn position(&mut self, v: &serde_json::Value, now_s: f64) -> Option<Nav> {
        let (Some(x), Some(y)) = (num(v, "x"), num(v, "y")) else {
            self.status.bad += 1;
            return None;
        };
        let n = Nav {
            time_s: now_s,
            north_m: x,
            east_m: y,
            depth_m: num(v, "z"),
            velocity_ned: None,
        };
        if n.implausible().is_some() {
            self.status.refused += 1;
            return None;
        }
        self.last_position_s = Some(now_s);
        self.status.positions += 1;
        Some(n)
    }

    fn velocity(
        &mut self,
        v: &serde_json::Value,
        now_s: f64,
        heading_deg: Option<f64>,
    ) -> Option<Nav> {
        let valid = v.get("velocity_valid").and_then(|b| b.as_bool()) == Some(true);
        let (Some(vx), Some(vy)) = (num(v, "vx"), num(v, "vy")) else {
            self.status.bad += 1;
            return None;
        };
        if !valid {
            self.status.invalid += 1;
            return None;
        }
        let vz = num(v, "vz").unwrap_or(0.0);
        if vx.hypot(vy).hypot(vz) > crate::source::event::MAX_NAV_REPORTED_SPEED_M_S {
            self.status.refused += 1;
            return None;
        }
        if self
            .last_position_s
            .is_some_and(|t| now_s - t <= PREFER_POSITION_S)
        {
            return None;
        }
        let heading = heading_deg?;
        let t = num(v, "time_of_validity").map_or(now_s, |us| us / 1e6);
        let (s, c) = heading.to_radians().sin_cos();
        // Body (forward, right) to north, east by the heading.
        let vel = [vx * c - vy * s, vx * s + vy * c];
        if let Some(t0) = self.last_velocity_s {
            let dt = t - t0;
            if dt > 0.0 && dt <= MAX_VELOCITY_GAP_S {
                self.integrated[0] += vel[0] * dt;
                self.integrated[1] += vel[1] * dt;
            }
        }
        self.last_velocity_s = Some(t);
        self.status.velocities += 1;
        Some(Nav {
            time_s: now_s,
            north_m: self.integrated[0],
            east_m: self.integrated[1],
            depth_m: None,
            velocity_ned: Some([vel[0], vel[1], vz]),
        })
    }
}

/// A running DVL reader; dropping it stops the thread.
pub struct DvlHandle {
    stop: Arc<AtomicBool>,
    status: Arc<Mutex<DvlStatus>>,
    join: Option<std::thread::JoinHandle<()>>,
}

impl DvlHandle {
    /// What the reader has seen so far.
    pub fn status(&self) -> DvlStatus {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }
}

impl Drop for DvlHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}

/// Connects to the DVL at `addr` (`HOST:PORT`) and sends its fixes to `tx` until dropped;
/// `heading` gives the vehicle's latest heading for integrating velocity reports.
pub fn spawn_dvl(
    addr: &str,
    tx: EventSender,
    heading: Option<SharedHeadingStatus>,
) -> Result<DvlHandle, String> {
    let target = addr
        .to_socket_addrs()
        .map_err(|e| format!("dvl {addr}: {e}"))?
        .next()
        .ok_or_else(|| format!("dvl {addr}: no address"))?;
    let stop = Arc::new(AtomicBool::new(false));
    let status = Arc::new(Mutex::new(DvlStatus {
        source: addr.to_string(),
        ..DvlStatus::default()
    }));
    let join = {
        let (stop, status) = (stop.clone(), status.clone());
        std::thread::spawn(move || run(target, &tx, heading.as_ref(), &stop, &status))
    };
    Ok(DvlHandle {
        stop,
        status,
        join: Some(join),
    })
}

fn set(status: &Mutex<DvlStatus>, f: impl FnOnce(&mut DvlStatus)) {
    if let Ok(mut s) = status.lock() {
        f(&mut s);
    }
}

fn run(
    target: std::net::SocketAddr,
    tx: &EventSender,
    heading: Option<&SharedHeadingStatus>,
    stop: &AtomicBool,
    status: &Mutex<DvlStatus>,
) {
    let mut decoder = DvlDecoder::default();
    let mut backoff = super::backoff::Backoff::new(RECONNECT_FIRST_S, RECONNECT_CAP_S);
    let mut first = true;
    while !stop.load(Ordering::Relaxed) {
        if !first {
            let wait = backoff.failed();
            set(status, |s| s.attempts = backoff.attempt);
            let t = Instant::now();
            while !stop.load(Ordering::Relaxed) && t.elapsed() < wait {
                std::thread::sleep(Duration::from_millis(20));
            }
            if stop.load(Ordering::Relaxed) {
                break;
            }
        }
        first = false;
        let conn = match TcpStream::connect_timeout(&target, Duration::from_secs(2)) {
            Ok(c) => c,
            Err(e) => {
                set(status, |s| {
                    s.connected = false;
                    s.last_error = Some(e.to_string());
                });
                continue;
            }
        };
        let _ = conn.set_read_timeout(Some(Duration::from_millis(100)));
        set(status, |s| {
            s.connected = true;
            s.connections += 1;
            s.last_error = None;
        });
        let reports_before = decoder.status.positions + decoder.status.velocities;
        let mut reader = BufReader::new(conn);
        let mut buf = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            match reader
                .by_ref()
                .take(MAX_LINE as u64)
                .read_until(b'\n', &mut buf)
            {
                Ok(0) => break,
                Ok(_) if !buf.ends_with(b"\n") && buf.len() < MAX_LINE => continue,
                Ok(_) => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue;
                }
                Err(_) => break,
            }
            let now = now_s();
            let psi = heading.and_then(|h| h.lock().ok().and_then(|s| s.last_degrees));
            let text = String::from_utf8_lossy(&buf).into_owned();
            buf.clear();
            if let Some(n) = decoder.line(&text, now, psi) {
                tx.send(Event::Nav(n));
                decoder.status.last_nav_s = Some(now);
            }
            if decoder.status.positions + decoder.status.velocities > reports_before {
                backoff.delivered();
            }
            let seen = decoder.status.clone();
            set(status, |s| {
                let (source, connected) = (s.source.clone(), s.connected);
                let (attempts, connections) = (backoff.attempt, s.connections);
                *s = DvlStatus {
                    source,
                    connected,
                    attempts,
                    connections,
                    ..seen
                };
            });
        }
        set(status, |s| s.connected = false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VELOCITY: &str = r#"{"time": 106.4, "vx": 0.5, "vy": 0.0, "vz": 0.01, "fom": 0.0002, "altitude": 0.49, "velocity_valid": true, "status": 0, "format": "json_v3", "type": "velocity", "time_of_validity": 1638191471563017, "time_of_transmission": 1638191471752336}"#;

    fn velocity_at(us: i64, vx: f64, valid: bool) -> String {
        VELOCITY
            .replace("1638191471563017", &us.to_string())
            .replace("\"vx\": 0.5", &format!("\"vx\": {vx}"))
            .replace(
                "\"velocity_valid\": true",
                &format!("\"velocity_valid\": {valid}"),
            )
    }

    #[test]
    fn specs_take_the_default_port() {
        assert_eq!(
            parse_spec("dvl:tcp://192.168.2.95").expect("spec"),
            "192.168.2.95:16171"
        );
        assert_eq!(
            parse_spec("dvl:tcp://127.0.0.1:9000").expect("spec"),
            "127.0.0.1:9000"
        );
        assert!(parse_spec("tcp://x").is_err() && parse_spec("dvl:tcp://").is_err());
    }

    #[test]
    fn dead_reckoning_is_used_directly() {
        let mut d = DvlDecoder::default();
        let n = d
            .line(
                r#"{"ts": 49056.809, "x": 12.4, "y": 64.6, "z": 1.7, "std": 0.002, "roll": 0.6, "pitch": 0.6, "yaw": 0.6, "type": "position_local", "status": 0, "format": "json_v2"}"#,
                100.0,
                None,
            )
            .expect("a fix");
        assert_eq!(
            (n.time_s, n.north_m, n.east_m, n.depth_m),
            (100.0, 12.4, 64.6, Some(1.7))
        );
        // While dead reckoning speaks, velocities are not integrated besides it.
        assert!(d.line(VELOCITY, 100.5, Some(0.0)).is_none());
    }

    #[test]
    fn velocities_are_turned_by_the_heading_and_integrated() {
        let mut d = DvlDecoder::default();
        // 0.5 m/s forward, heading east, for 2 s in 0.2 s steps: 1 m east.
        let t0 = 1_700_000_000_000_000i64;
        let mut last = None;
        for k in 0..=10 {
            last = d.line(
                &velocity_at(t0 + k * 200_000, 0.5, true),
                10.0 + 0.2 * k as f64,
                Some(90.0),
            );
        }
        let n = last.expect("a fix");
        assert!(
            n.north_m.abs() < 1e-9 && (n.east_m - 1.0).abs() < 1e-9,
            "{n:?}"
        );
        let v = n.velocity_ned.expect("velocity");
        assert!(v[0].abs() < 1e-9 && (v[1] - 0.5).abs() < 1e-12);
        // No bottom lock: skipped and counted; no heading yet: nothing to integrate with.
        assert!(
            d.line(&velocity_at(t0 + 2_200_000, 0.5, false), 12.2, Some(90.0))
                .is_none()
        );
        assert_eq!(d.status.invalid, 1);
        assert!(DvlDecoder::default().line(VELOCITY, 1.0, None).is_none());
        assert!(d.line("not json", 1.0, None).is_none());
        assert_eq!(d.status.bad, 1);
    }

    #[test]
    fn reports_no_vehicle_makes_are_refused_and_counted() {
        let mut d = DvlDecoder::default();
        let far = r#"{"x": 1e300, "y": 0.0, "z": 1.0, "type": "position_local"}"#;
        assert!(d.line(far, 10.0, None).is_none());
        assert!(
            d.line(&velocity_at(1_000_000, 1e308, true), 10.1, Some(0.0))
                .is_none()
        );
        assert_eq!(
            (d.status.refused, d.status.positions, d.status.velocities),
            (2, 0, 0)
        );
        // Nothing was integrated: the next velocities start from where the vehicle stood.
        d.line(&velocity_at(2_000_000, 0.5, true), 10.2, Some(0.0));
        let n = d
            .line(&velocity_at(2_200_000, 0.5, true), 10.4, Some(0.0))
            .expect("a fix");
        assert!((n.north_m - 0.1).abs() < 1e-9, "{}", n.north_m);
        assert!(d.status.describe(10.5).contains("2 refused (implausible)"));
    }

    #[test]
    fn an_endpoint_that_accepts_and_hangs_up_is_tried_again_after_a_growing_wait() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
        let addr = listener.local_addr().expect("addr").to_string();
        let (tx, _rx) = crate::source::live::event_channel(16);
        let dvl = spawn_dvl(&addr, tx, None).expect("spawn");
        let accepted = crate::source::live::backoff::hang_up_on_every_connection(
            &listener,
            Duration::from_millis(2500),
        );
        let st = dvl.status();
        drop(dvl);
        // Waits of 0.25, 0.5, 1 and 2 s: at most five connections in 2.5 s (thousands a
        // second without a wait).
        assert!(
            (2..=5).contains(&accepted),
            "{accepted} connections in 2.5 s"
        );
        assert!(st.attempts >= 2, "{st:?}");
        assert!(
            st.describe(now_s()).contains("reconnecting (attempt"),
            "{st:?}"
        );
    }
}
