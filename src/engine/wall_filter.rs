//! Stage 1 — wall filtering, the paper's Algorithm 1 (section 4): a single linear pass with a
//! moving threshold finds the last run of `run_length` bright bins that beat every earlier run.
//!
//! Near-field ringing: when `skip_ringing` is set, a bright run that starts at the first bin
//! considered and decays from there is the transducer still ringing, not a wall; Algorithm 1
//! starts after it (see [`ringing_end`]). The paper's preset keeps the paper's behaviour.

use super::params::{FilterParams, WallPick};

/// The wall found in one ping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallHit {
    /// Index of the chosen bin.
    pub bin: usize,
    /// Range of that bin, `bin × bin_length` (m).
    pub range_m: f64,
    /// Intensity of that bin (0–255).
    pub intensity: u8,
}

/// Bins skipped at once when all of them are at or below the threshold: exact, because such
/// bins only reset the run counter, and it lets the compiler vectorise the common case.
const SKIP_CHUNK: usize = 32;

/// Rise of the smoothed intensity above its lowest value in a ringing tail that marks a new
/// echo (intensity units): above the speckle that survives smoothing, below any wall echo.
pub const RINGING_RISE: f32 = 24.0;

/// Bins averaged when following a ringing tail, so single bright bins of speckle neither end
/// it nor count as a rise.
const RINGING_SMOOTH: usize = 4;

/// Number of leading bins of `bins` that are near-field ringing: when bin 0 is above
/// `threshold`, the stretch over which the mean of the next `RINGING_SMOOTH` bins stays above
/// the threshold and never rises more than [`RINGING_RISE`] above its lowest value so far. Zero
/// when bin 0 is not bright. A wall echo that rises out of the tail ends the ringing where its
/// rise begins, so the echo itself is still seen.
pub fn ringing_end(bins: &[u8], threshold: u8) -> usize {
    let Some(&first) = bins.first() else {
        return 0;
    };
    if first <= threshold {
        return 0;
    }
    let mean = |i: usize| {
        let w = &bins[i..(i + RINGING_SMOOTH).min(bins.len())];
        w.iter().map(|&x| f32::from(x)).sum::<f32>() / w.len() as f32
    };
    let mut low = mean(0);
    let mut i = 1;
    while i < bins.len() {
        let m = mean(i);
        if m <= f32::from(threshold) || m > low + RINGING_RISE {
            break;
        }
        low = low.min(m);
        i += 1;
    }
    i
}

/// First bin index at or beyond `min_range_m`, and one past the last bin within `max_range_m`.
pub fn bin_window(n_bins: usize, bin_length_m: f64, p: &FilterParams) -> (usize, usize) {
    if !(bin_length_m.is_finite() && bin_length_m > 0.0) {
        return (0, 0);
    }
    let first = (p.min_range_m / bin_length_m - 1e-9).ceil().max(0.0);
    let first = if first >= n_bins as f64 {
        n_bins
    } else {
        first as usize
    };
    let last = match p.max_range_m {
        Some(m) => {
            let l = (m / bin_length_m + 1e-9).floor() + 1.0;
            if l >= n_bins as f64 {
                n_bins
            } else {
                l.max(0.0) as usize
            }
        }
        None => n_bins,
    };
    (first, last.max(first))
}

/// Runs Algorithm 1 on one ping. `None` means no run of bright bins: no wall at this bearing.
pub fn detect(intensities: &[u8], bin_length_m: f64, p: &FilterParams) -> Option<WallHit> {
    run(intensities, bin_length_m, p, None)
}

/// Algorithm 1's result for one profile together with the settings it was found with, so that
/// it can run ahead of the engine (on a reading thread) and the engine can check it still
/// applies: [`super::Engine::insert_detected`] re-runs Algorithm 1 when the settings differ.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    /// The settings used.
    pub filter: FilterParams,
    /// The wall bin found, if any.
    pub hit: Option<WallHit>,
}

impl Detected {
    /// Runs [`detect`] on a profile.
    pub fn new(intensities: &[u8], bin_length_m: f64, p: &FilterParams) -> Self {
        Self {
            filter: p.clone(),
            hit: detect(intensities, bin_length_m, p),
        }
    }
}

/// As [`detect`], also recording the threshold in force at every bin (for the A-scan plot);
/// bins outside the range gate get the initial threshold.
pub fn detect_with_trace(
    intensities: &[u8],
    bin_length_m: f64,
    p: &FilterParams,
    trace: &mut Vec<u16>,
) -> Option<WallHit> {
    trace.clear();
    trace.resize(intensities.len(), u16::from(p.threshold));
    run(intensities, bin_length_m, p, Some(trace))
}

fn run(
    intensities: &[u8],
    bin_length_m: f64,
    p: &FilterParams,
    mut trace: Option<&mut Vec<u16>>,
) -> Option<WallHit> {
    let (mut first, last) = bin_window(intensities.len(), bin_length_m, p);
    if p.skip_ringing {
        first += ringing_end(&intensities[first..last], p.threshold);
    }
    let bins = &intensities[first..last];
    let mut threshold: u16 = u16::from(p.threshold);
    let mut max_val: u16 = u16::from(p.initial_max);
    let mut count: u32 = 0;
    // (candidate bin relative to `first`, threshold in force while its run was counted)
    let mut candidate: Option<(usize, u16)> = None;
    let mut b = 0;
    while b < bins.len() {
        if trace.is_none() && b + SKIP_CHUNK <= bins.len() {
            let chunk_max = bins[b..b + SKIP_CHUNK].iter().copied().max().unwrap_or(0);
            if u16::from(chunk_max) <= threshold {
                count = 0;
                b += SKIP_CHUNK;
                continue;
            }
        }
        let v = u16::from(bins[b]);
        if let Some(t) = trace.as_deref_mut() {
            t[first + b] = threshold;
        }
        if v > threshold {
            if v > max_val {
                max_val = v;
            }
            count += 1;
        } else {
            count = 0;
        }
        if count >= p.run_length {
            candidate = Some((b, threshold));
            threshold = max_val + u16::from(p.threshold_margin);
            count = 0;
        }
        b += 1;
    }
    let (c, run_threshold) = candidate?;
    let chosen = match p.pick {
        WallPick::Paper => c,
        WallPick::LeadingEdge => c + 1 - p.run_length as usize,
        WallPick::Peak => {
            let start = c + 1 - p.run_length as usize;
            let mut end = c + 1;
            while end < bins.len() && u16::from(bins[end]) > run_threshold {
                end += 1;
            }
            // First index of the maximum, so ties resolve towards the sonar.
            let mut best = start;
            for i in start..end {
                if bins[i] > bins[best] {
                    best = i;
                }
            }
            best
        }
    };
    let bin = first + chosen;
    Some(WallHit {
        bin,
        range_m: bin as f64 * bin_length_m,
        intensity: intensities[bin],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Algorithm 1 literally, as the paper states it.
    fn params() -> FilterParams {
        FilterParams {
            pick: WallPick::Paper,
            skip_ringing: false,
            ..FilterParams::default()
        }
    }

    #[test]
    fn a_bin_at_the_threshold_does_not_count_and_one_above_does() {
        // Algorithm 1 counts a bin only when v > threshold. A bright bin just after the run
        // keeps every 32-bin chunk before it from being skipped whole (a chunk whose brightest
        // bin is at the threshold is), so the run itself is judged bin by bin.
        let mut p = params();
        p.min_range_m = 0.0;
        let profile = |run: u8| {
            let mut v = vec![10u8; 64];
            v[10..13].fill(run);
            v[20] = 200;
            v
        };
        assert_eq!(
            detect(&profile(p.threshold), 0.05, &p),
            None,
            "at the threshold"
        );
        let hit = detect(&profile(p.threshold + 1), 0.05, &p).map(|h| h.bin);
        assert_eq!(
            hit,
            Some(12),
            "one above: the third bin of the run (the paper's pick)"
        );
    }

    #[test]
    fn ringing_past_the_near_gate_is_skipped() {
        // 0.05 m bins, gate at 0.3 m = bin 6: ringing still decays through bins 6–10.
        let mut v = vec![20u8; 60];
        v[0..11].copy_from_slice(&[250, 240, 230, 210, 190, 170, 150, 130, 110, 80, 60]);
        v[30..33].copy_from_slice(&[90, 120, 95]);
        let paper = detect(&v, 0.05, &params()).map(|h| h.bin);
        let mut p = params();
        p.skip_ringing = true;
        assert_eq!(ringing_end(&v[6..], p.threshold), 3, "bins 6–8 ring");
        assert_eq!(detect(&v, 0.05, &p).map(|h| h.bin), Some(32));
        // Without the rule the ringing run (150,130,110 at bins 6–8) is a candidate, and the wall
        // (120 < 150 + 5) cannot beat it.
        assert_eq!(paper, Some(8));
        // Ringing alone: no wall at all.
        v[30..33].copy_from_slice(&[20, 20, 20]);
        assert_eq!(detect(&v, 0.05, &p), None);
    }

    #[test]
    fn ringing_to_the_last_bin_ends_there_and_is_smoothed_over_four_bins() {
        // Bright to the end: the ringing ends at the profile's end, not past it.
        assert_eq!(ringing_end(&[200; 10], 50), 10);
        // Four bins of 200 then 20s: the means over the next four bins from bins 0-4 are 200,
        // 155, 110, 65 and 20, the first at or under 50 at bin 4, where the ringing ends.
        let mut v = [20u8; 12];
        v[..4].fill(200);
        assert_eq!(ringing_end(&v, 50), 4);
    }

    #[test]
    fn a_rise_of_exactly_the_limit_is_still_ringing() {
        // Means over four bins: 60 from bin 0 (the lowest), 84 from bin 1 (a rise of exactly
        // 24: still ringing), 50 from bin 2 (at the threshold): the ringing ends at bin 2.
        let v = [64, 136, 20, 20, 160, 0, 0, 0];
        assert_eq!(ringing_end(&v, 50), 2);
    }

    #[test]
    fn no_bin_window_without_a_usable_bin_length() {
        let p = FilterParams::default();
        for b in [0.0, -0.05, f64::NAN, f64::INFINITY] {
            assert_eq!(bin_window(500, b, &p), (0, 0), "bin length {b}");
        }
    }

    #[test]
    fn a_wall_rising_out_of_the_ringing_tail_is_kept() {
        let mut v = vec![20u8; 60];
        // Gate at bin 6; tail 120, 100, 80 then a wall echo 90, 160, 200, 150.
        v[6..13].copy_from_slice(&[120, 100, 80, 90, 160, 200, 150]);
        let p = FilterParams {
            pick: WallPick::Peak,
            skip_ringing: true,
            ..FilterParams::default()
        };
        assert_eq!(ringing_end(&v[6..], 50), 2);
        assert_eq!(detect(&v, 0.05, &p).map(|h| h.bin), Some(11));
    }

    /// A profile shaped like the paper's Figure 7: 0.05 m bins, ringing near 0 m, background
    /// noise, the wall around 0.9 m and a weaker multipath echo around 1.0 m.
    fn figure7_profile() -> Vec<u8> {
        let mut v = vec![20u8; 40];
        v[0..5].copy_from_slice(&[200, 180, 150, 120, 90]); // near-field ringing (< 0.3 m)
        v[8] = 60; // isolated noise spikes above threshold, never three in a row
        v[12] = 70;
        v[13] = 30;
        v[16..21].copy_from_slice(&[80, 120, 160, 140, 90]); // the wall: bins 16–20 (0.80–1.00 m)
        v[22..25].copy_from_slice(&[100, 110, 95]); // multipath: bright but below maxVal + 5
        v
    }

    #[test]
    fn figure7_finds_the_wall_not_the_ringing_or_multipath() {
        let v = figure7_profile();
        let hit = detect(&v, 0.05, &params()).expect("a wall");
        // Run 80,120,160 reaches 3 at bin 18; threshold becomes 165, nothing beats it after.
        assert_eq!(hit.bin, 18);
        assert!((hit.range_m - 0.90).abs() < 1e-12);
        assert_eq!(hit.intensity, 160);
    }

    #[test]
    fn pick_options_choose_edge_or_peak() {
        let v = figure7_profile();
        let mut p = params();
        p.pick = WallPick::LeadingEdge;
        assert_eq!(detect(&v, 0.05, &p).map(|h| h.bin), Some(16));
        p.pick = WallPick::Peak;
        // The echo containing the candidate runs 16..=20 above 50; its peak is bin 18 (160).
        assert_eq!(detect(&v, 0.05, &p).map(|h| h.bin), Some(18));
        let mut w = v.clone();
        w[19] = 190;
        assert_eq!(detect(&w, 0.05, &p).map(|h| h.bin), Some(19));
    }

    #[test]
    fn a_later_stronger_echo_wins_and_a_weaker_one_does_not() {
        let mut v = vec![0u8; 100];
        v[20..23].copy_from_slice(&[60, 60, 60]); // run 1 at threshold 50 → candidate 22, thr 65
        v[50..53].copy_from_slice(&[64, 64, 64]); // not above 65
        assert_eq!(detect(&v, 0.1, &params()).map(|h| h.bin), Some(22));
        v[70..73].copy_from_slice(&[66, 67, 66]); // above 65 → candidate 72, thr 72
        assert_eq!(detect(&v, 0.1, &params()).map(|h| h.bin), Some(72));
    }

    #[test]
    fn a_long_run_restarts_counting_at_the_raised_threshold() {
        // 10 bins of 100: candidate at bin 2 (thr → 105); nothing beats 105 after.
        let mut v = vec![0u8; 20];
        for x in v.iter_mut().take(10) {
            *x = 100;
        }
        let mut p = params();
        p.min_range_m = 0.0;
        assert_eq!(detect(&v, 0.1, &p).map(|h| h.bin), Some(2));
        // A ramp keeps beating maxVal + 5 in steps of 10: candidates every 3 bins.
        let ramp: Vec<u8> = (0..12).map(|i| 60 + 10 * i as u8).collect();
        assert_eq!(detect(&ramp, 0.1, &p).map(|h| h.bin), Some(11));
    }

    #[test]
    fn near_bins_are_ignored_and_no_wall_is_none() {
        let mut v = vec![0u8; 50];
        v[0..5].copy_from_slice(&[255, 255, 255, 255, 255]);
        assert_eq!(detect(&v, 0.1, &params()), None, "ringing inside 0.3 m");
        // Exactly 0.3 m (bin 3 at 0.1 m) is kept.
        let mut w = vec![0u8; 50];
        w[3..6].copy_from_slice(&[90, 90, 90]);
        assert_eq!(detect(&w, 0.1, &params()).map(|h| h.bin), Some(5));
        assert_eq!(detect(&[], 0.1, &params()), None);
        assert_eq!(detect(&w, 0.0, &params()), None, "zero bin length");
    }

    #[test]
    fn max_range_gates_far_echoes() {
        let mut v = vec![0u8; 100];
        v[80..83].copy_from_slice(&[90, 90, 90]);
        let mut p = params();
        p.max_range_m = Some(5.0);
        assert_eq!(detect(&v, 0.1, &p), None);
        p.max_range_m = Some(8.2);
        assert_eq!(detect(&v, 0.1, &p).map(|h| h.bin), Some(82));
    }

    #[test]
    fn chunk_skipping_matches_the_plain_loop() {
        // The trace variant never skips; both must agree on long noisy profiles with echoes
        // of every length, at every run length, threshold and margin.
        let mut bits = crate::engine::test_rng::high_bits(12345);
        let mut rnd = |m: u64| bits() % m;
        let mut trace = Vec::new();
        let mut found = 0;
        for case in 0..3000 {
            let noise = 20 + rnd(120);
            let mut v: Vec<u8> = (0..700).map(|_| rnd(noise) as u8).collect();
            for _ in 0..rnd(6) {
                let (at, len, level) = (rnd(690) as usize, 1 + rnd(40) as usize, rnd(256));
                for x in v.iter_mut().skip(at).take(len) {
                    *x = (level + rnd(20)).min(255) as u8;
                }
            }
            let mut p = params();
            p.run_length = [1, 2, 3, 4, 5, 8, 31, 32, 33][case % 9];
            p.threshold = rnd(256) as u8;
            p.threshold_margin = rnd(30) as u8;
            p.initial_max = rnd(256) as u8;
            let a = detect(&v, 0.02, &p);
            let b = detect_with_trace(&v, 0.02, &p, &mut trace);
            assert_eq!(a, b, "case {case}");
            found += usize::from(a.is_some());
        }
        assert!(found > 1000, "most cases must find a wall: {found}");
    }

    #[test]
    fn trace_shows_the_raised_threshold() {
        let v = figure7_profile();
        let mut trace = Vec::new();
        detect_with_trace(&v, 0.05, &params(), &mut trace);
        assert_eq!(trace[10], 50);
        assert_eq!(trace[19], 165);
        assert_eq!(trace.len(), v.len());
    }
}
