//! Structured damage to every record-framed reader, in process and within a fixed case budget:
//! a length-like field set to 0, 1, 0xFFFF or 0xFFFFFFFF, one byte inserted or deleted, a
//! non-UTF-8 byte. No reader panics, none reports more pings than were written or more bytes
//! skipped than the input holds, and after one inserted or deleted byte the readers that can
//! resynchronise (raw streams, V4LOG, Ping Viewer) lose at most two pings.

use proptest::prelude::*;
use sonarwall::source::file::{self, Format, Input, ReadOptions};
use sonarwall::source::record::Recorder;
use sonarwall::source::wire::TritechPing;
use sonarwall::source::{DeviceMeta, Event, Ping, WireProtocol};

const PINGS: usize = 40;

fn pings() -> Vec<Ping> {
    (0..PINGS)
        .map(|i| Ping {
            time_s: 1_500_000_000.0 + i as f64 * 0.1,
            head_angle_deg: (i as f64 * 1.8) % 360.0,
            bin_length_m: 0.02,
            intensities: (0..120).map(|k| ((k * 7 + i * 3) % 200) as u8).collect(),
            device: DeviceMeta {
                step_deg: Some(1.8),
                range_m: Some(2.4),
                ..DeviceMeta::default()
            },
        })
        .collect()
}

/// The same pings in each record-framed format.
fn recordings() -> Vec<(Format, Vec<u8>)> {
    let p = pings();
    let mut out = Vec::new();
    let mut b = Vec::new();
    file::write::tritech(&p, 1500.0, &mut b).expect("tritech");
    out.push((Format::Tritech, b));
    let mut b = Vec::new();
    file::write::ping_stream(&p, 1500.0, &mut b).expect("ping");
    out.push((Format::Ping, b));
    let mut b = Vec::new();
    file::write::v4log(&p, 1500.0, &mut b).expect("v4log");
    out.push((Format::V4log, b));
    let mut b = Vec::new();
    file::write::ping_viewer(&p, 1500.0, &mut b).expect("ping viewer");
    out.push((Format::PingViewer, b));
    let mut c = std::io::Cursor::new(Vec::new());
    {
        let mut r = Recorder::new(&mut c).expect("mcap");
        for ping in &p {
            let bytes = sonarwall::protocol::tritech::HeadData::from_ping(ping, 1500.0).encode();
            r.frame(WireProtocol::Tritech, ping.time_s, &bytes)
                .expect("frame");
        }
        r.finish().expect("finish");
    }
    out.push((Format::Mcap, c.into_inner()));
    out
}

/// Byte offset of the first ping's record in a clean recording.
fn first_record(format: Format, bytes: &[u8]) -> usize {
    let input = Input::bytes("clean", bytes.to_vec());
    let mut rec = file::open_input(&input, Some(format), &ReadOptions::default()).expect("clean");
    let _ = rec.by_ref().count();
    rec.ping_offsets()
        .first()
        .map_or(8, |&o| (o as usize).max(8))
}

fn read(format: Format, bytes: Vec<u8>) -> (usize, u64, u64) {
    let len = bytes.len() as u64;
    let input = Input::bytes("damaged", bytes);
    let Ok(mut rec) = file::open_input(&input, Some(format), &ReadOptions::default()) else {
        return (0, 0, len);
    };
    let n = rec
        .by_ref()
        .take_while(Result::is_ok)
        .filter(|e| matches!(e, Ok(Event::Ping(_))))
        .count();
    (n, rec.stats().decode.bytes_skipped, len)
}

/// One structured damage (`kind` at `place` in the records of recording `which`) and what
/// the reader kept; `Err` says what broke the bounds.
fn damage_case(which: usize, kind: usize, place: f64) -> Result<(), String> {
    let (format, clean) = recordings().swap_remove(which);
    // Damage inside the records (a broken file header is a different failure: the file is
    // refused with a message naming it).
    let first = first_record(format, &clean);
    let at = first + ((clean.len() - first - 16) as f64 * place) as usize;
    let mut b = clean.clone();
    let values: [[u8; 4]; 4] = [[0; 4], [1, 0, 0, 0], [0xFF, 0xFF, 0, 0], [0xFF; 4]];
    match kind {
        0..=3 => b[at..at + 4].copy_from_slice(&values[kind]),
        4 => {
            b.remove(at);
        }
        5 => b.insert(at, 0x00),
        _ => b[at] = 0xFF,
    }
    let (n, skipped, len) = read(format, b);
    if n > PINGS {
        return Err(format!("{format:?}: {n} pings from {PINGS}"));
    }
    if skipped > len {
        return Err(format!("{format:?}: {skipped} bytes skipped of {len}"));
    }
    let resyncs = matches!(
        format,
        Format::Tritech | Format::Ping | Format::V4log | Format::PingViewer
    );
    if resyncs && (kind == 4 || kind == 5) && n + 2 < PINGS {
        return Err(format!("{format:?} {kind}: {n} of {PINGS} pings"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, .. ProptestConfig::default() })]

    #[test]
    fn structured_damage_never_panics_and_loses_little(
        which in 0usize..5,
        kind in 0usize..7,
        place in 0.0f64..1.0,
    ) {
        let r = damage_case(which, kind, place);
        prop_assert!(r.is_ok(), "{}", r.err().unwrap_or_default());
    }
}

/// The cases `tests/proptest-regressions/structured_damage.txt` saved, as plain tests: the
/// first record's first byte deleted in the V4LOG (which 2) and in the Ping Viewer log (3).
#[test]
fn the_saved_structured_damage_cases_hold() {
    for which in [2, 3] {
        assert_eq!(damage_case(which, 4, 0.0), Ok(()), "which = {which}");
    }
}

#[test]
fn the_clean_recordings_read_whole() {
    for (format, b) in recordings() {
        let (n, skipped, _) = read(format, b);
        assert_eq!((n, skipped), (PINGS, 0), "{format:?}");
    }
}
