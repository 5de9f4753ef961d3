//! The `sonarwall` command line: parses arguments and calls library functions.

use std::io::{self, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use sonarwall::engine::Params;
use sonarwall::report::{self, Every};
use sonarwall::source::sim::{EchoModel, Scene, Simulator};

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
    },
    /// Print a parameter preset as TOML, to start a parameter file from.
    Params {
        /// Which preset.
        #[arg(value_enum, default_value = "default")]
        preset: Preset,
    },
    /// Time the engine on simulated scans of several sizes.
    Bench {
        /// Re-extractions per size.
        #[arg(long, default_value_t = 30)]
        reps: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => extract(None, None, EveryArg::Scan),
        Some(Command::Extract {
            file,
            params,
            every,
        }) => extract(file, params, every),
        Some(Command::Params { preset }) => {
            let p = match preset {
                Preset::Default => Params::default(),
                Preset::Paper => Params::paper(),
            };
            print!("{}", p.to_toml());
            Ok(())
        }
        Some(Command::Bench { reps }) => bench(reps),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("sonarwall: {msg}");
            ExitCode::from(1)
        }
    }
}

fn load_params(path: Option<PathBuf>) -> Result<Params, String> {
    let Some(path) = path else {
        return Ok(Params::default());
    };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Params::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn extract(file: Option<PathBuf>, params: Option<PathBuf>, every: EveryArg) -> Result<(), String> {
    let params = load_params(params)?;
    let every = match every {
        EveryArg::Scan => Every::Scan,
        EveryArg::Ping => Every::Ping,
    };
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let summary = match file {
        None => {
            let sim = Simulator::new(Scene::rectangular_pool(), EchoModel::default(), 1);
            report::extract_to(sim, params, every, &mut out).map_err(|e| format!("stdout: {e}"))?
        }
        Some(path) => {
            return Err(format!(
                "{}: reading recordings is not available yet",
                path.display()
            ));
        }
    };
    out.flush().map_err(|e| format!("stdout: {e}"))?;
    eprintln!(
        "pings {}, headings {}, lines {}",
        summary.pings, summary.headings, summary.lines
    );
    Ok(())
}

fn bench(reps: usize) -> Result<(), String> {
    println!(
        "{:>6} {:>6} {:>6} {:>12} {:>12} {:>14} {:>10} {:>10} {:>10} {:>10}",
        "slots",
        "bins",
        "walls",
        "ping p50 µs",
        "ping p95 µs",
        "rescan p50 ms",
        "filter ms",
        "fits ms",
        "cluster ms",
        "refit ms"
    );
    for (slots, bins) in [
        (200, 500),
        (200, 1500),
        (800, 500),
        (800, 1500),
        (6400, 500),
        (6400, 1500),
    ] {
        let r = sonarwall::perf::measure(slots, bins, reps);
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "{:>6} {:>6} {:>6} {:>12.1} {:>12.1} {:>14.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
            r.slots,
            r.bins,
            r.walls,
            r.ping_p50.as_secs_f64() * 1e6,
            r.ping_p95.as_secs_f64() * 1e6,
            ms(r.reprocess_p50),
            ms(r.stages[0]),
            ms(r.stages[1]),
            ms(r.stages[2]),
            ms(r.stages[3]),
        );
    }
    Ok(())
}
