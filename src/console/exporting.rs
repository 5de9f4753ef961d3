//! Exporting the walls of the open recording from the console (the Export menu): the same
//! export as `sonarwall export`, with the parameters in force, run on its own thread so the
//! console keeps playing while a long recording is written.

use std::path::{Path, PathBuf};

use crossbeam_channel::Receiver;

use crate::engine::Params;
use crate::report::export::{ExportFormat, ExportSummary, export_recording};
use crate::report::extract::Every;
use crate::source::file::{self, Input, ReadOptions};

/// Where an export stands.
#[derive(Debug, Clone, PartialEq)]
pub enum ExportStatus {
    /// Still writing.
    Running(PathBuf),
    /// Written.
    Done(PathBuf, ExportSummary),
    /// Failed, and why.
    Failed(String),
}

/// One export under way or finished.
#[derive(Debug)]
pub struct Export {
    rx: Receiver<Result<ExportSummary, String>>,
    status: ExportStatus,
}

impl Export {
    /// Starts writing the walls of `input` to `out` (format from its extension: `.csv`,
    /// `.geojson`).
    pub fn start(input: Input, params: Params, every: Every, out: &Path) -> Result<Self, String> {
        let format = ExportFormat::from_path(out)?;
        let (tx, rx) = crossbeam_channel::bounded(1);
        let path = out.to_path_buf();
        let target = path.clone();
        std::thread::Builder::new()
            .name("export".into())
            .spawn(move || {
                let _ = tx.send(write(&input, params, every, format, &target));
            })
            .map_err(|e| format!("cannot start the export: {e}"))?;
        Ok(Self {
            rx,
            status: ExportStatus::Running(path),
        })
    }

    /// Where it stands now.
    pub fn status(&mut self) -> &ExportStatus {
        if let (ExportStatus::Running(path), Ok(r)) = (&self.status, self.rx.try_recv()) {
            self.status = match r {
                Ok(s) => ExportStatus::Done(path.clone(), s),
                Err(e) => ExportStatus::Failed(e),
            };
        }
        &self.status
    }
}

fn write(
    input: &Input,
    params: Params,
    every: Every,
    format: ExportFormat,
    out: &Path,
) -> Result<ExportSummary, String> {
    let mut rec =
        file::open_input(input, None, &ReadOptions::default()).map_err(|e| e.to_string())?;
    let f = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut w = std::io::BufWriter::new(f);
    let s = export_recording(rec.as_mut(), params, every, format, &mut w)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    std::io::Write::flush(&mut w).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(s)
}
