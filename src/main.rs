//! The `sonarwall` command line: parse, call the library, map errors to exit codes.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use cli::Failure;
use cli::args::{Cli, Command, Preset};
use cli::commands;
use sonarwall::engine::Params;

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(msg)) => {
            eprintln!("sonarwall: {}", cli::printable(&msg));
            ExitCode::from(2)
        }
        Err(Failure::Input(msg)) => {
            eprintln!("sonarwall: {}", cli::printable(&msg));
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None => commands::view(cli::args::ViewArgs {
            file: None,
            simulate: None,
            play: None,
            screenshot: None,
            frames: 30,
            all_overlays: false,
            map: false,
            calibration: false,
            nav: None,
            window: None,
            serve: None,
            serve_control: false,
            motion: None,
        }),
        Some(Command::View(a)) => commands::view(a),
        Some(Command::Extract {
            file,
            params,
            every,
            input,
            report_peak_rss,
        }) => {
            let r = commands::extract(file.as_deref(), params.as_deref(), every, &input);
            if report_peak_rss && let Some(kb) = sonarwall::perf::peak_rss_kb() {
                eprintln!("peak RSS {kb} kB");
            }
            r
        }
        Some(Command::Dump { file, input }) => commands::dump(&file, &input),
        Some(Command::Score {
            file,
            truth,
            params,
            tol,
            input,
        }) => {
            let tol = cli::calibrate::tolerances(tol.rho_tol, tol.alpha_tol, tol.min_beams)?;
            cli::calibrate::score(&file, truth.as_deref(), params.as_deref(), tol, &input)
        }
        Some(Command::Tune {
            file,
            truth,
            params,
            keys,
            budget,
            evals,
            seed,
            holdout,
            holdout_truth,
            out,
            tol,
            input,
        }) => cli::calibrate::tune_cli(
            cli::calibrate::TuneCli {
                file: &file,
                truth: truth.as_deref(),
                params: params.as_deref(),
                keys: keys.as_deref(),
                budget,
                evals,
                seed,
                holdout: holdout.as_deref(),
                holdout_truth: holdout_truth.as_deref(),
                out: &out,
                tol,
            },
            &input,
        ),
        Some(Command::Export {
            file,
            walls,
            image,
            at,
            map,
            every,
            params,
            input,
        }) => {
            if let Some(walls) = &walls {
                commands::export(&file, walls, every, params.as_deref(), &input)?;
            }
            if let Some(map) = &map {
                commands::export_map(&file, map, params.as_deref(), &input)?;
            }
            match &image {
                Some(png) => {
                    commands::export_image(&file, png, at, params.as_deref(), input.motion)
                }
                None => Ok(()),
            }
        }
        Some(Command::Simulate {
            scene,
            seconds,
            out,
            protocol,
            truth,
            seed,
            params,
        }) => commands::simulate(
            &scene,
            seconds,
            &out,
            protocol,
            truth.as_deref(),
            seed,
            params.as_deref(),
        ),
        Some(Command::Record {
            from,
            head,
            out,
            params,
            input,
        }) => match (from, head) {
            (Some(f), _) => commands::record(&f, &out, params.as_deref(), &input),
            (None, Some(head)) => {
                commands::record_live(head, out, params.as_deref(), input.nav.as_deref())
            }
            (None, None) => Err(Failure::Usage(
                "record: give --from FILE or --sonar PORT --protocol P".into(),
            )),
        },
        Some(Command::Ports { discover }) => commands::ports(discover.as_deref()),
        Some(Command::Live(a)) => commands::live(a),
        Some(Command::Params { preset }) => {
            let p = match preset {
                Preset::Default => Params::default(),
                Preset::Paper => Params::paper(),
            };
            print!("{}", p.to_toml());
            Ok(())
        }
        Some(Command::Follow(a)) => cli::follow::follow(&a),
        Some(Command::Bench { reps, rss, latency }) => {
            sonarwall::perf::report::bench(reps, rss, latency).map_err(Failure::Input)
        }
    }
}
