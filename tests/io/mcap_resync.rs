//! MCAP after damage (issue 29, item 4): one byte deleted or changed must not lose the rest of
//! the dive. The reader skips to the next record that checks out and goes on; what it skipped
//! is counted.

use sonarwall::source::Event;
use sonarwall::source::file::{Input, ReadOptions, open_input};

const DEMO: &[u8] = include_bytes!("../../assets/demo.mcap");

/// Pings replayed from `bytes`, and the bytes the reader reports skipped.
fn pings(bytes: Vec<u8>) -> (usize, u64) {
    let input = Input::bytes("damaged.mcap", bytes);
    let mut rec = open_input(&input, None, &ReadOptions::default()).expect("opens");
    let mut n = 0;
    for ev in rec.as_mut() {
        if let Ok(Event::Ping(_)) = ev {
            n += 1;
        }
    }
    (n, rec.stats().decode.bytes_skipped)
}

#[test]
fn one_deleted_byte_loses_at_most_the_pings_around_it() {
    let (whole, skipped) = pings(DEMO.to_vec());
    assert_eq!(skipped, 0);
    assert!(whole > 1000, "the demo has {whole} pings");
    let mut worst = 0;
    let mut total_lost = 0;
    let offsets: Vec<usize> = (0..85)
        .map(|k| 20_000 + k * (DEMO.len() - 40_000) / 85)
        .collect();
    for &at in offsets.iter().chain(&[100_000]) {
        let mut d = DEMO.to_vec();
        d.remove(at);
        let (n, skipped) = pings(d);
        let lost = whole - n;
        worst = worst.max(lost);
        total_lost += lost;
        assert!(lost <= 2, "deleting byte {at} lost {lost} pings");
        assert!(skipped > 0, "byte {at}: the damage is counted");
    }
    eprintln!(
        "86 single-byte deletions: {:.2} pings lost on average, {worst} at worst",
        total_lost as f64 / 86.0
    );
}

#[test]
fn a_changed_length_byte_loses_at_most_the_pings_around_it() {
    let (whole, _) = pings(DEMO.to_vec());
    // Every record header of the first 200 kB, its length's low byte changed.
    let mut at = 8usize;
    let mut tried = 0;
    while at + 9 < 200_000 {
        let len = u64::from_le_bytes(DEMO[at + 1..at + 9].try_into().expect("8 bytes")) as usize;
        if DEMO[at] == 0x05 {
            let mut d = DEMO.to_vec();
            d[at + 1] ^= 0x5A;
            let (n, _) = pings(d);
            assert!(whole - n <= 3, "record at {at}: {n} of {whole} pings");
            tried += 1;
        }
        at += 9 + len;
    }
    assert!(tried > 50, "{tried} records tried");
}
