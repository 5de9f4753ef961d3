//! Wall following in the loop, simulated: the vehicle model ([`crate::source::sim::vehicle`])
//! moves under the follower's commands, the simulated sonar pings from wherever the vehicle is,
//! and every ping goes through the same feeder and engine as live ([`Extractor`]) before the
//! follower ([`WallFollower`]) turns the new target into the next command. The run is judged
//! against the scene's own geometry: the distance to the followed wall, the closest approach to
//! any wall or rock, the distance travelled and the stops.

use serde::Serialize;

use crate::control::wall_follow::{
    Command, FollowInput, FollowOutput, FollowParams, StopReason, TargetSeen, WallFollower,
};
use crate::engine::Params;
use crate::geom::wrap180;
use crate::report::{Every, Extractor};
use crate::source::sim::vehicle::{SetPoint, VehicleModel, VehicleState};
use crate::source::sim::{EchoModel, Rng, Scene, Segment, Simulator};
use crate::source::{Event, Nav};

/// Faults a test injects to show that the runs can fail.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Faults {
    /// The follower sees each extraction (target, walls and points) this late (s).
    pub target_delay_s: f64,
    /// The follower sees α* with its sign flipped.
    pub flip_alpha: bool,
}

/// What a closed-loop run needs.
#[derive(Debug, Clone)]
pub struct FollowRun {
    /// The scene (walls, rocks, current, the start pose from its first trajectory point).
    pub scene: Scene,
    /// Seed of the sonar noise and the heading noise.
    pub seed: u64,
    /// Length of the run (s).
    pub seconds: f64,
    /// The follower's settings.
    pub follow: FollowParams,
    /// The engine's parameters (the target sector and hysteresis are set from the side).
    pub params: Params,
    /// Give the engine the simulator's navigation (5 Hz, 1 cm noise).
    pub nav: bool,
    /// Heading noise (deg, one σ) on the compass the engine reads.
    pub heading_noise_deg: f64,
    /// The vehicle.
    pub model: VehicleModel,
    /// Injected faults.
    pub faults: Faults,
    /// Send the commands as MAVLink over loopback UDP to a fake ArduSub (GUIDED velocities or
    /// ALT_HOLD sticks) that flies what it decodes, instead of handing them to the vehicle.
    pub mavlink: Option<crate::runtime::drive::DriveMode>,
}

impl FollowRun {
    /// A run of `scene` with the defaults: navigation on, 0.5° heading noise, seed 1.
    pub fn new(scene: Scene, follow: FollowParams) -> Self {
        Self {
            seconds: scene.duration_s,
            scene,
            seed: 1,
            follow,
            params: Params::default(),
            nav: true,
            heading_noise_deg: 0.5,
            model: VehicleModel::default(),
            faults: Faults::default(),
            mavlink: None,
        }
    }
}

/// A stop: when and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StopEvent {
    /// Time since the start (s).
    pub t_s: f64,
    /// What stopped the vehicle.
    pub why: String,
}

/// How a run went, judged from the scene's geometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FollowSummary {
    /// RMS of the true distance to the followed wall less the set distance (m).
    pub distance_error_rms_m: f64,
    /// Largest such error (m).
    pub distance_error_max_m: f64,
    /// Nearest the vehicle came to any wall or rock (m).
    pub closest_approach_m: f64,
    /// Distance travelled over the ground (m).
    pub travelled_m: f64,
    /// The vehicle came within 0.25 m of a wall or rock.
    pub collided: bool,
    /// Each time the follower stopped the vehicle.
    pub stops: Vec<StopEvent>,
    /// Net turn over the run (deg, clockwise positive): 360 per lap.
    pub turned_deg: f64,
    /// The true distance ahead to a wall at the end (m), when one is in range.
    pub final_distance_ahead_m: Option<f64>,
    /// Length of the run (s).
    pub seconds: f64,
    /// Pings the engine took.
    pub pings: u64,
}

/// One step of a run, for a recording or a picture.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FollowStep {
    /// Time since the start (s).
    pub t_s: f64,
    /// The true position (north, east; m).
    pub true_ne: [f64; 2],
    /// The true heading (deg).
    pub true_heading_deg: f64,
    /// The true distance to the followed wall less the set distance (m), when beside one.
    pub true_distance_error_m: Option<f64>,
    /// What the follower decided.
    pub output: FollowOutput,
    /// From the ping's events taken in to the command made: the engine and the follower (µs).
    pub ping_to_command_us: f64,
}

/// The true distance from `p` to the nearest wall point beside the vehicle on `side_sign`'s
/// side (within 45° of abeam), and to any wall or rock at all.
fn true_distances(
    segs: &[Segment],
    p: [f64; 2],
    heading_deg: f64,
    side_sign: f64,
) -> (Option<f64>, f64) {
    let mut beside: Option<f64> = None;
    let mut any = f64::INFINITY;
    for s in segs {
        let (dn, de) = (s.b[0] - s.a[0], s.b[1] - s.a[1]);
        let len2 = (dn * dn + de * de).max(1e-18);
        let t = (((p[0] - s.a[0]) * dn + (p[1] - s.a[1]) * de) / len2).clamp(0.0, 1.0);
        let q = [s.a[0] + t * dn - p[0], s.a[1] + t * de - p[1]];
        let d = q[0].hypot(q[1]);
        any = any.min(d);
        if s.wall.is_some() {
            let rel = wrap180(q[1].atan2(q[0]).to_degrees() - heading_deg);
            if (rel - side_sign * 90.0).abs() <= 45.0 && beside.is_none_or(|b| d < b) {
                beside = Some(d);
            }
        }
    }
    (beside, any)
}

/// A fake ArduSub on loopback UDP for [`FollowRun::mavlink`]: the drive's link sends it real
/// datagrams, it answers with HEARTBEATs in the mode the drive needs (armed) and decodes the
/// set-points, which the simulated vehicle then flies.
struct FakeArduSub {
    link: crate::runtime::drive::DriveLink,
    sock: std::net::UdpSocket,
    config: crate::runtime::drive::DriveConfig,
    /// The newest set-point decoded, not yet flown.
    received: Option<Command>,
}

impl FakeArduSub {
    fn open(mode: crate::runtime::drive::DriveMode, follow: FollowParams) -> Result<Self, String> {
        let sock = std::net::UdpSocket::bind("127.0.0.1:0").map_err(|e| e.to_string())?;
        let at = sock.local_addr().map_err(|e| e.to_string())?;
        sock.set_read_timeout(Some(std::time::Duration::from_millis(200)))
            .map_err(|e| e.to_string())?;
        let config = crate::runtime::drive::DriveConfig {
            mode,
            follow,
            ..Default::default()
        };
        let mut link =
            crate::runtime::drive::DriveLink::open(&format!("mavlink:udpout:{at}"), config)?;
        link.driver.engage();
        Ok(Self {
            link,
            sock,
            config,
            received: None,
        })
    }

    /// One tick of the drive at `t`: the autopilot's heartbeat in, the drive's frames out and
    /// read back off the wire.
    fn exchange(
        &mut self,
        t: f64,
        input: &FollowInput,
    ) -> Result<crate::runtime::drive::Tick, String> {
        let to = self.link.local_addr()?;
        let hb = crate::runtime::drive::ardusub_heartbeat(self.config.mode);
        self.sock.send_to(&hb, to).map_err(|e| e.to_string())?;
        // Let the heartbeat land before the drive reads (loopback delivers at once; a loaded
        // machine may not).
        self.link
            .wait_readable(std::time::Duration::from_millis(200));
        let tick = self.link.tick(t, input);
        let mut buf = [0u8; 2048];
        for _ in 0..tick.frames.len() {
            let (n, _) = self
                .sock
                .recv_from(&mut buf)
                .map_err(|e| format!("fake ArduSub: {e}"))?;
            if let Some(c) = crate::runtime::drive::command_from_frame(&buf[..n], &self.config) {
                self.received = Some(c);
            }
        }
        Ok(tick)
    }
}

/// Runs `run`; `on_step` sees every ping's events and step.
pub fn run_follow(
    run: &FollowRun,
    mut on_step: impl FnMut(&[Event], &FollowStep) -> std::io::Result<()>,
) -> Result<FollowSummary, String> {
    let mut params = run.params.clone();
    let (lo, hi) = run.follow.side.target_sector_deg();
    params.target.sector_min_deg = lo;
    params.target.sector_max_deg = hi;
    params.target.switch_margin_m = params.target.switch_margin_m.max(0.2);
    let mut ex = Extractor::new(params, Every::Scan).map_err(|e| e.to_string())?;
    let mut follower = WallFollower::new(run.follow)?;
    let mut driver = match run.mavlink {
        None => None,
        Some(mode) => Some(FakeArduSub::open(mode, run.follow)?),
    };
    let mut flown = Command::default();
    let scene = &run.scene;
    let segs = scene.segments();
    let mut sim = Simulator::new(scene.clone(), EchoModel::default(), run.seed);
    let mut vehicle = VehicleState::at(scene.pose(0.0));
    let mut noise = Rng::new(run.seed ^ 0x4845_4144);
    // The extraction as the follower sees it: (time, target, walls, wall points), late by the
    // injected delay.
    type Seen = (
        f64,
        Option<TargetSeen>,
        Vec<crate::engine::refit::Wall>,
        Vec<[f64; 2]>,
    );
    let mut queue: std::collections::VecDeque<Seen> = Default::default();
    let mut delivered: Option<Seen> = None;
    let mut command = Command::default();
    let mut last_t = 0.0;
    let mut next_nav = 0.0;
    let nav_rng = &mut Rng::new(run.seed ^ 0x4E41_5600);
    let mut tally = Tally::new(run.follow.side.sign(), run.follow.distance_m);
    let mut events = Vec::with_capacity(3);
    let mut points = Vec::new();
    while sim.time_s() <= run.seconds {
        let t = sim.time_s();
        let before = vehicle;
        let sp = SetPoint {
            surge_mps: command.surge_mps,
            sway_mps: command.sway_mps,
            yaw_rate_dps: command.yaw_rate_dps,
        };
        vehicle.step(&run.model, sp, scene.current_ne, t - last_t);
        last_t = t;
        tally.moved(&before, &vehicle);
        events.clear();
        if run.nav && t >= next_nav {
            next_nav += 0.2;
            events.push(Event::Nav(Nav {
                time_s: t,
                north_m: vehicle.ne[0] + 0.01 * nav_rng.gauss(),
                east_m: vehicle.ne[1] + 0.01 * nav_rng.gauss(),
                depth_m: None,
                velocity_ned: None,
            }));
        }
        let (mut heading, ping) = sim.ping_from(vehicle.pose());
        heading.degrees =
            (heading.degrees + run.heading_noise_deg * noise.gauss()).rem_euclid(360.0);
        events.push(Event::Heading(heading));
        events.push(Event::Ping(ping));
        let started_at = std::time::Instant::now();
        for ev in &events {
            ex.push(ev);
        }
        tally.pings += 1;
        let snap = ex.engine().snapshot();
        let seen = snap.target.map(|tg| TargetSeen {
            rho_m: tg.rho_m,
            alpha_robot_deg: if run.faults.flip_alpha {
                -tg.alpha_robot_deg
            } else {
                tg.alpha_robot_deg
            },
            time_s: t,
            wall: Some(tg.wall),
        });
        // What the engine said `target_delay_s` ago (target, walls and points) reaches the
        // follower now, as if new.
        points.clear();
        points.extend(snap.points.iter().map(|p| snap.point_ne(p)));
        if run.faults.target_delay_s > 0.0 {
            queue.push_back((t, seen, snap.walls.clone(), points.clone()));
            while queue
                .front()
                .is_some_and(|q| q.0 <= t - run.faults.target_delay_s + 1e-9)
            {
                delivered = queue.pop_front();
            }
        } else {
            delivered = Some((t, seen, Vec::new(), Vec::new()));
        }
        let late = run.faults.target_delay_s > 0.0;
        let target = delivered
            .as_ref()
            .and_then(|d| d.1)
            .map(|tg| TargetSeen { time_s: t, ..tg });
        let (walls, seen_points): (&[crate::engine::refit::Wall], &[[f64; 2]]) = match &delivered {
            Some(d) if late => (&d.2, &d.3),
            _ if late => (&[], &[]),
            _ => (&snap.walls, &points),
        };
        let input = FollowInput {
            time_s: t,
            target,
            walls,
            points: seen_points,
            heading_deg: heading.degrees,
            heading_fresh: true,
            velocity_body: run
                .nav
                .then(|| vehicle.ground_velocity_body(scene.current_ne)),
        };
        let out = match driver.as_mut() {
            None => follower.step(&input),
            Some(fake) => {
                let tick = fake.exchange(t, &input)?;
                // The autopilot flies the last set-point it decoded.
                if let Some(c) = fake.received.take() {
                    flown = c;
                }
                let mut out = tick.output.unwrap_or(FollowOutput {
                    command: Command::default(),
                    stopped: Some(StopReason::NoTarget),
                    distance_error_m: None,
                    angle_error_deg: None,
                    clearance_ahead_m: None,
                });
                out.command = flown;
                out
            }
        };
        command = out.command;
        let ping_to_command_us = started_at.elapsed().as_secs_f64() * 1e6;
        let err = tally.decided(t, &out, &segs, &vehicle);
        let step = FollowStep {
            t_s: t,
            true_ne: vehicle.ne,
            true_heading_deg: vehicle.heading_deg,
            true_distance_error_m: err,
            output: out,
            ping_to_command_us,
        };
        on_step(&events, &step).map_err(|e| format!("writing the run: {e}"))?;
    }
    Ok(tally.summary(run, &vehicle, &segs))
}

/// What a run did, counted step by step against the scene's geometry.
struct Tally {
    side: f64,
    distance_m: f64,
    sum_sq: f64,
    judged: u64,
    max_err: f64,
    closest: f64,
    travelled: f64,
    turned: f64,
    stops: Vec<StopEvent>,
    was_stopped: Option<StopReason>,
    /// A target has come: the wait before the first revolution is no stop.
    started: bool,
    pings: u64,
}

impl Tally {
    fn new(side: f64, distance_m: f64) -> Self {
        Self {
            side,
            distance_m,
            sum_sq: 0.0,
            judged: 0,
            max_err: 0.0,
            closest: f64::INFINITY,
            travelled: 0.0,
            turned: 0.0,
            stops: Vec::new(),
            was_stopped: None,
            started: false,
            pings: 0,
        }
    }

    /// The vehicle went from `before` to `after`.
    fn moved(&mut self, before: &VehicleState, after: &VehicleState) {
        self.travelled += (after.ne[0] - before.ne[0]).hypot(after.ne[1] - before.ne[1]);
        self.turned += wrap180(after.heading_deg - before.heading_deg);
    }

    /// The follower decided `out` at `t` with the vehicle at `v`: counts a stop when one
    /// begins, the closest approach and the true distance error (returned when there is a wall
    /// beside to judge it by).
    fn decided(
        &mut self,
        t: f64,
        out: &FollowOutput,
        segs: &[Segment],
        v: &VehicleState,
    ) -> Option<f64> {
        self.started |= out.stopped.is_none();
        let changed = match (out.stopped, self.was_stopped) {
            (Some(s), Some(w)) => std::mem::discriminant(&s) != std::mem::discriminant(&w),
            (s, _) => s.is_some(),
        };
        if let (true, true, Some(s)) = (self.started, changed, out.stopped) {
            self.stops.push(StopEvent {
                t_s: t,
                why: s.to_string(),
            });
        }
        self.was_stopped = out.stopped;
        let (beside, any) = true_distances(segs, v.ne, v.heading_deg, self.side);
        self.closest = self.closest.min(any);
        // The error is judged once the vehicle is under way, while it runs along a wall (not
        // while it turns on the spot at a corner) and where there is a wall beside it to hold
        // (not across an opening).
        let err = beside
            .filter(|b| *b <= self.distance_m + 1.0)
            .map(|b| b - self.distance_m);
        if let Some(e) = err
            && self.started
            && out.angle_error_deg.is_some_and(|a| a.abs() < 30.0)
        {
            self.sum_sq += e * e;
            self.judged += 1;
            self.max_err = self.max_err.max(e.abs());
        }
        err
    }

    /// The summary, with the vehicle where the run ended.
    fn summary(self, run: &FollowRun, v: &VehicleState, segs: &[Segment]) -> FollowSummary {
        let p = v.pose();
        let scene = &run.scene;
        let ahead = scene
            .ray(segs, p.north, p.east, p.heading_deg)
            .map(|h| h.0)
            .filter(|d| *d <= scene.sonar.range_m);
        FollowSummary {
            distance_error_rms_m: if self.judged > 0 {
                (self.sum_sq / self.judged as f64).sqrt()
            } else {
                f64::NAN
            },
            distance_error_max_m: self.max_err,
            closest_approach_m: self.closest,
            travelled_m: self.travelled,
            collided: self.closest < 0.25,
            stops: self.stops,
            turned_deg: self.turned,
            final_distance_ahead_m: ahead,
            seconds: run.seconds,
            pings: self.pings,
        }
    }
}
