//! `sonarwall export`: every wall of every update of a recording as CSV (one row per wall
//! segment) or GeoJSON (one LineString feature per wall segment), with its segment's end points
//! in metres north and east of the sonar — for GIS tools, spreadsheets and survey reports. The
//! walls are exactly `extract`'s (the same [`Extractor`], the same updates).

use std::io::Write;

use super::ReportError;
use super::extract::{Every, Extractor};
use super::json::ExtractLine;
use crate::engine::{Params, Snapshot};

/// What to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// Comma-separated values with a header row.
    Csv,
    /// A GeoJSON FeatureCollection.
    GeoJson,
}

impl ExportFormat {
    /// The format a file name asks for: `.csv`, `.geojson` or `.json`.
    pub fn from_path(p: &std::path::Path) -> Result<Self, String> {
        match p
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .as_deref()
        {
            Some("csv") => Ok(Self::Csv),
            Some("geojson") | Some("json") => Ok(Self::GeoJson),
            _ => Err(format!(
                "{}: expected a .csv or .geojson file name",
                p.display()
            )),
        }
    }
}

/// The CSV header (a contract, as the `extract` keys are).
pub const CSV_HEADER: &str = "time_s,ping,update,wall_id,rho_m,alpha_deg,points,rms_m,target,segment,start_deg,end_deg,start_north_m,start_east_m,end_north_m,end_east_m";

/// What an export wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExportSummary {
    /// Updates (scans, or pings with `--every ping`).
    pub updates: u64,
    /// Wall rows or features written (one per wall segment).
    pub segments: u64,
}

/// Writes the walls of `rec` extracted with `params` at every `every` update.
pub fn export_recording(
    rec: &mut dyn crate::source::file::Recording,
    params: Params,
    every: Every,
    format: ExportFormat,
    out: &mut impl Write,
) -> Result<ExportSummary, ReportError> {
    let mut x = Extractor::new(params, every).map_err(ReportError::Params)?;
    let mut w = Writer {
        format,
        summary: ExportSummary::default(),
        first: true,
    };
    w.begin(out).map_err(ReportError::Output)?;
    for ev in &mut *rec {
        let ev = ev.map_err(ReportError::Input)?;
        if let Some(line) = x.push(&ev) {
            w.update(out, &line, x.engine().snapshot())
                .map_err(ReportError::Output)?;
        }
    }
    if let Some(line) = x.finish() {
        w.update(out, &line, x.engine().snapshot())
            .map_err(ReportError::Output)?;
    }
    w.end(out).map_err(ReportError::Output)?;
    Ok(w.summary)
}

struct Writer {
    format: ExportFormat,
    summary: ExportSummary,
    first: bool,
}

impl Writer {
    fn begin(&mut self, out: &mut impl Write) -> std::io::Result<()> {
        match self.format {
            ExportFormat::Csv => writeln!(out, "{CSV_HEADER}"),
            ExportFormat::GeoJson => write!(
                out,
                "{{\"type\":\"FeatureCollection\",\"sonarwall_frame\":\"local: x metres east, y metres north of the sonar; not WGS84\",\"features\":["
            ),
        }
    }

    fn end(&mut self, out: &mut impl Write) -> std::io::Result<()> {
        match self.format {
            ExportFormat::Csv => Ok(()),
            ExportFormat::GeoJson => writeln!(out, "]}}"),
        }
    }

    fn update(
        &mut self,
        out: &mut impl Write,
        line: &ExtractLine,
        s: &Snapshot,
    ) -> std::io::Result<()> {
        let update = self.summary.updates;
        self.summary.updates += 1;
        let target = line.target.as_ref().map(|t| t.id);
        // The line's walls are the snapshot's, in the same order.
        for (wl, wall) in line.walls.iter().zip(&s.walls) {
            for (k, g) in wall.segments.iter().enumerate() {
                self.summary.segments += 1;
                let is_target = target == Some(wl.id);
                match self.format {
                    ExportFormat::Csv => writeln!(
                        out,
                        "{},{},{update},{},{},{},{},{},{},{k},{},{},{:.3},{:.3},{:.3},{:.3}",
                        line.time_s,
                        line.ping,
                        wl.id,
                        wl.rho_m,
                        wl.alpha_deg,
                        wl.points,
                        wl.rms_m,
                        u8::from(is_target),
                        g.start_deg,
                        g.end_deg,
                        g.start_ne[0],
                        g.start_ne[1],
                        g.end_ne[0],
                        g.end_ne[1],
                    )?,
                    ExportFormat::GeoJson => {
                        let f = serde_json::json!({
                            "type": "Feature",
                            "geometry": {
                                "type": "LineString",
                                "coordinates": [
                                    [round3(g.start_ne[1]), round3(g.start_ne[0])],
                                    [round3(g.end_ne[1]), round3(g.end_ne[0])],
                                ],
                            },
                            "properties": {
                                "time_s": line.time_s,
                                "ping": line.ping,
                                "update": update,
                                "id": wl.id,
                                "rho_m": wl.rho_m,
                                "alpha_deg": wl.alpha_deg,
                                "rms_m": wl.rms_m,
                                "points": wl.points,
                                "target": is_target,
                                "segment": k,
                                "start_deg": g.start_deg,
                                "end_deg": g.end_deg,
                            },
                        });
                        if !self.first {
                            write!(out, ",")?;
                        }
                        self.first = false;
                        write!(out, "{f}")?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Millimetres are enough for a sonar's walls.
fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_follow_the_file_name() {
        use std::path::Path;
        assert_eq!(
            ExportFormat::from_path(Path::new("walls.CSV")),
            Ok(ExportFormat::Csv)
        );
        assert_eq!(
            ExportFormat::from_path(Path::new("w.geojson")),
            Ok(ExportFormat::GeoJson)
        );
        assert!(ExportFormat::from_path(Path::new("w.txt")).is_err());
    }
}
