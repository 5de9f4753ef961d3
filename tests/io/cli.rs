//! The command-line contract: outputs, exit codes and error messages naming file and place.

use crate::common;

use common::sonarwall as run;

#[test]
fn bad_usage_exits_2() {
    let (code, _, err) = run(&["dump", "--no-such-flag", "x"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = run(&["frobnicate"]);
    assert_eq!(code, 2);
    let (code, _, err) = run(&["dump", "x", "--sound-speed", "5"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn unreadable_inputs_exit_1_naming_file_and_place() {
    let dir = common::temp_dir("cli-errors");
    let garbage = dir.join("garbage.dat");
    std::fs::write(&garbage, b"hello, this is not sonar data at all").expect("write");
    let (code, out, err) = run(&["dump", garbage.to_str().expect("utf8")]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(
        err.starts_with(&format!(
            "sonarwall: {}: byte 0: not a recognised recording",
            garbage.display()
        )),
        "{err}"
    );

    let short = dir.join("short.V4LOG");
    std::fs::write(&short, b"SeaNetV4 Log File V1 but cut").expect("write");
    let (code, _, err) = run(&["dump", short.to_str().expect("utf8")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("short.V4LOG: byte 0: expected an 80-byte SeaNetV4 log header"),
        "{err}"
    );

    let mut header = b"SeaNetV4 Log File V1           \x1a".to_vec();
    header.resize(80, 0);
    header[40..44].copy_from_slice(&1_000_000u32.to_le_bytes());
    let bad = dir.join("bad_offset.V4LOG");
    std::fs::write(&bad, &header).expect("write");
    // A damaged data offset is damage, not the end: the records are searched for after the
    // header (this one has none) and the damage is counted.
    let (code, _, err) = run(&["dump", bad.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("pings 0") && err.contains("bad messages 1"),
        "{err}"
    );

    let (code, _, err) = run(&["dump", dir.join("missing.bin").to_str().expect("utf8")]);
    assert_eq!(code, 1);
    assert!(err.contains("missing.bin: cannot open"), "{err}");

    let is = dir.join("dive_IS.log");
    std::fs::write(&is, "% comment\n1.0 2 0.5 1 2 3\n").expect("write");
    let (code, _, err) = run(&["dump", is.to_str().expect("utf8")]);
    assert_eq!(code, 1);
    assert!(err.contains("dive_SETUP.log: cannot open"), "{err}");
    std::fs::write(dir.join("dive_SETUP.log"), "20 0.1 0.0314\n").expect("write");
    std::fs::write(&is, "% comment\nnot numbers here\n").expect("write");
    let (code, _, err) = run(&["dump", is.to_str().expect("utf8")]);
    assert_eq!(code, 1);
    assert!(
        err.contains("dive_IS.log: line 2: expected \"unix_time sensor_time_ms head_angle_rad"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dump_prints_the_contract_csv_and_a_summary() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let path = d.join("tritech_udphub_2017-11-02_port4002_serial.bin");
    let (code, out, err) = run(&["dump", path.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines[0],
        "index,time_s,angle_deg,bin_length_m,n_bins,sum,max,argmax"
    );
    assert_eq!(lines.len(), 766);
    assert!(
        err.contains("pings 765")
            && err.contains("bytes skipped 53")
            && err.contains("checksum errors 0"),
        "{err}"
    );
}

#[test]
fn extract_without_arguments_runs_the_built_in_scan() {
    let (code, out, err) = run(&["extract", "--every", "scan"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    assert!(lines.len() >= 2);
    let last = lines.last().expect("a line");
    for key in ["time_s", "ping", "heading_deg", "walls", "target"] {
        assert!(last.get(key).is_some(), "{key} missing in {last}");
    }
    let w = &last["walls"][0];
    for key in [
        "rho_m",
        "alpha_deg",
        "points",
        "rms_m",
        "start_deg",
        "end_deg",
    ] {
        assert!(w.get(key).is_some(), "{key} missing in {w}");
    }
    let t = &last["target"];
    for key in ["rho_m", "alpha_deg", "alpha_robot_deg"] {
        assert!(t.get(key).is_some(), "{key} missing in {t}");
    }
}

#[test]
fn ports_discover_lists_a_ping360_answering_on_loopback_and_sends_nothing_otherwise() {
    let fake = std::net::UdpSocket::bind("127.0.0.1:0").expect("fake");
    fake.set_read_timeout(Some(std::time::Duration::from_millis(300)))
        .expect("timeout");
    let addr = fake.local_addr().expect("addr");
    // Without --discover nothing reaches the fake.
    let (code, _, _) = run(&["ports"]);
    assert_eq!(code, 0);
    let mut buf = [0u8; 64];
    assert!(
        fake.recv_from(&mut buf).is_err(),
        "ports alone sent a datagram"
    );
    let t = crate::common::discovery_responder(fake);
    let (code, out, err) = run(&["ports", "--discover", &addr.to_string()]);
    assert!(
        t.join().unwrap_or(false),
        "the fake got the discovery request"
    );
    assert_eq!(code, 0, "{err}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("udp://127.0.0.1:12345") && l.contains("54-10-EC-79-7D-C5")),
        "{out}"
    );
    assert!(err.contains("1 Ping360 answered"), "{err}");
}

#[test]
fn export_writes_extract_s_walls_as_csv_and_as_geojson() {
    let dir = common::temp_dir("export");
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.mcap");
    let (code, lines, err) = run(&["extract", demo]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert!(lines.len() >= 5);
    // What each update of extract holds: (ping, wall ids, segments).
    let want: Vec<(u64, Vec<u64>, usize)> = lines
        .iter()
        .map(|l| {
            let walls = l["walls"].as_array().expect("walls");
            (
                l["ping"].as_u64().expect("ping"),
                walls
                    .iter()
                    .map(|w| w["id"].as_u64().expect("id"))
                    .collect(),
                walls
                    .iter()
                    .map(|w| w["segments"].as_array().map_or(0, Vec::len))
                    .sum(),
            )
        })
        .collect();

    // CSV: a header, then one row per wall segment; per update the walls are extract's.
    let csv = dir.join("walls.csv");
    let (code, _, err) = run(&["export", demo, "--walls", csv.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).expect("csv");
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (c_up, c_ping, c_id) = (col("update"), col("ping"), col("wall_id"));
    let mut got: Vec<(u64, Vec<u64>, usize)> = Vec::new();
    for r in rows {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(f.len(), header.len(), "row {r}");
        for v in &f[c_up..] {
            v.parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {v} in {r}"));
        }
        let up: usize = f[c_up].parse().expect("update");
        let id: u64 = f[c_id].parse().expect("id");
        while got.len() <= up {
            got.push((0, Vec::new(), 0));
        }
        let g = &mut got[up];
        g.0 = f[c_ping].parse().expect("ping");
        if !g.1.contains(&id) {
            g.1.push(id);
        }
        g.2 += 1;
    }
    let with_walls: Vec<_> = want.iter().filter(|w| !w.1.is_empty()).cloned().collect();
    let got: Vec<_> = got.into_iter().filter(|g| !g.1.is_empty()).collect();
    assert_eq!(
        got, with_walls,
        "per update: ping, wall ids and segments as extract's"
    );

    // GeoJSON (RFC 7946 structure): a FeatureCollection of Features with LineString geometry,
    // positions of two numbers, properties with the wall's id, ρ, α, rms and points.
    let gj = dir.join("walls.geojson");
    let (code, _, err) = run(&["export", demo, "--walls", gj.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&gj).expect("geojson")).expect("JSON");
    assert_eq!(v["type"], "FeatureCollection");
    let features = v["features"].as_array().expect("features");
    let segments: usize = want.iter().map(|w| w.2).sum();
    assert_eq!(features.len(), segments);
    for f in features {
        assert_eq!(f["type"], "Feature");
        assert_eq!(f["geometry"]["type"], "LineString");
        let pos = f["geometry"]["coordinates"]
            .as_array()
            .expect("coordinates");
        assert!(pos.len() >= 2, "a LineString has two or more positions");
        for p in pos {
            let p = p.as_array().expect("a position");
            assert_eq!(p.len(), 2);
            assert!(p.iter().all(|c| c.as_f64().is_some_and(f64::is_finite)));
        }
        let props = f["properties"].as_object().expect("properties");
        for k in ["id", "rho_m", "alpha_deg", "rms_m", "points"] {
            assert!(props.contains_key(k), "property {k}");
        }
    }
    // A file name that names no format is bad usage.
    let (code, _, err) = run(&["export", demo, "--walls", "walls.txt"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("walls.txt: expected a .csv or .geojson"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_image_draws_the_sweep_with_its_walls_and_target() {
    let dir = common::temp_dir("export-image");
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.mcap");
    let png_path = dir.join("sweep.png");
    let out = png_path.to_string_lossy().into_owned();
    let (code, _, err) = run(&["export", demo, "--image", &out, "--at", "900"]);
    assert_eq!(code, 0, "{err}");
    // On screen and in messages pings count from 1; --at takes the 0-based index.
    assert!(err.contains("ping 901 of 1601 (index 900)"), "{err}");
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).expect("written"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("frame");
    // The 768 px sweep in a frame for its labels.
    assert_eq!(info.width, info.height);
    assert!(info.width > 768, "{}", info.width);
    let w = info.width as usize;
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(4).collect();
    // Text in the frame: the caption at the top left, the legend at the bottom right, the
    // north arrow at the top right (light pixels where the frame is otherwise dark).
    let light = |x0: usize, x1: usize, y0: usize, y1: usize| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| px[y * w + x][..3].iter().all(|&v| v > 150))
            .count()
    };
    assert!(
        light(0, 300, 0, 45) > 100,
        "the caption and the target line"
    );
    assert!(light(w - 200, w, w - 80, w) > 100, "the legend");
    assert!(light(w - 60, w, 0, 80) > 20, "the north arrow");
    // The target wall is drawn white, the echoes in the palette: both are there.
    let white = px.iter().filter(|p| p[..3] == [255, 255, 255]).count();
    let lit = px.iter().filter(|p| p[0] > 60).count();
    assert!(white > 150, "{white} white pixels: the target wall");
    assert!(lit > 2000, "{lit} lit pixels: the sweep");
    // A ping past the end is refused, naming the range.
    let (code, _, err) = run(&["export", demo, "--image", &out, "--at", "5000"]);
    assert_eq!(code, 2);
    assert!(err.contains("pings 0 to 1600"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_terminal_escape_from_a_parameter_file_reaches_the_terminal() {
    let dir = common::temp_dir("cli-escapes");
    for (name, text) in [
        (
            "parse.toml",
            "[filter]\nthreshold = \u{1b}]0;pwned\u{7}\u{1b}[31m\n",
        ),
        (
            "variant.toml",
            "[filter]\npick = \"\u{1b}]0;pwned\u{7}\u{1b}[31m\"\n",
        ),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        let (code, _, err) = run(&["extract", "--params", p.to_str().expect("utf8")]);
        assert_ne!(code, 0, "{name}: refused");
        assert!(err.contains(name), "{name}: {err}");
        assert!(
            !err.chars().any(|c| c.is_control() && c != '\n'),
            "{name}: a control character reached the terminal: {err:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_endless_saved_settings_file_is_moved_aside_before_the_console_reads_it() {
    let dir = common::temp_dir("settings-zero");
    let store = dir.join("sonarwall");
    std::fs::create_dir_all(&store).expect("dir");
    let ron = store.join("app.ron");
    std::os::unix::fs::symlink("/dev/zero", &ron).expect("a link to /dev/zero");
    // No display: the window cannot open, but the settings are checked before it tries.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .arg("view")
        .env("XDG_DATA_HOME", &dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("runs");
    let t = std::time::Instant::now();
    while child.try_wait().ok().flatten().is_none() {
        if t.elapsed().as_secs() > 30 {
            let _ = child.kill();
            panic!("the console did not return within 30 s (read /dev/zero?)");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    assert!(
        err.contains("saved settings not read") && err.contains("longer than"),
        "{err}"
    );
    assert!(
        std::fs::symlink_metadata(&ron).is_err(),
        "moved aside: {err}"
    );
    let aside = std::fs::read_dir(&store)
        .expect("dir")
        .filter_map(Result::ok)
        .any(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with("app.ron.refused-")
        });
    assert!(aside, "kept beside it");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_relative_link_in_the_readme_and_the_docs_resolves() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    for e in std::fs::read_dir(root.join("docs")).expect("docs/") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "md") {
            files.push(p);
        }
    }
    let mut broken = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).expect("read");
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap_or("");
            if target.is_empty() || target.contains("://") {
                continue;
            }
            let dir = f.parent().expect("a folder");
            if !dir.join(target).exists() {
                broken.push(format!("{}: {target}", f.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    assert!(
        readme.lines().count() <= 250,
        "the README is a landing page"
    );
}

#[test]
fn follow_prints_one_json_summary_records_the_run_and_overwrites_nothing() {
    let dir = common::temp_dir("cli-follow");
    let out = dir.join("run.mcap");
    let (code, stdout, err) = run(&[
        "follow",
        "--scene",
        "dead-end",
        "--seconds",
        "20",
        "--json",
        "--out",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
    for key in [
        "distance_error_rms_m",
        "distance_error_max_m",
        "closest_approach_m",
        "travelled_m",
        "collided",
        "stops",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {stdout}");
    }
    // 20 s at up to 0.3 m/s, waiting for the first revolution: a few metres, no collision.
    let travelled = v["travelled_m"].as_f64().expect("number");
    assert!((1.0..6.0).contains(&travelled), "{travelled}");
    assert_eq!(v["collided"], serde_json::Value::Bool(false));
    // The recording replays: its pings and the /follow channel are there.
    let (code, _, summary) = run(&["dump", out.to_str().expect("utf8")]);
    assert_eq!(code, 0, "{summary}");
    assert!(summary.contains("pings 501"), "{summary}");
    let bytes = std::fs::read(&out).expect("read");
    assert!(bytes.windows(7).any(|w| w == b"/follow"));
    // A second run onto the same file is refused and the file kept.
    let (code, _, err) = run(&[
        "follow",
        "--scene",
        "dead-end",
        "--seconds",
        "5",
        "--out",
        out.to_str().expect("utf8"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read(&out).expect("kept"), bytes);
    // An unknown scene names the follow scenes.
    let (code, _, err) = run(&["follow", "--scene", "no-such-scene"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("bends") && err.contains("dead-end"), "{err}");
}
