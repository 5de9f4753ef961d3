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
    mut drive: Option<super::drive::DriveLoop>,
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
        let line = p.lines.recv_timeout(Duration::from_millis(50)).ok();
        if let Some(d) = drive.as_mut() {
            let now = crate::source::live::now_s();
            if let Some(l) = &line {
                d.extraction(l, now);
            }
            let heading_fresh = p.heading.as_ref().is_some_and(|h| {
                matches!(
                    h.status().state(now),
                    crate::source::live::heading_status::HeadingState::Streaming
                )
            });
            if let Some(said) = d.poll(now, heading_fresh) {
                let _ = writeln!(log, "sonarwall: {said}");
            }
        }
        if let Some(line) = line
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
    if let Some(d) = &drive {
        let (sent, failed) = d.counts();
        let _ = writeln!(
            log,
            "sonarwall: drive sent {sent} commands ({failed} datagrams failed to send)"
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
