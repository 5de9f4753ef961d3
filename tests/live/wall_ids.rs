//! Wall ids belong to the source: in a replay every ping shows the same ids however it was
//! reached (a straight play, random seeks, steps back); in a live dive the ids the engine
//! thread gives are the ones shown paused and after resuming.

use std::time::{Duration, Instant};

use sonarwall::console::wall_ids::UNIDENTIFIED;
use sonarwall::console::{Command, Session};
use sonarwall::engine::Params;

use crate::common;

/// The walls shown: (id, ρ in mm), by ρ.
fn walls(s: &Session) -> Vec<(u64, i64)> {
    let mut v: Vec<(u64, i64)> = s
        .snapshot()
        .walls
        .iter()
        .map(|w| (w.id, (w.line.rho_m * 1000.0).round() as i64))
        .collect();
    v.sort_by_key(|w| (w.1, w.0));
    v
}

#[test]
fn a_replay_shows_each_ping_with_the_same_ids_whatever_the_order_of_seeks() {
    let mut s = Session::demo(Params::default()).expect("demo");
    let t = Instant::now();
    while s.history_pass_time().is_none() {
        assert!(t.elapsed().as_secs() < 120, "the whole-recording pass");
        s.tick(0.0);
        std::thread::sleep(Duration::from_millis(20));
    }
    s.tick(0.0);
    // A straight play over the first 1200 pings (six revolutions).
    let n = 1200.min(s.len());
    s.command(Command::Home);
    let mut straight = vec![walls(&s)];
    for _ in 1..n {
        s.command(Command::Step(1));
        straight.push(walls(&s));
    }
    let shown: usize = straight.iter().map(Vec::len).sum();
    let unidentified = straight
        .iter()
        .flatten()
        .filter(|w| w.0 == UNIDENTIFIED)
        .count();
    let distinct: std::collections::BTreeSet<u64> =
        straight.iter().flatten().map(|w| w.0).collect();
    assert!(shown > n, "{shown} walls over {n} pings");
    assert!(
        unidentified * 50 < shown,
        "{unidentified} of {shown} walls without a canonical id"
    );
    assert!(distinct.len() >= 4, "ids {distinct:?}");

    // Random seeks, steps back and revolution jumps land on the same ids.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = |m: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % m as u64) as usize
    };
    for k in 0..150 {
        let c = match k % 5 {
            0 | 1 => Command::Seek(next(n)),
            2 => Command::Step(-(next(30) as i64) - 1),
            3 => Command::Step(1),
            _ => Command::StepRevolution(if next(2) == 0 { -1 } else { 1 }),
        };
        s.command(c.clone());
        let i = s.index().expect("a ping shown");
        if i < n {
            assert_eq!(walls(&s), straight[i], "ping {i} after {c:?}");
        }
    }
}

#[cfg(unix)]
#[test]
fn a_live_wall_keeps_its_id_paused_and_resumed() {
    use common::tcp_head::{TcpHead, pool_pings, tritech_at};
    use sonarwall::console::LiveStart;
    use sonarwall::source::live::heading::HeadingInput;
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let start = LiveStart::new(tritech_at(head.addr), HeadingInput::None);
    let mut s = Session::live(&start, Params::default()).expect("live");
    let t = Instant::now();
    while s.len() < 600 || s.snapshot().walls.len() < 4 {
        assert!(t.elapsed().as_secs() < 60, "no walls from the live head");
        s.tick(0.02);
        std::thread::sleep(Duration::from_millis(10));
    }
    let following = walls(&s);
    // The same wall (within 5 cm) has the same id.
    let same = |a: &[(u64, i64)], b: &[(u64, i64)], what: &str| {
        let mut matched = 0;
        for x in a {
            if let Some(y) = b.iter().find(|y| (y.1 - x.1).abs() <= 50) {
                assert_eq!(x.0, y.0, "{what}: the wall at {} mm: {a:?} vs {b:?}", x.1);
                matched += 1;
            }
        }
        assert!(
            matched >= 3,
            "{what}: only {matched} walls in common: {a:?} vs {b:?}"
        );
    };
    s.command(Command::Pause);
    let paused = walls(&s);
    same(&following, &paused, "paused");
    s.command(Command::Step(-40));
    same(&following, &walls(&s), "stepped back while paused");
    s.command(Command::Play);
    let n = s.len();
    while s.len() < n + 100 {
        assert!(t.elapsed().as_secs() < 90, "no pings after resuming");
        s.tick(0.02);
        std::thread::sleep(Duration::from_millis(10));
    }
    same(&following, &walls(&s), "resumed");
}

/// The walls of each line of `extract` output as (its ping's index, [(id, ρ mm)]), by ρ.
fn extract_walls(out: &str) -> Vec<(u64, Vec<(u64, i64)>)> {
    out.lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            let mut walls: Vec<(u64, i64)> = v["walls"]
                .as_array()
                .expect("walls")
                .iter()
                .map(|w| {
                    let id = w["id"].as_u64().expect("id");
                    let rho = w["rho_m"].as_f64().expect("rho");
                    (id, (rho * 1000.0).round() as i64)
                })
                .collect();
            walls.sort_by_key(|w| (w.1, w.0));
            (v["ping"].as_u64().expect("ping"), walls)
        })
        .collect()
}

/// The walls `export --walls` wrote for each update, as for [`extract_walls`] (one row per
/// segment: a wall's rows share its id).
fn exported_walls(csv: &str) -> std::collections::BTreeMap<u64, Vec<(u64, i64)>> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (ping, id, rho) = (col("ping"), col("wall_id"), col("rho_m"));
    let mut out: std::collections::BTreeMap<u64, Vec<(u64, i64)>> = Default::default();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let w = (
            f[id].parse().expect("id"),
            (f[rho].parse::<f64>().expect("rho") * 1000.0).round() as i64,
        );
        let v = out.entry(f[ping].parse().expect("ping")).or_default();
        if !v.contains(&w) {
            v.push(w);
        }
    }
    for v in out.values_mut() {
        v.sort_by_key(|w| (w.1, w.0));
    }
    out
}

/// Every wall of `a` carries the id of the wall of `b` nearest it in ρ when that is within 5 mm,
/// and at least `least` are matched.
fn same_ids(a: &[(u64, i64)], b: &[(u64, i64)], least: usize, what: &str) {
    let mut matched = 0;
    for x in a {
        let nearest = b.iter().min_by_key(|y| (y.1 - x.1).abs());
        if let Some(y) = nearest.filter(|y| (y.1 - x.1).abs() <= 5) {
            assert_eq!(x.0, y.0, "{what}: the wall at {} mm: {a:?} vs {b:?}", x.1);
            matched += 1;
        }
    }
    assert!(
        matched >= least,
        "{what}: {matched} walls in common: {a:?} vs {b:?}"
    );
}

/// `recording` replayed in the console, extracted per scan and per ping, and exported: at every
/// scan's end each wall has one id in all four. Returns the scan ends compared.
fn one_numbering(recording: &std::path::Path, least: usize) -> usize {
    let path = recording.display().to_string();
    let (code, per_scan, err) = common::sonarwall(&["extract", &path]);
    assert_eq!(code, 0, "{err}");
    let (code, per_ping, err) = common::sonarwall(&["extract", &path, "--every", "ping"]);
    assert_eq!(code, 0, "{err}");
    let dir = common::temp_dir("one-numbering");
    let csv = dir.join("walls.csv");
    let (code, _, err) =
        common::sonarwall(&["export", &path, "--walls", &csv.display().to_string()]);
    assert_eq!(code, 0, "{err}");
    let exported = exported_walls(&std::fs::read_to_string(&csv).expect("csv"));
    let per_ping: std::collections::BTreeMap<u64, Vec<(u64, i64)>> =
        extract_walls(&per_ping).into_iter().collect();

    let mut s = Session::open(recording, Params::default()).expect("open");
    let t = Instant::now();
    while s.history_pass_time().is_none() {
        assert!(t.elapsed().as_secs() < 120, "the whole-recording pass");
        s.tick(0.0);
        std::thread::sleep(Duration::from_millis(20));
    }
    s.tick(0.0);
    let scans = extract_walls(&per_scan);
    for (n, want) in &scans {
        let what = format!("{} at ping {n}", recording.display());
        if want.is_empty() {
            continue;
        }
        same_ids(want, &per_ping[n], want.len(), &format!("{what}, per ping"));
        same_ids(want, &exported[n], want.len(), &format!("{what}, export"));
        s.command(Command::Seek(*n as usize));
        same_ids(want, &walls(&s), least, &format!("{what}, console"));
    }
    let _ = std::fs::remove_dir_all(&dir);
    scans.len()
}

#[test]
fn the_demo_has_one_numbering_in_extract_export_and_the_console() {
    let demo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/demo.mcap");
    assert!(one_numbering(&demo, 2) >= 8);
}

#[cfg(unix)]
#[test]
fn a_recorded_live_dive_has_one_numbering_live_and_replayed() {
    use common::tcp_head::{TcpHead, pool_pings};
    let dir = common::temp_dir("live-numbering");
    let dive = dir.join("dive.mcap");
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args([
            "live",
            "--headless",
            "--protocol",
            "tritech",
            "--seconds",
            "5",
        ])
        .arg("--sonar")
        .arg(format!("tcp://{}", head.addr))
        .arg("--record")
        .arg(&dive)
        .output()
        .expect("sonarwall live --headless");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(head);
    // What the live engine said at each scan's end is what the replay says there.
    let live = extract_walls(&String::from_utf8_lossy(&out.stdout));
    assert!(live.len() >= 3, "{} live lines", live.len());
    let path = dive.display().to_string();
    let (code, replay, err) = common::sonarwall(&["extract", &path, "--every", "ping"]);
    assert_eq!(code, 0, "{err}");
    let replay: std::collections::BTreeMap<u64, Vec<(u64, i64)>> =
        extract_walls(&replay).into_iter().collect();
    for (n, walls) in &live {
        if let Some(r) = replay.get(n) {
            same_ids(walls, r, walls.len(), &format!("live at ping {n}"));
        }
    }
    assert!(one_numbering(&dive, 3) >= 3);
    let _ = std::fs::remove_dir_all(&dir);
}
