//! Controller output: one UDP datagram per extraction update, only to the address the user gave.
//! JSON: `{"time_s", "valid", "id", "rho_m", "alpha_deg", "alpha_robot_deg", "age_s", "walls",
//! "motion", "alarms"}` (null values when no wall lies in the target sector; `id` is the target
//! wall's id, as in the `extract` line; `motion` the motion used and the sweep's velocity with
//! its σ and observable axes; `alarms` lists what this ping raised).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};

use serde::Serialize;

use crate::engine::Snapshot;
use crate::engine::alarms::Alarm;
use crate::report::foxglove::TargetJson;

/// The datagram: the target as `/target` carries it (one shape for both), and the alarms.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ControllerMessage {
    /// The target, the walls' count and the motion used ([`TargetJson`]).
    #[serde(flatten)]
    pub target: TargetJson,
    /// Alarms this ping raised (wall too close, target lost, target switched).
    pub alarms: Vec<Alarm>,
}

impl ControllerMessage {
    /// The message for a snapshot and the alarms it raised.
    pub fn from_snapshot(s: &Snapshot, alarms: &[Alarm]) -> Self {
        Self {
            target: crate::report::foxglove::target_json(s),
            alarms: alarms.to_vec(),
        }
    }
}

/// What the controller sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Output {
    /// The JSON datagram above (`udp://HOST:PORT`).
    Json,
    /// MAVLink OBSTACLE_DISTANCE (`mavlink:udpout:HOST:PORT`), with its frame sequence.
    Obstacles(u8),
}

/// A UDP sender to one address.
pub struct Controller {
    sock: UdpSocket,
    to: SocketAddr,
    output: Output,
    /// The address as given (`udp://…` or `mavlink:udpout:…`).
    pub spec: String,
    /// Datagrams sent.
    pub sent: u64,
}

/// Where the controller's messages go, parsed once: `udp://HOST:PORT` (JSON datagrams) or
/// `mavlink:udpout:HOST:PORT` (OBSTACLE_DISTANCE).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerAddr {
    /// JSON datagrams to `HOST:PORT`.
    Json(String),
    /// MAVLink OBSTACLE_DISTANCE to `HOST:PORT`.
    Mavlink(String),
}

impl ControllerAddr {
    /// Reads an address: the scheme, then a host and a port (1–65535), without resolving or
    /// opening anything (the command line and the console's field refuse a typo before a dive
    /// starts).
    pub fn parse(spec: &str) -> Result<Self, String> {
        let (addr, kind): (&str, fn(String) -> Self) =
            if let Some(a) = crate::source::live::link::udp_peer(spec) {
                (a, Self::Json)
            } else if let Some(a) = spec.strip_prefix("mavlink:udpout:") {
                (a, Self::Mavlink)
            } else {
                return Err(format!(
                    "{spec}: expected udp://HOST:PORT or mavlink:udpout:HOST:PORT"
                ));
            };
        match addr.rsplit_once(':') {
            Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok_and(|p| p > 0) => {
                Ok(kind(addr.to_string()))
            }
            _ => Err(format!("{spec}: expected HOST:PORT after the scheme")),
        }
    }

    /// The `HOST:PORT` part.
    pub fn host_port(&self) -> &str {
        match self {
            Self::Json(a) | Self::Mavlink(a) => a,
        }
    }
}

/// Checks the form of a controller address without opening anything ([`ControllerAddr::parse`]).
pub fn check_spec(spec: &str) -> Result<(), String> {
    ControllerAddr::parse(spec).map(|_| ())
}

impl Controller {
    /// Parses `udp://HOST:PORT` (JSON) or `mavlink:udpout:HOST:PORT` (OBSTACLE_DISTANCE) and
    /// opens a socket on the interface that routes there.
    pub fn open(spec: &str) -> Result<Self, String> {
        let parsed = ControllerAddr::parse(spec)?;
        let output = match parsed {
            ControllerAddr::Json(_) => Output::Json,
            ControllerAddr::Mavlink(_) => Output::Obstacles(0),
        };
        let to = parsed
            .host_port()
            .to_socket_addrs()
            .map_err(|e| format!("{spec}: {e}"))?
            .next()
            .ok_or_else(|| format!("{spec}: no address"))?;
        let sock = UdpSocket::bind(crate::source::live::link::local_for(to))
            .map_err(|e| format!("{spec}: {e}"))?;
        Ok(Self {
            sock,
            to,
            output,
            spec: spec.to_string(),
            sent: 0,
        })
    }

    /// Sends the message for a snapshot and the alarms it raised; returns the datagram in words
    /// (the JSON text, or what the MAVLink frame says), or why it could not be sent (a send
    /// failure is the caller's to count, never fatal).
    pub fn send(&mut self, s: &Snapshot, alarms: &[Alarm]) -> Result<String, String> {
        let (data, text) = match &mut self.output {
            Output::Json => {
                let data = serde_json::to_vec(&ControllerMessage::from_snapshot(s, alarms))
                    .map_err(|e| e.to_string())?;
                let text = String::from_utf8_lossy(&data).into_owned();
                (data, text)
            }
            Output::Obstacles(seq) => {
                *seq = seq.wrapping_add(1);
                // A companion computer's component of the GCS system.
                let data = super::obstacle_distance::frame(s, 255, 191, *seq);
                let (d, max) = super::obstacle_distance::sector_distances(s);
                let nearest = d.iter().copied().filter(|&c| c <= max).min().unwrap_or(max);
                let text = format!(
                    "OBSTACLE_DISTANCE #{seq}: {} sectors of 5°, nearest {:.2} m, max {:.2} m",
                    d.len(),
                    f64::from(nearest) / 100.0,
                    f64::from(max) / 100.0
                );
                (data, text)
            }
        };
        self.sock
            .send_to(&data, self.to)
            .map_err(|e| format!("{}: {e}", self.spec))?;
        self.sent += 1;
        Ok(text)
    }
}

#[cfg(test)]
mod route_tests {
    use super::*;

    #[test]
    fn the_datagram_says_the_motion_used_and_the_sweep_s_velocity_with_its_sigma() {
        use crate::engine::motion::{Axis, MotionEstimate, MotionSource};
        let s = Snapshot {
            motion_source: MotionSource::Sweep,
            motion: Some(MotionEstimate {
                velocity_ne: [0.2, -0.05],
                covariance: [[0.0001, 0.0], [0.0, 0.04]],
                axes: [
                    Axis {
                        dir_ne: [1.0, 0.0],
                        sigma_mps: 0.01,
                        observable: true,
                    },
                    Axis {
                        dir_ne: [0.0, 1.0],
                        sigma_mps: 0.2,
                        observable: false,
                    },
                ],
                echoes: 300,
                walls: 2,
                moving: true,
            }),
            ..Snapshot::default()
        };
        let v = serde_json::to_value(ControllerMessage::from_snapshot(&s, &[])).expect("json");
        assert_eq!(v["motion"]["source"], "sweep");
        assert_eq!(v["motion"]["velocity_ne"], serde_json::json!([0.2, -0.05]));
        assert_eq!(v["motion"]["observable"], "one");
        let sigma = v["motion"]["velocity_sigma_ne"][0].as_f64().expect("sigma");
        assert!((sigma - 0.01).abs() < 1e-9, "{v}");
        // The target's fields stay at the top level, as before.
        assert_eq!(v["valid"], false);
        assert!(v.get("rho_m").is_some() && v.get("walls").is_some());
        let still =
            serde_json::to_value(ControllerMessage::from_snapshot(&Snapshot::default(), &[]))
                .expect("json");
        assert_eq!(still["motion"]["source"], "none");
        assert!(still["motion"].get("velocity_ne").is_none());
    }

    #[test]
    fn the_datagram_carries_the_alarms_raised() {
        use crate::engine::alarms::{Alarm, AlarmKind};
        let s = Snapshot::default();
        let quiet = serde_json::to_value(ControllerMessage::from_snapshot(&s, &[])).expect("j");
        assert_eq!(quiet["alarms"], serde_json::json!([]));
        let a = Alarm {
            time_s: 3.5,
            kind: AlarmKind::TooClose {
                id: 7,
                distance_m: 0.4,
            },
        };
        let v = serde_json::to_value(ControllerMessage::from_snapshot(&s, &[a])).expect("j");
        assert_eq!(
            v["alarms"],
            serde_json::json!([{"time_s": 3.5, "kind": "too_close", "id": 7, "distance_m": 0.4}])
        );
    }

    #[test]
    fn a_loopback_controller_gets_a_loopback_socket() {
        let c = Controller::open("udp://127.0.0.1:9").expect("open");
        let local = c.sock.local_addr().expect("bound");
        assert!(local.ip().is_loopback(), "{local}");
    }
}
