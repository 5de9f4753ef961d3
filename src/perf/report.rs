//! The `sonarwall bench` report: the workloads of [`super`] timed and printed as a table, so
//! the binary only parses its arguments and calls this.

use std::io::{BufWriter, Write};

/// `sonarwall bench`: latency (optional), seeks, decoding, `extract` throughput, peak memory
/// (optional) and the engine table, printed to standard output.
pub fn bench(reps: usize, rss: bool, latency: Option<usize>) -> Result<(), String> {
    if let Some(n) = latency {
        use super::latency::{LatencyLink, measure_latency};
        for link in [LatencyLink::Pty, LatencyLink::Udp] {
            let r = measure_latency(n, std::time::Duration::from_millis(2), link, false)?;
            println!(
                "live latency ({} → controller datagram), {} pings at ≤ 500/s: p50 {:.3} ms, p99 {:.3} ms (target p99 ≤ 2 ms)",
                link.describe(),
                r.pings,
                r.p50_ms,
                r.p99_ms
            );
            let v = measure_latency(n, std::time::Duration::from_millis(2), link, true)?;
            println!(
                "  with a Foxglove WebSocket viewer subscribed to every channel: p50 {:.3} ms, p99 {:.3} ms",
                v.p50_ms, v.p99_ms
            );
            let t = measure_latency(n, std::time::Duration::ZERO, link, false)?;
            println!(
                "live throughput ({}), head answering at once: {:.0} pings/s sustained over {} pings",
                link.describe(),
                t.pings_per_s,
                t.pings
            );
        }
    }
    let (p50, worst) = super::demo_seek_times(200)?;
    println!(
        "seek to any ping of the demo (1601 pings): median {:.2} ms, worst {:.2} ms (target < 50 ms)",
        p50.as_secs_f64() * 1e3,
        worst.as_secs_f64() * 1e3
    );
    let pass = super::demo_history_pass()?;
    println!(
        "whole-recording history pass on the demo: {:.1} ms in the background (target < 500 ms)",
        pass.as_secs_f64() * 1e3
    );
    let capture = super::tritech_capture(64 << 20);
    println!(
        "raw Tritech decoding: {:.0} MB/s (64 MB, best of 3)",
        super::tritech_decode_mb_s(&capture, 3)
    );
    drop(capture);
    bench_extract()?;
    if rss {
        bench_rss()?;
    }
    println!(
        "{:>6} {:>6} {:>6} {:>12} {:>12} {:>14} {:>10} {:>10} {:>10} {:>10}",
        "slots",
        "bins",
        "walls",
        "ping p50 µs",
        "ping p95 µs",
        "rescan p50 ms",
        "filter ms",
        "fits ms",
        "cluster ms",
        "refit ms"
    );
    for (slots, bins) in [
        (200, 500),
        (200, 1500),
        (800, 500),
        (800, 1500),
        (1600, 500),
        (1600, 1500),
        (6400, 500),
        (6400, 1500),
    ] {
        let r = super::measure(slots, bins, reps);
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        println!(
            "{:>6} {:>6} {:>6} {:>12.1} {:>12.1} {:>14.3} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
            r.slots,
            r.bins,
            r.walls,
            r.ping_p50.as_secs_f64() * 1e6,
            r.ping_p95.as_secs_f64() * 1e6,
            ms(r.reprocess_p50),
            ms(r.stages[0]),
            ms(r.stages[1]),
            ms(r.stages[2]),
            ms(r.stages[3]),
        );
    }
    let (t, segments) = super::hour_map_pass()?;
    println!(
        "\nmap pass of a one-hour dive (54 000 pings with navigation): {:.2} s, {segments} wall segments (target ≤ 2 s)",
        t.as_secs_f64()
    );
    bench_follow()?;
    println!(
        "\nvehicle moving at {} m/s: with navigation (points in the ground frame; target ≤ 1.5×) \
         and with the velocity from the sweep (target ≤ 2×) against the same pings taken as still",
        super::MOVING_SPEED_M_S
    );
    println!(
        "{:>6} {:>6} {:>22} {:>22} {:>22} {:>7} {:>7}",
        "slots",
        "bins",
        "still p50/p95/mean µs",
        "nav p50/p95/mean µs",
        "sweep p50/p95/mean µs",
        "nav ×",
        "sweep ×"
    );
    for slots in [200, 1600] {
        use super::BenchMotion;
        let us = |d: std::time::Duration| d.as_secs_f64() * 1e6;
        let cell = |(a, b, c): (
            std::time::Duration,
            std::time::Duration,
            std::time::Duration,
        )| { format!("{:.1}/{:.1}/{:.1}", us(a), us(b), us(c)) };
        let still = super::measure_ping(slots, 500, BenchMotion::Still);
        let nav = super::measure_ping(slots, 500, BenchMotion::Nav);
        let sweep = super::measure_ping(slots, 500, BenchMotion::Sweep);
        println!(
            "{:>6} {:>6} {:>22} {:>22} {:>22} {:>7.2} {:>7.2}",
            slots,
            500,
            cell(still),
            cell(nav),
            cell(sweep),
            us(nav.2) / us(still.2).max(1e-9),
            us(sweep.2) / us(still.2).max(1e-9)
        );
    }
    Ok(())
}

/// Ping to command in the closed loop: the engine and the follower after every ping of 60 s of
/// the bending tunnel (25 pings/s, the vehicle moving), p50/p99/max against the 5 ms budget.
fn bench_follow() -> Result<(), String> {
    use crate::runtime::closed_loop::{FollowRun, run_follow};
    let scene =
        crate::source::sim::follow_scenes::follow_scene("bends", false).ok_or("no bends scene")?;
    let mut run = FollowRun::new(scene, crate::control::wall_follow::FollowParams::default());
    run.seconds = 60.0;
    let mut us = Vec::new();
    run_follow(&run, |_, step| {
        us.push(step.ping_to_command_us);
        Ok(())
    })?;
    us.sort_by(f64::total_cmp);
    let at = |q: f64| us[((us.len() - 1) as f64 * q).round() as usize];
    if us.is_empty() {
        return Err("the follow run made no steps".into());
    }
    println!(
        "\nwall following, ping to command (engine + follower, {} pings): p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs (target p99 ≤ 5000)",
        us.len(),
        at(0.5),
        at(0.99),
        at(1.0)
    );
    Ok(())
}

/// `extract --every scan` throughput on a 24 000-ping Girona text log and a raw Tritech log.
fn bench_extract() -> Result<(), String> {
    let dir = std::env::temp_dir().join(format!("sonarwall-bench-{}", std::process::id()));
    let fail = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::create_dir_all(&dir).map_err(fail)?;
    let is = super::girona_log(&dir, 24_000).map_err(fail)?;
    let (pings, rate) = super::extract_pings_per_s(&is)?;
    println!(
        "extract --every scan, Girona text log: {pings} pings, {rate:.0} pings/s (target ≥ 40 000)"
    );
    let raw = dir.join("bench.tritech");
    std::fs::write(&raw, super::tritech_capture(50 << 20)).map_err(fail)?;
    let (pings, rate) = super::extract_pings_per_s(&raw)?;
    println!(
        "extract --every scan, raw Tritech log: {pings} pings, {rate:.0} pings/s (target ≥ 40 000)"
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// Writes a 100 MB raw Tritech log, runs `extract` on it as a child process and prints its
/// peak resident memory.
fn bench_rss() -> Result<(), String> {
    let path = std::env::temp_dir().join(format!("sonarwall-rss-{}.tritech", std::process::id()));
    let fail = |e: std::io::Error| format!("{}: {e}", path.display());
    {
        let mut f = BufWriter::new(std::fs::File::create(&path).map_err(fail)?);
        let chunk = super::tritech_capture(10 << 20);
        while f.get_ref().metadata().map(|m| m.len()).unwrap_or(0) < 100_000_000 {
            f.write_all(&chunk).map_err(fail)?;
            f.flush().map_err(fail)?;
        }
    }
    let (pings, mb_s) = super::tritech_file_read_mb_s(&path)?;
    println!("reading the raw Tritech log: {pings} pings, {mb_s:.0} MB/s");
    let exe = std::env::current_exe().map_err(fail)?;
    let t = std::time::Instant::now();
    let out = std::process::Command::new(exe)
        .args(["extract", "--report-peak-rss"])
        .arg(&path)
        .stdout(std::process::Stdio::null())
        .output()
        .map_err(fail)?;
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&path);
    let err = String::from_utf8_lossy(&out.stderr);
    let rss = err
        .lines()
        .find_map(|l| l.strip_prefix("peak RSS "))
        .unwrap_or("unknown");
    println!(
        "extract on a {:.0} MB raw Tritech log: peak RSS {rss}, {:.1} s",
        size as f64 / 1e6,
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
