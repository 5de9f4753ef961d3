//! Damaged inputs lose the damaged part only, in bounded memory, with messages that quote input
//! safely. Each damage is made here, in code, from a simulated recording or ../shared/data.

use std::io::Write;
use std::path::Path;

use crate::common;
use sonarwall::source::file::{self, ReadOptions};

fn stats_of(path: &Path) -> (usize, sonarwall::source::file::ReadStats) {
    let (pings, _, stats) = common::read_all(path);
    (pings.len(), stats)
}

/// An MCAP record header: op, u64 length.
fn record(op: u8, body: &[u8]) -> Vec<u8> {
    let mut v = vec![op];
    v.extend_from_slice(&(body.len() as u64).to_le_bytes());
    v.extend_from_slice(body);
    v
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[test]
fn mcap_lengths_are_checked_against_the_file_before_anything_is_allocated() {
    let dir = common::temp_dir("rel-mcap");
    // A record claiming 2^28 − 1 bytes in a 47-byte file.
    let mut b = MAGIC.to_vec();
    b.push(0x05);
    b.extend_from_slice(&((1u64 << 28) - 1).to_le_bytes());
    b.resize(47, 0);
    let p = dir.join("huge-record.mcap");
    std::fs::write(&p, &b).expect("write");
    let (n, st) = stats_of(&p);
    assert_eq!(n, 0);
    assert!(
        st.decode.bytes_skipped <= 47,
        "skipped {} of a 47-byte file",
        st.decode.bytes_skipped
    );
    // A chunk whose compression string claims 4 294 967 280 bytes, in a 112-byte file.
    let mut chunk = Vec::new();
    for _ in 0..3 {
        chunk.extend_from_slice(&0u64.to_le_bytes());
    }
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    let mut b = MAGIC.to_vec();
    b.extend(record(0x06, &chunk));
    b.resize(112, 0);
    let p = dir.join("huge-string.mcap");
    std::fs::write(&p, &b).expect("write");
    let (n, st) = stats_of(&p);
    assert_eq!(n, 0);
    assert!(st.decode.bytes_skipped <= 112, "{st:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn uncompressed_chunks_from_other_tools_replay_every_ping() {
    // The demo's messages rewritten into a chunked file by the mcap crate.
    let dir = common::temp_dir("rel-chunked");
    let plain = dir.join("plain.mcap");
    std::fs::write(&plain, sonarwall::console::session::DEMO_MCAP).expect("write");
    let (want, _, _) = common::read_all(&plain);
    let chunked = dir.join("chunked.mcap");
    {
        let out = std::io::BufWriter::new(std::fs::File::create(&chunked).expect("create"));
        let opts = mcap::WriteOptions::new()
            .use_chunks(true)
            .compression(None)
            .chunk_size(Some(64 * 1024));
        let mut w = mcap::Writer::with_options(out, opts).expect("writer");
        let bytes = std::fs::read(&plain).expect("read");
        for m in mcap::MessageStream::new(&bytes).expect("stream") {
            w.write(&m.expect("message")).expect("write");
        }
        w.finish().expect("finish");
    }
    let (got, _, st) = common::read_all(&chunked);
    assert_eq!(got.len(), want.len(), "{st:?}");
    assert_eq!(got, want);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_utf8_byte_loses_one_line_of_a_text_log() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let src = data.join("tritech_udphub_2017-11-02.csv");
    let text = std::fs::read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
    let (want, want_stats) = stats_of(&src);
    // A 0xFF byte in the middle of line 3001.
    let mut lines: Vec<Vec<u8>> = text
        .split_inclusive(|&b| b == b'\n')
        .map(<[u8]>::to_vec)
        .collect();
    assert!(lines.len() > 3001);
    let l = &mut lines[3000];
    let mid = l.len() / 2;
    l.insert(mid, 0xFF);
    let dir = common::temp_dir("rel-hub");
    let p = dir.join("hub.csv");
    std::fs::write(&p, lines.concat()).expect("write");
    let (got, st) = stats_of(&p);
    assert!(got + 1 >= want && got <= want, "{got} of {want} pings");
    assert!(
        st.decode.bad_messages > want_stats.decode.bad_messages,
        "{st:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn girona_logs_survive_a_bad_byte_and_a_runaway_line() {
    let dir = common::temp_dir("rel-girona");
    let is = sonarwall::perf::girona_log(&dir, 400).expect("log");
    let (want, _) = stats_of(&is);
    let text = std::fs::read(&is).expect("read");
    let mut lines: Vec<Vec<u8>> = text
        .split_inclusive(|&b| b == b'\n')
        .map(<[u8]>::to_vec)
        .collect();
    let n = lines.len();
    lines[n / 2].insert(10, 0xC3); // a cut UTF-8 sequence
    lines.insert(n / 3, vec![b'7'; 3 << 20]); // 3 MB without a newline until its end
    lines[n / 3].push(b'\n');
    std::fs::write(&is, lines.concat()).expect("write");
    let (got, st) = stats_of(&is);
    assert!(got + 2 >= want && got < want, "{got} of {want}");
    assert!(st.decode.bytes_skipped >= 3 << 20, "{st:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn error_messages_quote_input_briefly_and_without_terminal_escapes() {
    let dir = common::temp_dir("rel-quote");
    let is = sonarwall::perf::girona_log(&dir, 50).expect("log");
    let setup = dir.join(
        is.file_name()
            .and_then(|n| n.to_str())
            .map(|n| n.replace("IS.log", "SETUP.log"))
            .expect("name"),
    );
    let mut f = std::fs::File::create(&setup).expect("setup");
    let evil = format!("\u{1b}]0;owned\u{7}\u{1b}[31m{}\n", "A".repeat(5000));
    f.write_all(evil.as_bytes()).expect("write");
    drop(f);
    let err = match file::open(&is, None, &ReadOptions::default()) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a SETUP log without numbers is refused"),
    };
    assert!(!err.chars().any(|c| c.is_control()), "{err:?}");
    assert!(err.len() < 400, "{} characters", err.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Pings of a file and the byte offset of each (the reader's seek index).
fn pings_and_offsets(path: &Path) -> (usize, Vec<u64>) {
    let mut rec = file::open(path, None, &ReadOptions::default()).expect("open");
    let n = rec
        .by_ref()
        .filter(|e| matches!(e, Ok(sonarwall::source::Event::Ping(_))))
        .count();
    (n, rec.ping_offsets().to_vec())
}

#[test]
fn a_v4log_with_a_byte_lost_or_added_loses_only_the_damaged_record() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let src = data.join("tritech_seanet_90deg_target_moving_in.V4LOG");
    let bytes = std::fs::read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
    let (want, offsets) = pings_and_offsets(&src);
    assert_eq!(want, 468);
    let at = offsets[234] as usize - 5; // inside record 233, so the index no longer matches
    let dir = common::temp_dir("rel-v4log");
    for (name, damaged) in [
        ("deleted", [&bytes[..at], &bytes[at + 1..]].concat()),
        ("inserted", [&bytes[..at], &[0x5A], &bytes[at..]].concat()),
    ] {
        let p = dir.join(format!("{name}.V4LOG"));
        std::fs::write(&p, &damaged).expect("write");
        let (got, _) = pings_and_offsets(&p);
        assert!(got + 2 >= want, "{name}: {got} of {want} pings");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_v4log_with_a_damaged_data_offset_keeps_every_record() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let src = data.join("tritech_seanet_90deg_target_moving_in.V4LOG");
    let bytes = std::fs::read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
    let dir = common::temp_dir("rel-v4log-offset");
    for bad in [16_838_651u32, 3, 0] {
        let mut damaged = bytes.clone();
        damaged[40..44].copy_from_slice(&bad.to_le_bytes());
        let p = dir.join("offset.V4LOG");
        std::fs::write(&p, &damaged).expect("write");
        let (got, _) = pings_and_offsets(&p);
        assert_eq!(got, 468, "data offset {bad}: {got} of 468 pings");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_ping_viewer_log_with_a_bad_length_or_a_lost_byte_loses_only_that_message() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let src = data.join("ping360_tank_A_reconstructed_pingviewer.bin");
    let bytes = std::fs::read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
    let (want, offsets) = pings_and_offsets(&src);
    assert_eq!(want, 99);
    let at = offsets[50] as usize;
    let stamp_len = u32::from_be_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize;
    let len_at = at + 4 + stamp_len;
    let mut bad_len = bytes.clone();
    bad_len[len_at..len_at + 4].copy_from_slice(&0x00F0_0000u32.to_be_bytes());
    let mut short_len = bytes.clone();
    short_len[len_at..len_at + 4].copy_from_slice(&7u32.to_be_bytes());
    let deleted = [&bytes[..at + 9], &bytes[at + 10..]].concat();
    let dir = common::temp_dir("rel-pingviewer");
    for (name, damaged) in [
        ("bad-length", bad_len),
        ("short-length", short_len),
        ("deleted", deleted),
    ] {
        let p = dir.join(format!("{name}.bin"));
        std::fs::write(&p, &damaged).expect("write");
        let (got, _) = pings_and_offsets(&p);
        assert!(
            got + 1 >= want && got < want,
            "{name}: {got} of {want} pings"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Pings on the 0.9° grid with 300 bins of varied intensity, for writing in any format.
fn grid_pings(n: usize, seed: u64) -> Vec<sonarwall::source::Ping> {
    let mut s = seed;
    (0..n)
        .map(|i| sonarwall::source::Ping {
            time_s: 1_600_000_000.0 + 0.1 * i as f64,
            head_angle_deg: (i % 400) as f64 * 0.9,
            bin_length_m: 0.0024,
            intensities: (0..300)
                .map(|_| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (s >> 58) as u8
                })
                .collect(),
            device: sonarwall::source::DeviceMeta {
                step_deg: Some(0.9),
                ..Default::default()
            },
        })
        .collect()
}

#[test]
fn a_ping_viewer_log_with_a_foreign_capture_spliced_in_is_read_in_linear_work() {
    use sonarwall::source::file::pingviewer::PingViewerReader;
    use sonarwall::source::file::write;
    // A Tritech capture's bytes hold many small big-endian u32s: each one read as a record
    // length made the search read up to a megabyte at every position (68.7 s for 1.9 MB).
    let mut log = Vec::new();
    write::ping_viewer(&grid_pings(60, 3), 1500.0, &mut log).expect("encode");
    let mut foreign = Vec::new();
    write::tritech(&grid_pings(1500, 4), 1500.0, &mut foreign).expect("encode");
    let mut tail = Vec::new();
    write::ping_viewer(&grid_pings(60, 5), 1500.0, &mut tail).expect("encode");
    // The second log's records without its header: everything after the first record's start.
    let header_len = {
        let r = PingViewerReader::open_input(
            &file::Input::bytes("tail.bin", tail.clone()),
            &ReadOptions::default(),
        )
        .expect("open");
        r.bytes_read() as usize
    };
    let spliced = [&log[..], &foreign[..], &tail[header_len..]].concat();
    let len = spliced.len() as u64;
    let mut r = PingViewerReader::open_input(
        &file::Input::bytes("spliced.bin", spliced),
        &ReadOptions::default(),
    )
    .expect("open");
    let pings = r
        .by_ref()
        .filter(|e| matches!(e, Ok(sonarwall::source::Event::Ping(_))))
        .count();
    assert_eq!(
        pings, 120,
        "every Ping Viewer record on either side is kept"
    );
    let st = sonarwall::source::file::Recording::stats(&r);
    assert!(
        st.decode.bytes_skipped >= foreign.len() as u64,
        "the foreign bytes are counted as skipped: {st:?}"
    );
    assert!(
        r.bytes_read() <= 8 * len,
        "read {} bytes for a {len}-byte log ({} foreign)",
        r.bytes_read(),
        foreign.len()
    );
}

/// Structured damage to a recording: a length-like field (at a frame or record boundary and a
/// little inside) set to 0, 1, 0xFFFF or 0xFFFFFFFF, a byte inserted or deleted, a non-UTF-8
/// byte: `count` variants spread over the file.
fn mutations(bytes: &[u8], count: usize) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    if bytes.len() < 16 {
        return out;
    }
    let values: [&[u8]; 5] = [
        &[0, 0, 0, 0],
        &[1, 0, 0, 0],
        &[0xFF, 0xFF, 0, 0],
        &[0xFF; 4],
        &[0, 0, 0, 0xFF],
    ];
    for k in 0..count {
        let at = 8 + (k * 7919 * 131) % (bytes.len() - 12);
        let mut b = bytes.to_vec();
        match k % 4 {
            0 | 1 => b[at..at + 4].copy_from_slice(values[(k / 4) % values.len()]),
            2 => {
                b.remove(at);
            }
            _ => b.insert(at, 0xFF),
        }
        out.push(b);
    }
    out
}

#[cfg(unix)]
#[test]
fn every_reader_survives_structured_damage_under_a_150_mb_address_space_limit() {
    let dir = common::temp_dir("rel-ulimit");
    let mut inputs: Vec<(String, Vec<u8>)> = vec![(
        "demo.mcap".into(),
        sonarwall::console::session::DEMO_MCAP[..200_000].to_vec(),
    )];
    if let Some(data) = common::shared_data() {
        for name in [
            "tritech_seanet_90deg_target_moving_in.V4LOG",
            "ping360_tank_A_reconstructed_pingviewer.bin",
            "ping360_tank_A_reencoded.pingstream",
            "tritech_udphub_2017-11-02_port4002_serial.bin",
            "tritech_udphub_2017-11-02.csv",
        ] {
            let b = std::fs::read(data.join(name))
                .unwrap_or_else(|e| panic!("{}: {e}", data.join(name).display()));
            inputs.push((name.to_string(), b[..b.len().min(300_000)].to_vec()));
        }
    }
    let bin = env!("CARGO_BIN_EXE_sonarwall");
    let mut runs = 0;
    for (name, bytes) in &inputs {
        for (k, damaged) in mutations(bytes, 12).into_iter().enumerate() {
            let p = dir.join(format!("{k}-{name}"));
            std::fs::write(&p, &damaged).expect("write");
            let out = std::process::Command::new("sh")
                .arg("-c")
                .arg("ulimit -v 150000 && exec \"$0\" dump \"$1\" > /dev/null")
                .arg(bin)
                .arg(&p)
                .output()
                .expect("spawn");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(
                matches!(out.status.code(), Some(0) | Some(1)),
                "{name} variant {k}: {:?}\n{err}",
                out.status
            );
            assert!(
                !err.contains("panicked") && !err.contains("memory allocation"),
                "{err}"
            );
            runs += 1;
        }
    }
    assert!(runs >= 12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_text_log_with_a_bad_byte_near_its_start_is_still_recognised() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let src = data.join("tritech_udphub_2017-11-02.csv");
    let bytes = std::fs::read(&src).unwrap_or_else(|e| panic!("{}: {e}", src.display()));
    let (want, _) = pings_and_offsets(&src);
    assert!(want > 100, "{want}");
    let dir = common::temp_dir("rel-text-byte");
    for at in [300usize, 1000, 4000] {
        let mut damaged = bytes.clone();
        damaged[at] = 0xFF;
        let p = dir.join("damaged.csv");
        std::fs::write(&p, &damaged).expect("write");
        let (got, _) = pings_and_offsets(&p);
        assert!(got + 1 >= want, "byte {at}: {got} of {want} pings");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The pings of `bytes` written to `name` in `dir`, read as `format` (detected when `None`);
/// 0 when the file is refused.
fn pings_in(dir: &Path, name: &str, bytes: &[u8], format: Option<file::Format>) -> usize {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write");
    let Ok(mut rec) = file::open(&p, format, &ReadOptions::default()) else {
        return 0;
    };
    rec.as_mut()
        .filter(|e| matches!(e, Ok(sonarwall::source::Event::Ping(_))))
        .count()
}

/// 128 bytes that are not text and hold no frame.
fn garbage(n: usize) -> Vec<u8> {
    let mut s = 0x9E37_79B9u32;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s >> 24) as u8 | 0x80
        })
        .collect()
}

#[test]
fn damage_at_a_girona_log_s_start_loses_that_line_only() {
    let dir = common::temp_dir("rel-girona-start");
    let is = sonarwall::perf::girona_log(&dir, 400).expect("log");
    let (want, _) = stats_of(&is);
    let text = std::fs::read_to_string(&is).expect("read");
    // A bad token on the first data line ("19 1D1 18").
    let first = text
        .lines()
        .position(|l| !l.trim().is_empty() && !l.starts_with('%'))
        .expect("a data line");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut tokens: Vec<String> = lines[first].split(' ').map(str::to_string).collect();
    let k = tokens.len() / 2;
    tokens[k] = "1D1".into();
    lines[first] = tokens.join(" ");
    let damaged = lines.join("\n") + "\n";
    std::fs::write(&is, &damaged).expect("write");
    let (got, st) = stats_of(&is);
    assert_eq!((got, st.decode.bad_messages), (want - 1, 1));
    // 128 bytes of garbage in the first 2 kB: still a Girona log, the line it hit lost.
    let mut bytes = damaged.into_bytes();
    let at = bytes.len().min(1500);
    bytes.splice(at..at, garbage(128));
    std::fs::write(&is, &bytes).expect("write");
    let (got, _) = stats_of(&is);
    assert!(got + 2 >= want, "{got} of {want}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damage_at_a_real_log_s_start_loses_at_most_its_record() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let dir = common::temp_dir("rel-start");
    let read = |n: &str| std::fs::read(data.join(n)).unwrap_or_else(|e| panic!("{n}: {e}"));
    // The V4LOG's magic gone: detected by its records, and read with --input-format too; a
    // scan-line count flipped (byte 44) and an index offset flipped (byte 57) lose nothing.
    let v4 = read("tritech_seanet_90deg_target_moving_in.V4LOG");
    let mut b = v4.clone();
    b[..16].fill(b'X');
    assert_eq!(pings_in(&dir, "a.V4LOG", &b, None), 468);
    assert_eq!(
        pings_in(&dir, "a.V4LOG", &b, Some(file::Format::V4log)),
        468
    );
    for at in [44, 57] {
        let mut b = v4.clone();
        b[at] ^= 0xFF;
        assert_eq!(pings_in(&dir, "b.V4LOG", &b, None), 468, "byte {at}");
    }
    // The Ping Viewer log: a header byte lost (82–120), the magic damaged, a message length
    // damaged so that it swallows the next 50 records.
    let pv = read("ping360_tank_A_reconstructed_pingviewer.bin");
    for at in [82, 100, 120] {
        let mut b = pv.clone();
        b.remove(at);
        assert_eq!(pings_in(&dir, "a.bin", &b, None), 99, "byte {at} deleted");
    }
    let mut b = pv.clone();
    b[10] ^= 0xFF;
    assert_eq!(pings_in(&dir, "b.bin", &b, None), 99, "a damaged magic");
    let p = dir.join("b.bin");
    let rec = file::open(&p, None, &ReadOptions::default()).expect("open");
    assert_eq!(
        rec.format(),
        file::Format::PingViewer,
        "not read as a raw stream"
    );
    let mut b = pv.clone();
    b[232] ^= 0xFF;
    assert!(
        pings_in(&dir, "c.bin", &b, None) >= 98,
        "a length that swallows records"
    );
    // The hub log: its first line's time damaged; 128 bytes of garbage in its first 2 kB.
    let hub = read("tritech_udphub_2017-11-02.csv");
    let mut b = hub.clone();
    b[5] = b'#';
    assert!(pings_in(&dir, "a.csv", &b, None) >= 764);
    let mut b = hub.clone();
    b.splice(100..100, garbage(128));
    assert!(pings_in(&dir, "b.csv", &b, None) >= 764);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn damage_in_the_middle_of_a_v4log_loses_only_the_records_it_covers() {
    let Some(data) = common::shared_data() else {
        return;
    };
    let dir = common::temp_dir("rel-mid");
    let v4 = std::fs::read(data.join("tritech_seanet_90deg_target_moving_in.V4LOG")).expect("read");
    let mid = v4.len() / 2;
    // 1 440 bytes overwritten with zeros: two records of about 820 bytes, or three.
    let mut b = v4.clone();
    b[mid..mid + 1440].fill(0);
    assert!(pings_in(&dir, "z.V4LOG", &b, None) >= 465);
    // 1 440 zeros inserted, 4 kB of garbage inserted: every record is still there.
    let mut b = v4.clone();
    b.splice(mid..mid, vec![0u8; 1440]);
    assert!(pings_in(&dir, "i.V4LOG", &b, None) >= 467);
    let mut b = v4.clone();
    b.splice(mid..mid, garbage(4096));
    assert!(pings_in(&dir, "g.V4LOG", &b, None) >= 467);
    // A 20 kB block written twice: every record is read, the repeated ones too.
    let mut b = v4.clone();
    let block = v4[mid - 20_000..mid].to_vec();
    b.splice(mid..mid, block);
    assert!(pings_in(&dir, "d.V4LOG", &b, None) >= 468);
    let _ = std::fs::remove_dir_all(&dir);
}
