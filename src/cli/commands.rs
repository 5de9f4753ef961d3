//! One function per subcommand: check the options, call the library, report on stderr.

use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use sonarwall::engine::params::MotionChoice;
use sonarwall::report::results::ResultsAnnotator;
use sonarwall::report::{self, Every, dump};
use sonarwall::runtime::LiveConfig;
use sonarwall::source::WireProtocol;
use sonarwall::source::file::ReadOptions;
use sonarwall::source::live::heading::HeadingInput;
use sonarwall::source::live::{ScanConfig, SerialConfig};
use sonarwall::source::sim::{EchoModel, Scene, Simulator};

use super::Failure;
use super::args::{HeadArgs, InputArgs, LiveArgs, ViewArgs};
pub use super::inputs::load_params;
use super::inputs::{open, open_to_extract};

fn output(e: io::Error) -> Failure {
    Failure::Input(format!("output: {e}"))
}

/// `extract`.
pub fn extract(
    file: Option<&Path>,
    params: Option<&Path>,
    every: Every,
    input: &InputArgs,
) -> Result<(), Failure> {
    let params = load_params(params, input.motion)?;
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    match file {
        None => {
            let sim = Simulator::new(Scene::rectangular_pool(), EchoModel::default(), 1);
            let s = report::extract_to(sim, params, every, &mut out).map_err(output)?;
            eprintln!(
                "pings {}, headings {}, lines {}",
                s.pings, s.headings, s.lines
            );
        }
        Some(path) => {
            let mut rec = open_to_extract(path, input)?;
            let result = report::extract::extract_recording(rec.as_mut(), params, every, &mut out);
            out.flush().map_err(output)?;
            let s = result.map_err(|e| Failure::Input(e.to_string()))?;
            let nav = s.nav.describe().map(|n| format!("; nav: {n}"));
            eprintln!(
                "{}; lines {}{}",
                dump::summary(&rec.stats()),
                s.lines,
                nav.unwrap_or_default()
            );
        }
    }
    out.flush().map_err(output)
}

/// `export FILE --walls OUT`.
pub fn export(
    file: &Path,
    walls: &Path,
    every: Every,
    params: Option<&Path>,
    input: &InputArgs,
) -> Result<(), Failure> {
    use sonarwall::report::export::{ExportFormat, export_recording};
    let format = ExportFormat::from_path(walls).map_err(Failure::Usage)?;
    let params = load_params(params, input.motion)?;
    let mut rec = open_to_extract(file, input)?;
    let f = std::fs::File::create(walls)
        .map_err(|e| Failure::Input(format!("{}: {e}", walls.display())))?;
    let mut out = BufWriter::new(f);
    let result = export_recording(rec.as_mut(), params, every, format, &mut out);
    out.flush()
        .map_err(|e| Failure::Input(format!("{}: {e}", walls.display())))?;
    let s = result.map_err(|e| Failure::Input(e.to_string()))?;
    eprintln!(
        "{}; {} updates, {} wall segments written to {}",
        dump::summary(&rec.stats()),
        s.updates,
        s.segments,
        walls.display()
    );
    Ok(())
}

/// `export --map`: the tunnel's map along the dive, as GeoJSON or a PNG picture.
pub fn export_map(
    file: &Path,
    out: &Path,
    params: Option<&Path>,
    input: &InputArgs,
) -> Result<(), Failure> {
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let png = match ext.as_deref() {
        Some("png") => true,
        Some("geojson" | "json") => false,
        _ => {
            return Err(Failure::Usage(format!(
                "--map {}: expected OUT.geojson or OUT.png",
                out.display()
            )));
        }
    };
    let params = load_params(params, input.motion)?;
    let mut rec = open_to_extract(file, input)?;
    let map = sonarwall::report::tunnel_map::map_recording(rec.as_mut(), params)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let fail = |e: String| Failure::Input(format!("{}: {e}", out.display()));
    if png {
        let img = sonarwall::ui::map_png::render(&map, 1200)
            .ok_or_else(|| Failure::Input(format!("{}: no walls to map", file.display())))?;
        sonarwall::ui::save_png(out, &img).map_err(fail)?;
    } else {
        let f = std::fs::File::create(out).map_err(|e| fail(e.to_string()))?;
        let mut w = BufWriter::new(f);
        map.write_geojson(&mut w)
            .and_then(|()| w.flush())
            .map_err(|e| fail(e.to_string()))?;
    }
    eprintln!(
        "{}: {} wall segments from {} updates{}, mapped to {}",
        file.display(),
        map.segments.len(),
        map.track.len(),
        if map.navigated {
            ""
        } else {
            " (no navigation: the sonar's frame)"
        },
        out.display()
    );
    Ok(())
}

/// `export --image`: the sweep at ping `at` (default the last) with its overlays, as a PNG.
pub fn export_image(
    file: &Path,
    png: &Path,
    at: Option<usize>,
    params: Option<&Path>,
    motion: Option<MotionChoice>,
) -> Result<(), Failure> {
    use sonarwall::console::{Command, Session};
    let params = load_params(params, motion)?;
    let mut s = Session::open(file, params).map_err(Failure::Input)?;
    if s.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no pings to draw",
            file.display()
        )));
    }
    let last = s.len() - 1;
    let i = match at {
        Some(i) if i > last => {
            return Err(Failure::Usage(format!(
                "--at {i}: {} has pings 0 to {last}",
                file.display()
            )));
        }
        Some(i) => i,
        None => last,
    };
    s.command(Command::Seek(i));
    let settings = sonarwall::ui::settings::Settings::default();
    let image = s.image_mut().clone();
    let name = file.file_name().map_or_else(
        || file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let caption = format!(
        "{name} · ping {} of {} · t = {:.2} s",
        i + 1,
        s.len(),
        s.time_of(i)
    );
    let img = sonarwall::ui::sweep_png::render(
        &image,
        s.snapshot(),
        settings.palette,
        settings.gain,
        settings.contrast,
        &caption,
    );
    sonarwall::ui::save_png(png, &img).map_err(Failure::Input)?;
    eprintln!(
        "{}: ping {} of {} (index {i}), {} walls, drawn to {}",
        file.display(),
        i + 1,
        s.len(),
        s.snapshot().walls.len(),
        png.display()
    );
    Ok(())
}

/// `dump`.
pub fn dump(path: &Path, input: &InputArgs) -> Result<(), Failure> {
    let mut rec = open(path, input)?;
    let stdout = io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let result = dump::dump_to(rec.as_mut(), &mut out);
    out.flush().map_err(output)?;
    let stats = result.map_err(|e| Failure::Input(e.to_string()))?;
    eprintln!("{} ({})", dump::summary(&stats), rec.format().name());
    Ok(())
}

/// `simulate`.
pub fn simulate(
    scene: &str,
    seconds: Option<f64>,
    out: &Path,
    protocol: Option<WireProtocol>,
    truth: Option<&Path>,
    seed: u64,
    params: Option<&Path>,
) -> Result<(), Failure> {
    use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
    let mut results =
        ResultsAnnotator::new(load_params(params, None)?, Every::Scan).map_err(Failure::Usage)?;
    if let Some(s) = seconds
        && !(s.is_finite() && s > 0.0 && s <= 86_400.0)
    {
        return Err(Failure::Usage(format!("--seconds {s}: expected 0–86400")));
    }
    let mut sc = sonarwall::source::sim::wire::load_scene(scene).map_err(Failure::Input)?;
    if let Some(s) = seconds {
        sc.duration_s = s;
    }
    let output = protocol.map_or(SimOutput::Mcap, SimOutput::Raw);
    let s = simulate_to_file(sc.clone(), None, seed, output, out, None, &mut results)
        .map_err(|e| Failure::Input(format!("{}: {e}", out.display())))?;
    if let Some(t) = truth {
        super::calibrate::write_scene_truth(&sc, s.first_ping_s, &s.truth, t)?;
    }
    eprintln!(
        "{}: {} pings, {} headings, {} revolutions of truth",
        out.display(),
        s.pings,
        s.headings,
        s.truth.len()
    );
    Ok(())
}

/// `record --from`: a recording copied into MCAP.
pub fn record(
    from: &Path,
    out: &Path,
    params: Option<&Path>,
    input: &InputArgs,
) -> Result<(), Failure> {
    let mut results = ResultsAnnotator::new(load_params(params, input.motion)?, Every::Scan)
        .map_err(Failure::Usage)?;
    let mut rec = open(from, input)?;
    let stats = sonarwall::source::record::record_from(rec.as_mut(), out, &mut results)
        .map_err(|e| Failure::Input(e.to_string()))?;
    eprintln!("{}: {}", out.display(), dump::summary(&stats));
    Ok(())
}

/// `view`.
pub fn view(a: ViewArgs) -> Result<(), Failure> {
    use sonarwall::ui::{AutoRun, StartSource};
    let start = match (a.file, a.simulate) {
        (Some(f), _) if f.starts_with("ws://") => {
            sonarwall::source::live::remote::parse_remote(&f).map_err(Failure::Usage)?;
            StartSource::Remote(f)
        }
        (Some(f), _) => StartSource::File(PathBuf::from(f)),
        (None, Some(s)) => StartSource::Simulator(s),
        (None, None) => StartSource::Demo,
    };
    let auto = AutoRun {
        screenshot: a.screenshot,
        frames: a.frames,
        play_speed: a.play,
        all_overlays: a.all_overlays,
        show_map: a.map,
        show_calibration: a.calibration,
        nav: a.nav,
        window: a.window,
        motion: a.motion,
    };
    let serve = serve_request(a.serve.as_deref(), a.serve_control)?;
    sonarwall::ui::run(start, auto, serve, None).map_err(Failure::Input)
}

/// A checked `--serve` request.
fn serve_request(
    spec: Option<&str>,
    control: bool,
) -> Result<Option<sonarwall::ui::ServeRequest>, Failure> {
    spec.map(|s| {
        sonarwall::runtime::serve::parse_serve(s).map_err(Failure::Usage)?;
        Ok(sonarwall::ui::ServeRequest {
            spec: s.to_string(),
            control,
        })
    })
    .transpose()
}

/// The serial source a head's options describe.
fn serial_config(h: &HeadArgs) -> Result<SerialConfig, Failure> {
    let (sonar, protocol) = h.sonar().map_err(Failure::Usage)?;
    let configure = h.range.map(|r| ScanConfig {
        range_m: r,
        bins: h.bins(),
        gain: h.gain(),
        step_deg: h.step(),
        auto_transmit: h.auto_transmit(),
        ..ScanConfig::default()
    });
    // A Ping360 pings only when asked: it always gets a scan configuration.
    let configure = match protocol {
        WireProtocol::Ping360 => {
            let mut c = configure.unwrap_or(ScanConfig {
                gain: h.gain().min(2),
                step_deg: h.step(),
                auto_transmit: h.auto_transmit(),
                ..ScanConfig::default()
            });
            if let Some(r) = h.max_pings_per_s {
                c.max_pings_per_s = r;
            }
            Some(c)
        }
        WireProtocol::Tritech => configure,
    };
    Ok(SerialConfig {
        port: sonar.to_string(),
        baud: h.baud(),
        protocol,
        configure,
        options: ReadOptions::default(),
    })
}

/// `live`: the console on the head, or with `--headless` JSON lines on stdout.
pub fn live(a: LiveArgs) -> Result<(), Failure> {
    let params = load_params(a.params.as_deref(), a.motion)?;
    let heading = HeadingInput::parse(a.head.heading()).map_err(Failure::Usage)?;
    let dvl = a
        .nav
        .as_deref()
        .map(sonarwall::source::live::dvl::parse_spec)
        .transpose()
        .map_err(Failure::Usage)?;
    let serial = serial_config(&a.head)?;
    if let Some(spec) = &a.controller {
        sonarwall::runtime::controller::check_spec(spec).map_err(Failure::Usage)?;
    }
    let drive = match &a.drive {
        None => None,
        Some(spec) => {
            if matches!(heading, HeadingInput::None) {
                return Err(Failure::Usage(
                    "--drive needs --heading: the follower steers by the compass".into(),
                ));
            }
            let mut config = sonarwall::runtime::drive::DriveConfig {
                mode: a.drive_mode,
                ..Default::default()
            };
            config.follow.side = a.side;
            config.follow.distance_m = a.distance;
            config.follow.speed_mps = a.speed;
            config.follow.validate().map_err(Failure::Usage)?;
            if !spec.starts_with("mavlink:udpout:") {
                return Err(Failure::Usage(format!(
                    "--drive {spec}: expected mavlink:udpout:HOST:PORT"
                )));
            }
            if !a.engage && a.headless {
                eprintln!("sonarwall: drive to {spec} not engaged (--engage): heartbeats only");
            }
            Some(sonarwall::runtime::drive::DriveRequest {
                spec: spec.clone(),
                config,
                engage: a.engage,
            })
        }
    };
    if !a.headless {
        // The console runs the pipeline `--headless` runs: the same parameters, the same
        // controller output (shown and paused in its Controller panel), the same recording.
        let start = sonarwall::ui::StartSource::Live(Box::new(sonarwall::console::LiveStart {
            record: a.record,
            controller: a.controller,
            dvl,
            drive,
            ..sonarwall::console::LiveStart::new(serial, heading)
        }));
        let serve = serve_request(a.serve.as_deref(), a.serve_control)?;
        return sonarwall::ui::run(
            start,
            sonarwall::ui::AutoRun::default(),
            serve,
            Some(params),
        )
        .map_err(Failure::Input);
    }
    // The drive needs the target after every ping, not once a revolution.
    let every = if drive.is_some() {
        Every::Ping
    } else {
        a.every
    };
    let pipeline = sonarwall::runtime::live::start(LiveConfig {
        serial,
        heading,
        dvl,
        params,
        every,
        controller: a.controller,
        record: a.record,
        forward: false,
        serve: a.serve.clone(),
        serve_control: a.serve_control,
        drive,
    })
    .map_err(Failure::Input)?;
    if let (Some(spec), Some(port)) = (&a.serve, pipeline.engine.serve_port) {
        let host = sonarwall::runtime::serve::parse_serve(spec)
            .map(|(h, _)| h)
            .unwrap_or_default();
        eprintln!("sonarwall: serving the Foxglove WebSocket protocol on ws://{host}:{port}");
    }
    let stdout = io::stdout();
    sonarwall::runtime::headless::run(
        pipeline,
        a.head.seconds,
        &mut stdout.lock(),
        &mut io::stderr(),
    )
    .map(|_| ())
    .map_err(Failure::Input)
}

/// `record --sonar`: `live --headless --record`; `--nav` names a live DVL there
/// (`dvl:tcp://HOST:PORT`), not a log.
pub fn record_live(
    head: HeadArgs,
    out: PathBuf,
    params: Option<&Path>,
    nav: Option<&Path>,
) -> Result<(), Failure> {
    let nav = match nav.map(|n| n.to_string_lossy().into_owned()) {
        Some(n) if !n.starts_with("dvl:") => {
            return Err(Failure::Usage(format!(
                "record --sonar --nav {n}: a live head takes a DVL, dvl:tcp://HOST[:PORT] (a CSV log goes with --from)"
            )));
        }
        other => other,
    };
    live(LiveArgs {
        head,
        controller: None,
        record: Some(out),
        headless: true,
        nav,
        every: Every::Scan,
        params: params.map(Path::to_path_buf),
        serve: None,
        serve_control: false,
        motion: None,
        drive: None,
        drive_mode: Default::default(),
        engage: false,
        side: Default::default(),
        distance: 1.0,
        speed: 0.2,
    })
}

/// `ports [--discover [ADDR]]`: serial ports, then (when asked) the Ethernet Ping360s that
/// answer the discovery datagram, each with the `--sonar` string that connects to it.
pub fn ports(discover: Option<&str>) -> Result<(), Failure> {
    for p in sonarwall::source::live::serial::list_ports() {
        println!("{}", super::printable(&p.to_string()));
    }
    if let Some(addr) = discover {
        use sonarwall::source::live::discovery::{DISCOVERY_WAIT, discover};
        let found = discover(addr, DISCOVERY_WAIT).map_err(Failure::Input)?;
        eprintln!(
            "sonarwall: {} Ping360 answered discovery at {addr}",
            found.len()
        );
        // A reply names its sender: printed with its control characters escaped.
        for f in found {
            println!("{}", super::printable(&f.to_string()));
        }
    }
    Ok(())
}
