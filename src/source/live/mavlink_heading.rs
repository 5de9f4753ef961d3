//! Heading from the autopilot over MAVLink 2 (ArduSub through BlueOS's router): `ATTITUDE` yaw,
//! or `VFR_HUD` heading while no `ATTITUDE` has come for a second. Roll and pitch (`ATTITUDE`)
//! and depth (`VFR_HUD.alt`, which ArduSub fills with minus the depth) go out as
//! [`Vehicle`] events for the `/vehicle` channel; `LOCAL_POSITION_NED` (ArduSub's position
//! estimate, when it has one) goes out as [`crate::source::Nav`] events for the engine's ground
//! frame.
//!
//! `udpout:HOST:PORT` sends a HEARTBEAT to a router endpoint every second (BlueOS's "Ping360
//! Heading" endpoint on 14660 streams to whoever sent last) and reads what comes back;
//! `udpin:HOST:PORT` listens there for a router that sends to us. The first system that sends
//! a HEARTBEAT as an autopilot is followed, and only it: messages from any other component
//! (a GCS, a camera, a component that sends ATTITUDE without ever saying what it is) are counted
//! and ignored, before and after the autopilot is known. Frames are decoded by the `mavlink`
//! crate, so a bad frame (CRC, length) is skipped, never trusted; a position no vehicle has
//! ([`crate::source::Nav::implausible`]) is counted and refused.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{
    HEARTBEAT_DATA, MavAutopilot, MavMessage, MavModeFlag, MavState, MavType,
};
use mavlink::{MavHeader, MavlinkReader};

use super::channel::EventSender;
use super::heading_status::{SharedHeadingStatus, heard, update};
use super::now_s;
use crate::source::{Event, Heading, Vehicle};

/// Our identity on the MAVLink network: a companion-computer component of system 255 (a GCS).
const OUR_SYSTEM: u32 = 255;
const OUR_COMPONENT: u8 = 191;
/// How often udpout sends its HEARTBEAT.
const HEARTBEAT_EVERY: Duration = Duration::from_secs(1);
/// The largest ATTITUDE yaw taken (rad): a little over half a turn either way, as the
/// autopilot sends −π…π (some send 0…2π).
const MAX_YAW_RAD: f64 = 2.0 * std::f64::consts::PI + 0.01;

/// VFR_HUD is used only while ATTITUDE has been absent this long.
const ATTITUDE_FRESH: Duration = Duration::from_secs(1);

/// Which side opens the conversation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// We send HEARTBEATs to the address and read the replies.
    UdpOut,
    /// We listen on the address.
    UdpIn,
}

/// Parses `udpout:HOST:PORT` or `udpin:HOST:PORT` (after `mavlink:`).
pub fn parse(spec: &str) -> Result<(Mode, String), String> {
    let (mode, addr) = spec.split_once(':').ok_or_else(|| {
        format!("mavlink:{spec}: expected mavlink:udpout:HOST:PORT or mavlink:udpin:HOST:PORT")
    })?;
    let mode = match mode {
        "udpout" => Mode::UdpOut,
        "udpin" => Mode::UdpIn,
        _ => return Err(format!("mavlink:{spec}: expected udpout or udpin")),
    };
    if addr.rsplit_once(':').is_none() {
        return Err(format!("mavlink:{spec}: expected HOST:PORT"));
    }
    Ok((mode, addr.to_string()))
}

/// A HEARTBEAT frame from us, MAVLink 2.
pub fn heartbeat(sequence: u8) -> Vec<u8> {
    let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let header = MavHeader {
        system_id: OUR_SYSTEM,
        component_id: OUR_COMPONENT,
        sequence,
    };
    let mut out = Vec::new();
    let _ = mavlink::write_v2_msg(&mut out, header, &msg);
    out
}

/// What one autopilot message tells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// A heading (deg).
    Heading(f64),
    /// Roll and pitch (deg) with the latest depth (m), if any.
    Attitude {
        /// Roll (deg).
        roll_deg: f64,
        /// Pitch (deg).
        pitch_deg: f64,
        /// Depth (m, positive down).
        depth_m: Option<f64>,
    },
    /// The autopilot's position estimate in its local frame (LOCAL_POSITION_NED: x north,
    /// y east, z down, from its origin; velocities in the same frame), which ArduSub publishes
    /// when it has one (a DVL, say).
    Position(crate::source::Nav),
}

/// Follows one autopilot's heading messages.
#[derive(Debug, Default)]
pub struct HeadingFollower {
    /// The autopilot followed: (system, component), once known.
    pub autopilot: Option<(u32, u8)>,
    last_attitude: Option<Instant>,
    /// The latest depth (m) from VFR_HUD.
    depth_m: Option<f64>,
    /// When the last LOCAL_POSITION_NED came: ODOMETRY is used only while it is absent.
    last_local_position: Option<Instant>,
    /// Frames that failed to decode.
    pub bad: u64,
    /// Messages from components that are not the autopilot followed, ignored.
    pub ignored: u64,
    /// Position estimates refused ([`crate::source::Nav::implausible`]).
    pub refused: u64,
}

impl HeadingFollower {
    /// Decodes the frames of one datagram; returns the headings and attitudes they carry.
    pub fn datagram(&mut self, bytes: &[u8]) -> Vec<Reading> {
        let mut out = Vec::new();
        let mut r = MavlinkReader::new(bytes);
        loop {
            let (h, msg) = match r.read_any_message::<MavMessage>() {
                Ok(m) => m,
                Err(mavlink::error::MessageReadError::Io(_)) => break,
                Err(_) => {
                    self.bad += 1;
                    continue;
                }
            };
            let from = (h.system_id, h.component_id);
            match &msg {
                MavMessage::HEARTBEAT(hb)
                    if self.autopilot.is_none()
                        && hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID =>
                {
                    self.autopilot = Some(from);
                }
                _ => {}
            }
            if self.autopilot != Some(from) {
                self.ignored += 1;
                continue;
            }
            match msg {
                // A yaw beyond a turn (1e30 rad) is not a heading that wraps to a plausible one.
                MavMessage::ATTITUDE(a)
                    if a.yaw.is_finite() && f64::from(a.yaw).abs() <= MAX_YAW_RAD =>
                {
                    self.last_attitude = Some(Instant::now());
                    out.push(Reading::Heading(crate::geom::wrap360(
                        f64::from(a.yaw).to_degrees(),
                    )));
                    if a.roll.is_finite() && a.pitch.is_finite() {
                        out.push(Reading::Attitude {
                            roll_deg: f64::from(a.roll).to_degrees(),
                            pitch_deg: f64::from(a.pitch).to_degrees(),
                            depth_m: self.depth_m,
                        });
                    }
                }
                MavMessage::ODOMETRY(o)
                    if o.frame_id
                        == mavlink::dialects::ardupilotmega::MavFrame::MAV_FRAME_LOCAL_NED
                        && [o.x, o.y, o.z].iter().all(|x| x.is_finite())
                        && self
                            .last_local_position
                            .is_none_or(|t| t.elapsed() > ATTITUDE_FRESH) =>
                {
                    // Its velocity is in the child frame (the body's, usually): not used.
                    self.position(
                        crate::source::Nav {
                            time_s: 0.0,
                            north_m: f64::from(o.x),
                            east_m: f64::from(o.y),
                            depth_m: Some(f64::from(o.z)),
                            velocity_ned: None,
                        },
                        &mut out,
                    );
                }
                MavMessage::LOCAL_POSITION_NED(p)
                    if [p.x, p.y, p.z].iter().all(|x| x.is_finite()) =>
                {
                    self.last_local_position = Some(Instant::now());
                    let v = [p.vx, p.vy, p.vz].map(f64::from);
                    self.position(
                        crate::source::Nav {
                            time_s: 0.0,
                            north_m: f64::from(p.x),
                            east_m: f64::from(p.y),
                            depth_m: Some(f64::from(p.z)),
                            velocity_ned: v.iter().all(|x| x.is_finite()).then_some(v),
                        },
                        &mut out,
                    );
                }
                MavMessage::VFR_HUD(v) => {
                    if v.alt.is_finite() {
                        self.depth_m = Some(-f64::from(v.alt));
                    }
                    // VFR_HUD's heading is whole degrees 0–360: 32767 is no heading.
                    if self
                        .last_attitude
                        .is_none_or(|t| t.elapsed() > ATTITUDE_FRESH)
                        && (0..=360).contains(&v.heading)
                    {
                        out.push(Reading::Heading(crate::geom::wrap360(f64::from(v.heading))));
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// A position estimate, unless no vehicle can have it (counted).
    fn position(&mut self, n: crate::source::Nav, out: &mut Vec<Reading>) {
        if n.implausible().is_some() {
            self.refused += 1;
        } else {
            out.push(Reading::Position(n));
        }
    }
}

fn resolve(addr: &str) -> Result<SocketAddr, String> {
    addr.to_socket_addrs()
        .map_err(|e| format!("{addr}: {e}"))?
        .next()
        .ok_or_else(|| format!("{addr}: no address"))
}

/// Runs the input until `stop`: headings go to `tx`.
pub fn spawn(
    mode: Mode,
    addr: &str,
    tx: EventSender,
    stop: Arc<AtomicBool>,
    status: SharedHeadingStatus,
) -> Result<std::thread::JoinHandle<()>, String> {
    let target = resolve(addr)?;
    let sock = match mode {
        Mode::UdpIn => UdpSocket::bind(target),
        Mode::UdpOut => UdpSocket::bind(super::link::local_for(target)),
    }
    .map_err(|e| format!("mavlink {addr}: {e}"))?;
    sock.set_read_timeout(Some(Duration::from_millis(50)))
        .map_err(|e| e.to_string())?;
    Ok(std::thread::spawn(move || {
        let mut follower = HeadingFollower::default();
        let mut peer: Option<SocketAddr> = None;
        let mut last_hb: Option<Instant> = None;
        let mut seq = 0u8;
        let mut buf = [0u8; 2048];
        while !stop.load(Ordering::Relaxed) {
            if mode == Mode::UdpOut && last_hb.is_none_or(|t| t.elapsed() >= HEARTBEAT_EVERY) {
                let _ = sock.send_to(&heartbeat(seq), target);
                seq = seq.wrapping_add(1);
                last_hb = Some(Instant::now());
            }
            let Ok((n, from)) = sock.recv_from(&mut buf) else {
                continue;
            };
            // Once a sender is known, datagrams from anyone else are not read.
            if peer.is_some_and(|p| p != from) {
                continue;
            }
            let t = now_s();
            let readings = follower.datagram(&buf[..n]);
            if follower.autopilot.is_some() {
                peer.get_or_insert(from);
            }
            update(&status, |s| {
                s.autopilot = follower.autopilot;
                s.bad = follower.bad;
                s.ignored = follower.ignored;
                s.refused_navs = follower.refused;
            });
            for r in readings {
                match r {
                    Reading::Heading(degrees) => {
                        heard(&status, t, degrees);
                        tx.send(Event::Heading(Heading { time_s: t, degrees }));
                    }
                    Reading::Attitude {
                        roll_deg,
                        pitch_deg,
                        depth_m,
                    } => {
                        tx.send(Event::Vehicle(Vehicle {
                            time_s: t,
                            roll_deg,
                            pitch_deg,
                            depth_m,
                        }));
                    }
                    Reading::Position(n) => {
                        update(&status, |s| {
                            s.navs += 1;
                            s.last_nav_s = Some(t);
                        });
                        tx.send(Event::Nav(crate::source::Nav { time_s: t, ..n }));
                    }
                }
            }
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{ATTITUDE_DATA, VFR_HUD_DATA};

    fn frame(sys: u32, msg: &MavMessage) -> Vec<u8> {
        let mut out = Vec::new();
        let h = MavHeader {
            system_id: sys,
            component_id: 1,
            sequence: 0,
        };
        mavlink::write_v2_msg(&mut out, h, msg).expect("encode");
        out
    }

    fn autopilot_heartbeat(sys: u32) -> Vec<u8> {
        frame(
            sys,
            &MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_SUBMARINE,
                autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }),
        )
    }

    fn attitude(sys: u32, yaw_rad: f32) -> Vec<u8> {
        frame(
            sys,
            &MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: yaw_rad,
                ..Default::default()
            }),
        )
    }

    #[test]
    fn attitude_yaw_is_the_heading_and_vfr_hud_only_a_fallback() {
        let mut f = HeadingFollower::default();
        let mut d = autopilot_heartbeat(1);
        d.extend(attitude(1, -std::f32::consts::FRAC_PI_2));
        let h = headings(f.datagram(&d));
        assert_eq!(f.autopilot, Some((1, 1)));
        assert_eq!(h.len(), 1);
        assert!((h[0] - 270.0).abs() < 1e-4, "{h:?}");
        let hud = frame(
            1,
            &MavMessage::VFR_HUD(VFR_HUD_DATA {
                heading: 45,
                ..Default::default()
            }),
        );
        assert!(headings(f.datagram(&hud)).is_empty(), "ATTITUDE is fresh");
        let mut fresh = HeadingFollower::default();
        fresh.datagram(&autopilot_heartbeat(1));
        assert_eq!(headings(fresh.datagram(&hud)), vec![45.0]);
    }

    #[test]
    fn absurd_yaws_and_hud_headings_are_no_headings() {
        let mut f = HeadingFollower::default();
        let mut d = autopilot_heartbeat(1);
        d.extend(attitude(1, 1e30));
        assert!(headings(f.datagram(&d)).is_empty(), "yaw 1e30 rad");
        let hud = |heading: i16| {
            frame(
                1,
                &MavMessage::VFR_HUD(VFR_HUD_DATA {
                    heading,
                    ..Default::default()
                }),
            )
        };
        let mut fresh = HeadingFollower::default();
        fresh.datagram(&autopilot_heartbeat(1));
        assert!(
            headings(fresh.datagram(&hud(32767))).is_empty(),
            "heading 32767"
        );
        assert!(headings(fresh.datagram(&hud(-5))).is_empty(), "heading -5");
        assert_eq!(headings(fresh.datagram(&hud(360))), vec![0.0]);
    }

    fn headings(r: Vec<Reading>) -> Vec<f64> {
        r.into_iter()
            .filter_map(|r| match r {
                Reading::Heading(d) => Some(d),
                Reading::Attitude { .. } | Reading::Position(_) => None,
            })
            .collect()
    }

    #[test]
    fn attitude_gives_roll_and_pitch_with_the_depth_from_vfr_hud() {
        let mut f = HeadingFollower::default();
        f.datagram(&autopilot_heartbeat(1));
        let hud = frame(
            1,
            &MavMessage::VFR_HUD(VFR_HUD_DATA {
                alt: -3.5,
                heading: 10,
                ..Default::default()
            }),
        );
        f.datagram(&hud);
        let a = frame(
            1,
            &MavMessage::ATTITUDE(ATTITUDE_DATA {
                roll: 0.1,
                pitch: -0.05,
                yaw: 0.0,
                ..Default::default()
            }),
        );
        let r = f.datagram(&a);
        let Some(Reading::Attitude {
            roll_deg,
            pitch_deg,
            depth_m,
        }) = r.get(1).copied()
        else {
            panic!("an attitude after the heading: {r:?}");
        };
        assert!((roll_deg - 5.7296).abs() < 1e-3, "{roll_deg}");
        assert!((pitch_deg + 2.8648).abs() < 1e-3, "{pitch_deg}");
        assert_eq!(depth_m, Some(3.5));
    }

    #[test]
    fn local_position_ned_is_the_vehicle_position() {
        use mavlink::dialects::ardupilotmega::LOCAL_POSITION_NED_DATA;
        let mut f = HeadingFollower::default();
        f.datagram(&autopilot_heartbeat(1));
        let pos = frame(
            1,
            &MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: 5,
                x: 12.5,
                y: -3.25,
                z: 4.0,
                vx: 0.25,
                vy: 0.0,
                vz: f32::NAN,
            }),
        );
        let got: Vec<_> = f
            .datagram(&pos)
            .into_iter()
            .filter_map(|r| match r {
                Reading::Position(n) => Some(n),
                _ => None,
            })
            .collect();
        assert_eq!(got.len(), 1);
        let n = got[0];
        assert_eq!((n.north_m, n.east_m, n.depth_m), (12.5, -3.25, Some(4.0)));
        assert_eq!(n.velocity_ned, None, "a NaN component makes no velocity");
        // Another system's position is not followed.
        let other = frame(
            7,
            &MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: 5,
                x: 1.0,
                y: 1.0,
                z: 1.0,
                vx: 0.0,
                vy: 0.0,
                vz: 0.0,
            }),
        );
        assert!(f.datagram(&other).is_empty());
    }

    #[test]
    fn odometry_in_the_local_ned_frame_stands_in_for_local_position_ned() {
        use mavlink::dialects::ardupilotmega::{LOCAL_POSITION_NED_DATA, MavFrame, ODOMETRY_DATA};
        let odometry = |frame_id: MavFrame, x: f32| {
            frame(
                1,
                &MavMessage::ODOMETRY(ODOMETRY_DATA {
                    x,
                    y: 2.0,
                    z: 3.0,
                    frame_id,
                    ..Default::default()
                }),
            )
        };
        let positions = |r: Vec<Reading>| -> Vec<f64> {
            r.into_iter()
                .filter_map(|r| match r {
                    Reading::Position(n) => Some(n.north_m),
                    _ => None,
                })
                .collect()
        };
        let mut f = HeadingFollower::default();
        f.datagram(&autopilot_heartbeat(1));
        assert_eq!(
            positions(f.datagram(&odometry(MavFrame::MAV_FRAME_LOCAL_NED, 5.0))),
            [5.0]
        );
        assert!(
            positions(f.datagram(&odometry(MavFrame::MAV_FRAME_BODY_FRD, 6.0))).is_empty(),
            "another frame is not a position"
        );
        let local = frame(
            1,
            &MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                x: 7.0,
                ..Default::default()
            }),
        );
        assert_eq!(positions(f.datagram(&local)), [7.0]);
        assert!(
            positions(f.datagram(&odometry(MavFrame::MAV_FRAME_LOCAL_NED, 8.0))).is_empty(),
            "LOCAL_POSITION_NED is preferred while it comes"
        );
        // Magnitudes no vehicle has are refused and counted, from either message.
        let absurd = frame(
            1,
            &MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                x: 3e38,
                ..Default::default()
            }),
        );
        assert!(positions(f.datagram(&absurd)).is_empty());
        let mut fresh = HeadingFollower::default();
        fresh.datagram(&autopilot_heartbeat(1));
        assert!(
            positions(fresh.datagram(&odometry(MavFrame::MAV_FRAME_LOCAL_NED, 1e38))).is_empty()
        );
        assert_eq!((f.refused, fresh.refused), (1, 1));
    }

    #[test]
    fn another_system_and_broken_frames_are_ignored() {
        let mut f = HeadingFollower::default();
        f.datagram(&autopilot_heartbeat(1));
        assert!(f.datagram(&attitude(2, 1.0)).is_empty());
        let mut bad = attitude(1, 1.0);
        let n = bad.len();
        bad[n - 1] ^= 0xFF; // CRC
        assert!(f.datagram(&bad).is_empty());
        assert_eq!(headings(f.datagram(&attitude(1, 0.5))).len(), 1);
    }

    #[test]
    fn a_component_without_an_autopilot_heartbeat_never_becomes_the_heading_source() {
        // A GCS-like component (255/190) sends ATTITUDE before the autopilot's first
        // HEARTBEAT: it is counted and ignored, and the autopilot is followed once it says so.
        let mut f = HeadingFollower::default();
        let hijack = {
            let mut out = Vec::new();
            let h = MavHeader {
                system_id: 255,
                component_id: 190,
                sequence: 0,
            };
            let msg = MavMessage::ATTITUDE(ATTITUDE_DATA {
                yaw: 2.8,
                ..Default::default()
            });
            mavlink::write_v2_msg(&mut out, h, &msg).expect("encode");
            out
        };
        for _ in 0..5 {
            assert!(headings(f.datagram(&hijack)).is_empty());
        }
        assert_eq!((f.autopilot, f.ignored), (None, 5));
        assert!(
            headings(f.datagram(&attitude(1, 0.5))).is_empty(),
            "no heartbeat yet"
        );
        f.datagram(&autopilot_heartbeat(1));
        assert_eq!(f.autopilot, Some((1, 1)));
        let h = headings(f.datagram(&attitude(1, 0.5)));
        assert!(
            h.len() == 1 && (h[0] - 0.5f64.to_degrees()).abs() < 1e-4,
            "{h:?}"
        );
        assert!(headings(f.datagram(&hijack)).is_empty());
        assert_eq!(f.ignored, 7);
    }

    #[test]
    fn our_heartbeat_is_a_valid_mavlink2_frame() {
        let hb = heartbeat(7);
        let mut r = MavlinkReader::new(&hb[..]);
        let (h, msg) = r.read_any_message::<MavMessage>().expect("decodes");
        assert_eq!((h.system_id, h.component_id, h.sequence), (255, 191, 7));
        assert!(matches!(msg, MavMessage::HEARTBEAT(_)));
        assert_eq!(hb[0], 0xFD, "MAVLink 2");
    }
}
