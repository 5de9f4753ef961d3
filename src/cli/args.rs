//! The command line's shape: subcommands and their options (clap derive). The enums it offers
//! are the library's own ([`WireProtocol`], [`Format`], [`Every`], [`NibbleOrder`]), so a value
//! parsed here needs no translation.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use super::values;
use sonarwall::engine::params::MotionChoice;
use sonarwall::protocol::tritech::NibbleOrder;
use sonarwall::report::Every;
use sonarwall::source::WireProtocol;
use sonarwall::source::file::Format;

/// `sonarwall`.
#[derive(Parser)]
#[command(
    name = "sonarwall",
    version,
    about = "Wall extraction for mechanically scanning imaging sonars"
)]
pub struct Cli {
    /// What to do; the console on the bundled demo without one.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// A parameter preset.
#[derive(Clone, Copy, ValueEnum)]
pub enum Preset {
    /// sonarwall's defaults.
    Default,
    /// The paper's choices.
    Paper,
}

/// How to read a recording.
#[derive(Args)]
pub struct InputArgs {
    /// Format of the input; detected from its content when absent.
    #[arg(long, value_parser = values::choice(values::FORMATS))]
    pub input_format: Option<Format>,
    /// Speed of sound (m/s), for bin lengths.
    #[arg(long, default_value_t = 1500.0)]
    pub sound_speed: f64,
    /// Tritech 4-bit data: which nibble holds the nearer bin.
    #[arg(long, value_parser = values::choice(values::NIBBLES), default_value = "high-first")]
    pub nibbles: NibbleOrder,
    /// Added to every head angle (deg, clockwise).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub mount_offset: f64,
    /// The head is mounted reversed: head angles are mirrored.
    #[arg(long)]
    pub reversed: bool,
    /// Time between pings for inputs without time stamps (raw serial captures) (s).
    #[arg(long, default_value_t = 0.1)]
    pub untimed_interval: f64,
    /// A navigation log of the dive (CSV: time,north_m,east_m[,depth_m]; time in Unix
    /// seconds): wall points are kept where they are on the ground while the vehicle moves.
    #[arg(long, value_name = "NAV.csv")]
    pub nav: Option<PathBuf>,
    /// Where the vehicle's motion comes from [default: the parameter file's motion.source,
    /// else nav].
    #[arg(long, value_parser = values::choice(values::MOTIONS))]
    pub motion: Option<MotionChoice>,
}

/// How walls are matched to a pool's truth (README "Pool calibration").
#[derive(Args, Clone, Copy)]
pub struct TolArgs {
    /// Largest ρ error of a match (m).
    #[arg(long, default_value_t = 0.15)]
    pub rho_tol: f64,
    /// Largest α error of a match (deg).
    #[arg(long, default_value_t = 3.0)]
    pub alpha_tol: f64,
    /// Beams that must meet a truth wall first for it to be expected in a revolution.
    #[arg(long, default_value_t = 12)]
    pub min_beams: usize,
}

/// A live head on a serial port, as `live` and `record --sonar` take it. Nothing here has a
/// clap default value (the defaults are in the accessors): a defaulted argument would make
/// `record`'s optional head look present and demand --sonar from `record --from`.
#[derive(Args, Clone)]
pub struct HeadArgs {
    /// The head: a serial port (a /dev/serial/by-id link survives a USB adapter
    /// re-enumerating), udp://HOST:PORT (a Ping360 behind BlueOS: udp://192.168.2.2:9092) or
    /// tcp://HOST:PORT (a serial device server).
    /// Required by `live` and `record` without --from (checked by the command: clap would
    /// otherwise demand it from `record --from` too).
    #[arg(long)]
    pub sonar: Option<String>,
    /// Protocol of the head (required with --sonar).
    #[arg(long, value_parser = values::choice(values::PROTOCOLS))]
    pub protocol: Option<WireProtocol>,
    /// Baud rate [default: 115200].
    #[arg(long)]
    pub baud: Option<u32>,
    /// Heading: none, fixed:DEG, udp://HOST:PORT (NMEA), serial:PATH:BAUD (NMEA), or MAVLink from
    /// the autopilot: mavlink:udpout:HOST:PORT (BlueOS: mavlink:udpout:192.168.2.2:14660) or
    /// mavlink:udpin:HOST:PORT [default: none].
    #[arg(long)]
    pub heading: Option<String>,
    /// Configure the head (Tritech mtHeadCommand): range (m).
    #[arg(long)]
    pub range: Option<f64>,
    /// Bins per ping (with --range) [default: 500].
    #[arg(long)]
    pub bins: Option<u16>,
    /// Gain (device units) [default: 60].
    #[arg(long)]
    pub gain: Option<u8>,
    /// Step (deg) [default: 1.8].
    #[arg(long)]
    pub step: Option<f64>,
    /// Ping360: let the head sweep by itself (2602 auto_transmit).
    #[arg(long, num_args = 0, default_missing_value = "true")]
    pub auto_transmit: Option<bool>,
    /// Ping360: ask for this many transmissions a second at most [default: 50].
    #[arg(long, value_parser = parse_rate)]
    pub max_pings_per_s: Option<f64>,
    /// Stop after this many seconds (tests, unattended runs).
    #[arg(long)]
    pub seconds: Option<f64>,
}

impl HeadArgs {
    /// The sonar and its protocol, which `live` and `record --sonar` need.
    pub fn sonar(&self) -> Result<(&str, WireProtocol), String> {
        match (&self.sonar, self.protocol) {
            (Some(s), Some(p)) => Ok((s, p)),
            (None, _) => Err("expected --sonar PORT|udp://HOST:PORT|tcp://HOST:PORT".into()),
            (Some(_), None) => Err("expected --protocol tritech|ping360 with --sonar".into()),
        }
    }
    /// Baud rate.
    pub fn baud(&self) -> u32 {
        self.baud
            .unwrap_or(sonarwall::source::live::serial::DEFAULT_BAUD)
    }
    /// The heading input as typed.
    pub fn heading(&self) -> &str {
        self.heading.as_deref().unwrap_or("none")
    }
    /// Bins per ping.
    pub fn bins(&self) -> u16 {
        self.bins.unwrap_or(500)
    }
    /// Gain.
    pub fn gain(&self) -> u8 {
        self.gain.unwrap_or(60)
    }
    /// Step (deg).
    pub fn step(&self) -> f64 {
        self.step.unwrap_or(1.8)
    }
    /// Ping360 auto-transmit.
    pub fn auto_transmit(&self) -> bool {
        self.auto_transmit.unwrap_or(false)
    }
}

/// `live` options.
#[derive(Args)]
pub struct LiveArgs {
    /// The head.
    #[command(flatten)]
    pub head: HeadArgs,
    /// Send the walls out: udp://HOST:PORT (the target as JSON) or mavlink:udpout:HOST:PORT
    /// (OBSTACLE_DISTANCE to the autopilot).
    #[arg(long)]
    pub controller: Option<String>,
    /// Record everything to this MCAP file.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Print JSON lines instead of opening the console.
    #[arg(long)]
    pub headless: bool,
    /// The vehicle's position from a Water Linked DVL: dvl:tcp://HOST[:PORT] (port 16171 by
    /// default). MAVLink headings bring ArduSub's LOCAL_POSITION_NED without it.
    #[arg(long, value_name = "dvl:tcp://HOST:PORT")]
    pub nav: Option<String>,
    /// When to print a line.
    #[arg(long, value_parser = values::choice(values::EVERY), default_value = "scan")]
    pub every: Every,
    /// Publish the dive over the Foxglove WebSocket protocol at ws://HOST:PORT for any number
    /// of read-only viewers (Foxglove: Open connection → Foxglove WebSocket). Binds only the
    /// address given: ws://127.0.0.1:8765 (or just :8765) for this machine, a LAN address for
    /// the boat.
    #[arg(long, value_name = "ws://HOST:PORT")]
    pub serve: Option<String>,
    /// Let WebSocket clients change the engine parameters (Foxglove's Parameters panel);
    /// without it the server offers no parameters and clients only watch.
    #[arg(long, requires = "serve")]
    pub serve_control: bool,
    /// Parameter file (TOML).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Where the vehicle's motion comes from [default: the parameter file's motion.source,
    /// else nav].
    #[arg(long, value_parser = values::choice(values::MOTIONS))]
    pub motion: Option<MotionChoice>,
    /// Drive an ArduSub vehicle along the wall: mavlink:udpout:HOST:PORT (needs --heading;
    /// moves the vehicle only once engaged: --engage headless, the Follow panel in the console).
    #[arg(long, value_name = "mavlink:udpout:HOST:PORT")]
    pub drive: Option<String>,
    /// How to command: velocity (SET_POSITION_TARGET_LOCAL_NED in GUIDED, needs the
    /// autopilot's position estimate) or sticks (MANUAL_CONTROL in ALT_HOLD or STABILIZE).
    #[arg(long, value_parser = values::choice(values::DRIVE_MODES), default_value = "velocity", requires = "drive")]
    pub drive_mode: sonarwall::runtime::drive::DriveMode,
    /// Engage the drive from the start (without it, only heartbeats go out).
    #[arg(long, requires = "drive")]
    pub engage: bool,
    /// The wall to follow.
    #[arg(long, value_parser = values::choice(values::SIDES), default_value = "right", requires = "drive")]
    pub side: sonarwall::control::wall_follow::Side,
    /// Distance to hold from the wall (m).
    #[arg(long, default_value_t = 1.0, requires = "drive")]
    pub distance: f64,
    /// Speed along the wall (m/s).
    #[arg(long, default_value_t = 0.2, requires = "drive")]
    pub speed: f64,
}

/// Reads a ping rate ceiling: 0.5 to 500 a second.
fn parse_rate(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|r| (0.5..=500.0).contains(r))
        .ok_or_else(|| format!("{s}: expected pings a second between 0.5 and 500"))
}

/// Reads `NORTH,EAST` (m/s), each within ±3.
fn parse_current(s: &str) -> Result<[f64; 2], String> {
    let bad = || format!("{s}: expected NORTH,EAST in m/s, each within ±3, e.g. 0,0.1");
    let (n, e) = s.split_once(',').ok_or_else(bad)?;
    let v = [n.trim().parse::<f64>(), e.trim().parse::<f64>()];
    match v {
        [Ok(n), Ok(e)] if n.abs() <= 3.0 && e.abs() <= 3.0 => Ok([n, e]),
        _ => Err(bad()),
    }
}

/// What `follow` was asked.
#[derive(Debug, Clone, Args)]
pub struct FollowArgs {
    /// A follow scene (bends, corner, opening, narrowing, boulders, dead-end, pool), a
    /// shipped scene or a scene TOML file (the start pose is its first trajectory point).
    #[arg(long)]
    pub scene: String,
    /// Distance to hold from the wall (m).
    #[arg(long, default_value_t = 1.0)]
    pub distance: f64,
    /// Speed along the wall (m/s).
    #[arg(long, default_value_t = 0.3)]
    pub speed: f64,
    /// The wall to follow (a follow scene is mirrored for the left, so the turns are the
    /// same).
    #[arg(long, value_parser = values::choice(values::SIDES), default_value = "right")]
    pub side: sonarwall::control::wall_follow::Side,
    /// Length of the run (s); the scene's own when absent.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Record the run (MCAP: the sonar, headings, fixes and /follow with the commands and
    /// the true track); never over an existing file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Seed of the sonar and heading noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Water current, NORTH,EAST (m/s), in place of the scene's.
    #[arg(long, value_parser = parse_current)]
    pub current: Option<[f64; 2]>,
    /// Engine parameters (TOML).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Where the engine's motion comes from: nav (the simulator's navigation; the
    /// default), sweep (no navigation, the sweep's own estimate) or none.
    #[arg(long, value_parser = values::choice(values::MOTIONS))]
    pub motion: Option<MotionChoice>,
    /// A picture of the run (PNG): the true track in the scene, and the distance error
    /// along the distance travelled; never over an existing file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Reads `WIDTHxHEIGHT`.
fn parse_window(s: &str) -> Result<(f32, f32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s}: expected WIDTHxHEIGHT, e.g. 1024x700"))?;
    let n = |v: &str| {
        v.trim()
            .parse::<f32>()
            .ok()
            .filter(|x| (400.0..=8000.0).contains(x))
            .ok_or_else(|| format!("{s}: expected sizes between 400 and 8000"))
    };
    Ok((n(w)?, n(h)?))
}

/// `view` options.
#[derive(Args)]
pub struct ViewArgs {
    /// Recording to open, or ws://HOST:PORT of a sonarwall serving (`live --serve`).
    pub file: Option<String>,
    /// Open the simulator on this shipped scene (or scene file) instead.
    #[arg(long)]
    pub simulate: Option<String>,
    /// Start playing at this speed (×).
    #[arg(long)]
    pub play: Option<f64>,
    /// Save a screenshot here after --frames frames, then quit (for CI).
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Frames before the automatic screenshot.
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    /// Turn every overlay on.
    #[arg(long)]
    pub all_overlays: bool,
    /// Open the Map window (the tunnel's map along the dive).
    #[arg(long)]
    pub map: bool,
    /// Open the pool calibration section (the source's truth on the sweep, its score).
    #[arg(long)]
    pub calibration: bool,
    /// A navigation log of the dive (CSV: time,north_m,east_m[,depth_m]), as `extract --nav`.
    #[arg(long, value_name = "NAV.csv")]
    pub nav: Option<PathBuf>,
    /// Window size in logical points, WIDTHxHEIGHT (default 1366x768).
    #[arg(long, value_name = "WxH", value_parser = parse_window)]
    pub window: Option<(f32, f32)>,
    /// Publish what the console shows over the Foxglove WebSocket protocol at ws://HOST:PORT
    /// (the same channels as `live --headless --serve`).
    #[arg(long, value_name = "ws://HOST:PORT")]
    pub serve: Option<String>,
    /// Let WebSocket clients change the engine parameters (Foxglove's Parameters panel).
    #[arg(long, requires = "serve")]
    pub serve_control: bool,
    /// Where the vehicle's motion comes from [default: the parameter file's motion.source,
    /// else nav].
    #[arg(long, value_parser = values::choice(values::MOTIONS))]
    pub motion: Option<MotionChoice>,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Extract walls and print JSON lines (one per revolution or sweep by default).
    Extract {
        /// Recording to read; without it, the built-in simulated pool is used.
        file: Option<PathBuf>,
        /// Parameter file (TOML); missing keys take their defaults.
        #[arg(long)]
        params: Option<PathBuf>,
        /// When to print a line.
        #[arg(long, value_parser = values::choice(values::EVERY), default_value = "scan")]
        every: Every,
        #[command(flatten)]
        input: InputArgs,
        /// Print this process's peak resident memory on stderr at the end (Linux).
        #[arg(long, hide = true)]
        report_peak_rss: bool,
    },
    /// Write every wall of every update of a recording as CSV or GeoJSON, with each segment's
    /// end points in metres north and east of the sonar.
    Export {
        /// Recording to read.
        file: PathBuf,
        /// Output: OUT.csv (one row per wall segment, with a header) or OUT.geojson (a
        /// FeatureCollection of LineStrings in the local metric frame).
        #[arg(
            long,
            value_name = "OUT.csv|OUT.geojson",
            required_unless_present_any = ["image", "map"]
        )]
        walls: Option<PathBuf>,
        /// Also (or only) a PNG of the sweep at the last ping (or at --at), north up, with the
        /// wall points, the walls and the target drawn on it.
        #[arg(long, value_name = "OUT.png")]
        image: Option<PathBuf>,
        /// The ping (0-based) the image shows; default the last one.
        #[arg(long, value_name = "PING", requires = "image")]
        at: Option<usize>,
        /// Also (or only) the tunnel's map along the whole dive: every wall segment of every
        /// update placed in the navigation frame (give --nav for a recording without /nav),
        /// with the track; GeoJSON or a PNG picture.
        #[arg(long, value_name = "OUT.geojson|OUT.png")]
        map: Option<PathBuf>,
        /// When an update is due.
        #[arg(long, value_parser = values::choice(values::EVERY), default_value = "scan")]
        every: Every,
        /// Parameter file (TOML).
        #[arg(long)]
        params: Option<PathBuf>,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Print one CSV row per ping of a recording.
    Dump {
        /// Recording to read.
        file: PathBuf,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Score the walls of every revolution against a pool's truth: a table, a summary line,
    /// exit status 0 only when every revolution passes.
    Score {
        /// The recording.
        file: PathBuf,
        /// The truth (JSON); FILE.truth.json beside the recording when absent.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Engine parameters (TOML); the defaults when absent.
        #[arg(long)]
        params: Option<PathBuf>,
        #[command(flatten)]
        tol: TolArgs,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Search parameter keys for the set that scores best against a pool's truth; writes it.
    Tune {
        /// The recording.
        file: PathBuf,
        /// The truth (JSON); FILE.truth.json beside the recording when absent.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// The starting parameters (TOML); the defaults when absent.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Keys to search, comma-separated (default: filter.threshold, filter.initial_max,
        /// fit.window_deg, cluster.chiu_radius, outlier.max_point_error_m).
        #[arg(long)]
        keys: Option<String>,
        /// Wall-clock seconds at most.
        #[arg(long, default_value_t = 60.0)]
        budget: f64,
        /// Evaluations at most (one pass over the recording each).
        #[arg(long, default_value_t = 240)]
        evals: usize,
        /// Seed of the random phase (same seed and evaluations: same result).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A second recording to score the best set on (guards against over-fitting).
        #[arg(long)]
        holdout: Option<PathBuf>,
        /// The holdout's truth; HOLDOUT.truth.json when absent.
        #[arg(long)]
        holdout_truth: Option<PathBuf>,
        /// Where the best set goes (TOML; never over an existing file).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        tol: TolArgs,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Simulate a scene: an MCAP recording, or with --protocol a raw byte stream.
    Simulate {
        /// A shipped scene (pool, cistern, tunnel, well) or a scene TOML file.
        #[arg(long)]
        scene: String,
        /// Length (s); the scene's own when absent.
        #[arg(long)]
        seconds: Option<f64>,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
        /// Write a raw stream in this protocol instead of MCAP.
        #[arg(long, value_parser = values::choice(values::PROTOCOLS))]
        protocol: Option<WireProtocol>,
        /// Ground truth (JSON, the truth format `score` and `tune` read): the scene's walls,
        /// the sonar's track, and per revolution every wall's ρ, α, the beams that hit it and
        /// the target.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Engine parameters (TOML) for the results written beside the raw channels.
        #[arg(long)]
        params: Option<PathBuf>,
    },
    /// Record a source into MCAP: a live head (--sonar, as `live --headless --record`) or a
    /// recording (--from).
    Record {
        /// The recording to copy.
        #[arg(long, conflicts_with = "sonar")]
        from: Option<PathBuf>,
        /// A live head (instead of --from).
        #[command(flatten)]
        head: Option<HeadArgs>,
        /// Output MCAP file.
        #[arg(long)]
        out: PathBuf,
        /// Engine parameters (TOML) for the results written beside the raw channels.
        #[arg(long)]
        params: Option<PathBuf>,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Open the console on a recording (the bundled demo without one), the simulator, or a
    /// remote sonarwall (`view ws://HOST:PORT`, a pure viewer of its `--serve`).
    View(ViewArgs),
    /// Run a live sonar on a serial port: keep it talking, extract walls, feed the controller.
    Live(LiveArgs),
    /// List serial ports, with USB vendor and product where known; with --discover, also the
    /// Ethernet Ping360s that answer a discovery datagram.
    Ports {
        /// Send the Ping360 discovery datagram to ADDR (HOST or HOST:PORT, port 30303 by
        /// default; the broadcast address 255.255.255.255 when no ADDR is given) and list the
        /// sonars that answer within 1.5 s. Nothing is sent without this option.
        #[arg(long, value_name = "ADDR", num_args = 0..=1,
              default_missing_value = sonarwall::source::live::discovery::DEFAULT_DISCOVERY)]
        discover: Option<String>,
    },
    /// Print a parameter preset as TOML, to start a parameter file from.
    Params {
        /// Which preset.
        #[arg(value_enum, default_value = "default")]
        preset: Preset,
    },
    /// Wall following in a closed-loop simulation: the vehicle steers itself along a wall by
    /// the extracted target; prints how well it held the distance, how near it came to a wall
    /// and where it stopped.
    Follow(FollowArgs),
    /// Time the engine on simulated scans of several sizes, and decoding; with --rss, measure
    /// the memory `extract` needs for a 100 MB recording.
    Bench {
        /// Re-extractions per size.
        #[arg(long, default_value_t = 30)]
        reps: usize,
        /// Also write a 100 MB raw Tritech log to the temp dir and report extract's peak RSS.
        #[arg(long)]
        rss: bool,
        /// Also measure live latency (pty byte → controller datagram) over this many pings.
        #[arg(long)]
        latency: Option<usize>,
    },
}
