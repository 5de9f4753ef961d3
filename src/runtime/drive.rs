//! Driving an ArduSub vehicle along the wall (`live --drive mavlink:udpout:HOST:PORT`): the
//! follower's set-points go out as MAVLink at every tick (≥ 5 Hz), only while the operator has
//! engaged it and every safety rule holds.
//!
//! Two ways to command, as ArduSub takes them (ArduSub/GCS_Mavlink.cpp, joystick.cpp):
//! - **velocity**: SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_BODY_OFFSET_NED with only vx, vy,
//!   vz and yaw_rate used (position, acceleration and yaw ignored), which ArduSub obeys in
//!   GUIDED mode only, and GUIDED needs the autopilot's position estimate (a DVL);
//! - **sticks**: MANUAL_CONTROL (x forward, y right, r yaw, −1000…1000; z throttle 0…1000 with
//!   500 neutral), which ArduSub obeys in ALT_HOLD and STABILIZE without any position: forward
//!   and lateral are thrust, so the set-points are scaled by `stick_full_mps` and
//!   `stick_full_dps` (the vehicle's speed and yaw rate at full stick, to be measured on it).
//!
//! It stops the vehicle (a zero command once, then nothing but heartbeats) when the follower
//! holds it (no target, a target older than 1 s, a stale heading), the operator aborts or
//! disengages; it sends nothing but heartbeats while the autopilot is not heard (link stale),
//! is disarmed or is in another mode, and says why. NAMED_VALUE_FLOAT `WALL_D` (ρ*, m) and
//! `WALL_A` (α* relative to the heading, deg) go out with every tick that has a target, for a
//! ground station to show.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};

use mavlink::dialects::ardupilotmega::{
    MANUAL_CONTROL_DATA, MavFrame, MavMessage, MavModeFlag, NAMED_VALUE_FLOAT_DATA,
    PositionTargetTypemask, SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use mavlink::{MavHeader, MavlinkReader};

use crate::control::wall_follow::{Command, FollowInput, FollowOutput, FollowParams, WallFollower};
use crate::source::live::mavlink_heading::heartbeat;

/// Our identity: a companion computer's component of the GCS system.
const OUR_SYSTEM: u32 = 255;
const OUR_COMPONENT: u8 = 191;
/// ArduSub's mode numbers (ArduSub/defines.h, control_mode_t).
const STABILIZE: u32 = 0;
const ALT_HOLD: u32 = 2;
const GUIDED: u32 = 4;

/// How the set-points are sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DriveMode {
    /// SET_POSITION_TARGET_LOCAL_NED velocities in GUIDED (needs a position estimate).
    #[default]
    Velocity,
    /// MANUAL_CONTROL sticks in ALT_HOLD or STABILIZE (no position needed).
    Sticks,
}

/// The drive's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveConfig {
    /// Velocity set-points or sticks.
    pub mode: DriveMode,
    /// The follower's settings.
    pub follow: FollowParams,
    /// Speed at full stick, forward or sideways (m/s), for sticks.
    pub stick_full_mps: f64,
    /// Yaw rate at full stick (deg/s), for sticks.
    pub stick_full_dps: f64,
    /// The autopilot unheard this long is a stale link (s).
    pub link_timeout_s: f64,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            mode: DriveMode::Velocity,
            follow: FollowParams::default(),
            stick_full_mps: 1.0,
            stick_full_dps: 60.0,
            link_timeout_s: 3.0,
        }
    }
}

/// Why nothing moves the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Halt {
    /// The operator has not engaged (or disengaged).
    NotEngaged,
    /// The operator pressed abort.
    Aborted,
    /// No HEARTBEAT from the autopilot for this long (s), or never.
    LinkStale(Option<f64>),
    /// The autopilot is disarmed.
    Disarmed,
    /// The autopilot is in a mode the command is not for.
    WrongMode {
        /// Its mode number.
        mode: u32,
        /// What the drive needs.
        needs: &'static str,
    },
    /// The follower holds the vehicle.
    Follower(String),
}

impl std::fmt::Display for Halt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Halt::NotEngaged => write!(f, "not engaged"),
            Halt::Aborted => write!(f, "aborted by the operator"),
            Halt::LinkStale(None) => write!(f, "no heartbeat from the autopilot yet"),
            Halt::LinkStale(Some(s)) => write!(f, "autopilot silent for {s:.1} s"),
            Halt::Disarmed => write!(f, "autopilot disarmed"),
            Halt::WrongMode { mode, needs } => {
                write!(f, "autopilot in mode {mode}; the drive needs {needs}")
            }
            Halt::Follower(why) => write!(f, "{why}"),
        }
    }
}

/// What the autopilot last said of itself.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Autopilot {
    system: u8,
    component: u8,
    mode: u32,
    armed: bool,
    heard_s: f64,
}

/// One tick's result: the frames to send and what was decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// MAVLink frames, in order.
    pub frames: Vec<Vec<u8>>,
    /// The command sent, when one was.
    pub sent: Option<Command>,
    /// Why the vehicle is not driven, when it is not.
    pub halt: Option<Halt>,
    /// The follower's decision, when it ran.
    pub output: Option<FollowOutput>,
}

/// The drive's state: the follower, the engagement, what the autopilot said.
#[derive(Debug, Clone)]
pub struct Driver {
    cfg: DriveConfig,
    follower: WallFollower,
    engaged: bool,
    aborted: bool,
    autopilot: Option<Autopilot>,
    sequence: u8,
    last_heartbeat_s: Option<f64>,
    /// A zero command went out since the last real one.
    zeroed: bool,
    /// Commands sent (zeros included).
    pub commands_sent: u64,
}

impl Driver {
    /// A driver, disengaged.
    pub fn new(cfg: DriveConfig) -> Result<Self, String> {
        Ok(Self {
            follower: WallFollower::new(cfg.follow)?,
            cfg,
            engaged: false,
            aborted: false,
            autopilot: None,
            sequence: 0,
            last_heartbeat_s: None,
            zeroed: true,
            commands_sent: 0,
        })
    }

    /// Engages: the vehicle is driven from the next tick, if every rule holds.
    pub fn engage(&mut self) {
        self.engaged = true;
        self.aborted = false;
    }

    /// Disengages (a zero command goes out at the next tick).
    pub fn disengage(&mut self) {
        self.engaged = false;
    }

    /// The operator's abort: a zero command at the next tick, then nothing until engaged again.
    pub fn abort(&mut self) {
        self.aborted = true;
        self.engaged = false;
    }

    /// True while engaged.
    pub fn engaged(&self) -> bool {
        self.engaged
    }

    /// Takes a datagram from the autopilot's side: its HEARTBEATs say its mode and arming.
    pub fn received(&mut self, now_s: f64, bytes: &[u8]) {
        let mut r = MavlinkReader::new(bytes);
        loop {
            let (h, msg) = match r.read_any_message::<MavMessage>() {
                Ok(m) => m,
                Err(mavlink::error::MessageReadError::Io(_)) => break,
                Err(_) => continue,
            };
            if let MavMessage::HEARTBEAT(hb) = msg
                && hb.autopilot
                    != mavlink::dialects::ardupilotmega::MavAutopilot::MAV_AUTOPILOT_INVALID
            {
                self.autopilot = Some(Autopilot {
                    system: u8::try_from(h.system_id).unwrap_or(1),
                    component: h.component_id,
                    mode: hb.custom_mode,
                    armed: hb
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                    heard_s: now_s,
                });
            }
        }
    }

    /// Why the vehicle may not be driven now, before the follower is asked.
    fn gate(&self, now_s: f64) -> Option<Halt> {
        if self.aborted {
            return Some(Halt::Aborted);
        }
        if !self.engaged {
            return Some(Halt::NotEngaged);
        }
        let Some(a) = self.autopilot else {
            return Some(Halt::LinkStale(None));
        };
        let silent = now_s - a.heard_s;
        if silent > self.cfg.link_timeout_s {
            return Some(Halt::LinkStale(Some(silent)));
        }
        if !a.armed {
            return Some(Halt::Disarmed);
        }
        let ok = match self.cfg.mode {
            DriveMode::Velocity => a.mode == GUIDED,
            DriveMode::Sticks => a.mode == ALT_HOLD || a.mode == STABILIZE,
        };
        if !ok {
            let needs = match self.cfg.mode {
                DriveMode::Velocity => "GUIDED (4)",
                DriveMode::Sticks => "ALT_HOLD (2) or STABILIZE (0)",
            };
            return Some(Halt::WrongMode {
                mode: a.mode,
                needs,
            });
        }
        None
    }

    /// One tick at `now_s` with the follower's inputs: the frames to send.
    pub fn tick(&mut self, now_s: f64, input: &FollowInput) -> Tick {
        let mut frames = Vec::new();
        if self
            .last_heartbeat_s
            .is_none_or(|t| now_s - t >= 1.0 || now_s < t)
        {
            self.last_heartbeat_s = Some(now_s);
            frames.push(heartbeat(self.next_sequence()));
        }
        let mut tick = Tick {
            frames,
            sent: None,
            halt: self.gate(now_s),
            output: None,
        };
        // The autopilot can take a command only when it is heard, armed and in the mode.
        let can_command = !matches!(
            tick.halt,
            Some(Halt::LinkStale(_) | Halt::Disarmed | Halt::WrongMode { .. })
        );
        if tick.halt.is_none() {
            let out = self.follower.step(input);
            tick.output = Some(out);
            if let Some(s) = out.stopped
                && !matches!(s, crate::control::wall_follow::StopReason::WallAhead { .. })
            {
                tick.halt = Some(Halt::Follower(s.to_string()));
            } else {
                self.send(&mut tick, now_s, out.command);
                self.zeroed = false;
            }
            if let Some(t) = input.target {
                self.values(&mut tick, now_s, t.rho_m, t.alpha_robot_deg);
            }
        }
        if tick.halt.is_some() && !self.zeroed && can_command {
            self.send(&mut tick, now_s, Command::default());
            self.zeroed = true;
        }
        tick
    }

    fn next_sequence(&mut self) -> u8 {
        self.sequence = self.sequence.wrapping_add(1);
        self.sequence
    }

    fn header(&mut self) -> MavHeader {
        MavHeader {
            system_id: OUR_SYSTEM,
            component_id: OUR_COMPONENT,
            sequence: self.next_sequence(),
        }
    }

    fn target(&self) -> (u8, u8) {
        self.autopilot.map_or((1, 1), |a| (a.system, a.component))
    }

    /// Encodes `c` as the mode says and adds it to the tick.
    fn send(&mut self, tick: &mut Tick, now_s: f64, c: Command) {
        let (system, component) = self.target();
        let msg = match self.cfg.mode {
            DriveMode::Velocity => {
                let ignore = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Z_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AX_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AY_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AZ_IGNORE
                    | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE;
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
                    time_boot_ms: (now_s * 1000.0).rem_euclid(u32::MAX as f64) as u32,
                    target_system: system,
                    target_component: component,
                    // BODY_OFFSET_NED, which every ArduSub with velocity control takes (newer
                    // ones also take its successor BODY_FRD, older ones do not).
                    #[allow(deprecated)]
                    coordinate_frame: MavFrame::MAV_FRAME_BODY_OFFSET_NED,
                    type_mask: ignore,
                    vx: c.surge_mps as f32,
                    vy: c.sway_mps as f32,
                    vz: 0.0,
                    yaw_rate: c.yaw_rate_dps.to_radians() as f32,
                    ..Default::default()
                })
            }
            DriveMode::Sticks => {
                let stick =
                    |v: f64, full: f64| (v / full * 1000.0).round().clamp(-1000.0, 1000.0) as i16;
                MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
                    target: system,
                    x: stick(c.surge_mps, self.cfg.stick_full_mps),
                    y: stick(c.sway_mps, self.cfg.stick_full_mps),
                    z: 500,
                    r: stick(c.yaw_rate_dps, self.cfg.stick_full_dps),
                    buttons: 0,
                })
            }
        };
        let mut out = Vec::new();
        let header = self.header();
        if mavlink::write_v2_msg(&mut out, header, &msg).is_ok() {
            tick.frames.push(out);
            tick.sent = Some(c);
            self.commands_sent += 1;
        }
    }

    /// NAMED_VALUE_FLOAT `WALL_D` and `WALL_A`.
    fn values(&mut self, tick: &mut Tick, now_s: f64, rho_m: f64, alpha_deg: f64) {
        for (name, value) in [("WALL_D", rho_m), ("WALL_A", alpha_deg)] {
            let msg = MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                time_boot_ms: (now_s * 1000.0).rem_euclid(u32::MAX as f64) as u32,
                value: value as f32,
                name: name.into(),
            });
            let mut out = Vec::new();
            let header = self.header();
            if mavlink::write_v2_msg(&mut out, header, &msg).is_ok() {
                tick.frames.push(out);
            }
        }
    }
}

/// What ArduSub makes of one of our command frames, as the velocity set-point it flies
/// (`None` for any other frame): a fake autopilot's side of the drive, for the closed-loop
/// simulation and the tests. Sticks are read back with the config's full-stick scales, as a
/// vehicle calibrated to them would move.
pub fn command_from_frame(bytes: &[u8], cfg: &DriveConfig) -> Option<Command> {
    let (_, msg) = MavlinkReader::new(bytes)
        .read_any_message::<MavMessage>()
        .ok()?;
    match msg {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => Some(Command {
            surge_mps: f64::from(s.vx),
            sway_mps: f64::from(s.vy),
            yaw_rate_dps: f64::from(s.yaw_rate).to_degrees(),
        }),
        MavMessage::MANUAL_CONTROL(m) => Some(Command {
            surge_mps: f64::from(m.x) / 1000.0 * cfg.stick_full_mps,
            sway_mps: f64::from(m.y) / 1000.0 * cfg.stick_full_mps,
            yaw_rate_dps: f64::from(m.r) / 1000.0 * cfg.stick_full_dps,
        }),
        _ => None,
    }
}

/// A HEARTBEAT as ArduSub sends it (system 1, component 1): `mode` and armed, for a fake
/// autopilot.
pub fn ardusub_heartbeat(mode: DriveMode) -> Vec<u8> {
    use mavlink::dialects::ardupilotmega::{HEARTBEAT_DATA, MavAutopilot, MavState, MavType};
    let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: match mode {
            DriveMode::Velocity => GUIDED,
            DriveMode::Sticks => ALT_HOLD,
        },
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let mut out = Vec::new();
    let h = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let _ = mavlink::write_v2_msg(&mut out, h, &msg);
    out
}

/// The drive on its socket: sends each tick's frames to the autopilot's address and reads what
/// comes back on the same socket (udpout, as BlueOS's MAVLink router expects).
pub struct DriveLink {
    sock: UdpSocket,
    to: SocketAddr,
    /// The driver.
    pub driver: Driver,
    /// Datagrams that could not be sent.
    pub send_errors: u64,
}

impl DriveLink {
    /// Opens `mavlink:udpout:HOST:PORT`.
    pub fn open(spec: &str, cfg: DriveConfig) -> Result<Self, String> {
        let addr = spec
            .strip_prefix("mavlink:udpout:")
            .ok_or_else(|| format!("{spec}: expected mavlink:udpout:HOST:PORT"))?;
        let to = addr
            .to_socket_addrs()
            .map_err(|e| format!("{spec}: {e}"))?
            .next()
            .ok_or_else(|| format!("{spec}: no address"))?;
        let sock = UdpSocket::bind(crate::source::live::link::local_for(to))
            .map_err(|e| format!("{spec}: {e}"))?;
        sock.set_nonblocking(true)
            .map_err(|e| format!("{spec}: {e}"))?;
        Ok(Self {
            sock,
            to,
            driver: Driver::new(cfg)?,
            send_errors: 0,
        })
    }

    /// The local address the autopilot answers to.
    pub fn local_addr(&self) -> Result<SocketAddr, String> {
        self.sock.local_addr().map_err(|e| e.to_string())
    }

    /// Waits up to `timeout` for a datagram from the autopilot to be readable (for a fake
    /// autopilot stepping in lock with the drive).
    pub fn wait_readable(&self, timeout: std::time::Duration) {
        let deadline = std::time::Instant::now() + timeout;
        let mut buf = [0u8; 1];
        while std::time::Instant::now() < deadline {
            if self.sock.peek_from(&mut buf).is_ok() {
                return;
            }
            std::thread::yield_now();
        }
    }

    /// Reads what the autopilot sent, runs one tick and sends its frames.
    pub fn tick(&mut self, now_s: f64, input: &FollowInput) -> Tick {
        let mut buf = [0u8; 2048];
        while let Ok((n, from)) = self.sock.recv_from(&mut buf) {
            if from == self.to {
                self.driver.received(now_s, &buf[..n]);
            }
        }
        let tick = self.driver.tick(now_s, input);
        for f in &tick.frames {
            if self.sock.send_to(f, self.to).is_err() {
                self.send_errors += 1;
            }
        }
        tick
    }
}

/// What the live pipeline is asked to drive: where, how, and whether engaged from the start.
#[derive(Debug, Clone)]
pub struct DriveRequest {
    /// `mavlink:udpout:HOST:PORT`.
    pub spec: String,
    /// Command mode and the follower's settings.
    pub config: DriveConfig,
    /// Engaged from the start (`--engage`).
    pub engage: bool,
}

/// The operator's commands to the drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriveCommand {
    /// Engage: drive from the next tick, if every rule holds.
    Engage,
    /// Disengage: a zero command, then only heartbeats.
    Disengage,
    /// Abort: a zero command at once, then only heartbeats until engaged again.
    Abort,
}

/// The drive's state, shared with whoever shows it (the headless loop, a console).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriveStatus {
    /// The address driven.
    pub spec: String,
    /// The operator has engaged it.
    pub engaged: bool,
    /// Why the vehicle is not driven, when it is not ("driving along the wall" otherwise).
    pub state: String,
    /// The last command sent.
    pub last_command: Option<Command>,
    /// Commands sent (zeros included).
    pub commands_sent: u64,
    /// Datagrams that could not be sent.
    pub send_errors: u64,
    /// Ticks run.
    pub ticks: u64,
}

/// The drive inside the engine thread: ticked at 10 Hz whether or not pings come, so a target
/// that stops coming ages and stops the vehicle, with the newest snapshot's walls and points.
pub struct DriveWorker {
    link: DriveLink,
    status: std::sync::Arc<std::sync::Mutex<DriveStatus>>,
    /// The state last said, without its numbers (so an age counting up is said once).
    said: Option<String>,
}

impl DriveWorker {
    /// Opens the link of `req`; its status is in `status`.
    pub fn open(
        req: &DriveRequest,
        status: std::sync::Arc<std::sync::Mutex<DriveStatus>>,
    ) -> Result<Self, String> {
        let mut link = DriveLink::open(&req.spec, req.config)?;
        if req.engage {
            link.driver.engage();
        }
        if let Ok(mut st) = status.lock() {
            st.spec = req.spec.clone();
            st.engaged = req.engage;
        }
        Ok(Self {
            link,
            status,
            said: None,
        })
    }

    /// The operator's command.
    pub fn command(&mut self, c: DriveCommand) {
        match c {
            DriveCommand::Engage => self.link.driver.engage(),
            DriveCommand::Disengage => self.link.driver.disengage(),
            DriveCommand::Abort => self.link.driver.abort(),
        }
    }

    /// One tick at `now_s` on `snap` (the newest extraction; its `time_s` the clock of
    /// `now_s`); returns the state when it changed, to be said and recorded.
    pub fn tick(
        &mut self,
        now_s: f64,
        snap: &crate::engine::Snapshot,
        heading_fresh: bool,
    ) -> Option<String> {
        let points: Vec<[f64; 2]> = snap.points.iter().map(|p| snap.point_ne(p)).collect();
        let input = FollowInput {
            time_s: now_s,
            target: snap
                .target
                .map(|t| crate::control::wall_follow::TargetSeen {
                    rho_m: t.rho_m,
                    alpha_robot_deg: t.alpha_robot_deg,
                    time_s: snap.time_s,
                    wall: Some(t.wall),
                }),
            walls: &snap.walls,
            points: &points,
            heading_deg: snap.heading_deg,
            heading_fresh,
            velocity_body: None,
        };
        let tick = self.link.tick(now_s, &input);
        let state = tick.halt.as_ref().map_or_else(
            || "driving along the wall".to_string(),
            |h| format!("drive held: {h}"),
        );
        if let Ok(mut st) = self.status.lock() {
            st.engaged = self.link.driver.engaged();
            st.state = state.clone();
            if tick.sent.is_some() {
                st.last_command = tick.sent;
            }
            st.commands_sent = self.link.driver.commands_sent;
            st.send_errors = self.link.send_errors;
            st.ticks += 1;
        }
        let kind: String = state
            .chars()
            .filter(|c| !c.is_ascii_digit() && *c != '.')
            .collect();
        (self.said.as_deref() != Some(kind.as_str())).then(|| {
            self.said = Some(kind);
            state
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::wall_follow::TargetSeen;
    use mavlink::dialects::ardupilotmega::{HEARTBEAT_DATA, MavAutopilot, MavState, MavType};

    /// A HEARTBEAT from ArduSub (system 1, component 1) in `mode`.
    fn ardusub(mode: u32, armed: bool) -> Vec<u8> {
        let msg = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: mode,
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: if armed {
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
                    | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            } else {
                MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            },
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        });
        let mut out = Vec::new();
        let h = MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: 0,
        };
        mavlink::write_v2_msg(&mut out, h, &msg).expect("encode");
        out
    }

    fn decode(frames: &[Vec<u8>]) -> Vec<MavMessage> {
        frames
            .iter()
            .filter_map(|f| {
                MavlinkReader::new(&f[..])
                    .read_any_message::<MavMessage>()
                    .ok()
            })
            .map(|(_, m)| m)
            .collect()
    }

    fn input(t: f64, target_time: f64) -> FollowInput<'static> {
        FollowInput {
            time_s: t,
            target: Some(TargetSeen {
                rho_m: 1.3,
                alpha_robot_deg: 95.0,
                time_s: target_time,
                wall: None,
            }),
            walls: &[],
            points: &[],
            heading_deg: 0.0,
            heading_fresh: true,
            velocity_body: None,
        }
    }

    fn commands(m: &[MavMessage]) -> usize {
        m.iter()
            .filter(|m| {
                matches!(
                    m,
                    MavMessage::SET_POSITION_TARGET_LOCAL_NED(_) | MavMessage::MANUAL_CONTROL(_)
                )
            })
            .count()
    }

    #[test]
    fn engaged_in_guided_it_sends_body_frame_velocities_and_the_wall_values() {
        let mut d = Driver::new(DriveConfig::default()).expect("driver");
        d.received(0.0, &ardusub(GUIDED, true));
        d.engage();
        let mut last = None;
        for k in 0..20 {
            let t = k as f64 * 0.1;
            last = Some(decode(&d.tick(t, &input(t, t)).frames));
        }
        let msgs = last.expect("ticks");
        let sp = msgs
            .iter()
            .find_map(|m| match m {
                MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => Some(s.clone()),
                _ => None,
            })
            .expect("a velocity set-point");
        #[allow(deprecated)]
        let body = MavFrame::MAV_FRAME_BODY_OFFSET_NED;
        assert_eq!(sp.coordinate_frame, body);
        assert_eq!((sp.target_system, sp.target_component), (1, 1));
        assert!(
            !sp.type_mask
                .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE)
        );
        assert!(
            !sp.type_mask
                .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
        );
        assert!(
            sp.type_mask
                .contains(PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE)
        );
        // The wall is 1.3 m away on the right (0.3 m too far) and turned 5° away: sway right,
        // yaw right, forward.
        assert!(sp.vx > 0.05 && sp.vy > 0.05 && sp.yaw_rate > 0.0, "{sp:?}");
        let names: Vec<String> = msgs
            .iter()
            .filter_map(|m| match m {
                MavMessage::NAMED_VALUE_FLOAT(v) => v
                    .name
                    .to_str()
                    .ok()
                    .map(|s| s.trim_end_matches('\0').to_string()),
                _ => None,
            })
            .collect();
        assert_eq!(names, ["WALL_D", "WALL_A"]);
    }

    #[test]
    fn in_the_wrong_mode_disarmed_or_unheard_only_heartbeats_go_out_and_say_why() {
        for (hb, want) in [
            (Some(ardusub(ALT_HOLD, true)), "mode 2"),
            (Some(ardusub(GUIDED, false)), "disarmed"),
            (None, "no heartbeat"),
        ] {
            let mut d = Driver::new(DriveConfig::default()).expect("driver");
            if let Some(hb) = &hb {
                d.received(0.0, hb);
            }
            d.engage();
            for k in 0..10 {
                let t = k as f64 * 0.2;
                let tick = d.tick(t, &input(t, t));
                let m = decode(&tick.frames);
                assert_eq!(commands(&m), 0, "{want}: {m:?}");
                assert!(
                    tick.halt
                        .as_ref()
                        .is_some_and(|h| h.to_string().contains(want)),
                    "{:?}",
                    tick.halt
                );
            }
        }
        // Sticks want ALT_HOLD or STABILIZE: GUIDED is refused.
        let cfg = DriveConfig {
            mode: DriveMode::Sticks,
            ..DriveConfig::default()
        };
        let mut d = Driver::new(cfg).expect("driver");
        d.received(0.0, &ardusub(GUIDED, true));
        d.engage();
        assert_eq!(commands(&decode(&d.tick(0.0, &input(0.0, 0.0)).frames)), 0);
        d.received(0.1, &ardusub(ALT_HOLD, true));
        let m = decode(&d.tick(0.2, &input(0.2, 0.2)).frames);
        let mc = m.iter().find_map(|m| match m {
            MavMessage::MANUAL_CONTROL(c) => Some(c.clone()),
            _ => None,
        });
        assert!(mc.is_some_and(|c| c.z == 500 && c.target == 1), "{m:?}");
    }

    #[test]
    fn a_stale_target_or_the_abort_key_sends_one_zero_command_then_nothing() {
        let mut d = Driver::new(DriveConfig::default()).expect("driver");
        d.received(0.0, &ardusub(GUIDED, true));
        d.engage();
        for k in 0..10 {
            let t = k as f64 * 0.1;
            d.tick(t, &input(t, t));
        }
        // The target stops coming: the last one at 0.9 s.
        let mut zero_at = None;
        for k in 10..40 {
            let t = k as f64 * 0.1;
            d.received(t, &ardusub(GUIDED, true));
            let tick = d.tick(t, &input(t, 0.9));
            let m = decode(&tick.frames);
            match (commands(&m), tick.sent) {
                (1, Some(c)) if c == Command::default() => {
                    assert!(zero_at.is_none(), "a second zero at {t}");
                    zero_at = Some(t);
                }
                (0, None) => assert!(zero_at.is_some() || t <= 1.9 + 1e-9),
                other => assert!(zero_at.is_none() && t <= 1.9 + 1e-9, "{t}: {other:?}"),
            }
        }
        let z = zero_at.expect("a zero command");
        assert!(
            z - 0.9 <= 1.0 + 0.1 + 1e-9,
            "zero {:.1} s after the last target",
            z - 0.9
        );
        // Driving again, then abort: zero at the very next tick.
        let mut d = Driver::new(DriveConfig::default()).expect("driver");
        d.received(0.0, &ardusub(GUIDED, true));
        d.engage();
        d.tick(0.0, &input(0.0, 0.0));
        d.tick(0.1, &input(0.1, 0.1));
        d.abort();
        let tick = d.tick(0.2, &input(0.2, 0.2));
        assert_eq!(tick.sent, Some(Command::default()));
        assert_eq!(tick.halt, Some(Halt::Aborted));
        let after = d.tick(0.3, &input(0.3, 0.3));
        assert_eq!(after.sent, None);
    }
}
