//! The command line's shape: subcommands and their options (clap derive). The enums it offers
//! are the library's own ([`WireProtocol`], [`Format`], [`Every`], [`NibbleOrder`]), so a value
//! parsed here needs no translation.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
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
    #[arg(long, value_enum)]
    pub input_format: Option<Format>,
    /// Speed of sound (m/s), for bin lengths.
    #[arg(long, default_value_t = 1500.0)]
    pub sound_speed: f64,
    /// Tritech 4-bit data: which nibble holds the nearer bin.
    #[arg(long, value_enum, default_value = "high-first")]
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
}

/// A live head on a serial port, as `live` and `record --sonar` take it.
#[derive(Args, Clone)]
pub struct HeadArgs {
    /// The head: a serial port (a /dev/serial/by-id link survives a USB adapter
    /// re-enumerating), udp://HOST:PORT (a Ping360 behind BlueOS: udp://192.168.2.2:9092) or
    /// tcp://HOST:PORT (a serial device server).
    #[arg(long)]
    pub sonar: String,
    /// Protocol of the head.
    #[arg(long, value_enum)]
    pub protocol: WireProtocol,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Heading: none, fixed:DEG, udp://HOST:PORT (NMEA), serial:PATH:BAUD (NMEA), or MAVLink from
    /// the autopilot: mavlink:udpout:HOST:PORT (BlueOS: mavlink:udpout:192.168.2.2:14660) or
    /// mavlink:udpin:HOST:PORT.
    #[arg(long, default_value = "none")]
    pub heading: String,
    /// Configure the head (Tritech mtHeadCommand): range (m).
    #[arg(long)]
    pub range: Option<f64>,
    /// Bins per ping (with --range).
    #[arg(long, default_value_t = 500)]
    pub bins: u16,
    /// Gain (device units).
    #[arg(long, default_value_t = 60)]
    pub gain: u8,
    /// Step (deg).
    #[arg(long, default_value_t = 1.8)]
    pub step: f64,
    /// Ping360: let the head sweep by itself (2602 auto_transmit).
    #[arg(long)]
    pub auto_transmit: bool,
    /// Stop after this many seconds (tests, unattended runs).
    #[arg(long)]
    pub seconds: Option<f64>,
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
    /// When to print a line.
    #[arg(long, value_enum, default_value = "scan")]
    pub every: Every,
    /// Parameter file (TOML).
    #[arg(long)]
    pub params: Option<PathBuf>,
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
        #[arg(long, value_enum, default_value = "scan")]
        every: Every,
        #[command(flatten)]
        input: InputArgs,
        /// Print this process's peak resident memory on stderr at the end (Linux).
        #[arg(long, hide = true)]
        report_peak_rss: bool,
    },
    /// Print one CSV row per ping of a recording.
    Dump {
        /// Recording to read.
        file: PathBuf,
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
        #[arg(long, value_enum)]
        protocol: Option<WireProtocol>,
        /// Ground truth (JSON): every wall's ρ, α per revolution, beams that hit it, the target.
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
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
        #[command(flatten)]
        input: InputArgs,
    },
    /// Open the console on a recording (the bundled demo without one) or the simulator.
    View {
        /// Recording to open.
        file: Option<PathBuf>,
        /// Open the simulator on this shipped scene (or scene file) instead.
        #[arg(long)]
        simulate: Option<String>,
        /// Start playing at this speed (×).
        #[arg(long)]
        play: Option<f64>,
        /// Save a screenshot here after --frames frames, then quit (for CI).
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Frames before the automatic screenshot.
        #[arg(long, default_value_t = 30)]
        frames: u32,
        /// Turn every overlay on.
        #[arg(long)]
        all_overlays: bool,
    },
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
