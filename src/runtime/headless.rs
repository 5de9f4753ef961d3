//! `live --headless`: a running [`LivePipeline`] printed as JSON lines on stdout, its source's
//! and its heading input's state changes as plain sentences on stderr, until the output closes or the time is up.

use std::io::Write;
use std::time::{Duration, Instant};

use super::live::LivePipeline;
use crate::source::live::SourceStatus;

/// Runs until `seconds` have passed (if given) or `out` closes; returns the source's final
/// counters after the engine thread has flushed its last line and recording.
pub fn run(
    p: LivePipeline,
    seconds: Option<f64>,
    out: &mut impl Write,
    log: &mut impl Write,
) -> Result<SourceStatus, String> {
    let start = Instant::now();
    let mut last_state = None;
    let mut last_heading = None;
    let mut last_dvl: Option<String> = None;
    let mut last_nav: Option<String> = None;
    let mut last_device = None;
    let mut reported_drops = 0;
    let mut last_recording_error = None;
    let dropped = || p.dropped.load(std::sync::atomic::Ordering::Relaxed);
    loop {
        if let Ok(line) = p.lines.recv_timeout(Duration::from_millis(100))
            && writeln!(out, "{}", line.to_json())
                .and_then(|_| out.flush())
                .is_err()
        {
            break;
        }
        let st = p.serial.status();
        if last_state != Some(st.state) {
            let why = st
                .last_error
                .as_deref()
                .map(|e| format!(" ({e})"))
                .unwrap_or_default();
            let _ = writeln!(log, "sonarwall: {}{why}", st.state);
            last_state = Some(st.state);
        }
        if st.device.is_some() && st.device != last_device {
            let _ = writeln!(
                log,
                "sonarwall: the head is a {}",
                st.device.as_deref().unwrap_or("")
            );
            last_device = st.device.clone();
        }
        if let Some(h) = p.heading.as_ref() {
            let hs = h.status();
            let now = crate::source::live::now_s();
            let kind = std::mem::discriminant(&hs.state(now));
            if last_heading != Some(kind) {
                let _ = writeln!(log, "sonarwall: {}", hs.describe(now));
                last_heading = Some(kind);
            }
            // The position estimate's state when it changes (streaming, stale, none).
            let nav = hs.describe_nav(now);
            let nav_kind = Some(nav.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
            if hs.navs > 0 && last_nav != nav_kind {
                let _ = writeln!(log, "sonarwall: heading {}{nav}", hs.source);
                last_nav = nav_kind;
            }
        }
        if let Some(d) = p.dvl.as_ref() {
            let ds = d.status();
            let now = crate::source::live::now_s();
            let line = ds.describe(now);
            let kind = Some(line.split(" · ").next().unwrap_or("").to_string());
            if last_dvl != kind {
                let _ = writeln!(log, "sonarwall: {line}");
                last_dvl = kind;
            }
        }
        let rec_err = p.engine.recording.lock().ok().and_then(|r| r.error.clone());
        if rec_err.is_some() && rec_err != last_recording_error {
            let _ = writeln!(log, "sonarwall: {}", rec_err.as_deref().unwrap_or(""));
            last_recording_error = rec_err;
        }
        let d = dropped();
        if d > reported_drops {
            let _ = writeln!(
                log,
                "sonarwall: {d} events dropped so far (the engine falls behind the source)"
            );
            reported_drops = d;
        }
        if seconds.is_some_and(|s| start.elapsed().as_secs_f64() >= s) {
            break;
        }
    }
    let LivePipeline {
        serial,
        heading,
        engine,
        lines,
        ..
    } = p;
    if let Some(d) = engine
        .drive
        .as_ref()
        .and_then(|d| d.lock().ok().map(|d| d.clone()))
    {
        let _ = writeln!(
            log,
            "sonarwall: drive sent {} commands ({} datagrams failed to send)",
            d.commands_sent, d.send_errors
        );
    }
    let st = serial.status();
    let dropped = dropped();
    serial.stop();
    drop(heading);
    engine.stop()?;
    while let Ok(line) = lines.try_recv() {
        let _ = writeln!(out, "{}", line.to_json());
    }
    let _ = writeln!(
        log,
        "pings {}, bytes {}, skipped {}, checksum errors {}, bad messages {}, connections {}, \
         events dropped {dropped}, unanswered {}, unasked {}",
        st.pings,
        st.bytes,
        st.decode.bytes_skipped,
        st.decode.checksum_errors,
        st.decode.bad_messages,
        st.connections,
        st.unanswered,
        st.unasked
    );
    Ok(st)
}
