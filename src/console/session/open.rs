//! Opening a [`Session`] on a recording, the demo, the simulator or a remote sonarwall, and
//! exporting a recording's walls.

use std::path::Path;

use super::{DEMO_MCAP, DEMO_TRUTH, Session, SourceInfo};
use crate::calibration::{Truth, truth_path};
use crate::console::bookmarks::Bookmarks;
use crate::console::calibrating::{EventSource, TruthOrigin};
use crate::console::exporting::{Export, ExportStatus};
use crate::console::live_follower::LiveFollower;
use crate::console::playback::Playback;
use crate::engine::Params;
use crate::source::file::{self, ReadOptions, ReadStats};
use crate::source::replay::Timeline;
use crate::source::sim::wire::{WireSimulator, load_scene};

impl Session {
    /// A session over an in-memory timeline.
    pub fn from_timeline(
        info: SourceInfo,
        timeline: Timeline,
        params: Params,
    ) -> Result<Self, String> {
        let mut s = Self::new(info, Playback::new(timeline, params, None)?, None, None);
        s.restart_history_pass();
        Ok(s)
    }

    /// A pure viewer of a remote sonarwall serving at `url` (`ws://HOST:PORT`): its events fill
    /// the timeline, its extraction is shown while following, and its parameters are taken for
    /// the console's own engine (pausing shows the same walls from the same parameters).
    pub fn remote(url: &str, params: Params) -> Result<Self, String> {
        let follower = LiveFollower::remote(url)?;
        let info = SourceInfo {
            name: format!("remote: {url}"),
            format: "sonarwall (Foxglove WebSocket)".into(),
            stats: ReadStats::default(),
        };
        let playback = Playback::new(Timeline::live(), params, None)?;
        Ok(Self::new(info, playback, Some(follower), None))
    }

    /// Opens a recording of any supported format.
    pub fn open(path: &Path, params: Params) -> Result<Self, String> {
        Self::open_with_nav(path, None, params)
    }

    /// Opens a recording with a navigation log beside it (CSV, see `--nav`): its fixes place
    /// the pings as a recorded `/nav` channel would.
    pub fn open_with_nav(path: &Path, nav: Option<&Path>, params: Params) -> Result<Self, String> {
        let mut s = Self::read(&file::Input::file(path), nav, params)?;
        s.bookmarks = Bookmarks::beside(path);
        Ok(s)
    }

    /// Opens a recording held in a file or in memory.
    pub fn open_input(input: &file::Input, params: Params) -> Result<Self, String> {
        Self::read(input, None, params)
    }

    fn read(input: &file::Input, nav: Option<&Path>, params: Params) -> Result<Self, String> {
        use crate::source::file::nav_csv::{NavLog, WithNav};
        let path = input.path();
        let rec =
            file::open_input(input, None, &ReadOptions::default()).map_err(|e| e.to_string())?;
        let mut rec = match nav {
            Some(n) => {
                let log = NavLog::open(n).map_err(|e| e.to_string())?;
                Box::new(WithNav::new(rec, log)) as Box<dyn file::Recording + Send>
            }
            None => rec,
        };
        let format = rec.format().name().to_string();
        let timeline = Timeline::load(rec.as_mut()).map_err(|e| e.to_string())?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let info = SourceInfo {
            name,
            format,
            stats: timeline.stats,
        };
        let mut s = Self::from_timeline(info, timeline, params)?;
        s.input = Some(input.clone());
        s.event_source = Some(EventSource::Input(
            input.clone(),
            nav.map(Path::to_path_buf),
        ));
        if !input.in_memory() {
            // The truth kept beside the recording comes back with it; a damaged one is named.
            let beside = truth_path(path);
            if beside.exists() {
                s.own_truth =
                    Some(Truth::load(&beside).map(|t| (t, TruthOrigin::File(beside.clone()))));
            }
        }
        Ok(s)
    }

    /// Writes the walls of the whole recording, extracted with the parameters in force, to
    /// `out` (`.csv` or `.geojson`, as `sonarwall export` does), on a thread of its own.
    pub(super) fn export_walls(&mut self, out: &Path) -> Result<(), String> {
        let input = self
            .input
            .clone()
            .ok_or("only a recording can be exported (record a live dive first)")?;
        self.export = Some(Export::start(
            input,
            self.params().clone(),
            crate::report::extract::Every::Scan,
            out,
        )?);
        Ok(())
    }

    /// Where the last export stands.
    pub fn export_status(&mut self) -> Option<ExportStatus> {
        self.export.as_mut().map(|e| e.status().clone())
    }

    /// The bundled demo dive.
    pub fn demo(params: Params) -> Result<Self, String> {
        let input = file::Input::bytes("demo.mcap", DEMO_MCAP);
        let mut s = Self::open_input(&input, params)?;
        s.info.name = "demo dive (a tunnel with a side passage, simulated, with navigation)".into();
        s.own_truth = Some(Truth::from_json("the demo's truth", DEMO_TRUTH).map(|t| {
            (
                t,
                TruthOrigin::Shipped("the demo's (its scene, assets/demo.toml)".into()),
            )
        }));
        Ok(s)
    }

    /// A simulated dive of a shipped scene (or scene file), through its wire protocol.
    pub fn simulated(scene: &str, params: Params) -> Result<Self, String> {
        let sc = load_scene(scene)?;
        let name = format!("simulator: {}", sc.name);
        let events: Vec<crate::source::Event> =
            WireSimulator::new(sc.clone(), Default::default(), 1).collect();
        let first_ping = events.iter().find_map(|e| match e {
            crate::source::Event::Ping(p) => Some(p.time_s),
            _ => None,
        });
        let events = std::sync::Arc::new(events);
        let timeline = Timeline::from_events(events.iter().cloned());
        let info = SourceInfo {
            name,
            format: "simulator".into(),
            stats: timeline.stats,
        };
        let mut s = Self::from_timeline(info, timeline, params)?;
        s.event_source = Some(EventSource::Events(events));
        s.own_truth = Some(Ok((
            Truth::of_scene(&sc, first_ping.unwrap_or(0.0)),
            TruthOrigin::Shipped(format!("the scene's ({})", sc.name)),
        )));
        Ok(s)
    }
}
