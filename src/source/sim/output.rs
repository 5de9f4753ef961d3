//! `simulate`: a scene to an MCAP recording or a raw protocol stream, with ground truth.

use std::io::Write;
use std::path::Path;

use super::truth::{TruthRevolution, simulate_with_truth};
use super::wire::{WireDecoder, encode};
use super::{EchoModel, Scene};
use crate::engine::params::TargetParams;
use crate::source::Event;
use crate::source::WireProtocol;
use crate::source::record::{Annotator, Recorder};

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
    /// Time of the first ping (s): truth given "since the first ping" is counted from it.
    pub first_ping_s: f64,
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
    annotate: &mut dyn Annotator<std::io::BufWriter<std::fs::File>>,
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
    let first_ping_s = events
        .iter()
        .find_map(|e| match e {
            Event::Ping(p) => Some(p.time_s),
            _ => None,
        })
        .unwrap_or(0.0);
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
            let mut wire = WireDecoder::new(protocol);
            for ev in &events {
                match ev {
                    Event::Ping(p) => {
                        let bytes = encode(p, protocol);
                        rec.frame(protocol, p.time_s, &bytes)?;
                        pings += 1;
                        // The results see the ping as replay will decode it.
                        if let Some(decoded) = wire.decode(bytes, p.time_s) {
                            annotate.event(&mut rec, &decoded)?;
                        }
                    }
                    Event::Heading(h) => {
                        rec.heading(h.time_s, h.degrees)?;
                        headings += 1;
                        annotate.event(&mut rec, ev)?;
                    }
                    Event::Vehicle(v) => {
                        rec.vehicle(v)?;
                        annotate.event(&mut rec, ev)?;
                    }
                    Event::Nav(n) => {
                        rec.nav(n)?;
                        annotate.event(&mut rec, ev)?;
                    }
                    Event::Skipped(_) => {}
                }
            }
            annotate.finish(&mut rec)?;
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
        first_ping_s,
    })
}
