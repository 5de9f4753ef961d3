//! Fuzzing by property: arbitrary bytes in arbitrary chunks never make a decoder or reader
//! panic, whatever they return is valid, and valid frames mixed with garbage all come through.

use crate::common;

use proptest::prelude::*;
use sonarwall::protocol::nmea::{self, LineDecoder};
use sonarwall::protocol::ping::{self, DeviceData};
use sonarwall::protocol::tritech::{self, HeadData};
use sonarwall::source::file::{self, Format, ReadOptions};
use sonarwall::source::wire::{Ping360Ping, TritechPing};
use sonarwall::source::{DeviceMeta, Ping};

fn chunked(bytes: &[u8], cuts: &[usize]) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let mut at = 0;
    for &c in cuts {
        let end = (at + c).min(bytes.len());
        out.push(bytes[at..end].to_vec());
        at = end;
    }
    out.push(bytes[at..].to_vec());
    out
}

fn tritech_frames(chunks: &[Vec<u8>]) -> (Vec<tritech::Packet>, sonarwall::protocol::DecodeStats) {
    let mut f = tritech::Framer::new();
    let mut out = Vec::new();
    for c in chunks {
        f.push(c);
        out.extend(std::iter::from_fn(|| f.next_packet()));
    }
    out.extend(std::iter::from_fn(|| f.finish()));
    (out, f.stats())
}

fn ping_frames(chunks: &[Vec<u8>]) -> Vec<ping::Frame> {
    let mut f = ping::Framer::new();
    let mut out = Vec::new();
    for c in chunks {
        f.push(c);
        out.extend(std::iter::from_fn(|| f.next_frame()));
    }
    out.extend(std::iter::from_fn(|| f.finish()));
    out
}

fn ping_of(seed: u8, n: usize) -> Ping {
    Ping {
        time_s: 0.0,
        head_angle_deg: f64::from(seed) * 0.9,
        bin_length_m: 0.0024,
        intensities: (0..n).map(|i| (i as u8).wrapping_mul(seed)).collect(),
        device: DeviceMeta::default(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic_and_frames_are_valid(
        bytes in prop::collection::vec(any::<u8>(), 0..4000),
        cuts in prop::collection::vec(0usize..300, 0..20),
    ) {
        let chunks = chunked(&bytes, &cuts);
        let (packets, stats) = tritech_frames(&chunks);
        let framed: u64 = packets.iter().map(|p| p.bytes.len() as u64).sum();
        prop_assert_eq!(framed + stats.bytes_skipped, bytes.len() as u64, "every byte framed or skipped");
        for p in &packets {
            prop_assert!(p.bytes[0] == b'@' && p.bytes[p.bytes.len() - 1] == 0x0A);
            let _ = HeadData::decode(p);
            let _ = tritech::Alive::decode(p);
            let _ = tritech::VersionData::decode(p);
            let _ = tritech::HeadCommand::decode(p);
        }
        for f in ping_frames(&chunks) {
            let n = f.bytes.len();
            let sum = f.bytes[..n - 2].iter().fold(0u16, |s, &x| s.wrapping_add(u16::from(x)));
            prop_assert_eq!(sum, u16::from_le_bytes([f.bytes[n - 2], f.bytes[n - 1]]));
            let _ = DeviceData::decode(&f);
            let _ = ping::Common::decode(&f);
        }
        let mut d = LineDecoder::new();
        for c in &chunks {
            d.push(c, |h| assert!((0.0..360.0).contains(&h.degrees)));
        }
        d.finish(|_| {});
        let _ = nmea::parse(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn valid_frames_survive_garbage_between_them(
        garbage in prop::collection::vec(prop::collection::vec(any::<u8>().prop_filter("no frame starts", |b| *b != b'@' && *b != b'B'), 0..60), 1..8),
        cuts in prop::collection::vec(0usize..500, 0..30),
        seeds in prop::collection::vec(1u8..255, 1..8),
    ) {
        let mut t_stream = Vec::new();
        let mut p_stream = Vec::new();
        let mut want_t = Vec::new();
        let mut want_p = Vec::new();
        for (i, s) in seeds.iter().enumerate() {
            let g = &garbage[i % garbage.len()];
            t_stream.extend_from_slice(g);
            p_stream.extend_from_slice(g);
            let t = HeadData::from_ping(&ping_of(*s, 50 + *s as usize), 1500.0).encode();
            let p = DeviceData::from_ping(&ping_of(*s, 40 + *s as usize), 1500.0).encode();
            t_stream.extend_from_slice(&t);
            p_stream.extend_from_slice(&p);
            want_t.push(t);
            want_p.push(p);
        }
        let (got_t, _) = tritech_frames(&chunked(&t_stream, &cuts));
        prop_assert_eq!(got_t.into_iter().map(|p| p.bytes).collect::<Vec<_>>(), want_t);
        let got_p = ping_frames(&chunked(&p_stream, &cuts));
        prop_assert_eq!(got_p.into_iter().map(|f| f.bytes).collect::<Vec<_>>(), want_p);
    }

    /// Every valid frame comes through, in order, and nothing else, when each is preceded by
    /// a cut one (a valid frame missing its tail: a false start) and garbage that may hold
    /// frame starts ('@', "BR").
    #[test]
    fn every_frame_that_validates_is_returned_in_order_after_cut_frames(
        garbage in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..40), 1..8),
        keep in prop::collection::vec(0.0f64..1.0, 1..8),
        cuts in prop::collection::vec(0usize..500, 0..30),
        seeds in prop::collection::vec(1u8..255, 1..8),
    ) {
        let mut t_stream = Vec::new();
        let mut p_stream = Vec::new();
        let mut want_t = Vec::new();
        let mut want_p = Vec::new();
        for (i, s) in seeds.iter().enumerate() {
            let t = HeadData::from_ping(&ping_of(*s, 50 + *s as usize), 1500.0).encode();
            let p = DeviceData::from_ping(&ping_of(*s, 40 + *s as usize), 1500.0).encode();
            let g = &garbage[i % garbage.len()];
            let k = keep[i % keep.len()];
            // The frame before this one, cut somewhere before its last byte.
            let cut_t = &t[..((t.len() - 1) as f64 * k) as usize];
            let cut_p = &p[..((p.len() - 1) as f64 * k) as usize];
            for (stream, cut, frame) in [(&mut t_stream, cut_t, &t), (&mut p_stream, cut_p, &p)] {
                stream.extend_from_slice(g);
                stream.extend_from_slice(cut);
                stream.extend_from_slice(frame);
            }
            want_t.push(t);
            want_p.push(p);
        }
        let (got_t, _) = tritech_frames(&chunked(&t_stream, &cuts));
        let got_t: Vec<Vec<u8>> = got_t.into_iter().map(|p| p.bytes).collect();
        prop_assert_eq!(&got_t, &want_t, "Tritech: the valid packets, in order, nothing spliced");
        let got_p: Vec<Vec<u8>> = ping_frames(&chunked(&p_stream, &cuts)).into_iter().map(|f| f.bytes).collect();
        prop_assert_eq!(got_p, want_p, "Ping: the valid frames, in order, nothing spliced");
    }

    #[test]
    fn readers_survive_arbitrary_files(
        bytes in prop::collection::vec(any::<u8>(), 0..3000),
        prefix in 0usize..6,
    ) {
        // Start some files like a real format so the readers get past their headers.
        let mut content = match prefix {
            0 => b"SeaNetV4 Log File V1           \x1a".to_vec(),
            1 => {
                let mut v = (52u32).to_be_bytes().to_vec();
                v.extend("PingViewer sensor log file".encode_utf16().flat_map(|u| u.to_be_bytes()));
                v
            }
            2 => b"2017.11.02 08.58.46.723;10.3.0.40;4002;40 30 30".to_vec(),
            _ => Vec::new(),
        };
        content.extend_from_slice(&bytes);
        let dir = common::temp_dir(&format!("fuzz-{prefix}-{}", bytes.len()));
        let path = dir.join("x_IS.log");
        std::fs::write(&path, &content).expect("write");
        std::fs::write(dir.join("x_SETUP.log"), &bytes).expect("write");
        for format in [None, Some(Format::V4log), Some(Format::Tritech), Some(Format::Ping), Some(Format::PingViewer), Some(Format::Girona), Some(Format::UdpHub)] {
            if let Ok(mut rec) = file::open(&path, format, &ReadOptions::default()) {
                for ev in rec.by_ref().take(10_000) {
                    if ev.is_err() {
                        break;
                    }
                }
                let _ = rec.stats();
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
