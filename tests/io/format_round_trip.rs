//! The same pings written as raw Tritech, V4LOG, raw Ping360, Ping Viewer and Girona text read
//! back into identical `dump` rows; every encoder round-trips through its decoder.

use crate::common;

use common::{read_all, temp_dir};
use sonarwall::report::dump;
use sonarwall::source::file::write;
use sonarwall::source::{DeviceMeta, Heading, Ping};

/// Pings every format can carry exactly: angles on the 0.9° grid (Ping360 gradians, and 16
/// Tritech steps), bins of 2.4 mm (5 Tritech ADIntervals = 128 Ping360 sample periods at
/// 1500 m/s), 0.1 s apart (the spacing assumed for untimed raw streams).
fn pings() -> Vec<Ping> {
    let mut seed = 5u64;
    (0..120)
        .map(|i| {
            let intensities = (0..300)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (seed >> 56) as u8
                })
                .collect();
            Ping {
                time_s: 1_600_000_000.0 + 0.1 * i as f64,
                head_angle_deg: (i * 7 % 400) as f64 * 0.9,
                bin_length_m: 0.0024,
                intensities,
                device: DeviceMeta {
                    step_deg: Some(0.9),
                    ..DeviceMeta::default()
                },
            }
        })
        .collect()
}

fn rows(path: &std::path::Path) -> Vec<String> {
    let (p, _, _) = read_all(path);
    let t0 = p.first().map(|x| x.time_s).unwrap_or(0.0);
    p.iter()
        .enumerate()
        .map(|(i, x)| dump::row(i as u64, x, t0))
        .collect()
}

#[test]
fn every_format_gives_identical_dump_rows() {
    let dir = temp_dir("round-trip");
    let ps = pings();
    let mut files = Vec::new();
    for (name, f) in [
        (
            "a.tritech",
            write::tritech as fn(&[Ping], f64, &mut Vec<u8>) -> std::io::Result<()>,
        ),
        ("b.V4LOG", write::v4log),
        ("c.ping", write::ping_stream),
        ("d.bin", write::ping_viewer),
    ] {
        let mut buf = Vec::new();
        f(&ps, 1500.0, &mut buf).expect("write");
        let path = dir.join(name);
        std::fs::write(&path, buf).expect("write file");
        files.push(path);
    }
    let headings = [Heading {
        time_s: ps[0].time_s - 1.0,
        degrees: 10.0,
    }];
    files.push(write::girona(&dir, "run_", &ps, &headings).expect("girona"));
    let reference = rows(&files[0]);
    assert_eq!(reference.len(), ps.len());
    // The Tritech rows equal the original pings' rows.
    let t0 = ps[0].time_s;
    let original: Vec<String> = ps
        .iter()
        .enumerate()
        .map(|(i, p)| dump::row(i as u64, p, t0))
        .collect();
    assert_eq!(reference, original);
    for f in &files[1..] {
        assert_eq!(rows(f), reference, "{}", f.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn girona_headings_come_out_merged_in_time_order() {
    let dir = temp_dir("girona-merge");
    let ps: Vec<Ping> = pings().into_iter().take(10).collect();
    let hs: Vec<Heading> = (0..5)
        .map(|i| Heading {
            time_s: ps[0].time_s + 0.25 * i as f64,
            degrees: 370.0 + i as f64,
        })
        .collect();
    let path = write::girona(&dir, "m_", &ps, &hs).expect("girona");
    let (p, h, stats) = read_all(&path);
    assert_eq!((p.len(), h.len()), (10, 5));
    assert_eq!(stats.headings, 5);
    assert_eq!(
        h[0].degrees, 10.0,
        "yaw of any range is wrapped to a compass bearing"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
