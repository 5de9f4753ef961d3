//! MCAP recording and replay: bit-for-bit pings, `extract` equal to the source's, crash safety
//! at any cut, and seeks that equal continuous play.

use crate::common;

use common::{read_all, temp_dir};
use sonarwall::engine::{Engine, Params};
use sonarwall::report::extract::{Every, extract_recording};
use sonarwall::source::file::mcap::McapReader;
use sonarwall::source::file::{self, ReadOptions};
use sonarwall::source::record;
use sonarwall::source::replay::Timeline;
use sonarwall::source::sim::output::{SimOutput, simulate_to_file};
use sonarwall::source::sim::wire::load_scene;

fn extract_lines(path: &std::path::Path) -> String {
    let mut rec = file::open(path, None, &ReadOptions::default()).expect("opens");
    let mut out = Vec::new();
    extract_recording(rec.as_mut(), Params::default(), Every::Ping, &mut out).expect("extract");
    String::from_utf8(out).expect("utf8")
}

fn copy_to_mcap(src: &std::path::Path, out: &std::path::Path) {
    let mut rec = file::open(src, None, &ReadOptions::default()).expect("opens");
    record::record_from(rec.as_mut(), out, &mut record::NoAnnotation)
        .unwrap_or_else(|_| panic!("record {}", src.display()));
}

#[test]
fn replay_is_bit_for_bit_and_extract_equals_the_source() {
    let dir = temp_dir("mcap-equal");
    // A simulated raw Tritech stream and a Girona dataset (no wire frames: JSON pings), and the
    // real offshore hub log when ../shared/data is here (real times and headings).
    let raw = dir.join("pool.tritech");
    simulate_to_file(
        load_scene("pool").expect("scene"),
        Some(20.0),
        3,
        SimOutput::Raw(sonarwall::source::WireProtocol::Tritech),
        &raw,
        None,
        &mut record::NoAnnotation,
    )
    .expect("simulate");
    let mut sources = vec![raw];
    let (pings, headings, _) = {
        let (events, _) = sonarwall::source::sim::truth::simulate_with_truth(
            load_scene("tunnel").expect("scene"),
            Default::default(),
            5,
            &Default::default(),
        );
        let t = Timeline::from_events(events);
        (t.pings, t.headings, ())
    };
    sources.push(
        sonarwall::source::file::write::girona(&dir, "t_", &pings, &headings).expect("girona"),
    );
    if let Some(d) = common::shared_data() {
        sources.push(d.join("tritech_udphub_2017-11-02.csv"));
        sources.push(d.join("ping360_tank_A_reconstructed_pingviewer.bin"));
    }
    for (k, src) in sources.iter().enumerate() {
        let mcap = dir.join(format!("copy{k}.mcap"));
        copy_to_mcap(src, &mcap);
        let (a, ha, _) = read_all(src);
        let (b, hb, _) = read_all(&mcap);
        assert_eq!(a.len(), b.len(), "{}", src.display());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.intensities, y.intensities);
            assert_eq!(x.head_angle_deg.to_bits(), y.head_angle_deg.to_bits());
            assert_eq!(x.bin_length_m.to_bits(), y.bin_length_m.to_bits());
            // Recorded at nanosecond resolution; Unix times (all real logs) survive exactly.
            if x.time_s > 1e8 {
                assert_eq!(
                    x.time_s.to_bits(),
                    y.time_s.to_bits(),
                    "{}: times survive exactly",
                    src.display()
                );
            } else {
                assert!((x.time_s - y.time_s).abs() <= 1e-9, "{}", src.display());
            }
            assert_eq!(x.device.frame, y.device.frame, "the wire frames themselves");
        }
        assert_eq!(ha.len(), hb.len());
        assert!(
            ha.iter()
                .zip(&hb)
                .all(|(x, y)| x.degrees == y.degrees && (x.time_s - y.time_s).abs() <= 1e-9),
            "headings differ"
        );
        assert_eq!(
            extract_lines(src),
            extract_lines(&mcap),
            "{}",
            src.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// End offsets of the message records in an MCAP file, by walking its records.
fn message_ends(bytes: &[u8]) -> Vec<(usize, u16)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().expect("8 bytes")) as usize;
        let end = pos + 9 + len;
        if end > bytes.len() {
            break;
        }
        if op == 0x05 {
            out.push((end, u16::from_le_bytes([bytes[pos + 9], bytes[pos + 10]])));
        }
        pos = end;
    }
    out
}

#[test]
fn skipped_bytes_are_recorded_and_replayed() {
    let Some(d) = common::shared_data() else {
        return;
    };
    let src = d.join("tritech_udphub_2017-11-02_port4002_serial.bin");
    let dir = temp_dir("mcap-skipped");
    let mcap = dir.join("serial.mcap");
    copy_to_mcap(&src, &mcap);
    let mut rec = file::open(&mcap, None, &ReadOptions::default()).expect("opens");
    let mut skipped = Vec::new();
    for ev in &mut *rec {
        if let sonarwall::source::Event::Skipped(s) = ev.expect("event") {
            skipped.push(s.bytes);
        }
    }
    assert_eq!(rec.stats().decode.bytes_skipped, 53);
    let raw = std::fs::read(&src).expect("read");
    assert_eq!(
        skipped,
        vec![raw[..24].to_vec(), raw[raw.len() - 29..].to_vec()],
        "the cut packets at both ends, byte for byte"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_cut_at_any_byte_replays_up_to_its_last_complete_message() {
    let dir = temp_dir("mcap-cut");
    let path = dir.join("sim.mcap");
    simulate_to_file(
        load_scene("pool").expect("scene"),
        Some(3.0),
        9,
        SimOutput::Mcap,
        &path,
        None,
        &mut record::NoAnnotation,
    )
    .expect("simulate");
    let bytes = std::fs::read(&path).expect("read");
    let ends = message_ends(&bytes);
    let full = read_all(&path);
    let cut_path = dir.join("cut.mcap");
    let mut cuts: Vec<usize> = (0..bytes.len()).step_by(251).collect();
    cuts.extend([1, 7, 8, 9, bytes.len() - 1, bytes.len()]);
    cuts.extend(ends.iter().take(5).flat_map(|&(e, _)| [e - 1, e, e + 1]));
    for cut in cuts {
        std::fs::write(&cut_path, &bytes[..cut]).expect("write");
        let mut r =
            McapReader::open(&cut_path, &ReadOptions::default()).expect("a cut file still opens");
        let mut events = Vec::new();
        for ev in &mut r {
            events.push(ev.unwrap_or_else(|e| panic!("cut at {cut}: {e}")));
        }
        let complete = ends.iter().filter(|&&(e, _)| e <= cut).count();
        assert_eq!(events.len(), complete, "cut at {cut}");
        // And they are the same events, in order, as in the whole file.
        let (fp, fh) = (&full.0, &full.1);
        let pings: Vec<_> = events
            .iter()
            .filter_map(|e| {
                if let sonarwall::source::Event::Ping(p) = e {
                    Some(p)
                } else {
                    None
                }
            })
            .collect();
        assert!(pings.iter().zip(fp.iter()).all(|(a, b)| *a == b));
        assert!(pings.len() <= fp.len() && fh.len() >= events.len() - pings.len());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Walls without their ids.
fn unnamed(walls: &[sonarwall::engine::refit::Wall]) -> Vec<sonarwall::engine::refit::Wall> {
    walls
        .iter()
        .map(|w| sonarwall::engine::refit::Wall { id: 0, ..w.clone() })
        .collect()
}

#[test]
fn a_seek_shows_what_continuous_play_shows() {
    let dir = temp_dir("mcap-seek");
    let path = dir.join("cistern.mcap");
    simulate_to_file(
        load_scene("cistern").expect("scene"),
        Some(40.0),
        2,
        SimOutput::Mcap,
        &path,
        None,
        &mut record::NoAnnotation,
    )
    .expect("simulate");
    let mut rec = file::open(&path, None, &ReadOptions::default()).expect("opens");
    let t = Timeline::load(rec.as_mut()).expect("loads");
    assert_eq!(t.len(), 801);
    let targets = [0, 1, 57, 199, 200, 333, 512, 640, 800];
    let mut play = Engine::new(Params::default()).expect("params");
    let mut seek = Engine::new(Params::default()).expect("params");
    for i in 0..t.len() {
        play.push(&t.ping_in(i)).expect("ping");
        if targets.contains(&i) {
            let a = play.snapshot();
            let b = t.seek(&mut seek, i).expect("in range");
            // Buffer entry numbers are storage slots; compare what they hold.
            let pts = |s: &sonarwall::engine::Snapshot| {
                s.points
                    .iter()
                    .map(|p| (p.ping, p.bearing_deg, p.range_m, p.bin, p.intensity))
                    .collect::<Vec<_>>()
            };
            let fits = |s: &sonarwall::engine::Snapshot| {
                s.fits
                    .iter()
                    .map(|f| {
                        (
                            f.center_deg,
                            f.left,
                            f.right,
                            f.line,
                            f.mse_m2,
                            f.rejected.is_some(),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(pts(a), pts(b), "ping {i}");
            assert_eq!(fits(a), fits(b), "ping {i}");
            // Wall ids restart after a seek (a new run of the tracker); the geometry is the same.
            assert_eq!(unnamed(&a.walls), unnamed(&b.walls), "ping {i}");
            assert_eq!(
                a.target.map(|t| (t.rho_m, t.alpha_deg, t.wall)),
                b.target.map(|t| (t.rho_m, t.alpha_deg, t.wall)),
                "ping {i}"
            );
            assert_eq!(a.pings, b.pings);
        }
    }
    // Seeking backwards works the same.
    let b = t.seek(&mut seek, 57).expect("in range").walls.clone();
    let mut replay = Engine::new(Params::default()).expect("params");
    for i in 0..=57 {
        replay.push(&t.ping_in(i)).expect("ping");
    }
    assert_eq!(unnamed(&replay.snapshot().walls), unnamed(&b));
    assert_eq!(t.revolution_of(250), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
