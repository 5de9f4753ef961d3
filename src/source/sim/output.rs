//! `simulate`: a scene to an MCAP recording or a raw protocol stream, with ground truth.

use std::io::Write;
use std::path::Path;

use super::truth::{TruthRevolution, simulate_with_truth};
use super::wire::encode;
use super::{EchoModel, Scene};
use crate::engine::params::TargetParams;
use crate::source::Event;
use crate::source::WireProtocol;
use crate::source::record::Recorder;

/// Where `simulate` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimOutput {
    /// An MCAP recording (raw frames in the scene's protocol and headings).
    Mcap,
    /// A raw byte stream in this protocol, no headings.
    Raw(WireProtocol),
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSummary {
    /// Pings written.
    pub pings: u64,
    /// Headings written.
    pub headings: u64,
    /// Ground truth, one entry per revolution or sweep.
    pub truth: Vec<TruthRevolution>,
}

/// Runs `scene` (for `seconds` when given) and writes it to `out`; writes the truth as JSON to
/// `truth` when given.
pub fn simulate_to_file(
    mut scene: Scene,
    seconds: Option<f64>,
    seed: u64,
    output: SimOutput,
    out: &Path,
    truth: Option<&Path>,
) -> std::io::Result<SimSummary> {
    if let Some(s) = seconds {
        scene.duration_s = s;
    }
    let protocol = match output {
        SimOutput::Raw(p) => p,
        SimOutput::Mcap => scene.sonar.protocol,
    };
    scene.sonar.protocol = protocol;
    let (events, revs) =
        simulate_with_truth(scene, EchoModel::default(), seed, &TargetParams::default());
    let (mut pings, mut headings) = (0u64, 0u64);
    match output {
        SimOutput::Raw(p) => {
            let mut w = std::io::BufWriter::new(std::fs::File::create(out)?);
            for ev in &events {
                if let Event::Ping(ping) = ev {
                    w.write_all(&encode(ping, p))?;
                    pings += 1;
                }
            }
            w.flush()?;
        }
        SimOutput::Mcap => {
            let mut rec = Recorder::create(out)?;
            for ev in &events {
                match ev {
                    Event::Ping(p) => {
                        rec.frame(protocol, p.time_s, &encode(p, protocol))?;
                        pings += 1;
                    }
                    Event::Heading(h) => {
                        rec.heading(h.time_s, h.degrees)?;
                        headings += 1;
                    }
                    Event::Vehicle(v) => rec.vehicle(v)?,
                    Event::Skipped(_) => {}
                }
            }
            rec.finish()?;
        }
    }
    if let Some(t) = truth {
        std::fs::write(
            t,
            serde_json::to_vec_pretty(&revs).map_err(std::io::Error::other)?,
        )?;
    }
    Ok(SimSummary {
        pings,
        headings,
        truth: revs,
    })
}
