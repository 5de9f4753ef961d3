//! Events in, JSON lines out: the engine driven over a whole recording, as `extract` does it.

use std::io::{self, Write};

use serde::{Deserialize, Serialize};

use super::dump::ReportError;
use super::json::ExtractLine;
use crate::engine::wall_filter::Detected;
use crate::engine::{Engine, Params};
use crate::source::Event;
use crate::source::feeder::Feeder;

/// How often `extract` writes a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Every {
    /// After each revolution or sector sweep, and once at the end.
    #[default]
    Scan,
    /// After every ping.
    Ping,
}

/// Counts of what an extraction run saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExtractSummary {
    /// Pings taken in.
    pub pings: u64,
    /// Pings the engine refused (non-finite fields).
    pub rejected_pings: u64,
    /// Heading readings.
    pub headings: u64,
    /// Lines written.
    pub lines: u64,
    /// Navigation fixes the pairing refused, by reason.
    pub nav: crate::source::nav_track::NavRefusals,
}

/// Feeds the engine through the [`Feeder`] and writes a line when one is due.
#[derive(Debug)]
pub struct Extractor {
    engine: Engine,
    feeder: Feeder,
    t0: Option<f64>,
    every: Every,
    summary: ExtractSummary,
    dirty: bool,
    /// The pipeline runs after every ping (the default), or only when a line is due.
    at_lines_only: bool,
    /// The engine's snapshot reflects every ping taken in.
    fresh: bool,
    /// Global bearing of the last ping taken in (deg).
    last_bearing: Option<f64>,
    /// What the last ping taken in was paired with.
    last_paired: Option<crate::source::feeder::Paired>,
}

impl Extractor {
    /// An extractor with fresh engine state.
    pub fn new(params: Params, every: Every) -> Result<Self, crate::engine::params::ParamsError> {
        Ok(Self {
            engine: Engine::new(params)?,
            feeder: Feeder::new(),
            t0: None,
            every,
            summary: ExtractSummary::default(),
            dirty: false,
            at_lines_only: false,
            fresh: true,
            last_bearing: None,
            last_paired: None,
        })
    }

    /// Runs the pipeline only when a line is due, not after every ping: the walls' geometry is
    /// the same (it depends only on the buffered pings), but their ids and the target's
    /// hysteresis follow the extractions that ran, so they are not the ids `extract` prints.
    /// For scoring and tuning, which judge geometry against a truth and print no ids.
    pub fn extract_only_at_lines(&mut self) {
        self.at_lines_only = true;
    }

    /// The engine, for callers that want the full snapshot.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Pair pings with the heading extrapolated to their receive time (live sources).
    pub fn extrapolate_heading(&mut self, on: bool) {
        self.feeder.extrapolate_heading(on);
    }

    /// Replaces the engine parameters (re-extracts the buffered scan).
    pub fn set_params(&mut self, p: Params) {
        if self.engine.set_params(p).is_ok() {
            self.fresh = true;
        }
    }

    /// The engine's faults since the last call (a stage that failed, the parameters it failed
    /// with and the set restored; see [`crate::engine::guard`]).
    pub fn take_faults(&mut self) -> Vec<crate::engine::guard::EngineFault> {
        self.engine.take_faults()
    }

    /// Fault injection ([`Engine::fail_at_ping`]), for tests of the defence end to end.
    pub fn fail_at_ping(&mut self, ping: Option<u64>) {
        self.engine.fail_at_ping(ping);
    }

    /// The navigation fixes the pairing refused so far, by reason.
    pub fn nav_refusals(&self) -> crate::source::nav_track::NavRefusals {
        self.feeder.nav_track().refused
    }

    /// What has been seen so far.
    pub fn summary(&self) -> ExtractSummary {
        ExtractSummary {
            nav: self.nav_refusals(),
            ..self.summary
        }
    }

    /// Takes one event; returns a line when one is due.
    pub fn push(&mut self, ev: &Event) -> Option<ExtractLine> {
        self.push_detected(ev, None)
    }

    /// As [`Extractor::push`], with Algorithm 1 already run on a ping's profile (see
    /// [`Engine::insert_detected`]); the lines are the same.
    pub fn push_detected(
        &mut self,
        ev: &Event,
        detected: Option<&Detected>,
    ) -> Option<ExtractLine> {
        match ev {
            Event::Skipped(_) | Event::Vehicle(_) => None,
            Event::Nav(n) => {
                self.feeder.nav(*n);
                None
            }
            Event::Heading(h) => {
                self.feeder.heading(*h);
                self.summary.headings += 1;
                None
            }
            Event::Ping(p) => match detected {
                Some(d) => self.push_ping(p, Intake::Detected(d)),
                None => self.push_ping(p, Intake::Plain),
            },
        }
    }

    /// As [`Extractor::push_detected`], moving a ping's profile into the engine's buffer when
    /// Algorithm 1 already ran on it ([`Engine::insert_detected_owned`]): afterwards the ping's
    /// `intensities` hold an old allocation, to be freed by whoever made the ping.
    pub fn push_detected_owned(
        &mut self,
        ev: &mut Event,
        detected: Option<&Detected>,
    ) -> Option<ExtractLine> {
        match (ev, detected) {
            (Event::Ping(p), Some(d)) => {
                let mut profile = std::mem::take(&mut p.intensities);
                let line = self.push_ping(p, Intake::Moved(d, &mut profile));
                p.intensities = profile;
                line
            }
            (other, detected) => self.push_detected(other, detected),
        }
    }

    /// A ping, taken into the engine as `intake` says.
    fn push_ping(&mut self, p: &crate::source::Ping, intake: Intake) -> Option<ExtractLine> {
        let t0 = *self.t0.get_or_insert(p.time_s);
        // The pipeline runs after every ping, whenever lines are due: the walls' ids and the
        // target's hysteresis follow the sequence of extractions, so one cadence everywhere
        // (extract per scan or per ping, export, the console, live) gives one numbering.
        // Scoring runs it only when a line is due (`extract_only_at_lines`).
        let fed = self.feeder.ping(p);
        let ping = fed.ping_in(p);
        self.last_bearing = Some(ping.bearing_deg(self.engine.params().buffer.mount_offset_deg));
        self.last_paired = Some(fed.paired());
        let r = match intake {
            Intake::Plain => self.engine.insert(&ping),
            Intake::Detected(d) => self.engine.insert_detected(&ping, d),
            Intake::Moved(d, v) => self.engine.insert_detected_owned(&ping, v, d),
        };
        if r.is_ok() && !self.at_lines_only {
            self.engine.refresh();
        }
        self.fresh = !self.at_lines_only;
        if r.is_err() {
            self.summary.rejected_pings += 1;
            return None;
        }
        self.summary.pings += 1;
        self.dirty = true;
        let due = match self.every {
            Every::Ping => true,
            Every::Scan => fed.scan_ended,
        };
        due.then(|| self.line(t0))
    }

    /// Where the last ping taken in looked from: its global bearing and the vehicle's position
    /// (the origin without navigation), for drawing its echoes where they were.
    pub fn last_beam(&self) -> Option<crate::report::foxglove::Beam> {
        Some(crate::report::foxglove::Beam {
            bearing_deg: self.last_bearing?,
            position_ne: self
                .last_paired
                .and_then(|p| p.position_ne)
                .unwrap_or([0.0; 2]),
        })
    }

    /// What the last ping taken in was paired with (heading, position): handed on with the
    /// ping, so that no one pairs it again.
    pub fn last_paired(&self) -> Option<crate::source::feeder::Paired> {
        self.last_paired
    }

    /// The final line, if anything happened since the last one.
    pub fn finish(&mut self) -> Option<ExtractLine> {
        let t0 = self.t0?;
        self.dirty.then(|| self.line(t0))
    }

    fn line(&mut self, t0: f64) -> ExtractLine {
        self.dirty = false;
        self.summary.lines += 1;
        if !self.fresh {
            self.engine.refresh();
            self.fresh = true;
        }
        ExtractLine::from_snapshot(self.engine.snapshot(), t0)
    }
}

/// How a ping enters the engine.
enum Intake<'a> {
    /// Algorithm 1 runs in the engine, on a copy of the profile.
    Plain,
    /// Algorithm 1 already ran; the profile is copied.
    Detected(&'a Detected),
    /// Algorithm 1 already ran; the profile is moved in from the vector, which gets an old one.
    Moved(&'a Detected, &'a mut Vec<u8>),
}

/// Runs a whole event stream through the engine and writes JSON lines to `out`.
pub fn extract_to<E, I>(
    events: I,
    params: Params,
    every: Every,
    out: &mut impl Write,
) -> io::Result<ExtractSummary>
where
    I: IntoIterator<Item = E>,
    E: std::borrow::Borrow<Event>,
{
    let mut x = Extractor::new(params, every)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    for ev in events {
        let line = x.push(ev.borrow());
        if let Some(fault) = x.take_faults().into_iter().next() {
            return Err(io::Error::other(fault.to_string()));
        }
        if let Some(line) = line {
            writeln!(out, "{}", line.to_json())?;
        }
    }
    if let Some(line) = x.finish() {
        writeln!(out, "{}", line.to_json())?;
    }
    Ok(x.summary())
}

/// Runs a recording through the engine and writes JSON lines to `out`; stops at the first
/// unreadable part of the input, after writing the lines before it. The recording is read and
/// decoded, and Algorithm 1 run on each ping, on a second thread, in batches, while this one
/// extracts: reading a long log costs about as much as extracting it.
pub fn extract_recording(
    rec: &mut (dyn crate::source::file::Recording + Send),
    params: Params,
    every: Every,
    out: &mut impl Write,
) -> Result<ExtractSummary, ReportError> {
    let filter = params.filter.clone();
    let mut x = Extractor::new(params, every).map_err(ReportError::Params)?;
    let (tx, rx) = crossbeam_channel::bounded::<Vec<ReadItem>>(READ_AHEAD_BATCHES);
    // Spent batches go back to be freed where they were allocated: frees from the other thread
    // would contend for the allocator's lock.
    let (spent_tx, spent_rx) = crossbeam_channel::bounded::<Vec<ReadItem>>(2 * READ_AHEAD_BATCHES);
    std::thread::scope(|scope| {
        scope.spawn(move || read_batches(rec, &filter, &tx, &spent_rx));
        // Dropping `rx` on an early return stops the reader at its next batch.
        let rx = rx;
        for mut batch in &rx {
            // The reader ends a batch at its first error.
            let failed = match batch.last() {
                Some((Err(_), _)) => batch.pop().and_then(|(r, _)| r.err()),
                _ => None,
            };
            for (ev, detected) in &mut batch {
                let Ok(ev) = ev else { continue };
                let line = x.push_detected_owned(ev, detected.as_ref());
                if let Some(fault) = x.take_faults().into_iter().next() {
                    return Err(ReportError::Engine(Box::new(fault)));
                }
                if let Some(line) = line {
                    writeln!(out, "{}", line.to_json()).map_err(ReportError::Output)?;
                }
            }
            let _ = spent_tx.try_send(batch);
            if let Some(e) = failed {
                return Err(ReportError::Input(e));
            }
        }
        if let Some(line) = x.finish() {
            writeln!(out, "{}", line.to_json()).map_err(ReportError::Output)?;
        }
        Ok(x.summary())
    })
}

/// An event read, with Algorithm 1's result when it is a ping.
type ReadItem = (
    Result<Event, crate::source::file::InputError>,
    Option<Detected>,
);

/// Events per batch handed from the reading thread to the extracting one.
const READ_BATCH: usize = 128;
/// Batches the reader may be ahead by.
const READ_AHEAD_BATCHES: usize = 8;

/// Reads `rec` to its end or its first error, in batches (an error ends its batch), running
/// Algorithm 1 on each ping; stops when the receiver is gone. Frees the batches that come back
/// spent.
fn read_batches(
    rec: &mut (dyn crate::source::file::Recording + Send),
    filter: &crate::engine::params::FilterParams,
    tx: &crossbeam_channel::Sender<Vec<ReadItem>>,
    spent: &crossbeam_channel::Receiver<Vec<ReadItem>>,
) {
    let mut batch = Vec::with_capacity(READ_BATCH);
    for ev in rec {
        let failed = ev.is_err();
        let detected = match &ev {
            Ok(Event::Ping(p)) => Some(Detected::new(&p.intensities, p.bin_length_m, filter)),
            _ => None,
        };
        batch.push((ev, detected));
        if failed || batch.len() == READ_BATCH {
            let next = match spent.try_recv() {
                Ok(mut old) => {
                    old.clear();
                    old
                }
                Err(_) => Vec::with_capacity(READ_BATCH),
            };
            let full = std::mem::replace(&mut batch, next);
            if tx.send(full).is_err() || failed {
                return;
            }
            while let Ok(old) = spent.try_recv() {
                drop(old);
            }
        }
    }
    if !batch.is_empty() {
        let _ = tx.send(batch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::file::{Format, InputError, ReadStats, Recording};
    use crate::source::sim::{EchoModel, Scene, Simulator};

    /// A recording of simulated events that fails after `fail_at` of them, if given.
    struct Failing {
        events: std::vec::IntoIter<Event>,
        read: usize,
        fail_at: Option<usize>,
    }

    impl Iterator for Failing {
        type Item = Result<Event, InputError>;
        fn next(&mut self) -> Option<Self::Item> {
            if self.fail_at == Some(self.read) {
                self.fail_at = None;
                self.events = Vec::new().into_iter();
                return Some(Err(InputError::at_line(
                    std::path::Path::new("dive.log"),
                    77,
                    "expected a ping",
                )));
            }
            self.read += 1;
            self.events.next().map(Ok)
        }
    }

    impl Recording for Failing {
        fn format(&self) -> Format {
            Format::Girona
        }
        fn stats(&self) -> ReadStats {
            ReadStats::default()
        }
        fn ping_offsets(&self) -> &[u64] {
            &[]
        }
    }

    #[test]
    fn the_threaded_extraction_writes_what_came_before_an_error_and_then_reports_it() {
        let mut scene = Scene::rectangular_pool();
        scene.duration_s = 40.0;
        let events: Vec<Event> = Simulator::new(scene, EchoModel::default(), 3).collect();
        // Whole: the lines extract_to writes.
        let mut whole = Vec::new();
        extract_to(events.iter(), Params::default(), Every::Scan, &mut whole).expect("whole");
        let whole = String::from_utf8(whole).expect("utf8");
        let mut rec = Failing {
            events: events.clone().into_iter(),
            read: 0,
            fail_at: None,
        };
        let mut out = Vec::new();
        let s = extract_recording(&mut rec, Params::default(), Every::Scan, &mut out)
            .expect("no error: every event read");
        assert_eq!(
            String::from_utf8(out).expect("utf8"),
            whole,
            "same lines on two threads"
        );
        assert!(s.lines >= 3);
        // Failing two thirds in: the lines before it, then the error naming file and line.
        let cut = events.len() * 2 / 3;
        let mut rec = Failing {
            events: events.clone().into_iter(),
            read: 0,
            fail_at: Some(cut),
        };
        let mut out = Vec::new();
        let err = extract_recording(&mut rec, Params::default(), Every::Scan, &mut out)
            .expect_err("the error");
        assert!(
            err.to_string()
                .contains("dive.log: line 77: expected a ping"),
            "{err}"
        );
        let partial = String::from_utf8(out).expect("utf8");
        let written: Vec<&str> = partial.lines().collect();
        assert!(!written.is_empty() && written.len() < whole.lines().count());
        assert!(
            whole.starts_with(&partial),
            "the lines before the error are the whole run's"
        );
    }
}
