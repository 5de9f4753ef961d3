//! The `sonarwall` command line: parses arguments and calls library functions.

use std::io::{self, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use sonarwall::engine::Params;
use sonarwall::protocol::tritech::NibbleOrder;
use sonarwall::report::dump::{self, DumpError};
use sonarwall::report::{self, Every};
use sonarwall::source::file::{self, Format, ReadOptions};
use sonarwall::source::sim::{EchoModel, Scene, Simulator};
use sonarwall::source::wire::{HeadGeometry, PingOptions};

#[derive(Parser)]
#[command(
    name = "sonarwall",
    version,
    about = "Wall extraction for mechanically scanning imaging sonars"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Clone, Copy, ValueEnum)]
enum EveryArg {
    Scan,
    Ping,
}

#[derive(Clone, Copy, ValueEnum)]
enum Preset {
    Default,
    Paper,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    V4log,
    Tritech,
    Ping,
    PingViewer,
    Girona,
    Udphub,
    Mcap,
}

#[derive(Clone, Copy, ValueEnum)]
enum SimProtocolArg {
    Tritech,
    Ping360,
}

#[derive(Clone, Copy, ValueEnum)]
enum NibbleArg {
    HighFirst,
    LowFirst,
}

/// How to read a recording.
#[derive(Args)]
struct InputArgs {
    /// Format of the input; detected from its content when absent.
    #[arg(long, value_enum)]
    input_format: Option<FormatArg>,
    /// Speed of sound (m/s), for bin lengths.
    #[arg(long, default_value_t = 1500.0)]
    sound_speed: f64,
    /// Tritech 4-bit data: which nibble holds the nearer bin.
    #[arg(long, value_enum, default_value = "high-first")]
    nibbles: NibbleArg,
    /// Added to every head angle (deg, clockwise).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    mount_offset: f64,
    /// The head is mounted reversed: head angles are mirrored.
    #[arg(long)]
    reversed: bool,
    /// Time between pings for inputs without time stamps (raw serial captures) (s).
    #[arg(long, default_value_t = 0.1)]
    untimed_interval: f64,
}

#[derive(Subcommand)]
enum Command {
    /// Extract walls and print JSON lines (one per revolution or sweep by default).
    Extract {
        /// Recording to read; without it, the built-in simulated pool is used.
        file: Option<PathBuf>,
        /// Parameter file (TOML); missing keys take their defaults.
        #[arg(long)]
        params: Option<PathBuf>,
        /// When to print a line.
        #[arg(long, value_enum, default_value = "scan")]
        every: EveryArg,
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
        protocol: Option<SimProtocolArg>,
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
        /// A live head on this serial port.
        #[arg(long, required_unless_present = "from")]
        sonar: Option<String>,
        /// Protocol of the live head.
        #[arg(long, value_enum, default_value = "tritech")]
        protocol: SimProtocolArg,
        /// Baud rate of the live head.
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// Heading input for the live head.
        #[arg(long, default_value = "none")]
        heading: String,
        /// Stop after this many seconds.
        #[arg(long)]
        seconds: Option<f64>,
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
    /// List serial ports, with USB vendor and product where known.
    Ports,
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => view(None, None, None, None, 30, false),
        Some(Command::View {
            file,
            simulate,
            play,
            screenshot,
            frames,
            all_overlays,
        }) => view(file, simulate, play, screenshot, frames, all_overlays),
        Some(Command::Extract {
            file,
            params,
            every,
            input,
            report_peak_rss,
        }) => {
            let r = extract(file, params, every, Some(input));
            if report_peak_rss && let Some(kb) = sonarwall::perf::peak_rss_kb() {
                eprintln!("peak RSS {kb} kB");
            }
            r
        }
        Some(Command::Dump { file, input }) => run_dump(file, &input),
        Some(Command::Simulate {
            scene,
            seconds,
            out,
            protocol,
            truth,
            seed,
        }) => simulate(&scene, seconds, &out, protocol, truth, seed),
        Some(Command::Record {
            from,
            sonar,
            protocol,
            baud,
            heading,
            seconds,
            out,
            input,
        }) => match (from, sonar) {
            (Some(f), _) => record(&f, &out, &input),
            (None, Some(port)) => live(LiveArgs {
                sonar: port,
                protocol,
                baud,
                heading,
                controller: None,
                record: Some(out),
                headless: true,
                every: EveryArg::Scan,
                params: None,
                range: None,
                bins: 500,
                gain: 60,
                step: 1.8,
                seconds,
                auto_transmit: false,
            }),
            (None, None) => Err(Failure::Usage(
                "record: give --from FILE or --sonar PORT".into(),
            )),
        },
        Some(Command::Ports) => {
            for p in sonarwall::source::live::serial::list_ports() {
                println!("{p}");
            }
            Ok(())
        }
        Some(Command::Live(a)) => live(a),
        Some(Command::Params { preset }) => {
            let p = match preset {
                Preset::Default => Params::default(),
                Preset::Paper => Params::paper(),
            };
            print!("{}", p.to_toml());
            Ok(())
        }
        Some(Command::Bench { reps, rss, latency }) => {
            sonarwall::perf::report::bench(reps, rss, latency).map_err(Failure::Input)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(msg)) => {
            eprintln!("sonarwall: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Input(msg)) => {
            eprintln!("sonarwall: {msg}");
            ExitCode::from(1)
        }
    }
}

enum Failure {
    Usage(String),
    Input(String),
}

fn from_dump(e: DumpError) -> Failure {
    match e {
        DumpError::Input(e) => Failure::Input(e.to_string()),
        DumpError::Output(e) => Failure::Input(format!("output: {e}")),
    }
}

fn read_options(a: &InputArgs) -> Result<(Option<Format>, ReadOptions), Failure> {
    if !(a.sound_speed.is_finite() && (1000.0..=2000.0).contains(&a.sound_speed)) {
        return Err(Failure::Usage(format!(
            "--sound-speed {}: expected 1000–2000 m/s",
            a.sound_speed
        )));
    }
    if !(a.untimed_interval.is_finite() && a.untimed_interval > 0.0) {
        return Err(Failure::Usage(
            "--untimed-interval: expected a positive number of seconds".into(),
        ));
    }
    let format = a.input_format.map(|f| match f {
        FormatArg::V4log => Format::V4log,
        FormatArg::Tritech => Format::Tritech,
        FormatArg::Ping => Format::Ping,
        FormatArg::PingViewer => Format::PingViewer,
        FormatArg::Girona => Format::Girona,
        FormatArg::Udphub => Format::UdpHub,
        FormatArg::Mcap => Format::Mcap,
    });
    let opts = ReadOptions {
        tritech: PingOptions {
            speed_of_sound: a.sound_speed,
            nibbles: match a.nibbles {
                NibbleArg::HighFirst => NibbleOrder::HighFirst,
                NibbleArg::LowFirst => NibbleOrder::LowFirst,
            },
            geometry: HeadGeometry {
                offset_deg: a.mount_offset,
                reversed: a.reversed,
            },
        },
        untimed_interval_s: a.untimed_interval,
    };
    Ok((format, opts))
}

fn load_params(path: Option<PathBuf>) -> Result<Params, Failure> {
    let Some(path) = path else {
        return Ok(Params::default());
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
    Params::from_toml(&text).map_err(|e| Failure::Input(format!("{}: {e}", path.display())))
}

fn extract(
    file: Option<PathBuf>,
    params: Option<PathBuf>,
    every: EveryArg,
    input: Option<InputArgs>,
) -> Result<(), Failure> {
    let params = load_params(params)?;
    let every = match every {
        EveryArg::Scan => Every::Scan,
        EveryArg::Ping => Every::Ping,
    };
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    match file {
        None => {
            let sim = Simulator::new(Scene::rectangular_pool(), EchoModel::default(), 1);
            let s = report::extract_to(sim, params, every, &mut out)
                .map_err(|e| Failure::Input(format!("output: {e}")))?;
            eprintln!(
                "pings {}, headings {}, lines {}",
                s.pings, s.headings, s.lines
            );
        }
        Some(path) => {
            let (format, opts) = match &input {
                Some(a) => read_options(a)?,
                None => (None, ReadOptions::default()),
            };
            let mut rec =
                file::open(&path, format, &opts).map_err(|e| Failure::Input(e.to_string()))?;
            let result = report::extract::extract_recording(rec.as_mut(), params, every, &mut out);
            out.flush()
                .map_err(|e| Failure::Input(format!("output: {e}")))?;
            let s = result.map_err(from_dump)?;
            eprintln!("{}; lines {}", dump::summary(&rec.stats()), s.lines);
        }
    }
    out.flush()
        .map_err(|e| Failure::Input(format!("output: {e}")))
}

fn run_dump(path: PathBuf, input: &InputArgs) -> Result<(), Failure> {
    let (format, opts) = read_options(input)?;
    let mut rec = file::open(&path, format, &opts).map_err(|e| Failure::Input(e.to_string()))?;
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let result = dump::dump_to(rec.as_mut(), &mut out);
    out.flush()
        .map_err(|e| Failure::Input(format!("output: {e}")))?;
    let stats = result.map_err(from_dump)?;
    eprintln!("{} ({})", dump::summary(&stats), rec.format().name());
    Ok(())
}

fn simulate(
    scene: &str,
    seconds: Option<f64>,
    out: &std::path::Path,
    protocol: Option<SimProtocolArg>,
    truth: Option<PathBuf>,
    seed: u64,
) -> Result<(), Failure> {
    use sonarwall::source::sim::SimProtocol;
    use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
    if let Some(s) = seconds
        && !(s.is_finite() && s > 0.0 && s <= 86_400.0)
    {
        return Err(Failure::Usage(format!("--seconds {s}: expected 0–86400")));
    }
    let sc = sonarwall::source::sim::wire::load_scene(scene).map_err(Failure::Input)?;
    let output = match protocol {
        Some(SimProtocolArg::Tritech) => SimOutput::Raw(SimProtocol::Tritech),
        Some(SimProtocolArg::Ping360) => SimOutput::Raw(SimProtocol::Ping360),
        None => SimOutput::Mcap,
    };
    let s = simulate_to_file(sc, seconds, seed, output, out, truth.as_deref())
        .map_err(|e| Failure::Input(format!("{}: {e}", out.display())))?;
    eprintln!(
        "{}: {} pings, {} headings, {} revolutions of truth",
        out.display(),
        s.pings,
        s.headings,
        s.truth.len()
    );
    Ok(())
}

fn record(from: &std::path::Path, out: &std::path::Path, input: &InputArgs) -> Result<(), Failure> {
    let (format, opts) = read_options(input)?;
    let mut rec = file::open(from, format, &opts).map_err(|e| Failure::Input(e.to_string()))?;
    let stats = sonarwall::source::record::record_from(rec.as_mut(), out)
        .map_err(|e| Failure::Input(e.to_string()))?;
    eprintln!("{}: {}", out.display(), dump::summary(&stats));
    Ok(())
}

fn view(
    file: Option<PathBuf>,
    simulate: Option<String>,
    play: Option<f64>,
    screenshot: Option<PathBuf>,
    frames: u32,
    all_overlays: bool,
) -> Result<(), Failure> {
    use sonarwall::ui::{AutoRun, StartSource};
    let start = match (file, simulate) {
        (Some(f), _) => StartSource::File(f),
        (None, Some(s)) => StartSource::Simulator(s),
        (None, None) => StartSource::Demo,
    };
    sonarwall::ui::run(
        start,
        AutoRun {
            screenshot,
            frames,
            play_speed: play,
            all_overlays,
        },
    )
    .map_err(Failure::Input)
}

/// `live` options.
#[derive(Args)]
struct LiveArgs {
    /// Serial port (a /dev/serial/by-id link survives a USB adapter re-enumerating).
    #[arg(long)]
    sonar: String,
    /// Protocol of the head.
    #[arg(long, value_enum)]
    protocol: SimProtocolArg,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// Heading: none, fixed:DEG, udp://HOST:PORT (NMEA) or serial:PATH:BAUD (NMEA).
    #[arg(long, default_value = "none")]
    heading: String,
    /// Send the target to the controller: udp://HOST:PORT.
    #[arg(long)]
    controller: Option<String>,
    /// Record everything to this MCAP file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Print JSON lines instead of opening the console.
    #[arg(long)]
    headless: bool,
    /// When to print a line.
    #[arg(long, value_enum, default_value = "scan")]
    every: EveryArg,
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Configure the head (Tritech mtHeadCommand): range (m).
    #[arg(long)]
    range: Option<f64>,
    /// Bins per ping (with --range).
    #[arg(long, default_value_t = 500)]
    bins: u16,
    /// Gain (device units).
    #[arg(long, default_value_t = 60)]
    gain: u8,
    /// Step (deg).
    #[arg(long, default_value_t = 1.8)]
    step: f64,
    /// Stop after this many seconds (tests, unattended runs).
    #[arg(long)]
    seconds: Option<f64>,
    /// Ping360: let the head sweep by itself (2602 auto_transmit).
    #[arg(long)]
    auto_transmit: bool,
}

fn live(a: LiveArgs) -> Result<(), Failure> {
    use sonarwall::runtime::{LiveOptions, spawn_engine};
    use sonarwall::source::live::heading::{HeadingInput, spawn_heading};
    use sonarwall::source::live::{
        LiveProtocol, ScanConfig, SerialConfig, event_channel, spawn_serial,
    };
    let params = load_params(a.params)?;
    let heading = HeadingInput::parse(&a.heading).map_err(Failure::Usage)?;
    let protocol = match a.protocol {
        SimProtocolArg::Tritech => LiveProtocol::Tritech,
        SimProtocolArg::Ping360 => LiveProtocol::Ping360,
    };
    let configure = a.range.map(|r| ScanConfig {
        range_m: r,
        bins: a.bins,
        gain: a.gain,
        step_deg: a.step,
        auto_transmit: a.auto_transmit,
        ..ScanConfig::default()
    });
    let configure = match protocol {
        LiveProtocol::Ping360 => Some(configure.unwrap_or(ScanConfig {
            gain: a.gain.min(2),
            step_deg: a.step,
            auto_transmit: a.auto_transmit,
            ..ScanConfig::default()
        })),
        LiveProtocol::Tritech => configure,
    };
    if !a.headless {
        let cfg = SerialConfig {
            port: a.sonar,
            baud: a.baud,
            protocol,
            configure,
            options: ReadOptions::default(),
        };
        let start = sonarwall::ui::StartSource::Live(Box::new(cfg), heading, a.record);
        return sonarwall::ui::run(start, sonarwall::ui::AutoRun::default())
            .map_err(Failure::Input);
    }
    let (tx, rx) = event_channel(4096);
    let (line_tx, line_rx) = crossbeam_channel::unbounded();
    let every = match a.every {
        EveryArg::Scan => Every::Scan,
        EveryArg::Ping => Every::Ping,
    };
    let engine = spawn_engine(
        rx,
        params,
        LiveOptions {
            every,
            controller: a.controller,
            record: a.record,
            forward: None,
        },
        line_tx,
    )
    .map_err(Failure::Input)?;
    let _heading = spawn_heading(&heading, tx.clone()).map_err(Failure::Input)?;
    let serial = spawn_serial(
        SerialConfig {
            port: a.sonar,
            baud: a.baud,
            protocol,
            configure,
            options: ReadOptions::default(),
        },
        tx.clone(),
    );
    let start = std::time::Instant::now();
    let stdout = io::stdout();
    let mut out = stdout.lock();
    let mut last_state = None;
    loop {
        if let Ok(line) = line_rx.recv_timeout(std::time::Duration::from_millis(100)) {
            if writeln!(out, "{}", line.to_json())
                .and_then(|_| out.flush())
                .is_err()
            {
                break;
            }
        }
        let st = serial.status();
        if last_state != Some(st.state) {
            eprintln!(
                "sonarwall: {:?}{}",
                st.state,
                st.last_error
                    .as_deref()
                    .map(|e| format!(" ({e})"))
                    .unwrap_or_default()
            );
            last_state = Some(st.state);
        }
        if a.seconds
            .is_some_and(|s| start.elapsed().as_secs_f64() >= s)
        {
            break;
        }
    }
    let st = serial.status();
    serial.stop();
    drop(tx);
    engine.stop().map_err(Failure::Input)?;
    while let Ok(line) = line_rx.try_recv() {
        let _ = writeln!(out, "{}", line.to_json());
    }
    eprintln!(
        "pings {}, bytes {}, skipped {}, checksum errors {}, connections {}",
        st.pings, st.bytes, st.decode.bytes_skipped, st.decode.checksum_errors, st.connections
    );
    Ok(())
}
