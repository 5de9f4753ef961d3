//! A recording held in memory for the console's timeline: play, step, scrub and seek to any
//! ping, with the picture after a seek equal to what continuous play shows at that ping.

use crate::engine::{Engine, PingIn, Snapshot};
use crate::source::event::{MarkerKind, RecordedMarker};
use crate::source::feeder::{Feeder, Paired};
use crate::source::file::{InputError, ReadStats, Recording};
use crate::source::{Event, Heading, Nav, Ping};

/// All pings of a recording, each with the heading it is paired with.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// Pings in order.
    pub pings: Vec<Ping>,
    /// Heading paired with each ping (see [`Feeder`]).
    pub heading_at: Vec<f64>,
    /// Position paired with each ping, when navigation is known (see [`Feeder`]).
    pub position_at: Vec<Option<[f64; 2]>>,
    /// Every heading reading.
    pub headings: Vec<Heading>,
    /// Every navigation fix, in recorded order.
    pub navs: Vec<Nav>,
    /// The vehicle's attitude and depth, in recorded order.
    pub vehicles: Vec<crate::source::Vehicle>,
    /// Index of the first ping of each revolution or sweep.
    pub revolutions: Vec<usize>,
    /// Reader counters.
    pub stats: ReadStats,
    /// Markers the recording keeps (bookmarks, alarms, source changes made live).
    pub markers: Vec<crate::source::record::RecordedMarker>,
    feeder: Feeder,
    /// A live timeline keeps the profiles of its newest pings only (see [`LIVE_PROFILES`]).
    profile_window: Option<usize>,
    /// Pings at the front whose profiles were let go.
    thinned: usize,
}

/// A marker for every parameter change a recording kept (after the set it started with),
/// saying which keys changed: "filter.threshold: 50 -> 60".
fn param_changes(
    params: &[(f64, crate::engine::Params)],
) -> impl Iterator<Item = RecordedMarker> + '_ {
    params.windows(2).filter_map(|w| {
        let (_, a) = &w[0];
        let (t, b) = &w[1];
        let changes: Vec<String> = crate::engine::param_table::diff(a, b)
            .into_iter()
            .map(|(k, x, y)| format!("{k}: {x} -> {y}"))
            .collect();
        (!changes.is_empty()).then(|| RecordedMarker {
            time_s: *t,
            kind: MarkerKind::Params,
            text: changes.join(", "),
        })
    })
}

/// Pings whose profiles (intensities and wire frame) a live timeline keeps: half an hour at 20
/// pings/s, about 70 MB. Older pings keep their time, angle and settings (about 170 bytes
/// each), so the timeline, its markers and the history strips still span the whole dive, and
/// an 8-hour dive at 20 pings/s stays under 300 MB; their profiles are in the recording.
pub const LIVE_PROFILES: usize = 36_000;

impl Timeline {
    /// Reads a whole recording.
    pub fn load(rec: &mut dyn Recording) -> Result<Self, InputError> {
        let mut t = Timeline::default();
        for ev in &mut *rec {
            t.push(ev?);
        }
        t.stats = rec.stats();
        t.markers = rec.markers().to_vec();
        t.markers.extend(param_changes(rec.recorded_params()));
        t.markers.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        Ok(t)
    }

    /// An empty timeline for a live source, which grows with [`Timeline::push`]; its pings take
    /// the heading extrapolated to their receive time.
    pub fn live() -> Self {
        Self {
            feeder: Feeder::live(),
            profile_window: Some(LIVE_PROFILES),
            ..Self::default()
        }
    }

    /// The navigation fixes the pairing refused so far, by reason.
    pub fn nav_refusals(&self) -> crate::source::nav_track::NavRefusals {
        self.feeder.nav_track().refused
    }

    /// The first ping that still has its profile (0 unless a live timeline let older ones go).
    pub fn profiles_from(&self) -> usize {
        self.thinned
    }

    /// Lets go of the profiles of the pings older than the window.
    fn thin(&mut self) {
        let Some(window) = self.profile_window else {
            return;
        };
        while self.pings.len() - self.thinned > window {
            let p = &mut self.pings[self.thinned];
            p.intensities = Vec::new();
            p.device.frame = None;
            self.thinned += 1;
        }
    }

    /// Pair the pings pushed from now on with the heading extrapolated to their receive time
    /// (live sources).
    pub fn extrapolate_heading(&mut self, on: bool) {
        self.feeder.extrapolate_heading(on);
    }

    /// Appends one event (a live source's timeline grows this way); returns the new ping's index.
    pub fn push(&mut self, ev: Event) -> Option<usize> {
        self.push_paired(ev, None)
    }

    /// As [`Timeline::push`], a ping coming with what it was already paired with (the live
    /// engine thread's: the console pairs nothing a second time).
    pub fn push_paired(&mut self, ev: Event, paired: Option<Paired>) -> Option<usize> {
        if self.revolutions.is_empty() {
            self.revolutions.push(0);
        }
        match ev {
            Event::Heading(h) => {
                self.feeder.heading(h);
                self.headings.push(h);
                None
            }
            Event::Vehicle(v) => {
                self.vehicles.push(v);
                None
            }
            Event::Nav(n) => {
                self.feeder.nav(n);
                self.navs.push(n);
                None
            }
            Event::Skipped(s) => {
                self.stats.decode.bytes_skipped += s.bytes.len() as u64;
                None
            }
            Event::Ping(p) => {
                let fed = match paired {
                    Some(h) => self.feeder.paired_ping(&p, h),
                    None => self.feeder.ping(&p),
                };
                if fed.scan_ended {
                    self.revolutions.push(self.pings.len());
                }
                self.heading_at.push(fed.heading_deg);
                self.position_at.push(fed.position_ne);
                self.pings.push(p);
                self.thin();
                Some(self.pings.len() - 1)
            }
        }
    }

    /// Events in recorded order (pings with their headings), for re-recording.
    pub fn from_events(events: impl IntoIterator<Item = Event>) -> Self {
        struct Mem<I: Iterator<Item = Event>>(I);
        impl<I: Iterator<Item = Event>> Iterator for Mem<I> {
            type Item = Result<Event, InputError>;
            fn next(&mut self) -> Option<Self::Item> {
                self.0.next().map(Ok)
            }
        }
        impl<I: Iterator<Item = Event>> Recording for Mem<I> {
            fn format(&self) -> crate::source::file::Format {
                crate::source::file::Format::Mcap
            }
            fn stats(&self) -> ReadStats {
                ReadStats::default()
            }
            fn ping_offsets(&self) -> &[u64] {
                &[]
            }
        }
        Self::load(&mut Mem(events.into_iter())).unwrap_or_default()
    }

    /// Number of pings.
    pub fn len(&self) -> usize {
        self.pings.len()
    }

    /// True without pings.
    pub fn is_empty(&self) -> bool {
        self.pings.is_empty()
    }

    /// Ping `i` as the engine takes it.
    pub fn ping_in(&self, i: usize) -> PingIn<'_> {
        Paired {
            heading_deg: self.heading_at[i],
            position_ne: self.position_at[i],
        }
        .ping_in(&self.pings[i])
    }

    /// The revolution ping `i` belongs to (index into `revolutions`).
    pub fn revolution_of(&self, i: usize) -> usize {
        self.revolutions
            .partition_point(|&r| r <= i)
            .saturating_sub(1)
    }

    /// Puts the engine in the state continuous play reaches after ping `i`: the pings from
    /// [`Engine::replay_start`] on (far enough back that every older look has been replaced)
    /// are inserted, then one extraction runs.
    pub fn seek<'e>(&self, engine: &'e mut Engine, i: usize) -> Option<&'e Snapshot> {
        if i >= self.pings.len() {
            return None;
        }
        let start = engine.replay_start(i, |j| self.ping_in(j));
        let list: Vec<(u64, PingIn)> = (start..=i).map(|j| (j as u64, self.ping_in(j))).collect();
        Some(engine.load_scan(&list, i as u64 + 1))
    }
}
