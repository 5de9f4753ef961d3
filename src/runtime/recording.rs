//! The live recording the engine thread writes (`--record`, the console's Record and Stop): every
//! event as it went into the engine, the parameter changes and the result channels, flushed as it
//! goes. A recording can start and stop while the dive goes on; a write error (disk full, the
//! stick pulled) ends the recording and says why, never the dive.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::engine::{Params, Snapshot};
use crate::report::json::ExtractLine;
use crate::report::results::ResultsWriter;
use crate::source::record::FileRecorder;
pub use crate::source::record::RecordedMarker as Marker;
use crate::source::{Event, Ping};

/// What a console shows of the recording.
#[derive(Debug, Clone, Default)]
pub struct RecordingStatus {
    /// The file being written and since when.
    pub active: Option<(PathBuf, Instant)>,
    /// Why the last recording stopped by itself (or could not start).
    pub error: Option<String>,
    /// The name asked for was taken: what it was (the recording went to a suffixed name
    /// instead, `active`'s).
    pub renamed_from: Option<PathBuf>,
    /// Skipped bytes (garbage on the link) counted but not kept: past the recording's bound
    /// ([`crate::source::record::writer::MAX_SKIPPED_KEPT`]).
    pub skipped_not_kept: u64,
}

/// The recording, owned by the engine thread.
pub struct LiveRecording {
    rec: Option<(FileRecorder, ResultsWriter)>,
    status: Arc<Mutex<RecordingStatus>>,
    /// The parameters in force at the start, written with the first event's time (so the
    /// recording's clock starts at the dive's, not at zero).
    pending_params: Option<Params>,
}

/// Opens a new recording at `path` or, when that file exists, at the first free suffixed name
/// (never overwriting a dive); the folder is made when missing. Returns where it went.
fn open(path: &Path) -> Result<(FileRecorder, ResultsWriter, PathBuf), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let (mut r, at) =
        FileRecorder::create_unique(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.flush_each = true;
    let w = ResultsWriter::new(&mut r).map_err(|e| format!("{}: {e}", at.display()))?;
    Ok((r, w, at))
}

impl LiveRecording {
    /// Not recording yet; the status is shared with whoever shows it.
    pub fn new(status: Arc<Mutex<RecordingStatus>>) -> Self {
        Self {
            rec: None,
            status,
            pending_params: None,
        }
    }

    fn set(&self, f: impl FnOnce(&mut RecordingStatus)) {
        if let Ok(mut s) = self.status.lock() {
            f(&mut s);
        }
    }

    /// Starts writing `path` (a recording already running is finished first); it starts with
    /// the parameters in force, so it replays as it was shown. An existing file is never
    /// overwritten: the recording goes to the first free suffixed name, returned.
    pub fn start(&mut self, path: &Path, params: &Params) -> Result<PathBuf, String> {
        self.stop();
        match open(path) {
            Ok((r, w, at)) => {
                self.rec = Some((r, w));
                self.pending_params = Some(params.clone());
                let renamed = (at != path).then(|| path.to_path_buf());
                let p = at.clone();
                self.set(|s| {
                    s.active = Some((p, Instant::now()));
                    s.error = None;
                    s.renamed_from = renamed;
                });
                Ok(at)
            }
            Err(e) => {
                self.set(|s| s.error = Some(e.clone()));
                Err(e)
            }
        }
    }

    /// Finishes the file (its summary and footer) and stops recording.
    pub fn stop(&mut self) {
        if let Some((r, _)) = self.rec.take() {
            let path = self.path();
            let res = r.finish();
            self.set(|s| {
                s.active = None;
                if let Err(e) = res {
                    s.error = Some(format!("{}: {e}", path.display()));
                }
            });
        }
    }

    fn path(&self) -> PathBuf {
        self.status
            .lock()
            .ok()
            .and_then(|s| s.active.as_ref().map(|(p, _)| p.clone()))
            .unwrap_or_default()
    }

    /// A write failed: the recording ends (what was written replays) and the error is kept.
    fn fail(&mut self, e: std::io::Error) {
        let path = self.path();
        self.rec = None;
        self.set(|s| {
            s.active = None;
            s.error = Some(stopped_message(&path, &e));
        });
    }

    fn write(&mut self, f: impl FnOnce(&mut FileRecorder, &ResultsWriter) -> std::io::Result<()>) {
        if let Some((r, w)) = self.rec.as_mut()
            && let Err(e) = f(r, w)
        {
            self.fail(e);
        }
    }

    /// An event as the engine took it.
    pub fn event(&mut self, ev: &Event) {
        if let Some(p) = self.pending_params.take() {
            let t = ev.time_s();
            self.write(|r, _| r.params(t, &p));
        }
        self.write(|r, _| r.event(ev));
        if let (Event::Skipped(_), Some((r, _))) = (ev, self.rec.as_ref()) {
            let n = r.skipped_not_kept;
            self.set(|s| s.skipped_not_kept = n);
        }
    }

    /// True while a file is being written.
    pub fn active(&self) -> bool {
        self.rec.is_some()
    }

    /// A ping's echoes at its global bearing, from where the vehicle was (`/sonar/sweep`).
    pub fn ping(&mut self, p: &Ping, beam: crate::report::foxglove::Beam) {
        self.write(|r, w| w.ping(r, p, beam));
    }

    /// An extraction update.
    pub fn update(&mut self, s: &Snapshot, line: &ExtractLine) {
        self.write(|r, w| w.update(r, s, line));
    }

    /// A parameter change.
    pub fn params(&mut self, time_s: f64, p: &Params) {
        self.write(|r, _| r.params(time_s, p));
    }

    /// A marker (bookmark, alarm, source change) on `/sonarwall/marker`.
    pub fn marker(&mut self, m: &Marker) {
        self.write(|r, _| r.marker(m));
    }
}

/// What the operator reads when a write fails: a full disk said in plain words, with the file
/// whose disk it is; anything else as the operating system put it.
fn stopped_message(path: &Path, e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::StorageFull {
        format!(
            "no space left on the disk of {}: recording stopped (what was written replays)",
            path.display()
        )
    } else {
        format!("recording stopped: {}: {e}", path.display())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_disk_says_so_and_names_the_recording() {
        let e = std::io::Error::from(std::io::ErrorKind::StorageFull);
        let m = stopped_message(Path::new("/dives/a.mcap"), &e);
        assert!(m.starts_with("no space left on"), "{m}");
        assert!(
            m.contains("/dives/a.mcap") && m.contains("recording stopped"),
            "{m}"
        );
        let e = std::io::Error::from(std::io::ErrorKind::PermissionDenied);
        let m = stopped_message(Path::new("/dives/a.mcap"), &e);
        assert!(m.starts_with("recording stopped: /dives/a.mcap: "), "{m}");
    }
}
