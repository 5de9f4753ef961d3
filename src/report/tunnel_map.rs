//! The tunnel's map along the dive (the paper's title is tunnel *mapping*): every wall segment
//! of every update placed in the navigation's ground frame (the vehicle's position at the update
//! plus the segment as the vehicle saw it), a sample of the wall points, and the vehicle's
//! track. Without navigation the frame is the sonar's and the map is the scans overlaid.
//! `sonarwall export --map` writes it as GeoJSON or a picture; the console draws it.

use std::io::Write;

use super::dump::ReportError;
use super::extract::{Every, Extractor};
use crate::engine::{Params, Snapshot};

/// Most wall points kept per update (a sample: the segments carry the walls).
const POINTS_PER_UPDATE: usize = 200;

/// Most wall points a map keeps (about 8 MB): past it, every other point is let go, oldest and
/// newest alike, so a dive of any length keeps a sample over its whole length. A day of live
/// revolutions (10 s each, 200 points) would otherwise hold 1.7 million.
pub const MAX_POINTS: usize = 500_000;

/// One observation of a wall segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapSegment {
    /// Time of the update (s, the pings' clock).
    pub time_s: f64,
    /// The wall's id.
    pub wall_id: u64,
    /// Its ends in the ground frame (north, east; m).
    pub ends_ne: [[f64; 2]; 2],
}

/// The map built so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TunnelMap {
    /// Every segment of every update, oldest first.
    pub segments: Vec<MapSegment>,
    /// A sample of each update's wall points in the ground frame.
    pub points: Vec<[f64; 2]>,
    /// The vehicle's position at each update, oldest first.
    pub track: Vec<[f64; 2]>,
    /// True when positions came from navigation (else the sonar's frame).
    pub navigated: bool,
}

impl TunnelMap {
    /// Adds an update: its walls' segments, a sample of its points, the vehicle's position.
    pub fn add(&mut self, s: &Snapshot) {
        let at = s.position_ne.unwrap_or([0.0; 2]);
        self.navigated |= s.position_ne.is_some();
        let add = |p: [f64; 2]| [at[0] + p[0], at[1] + p[1]];
        for w in &s.walls {
            for seg in &w.segments {
                self.segments.push(MapSegment {
                    time_s: s.time_s,
                    wall_id: w.id,
                    ends_ne: [add(seg.start_ne), add(seg.end_ne)],
                });
            }
        }
        let stride = s.points.len().div_ceil(POINTS_PER_UPDATE).max(1);
        self.points
            .extend(s.points.iter().step_by(stride).map(|p| add(s.point_ne(p))));
        self.track.push(at);
        self.thin_points();
    }

    /// Keeps the points within [`MAX_POINTS`] by letting every other one go.
    fn thin_points(&mut self) {
        if self.points.len() > MAX_POINTS {
            let mut k = 0;
            self.points.retain(|_| {
                k += 1;
                k % 2 == 1
            });
        }
    }

    /// Appends a later part of the map.
    pub fn extend(&mut self, later: TunnelMap) {
        self.segments.extend(later.segments);
        self.points.extend(later.points);
        self.track.extend(later.track);
        self.navigated |= later.navigated;
        self.thin_points();
    }

    /// North, east bounds of everything on the map (min, max), `None` when empty.
    pub fn bounds(&self) -> Option<([f64; 2], [f64; 2])> {
        let all = self
            .segments
            .iter()
            .flat_map(|s| s.ends_ne)
            .chain(self.points.iter().copied())
            .chain(self.track.iter().copied());
        all.fold(None, |b, p| {
            Some(match b {
                None => (p, p),
                Some((lo, hi)) => (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                ),
            })
        })
    }

    /// The map as a GeoJSON FeatureCollection in the ground frame (x east, y north, metres; a
    /// local metric frame, named by the foreign member `sonarwall_frame`): a LineString per
    /// segment (properties `time_s`, `wall_id`), the track as a LineString and the points as a
    /// MultiPoint.
    pub fn write_geojson(&self, out: &mut impl Write) -> std::io::Result<()> {
        let xy = |p: [f64; 2]| serde_json::json!([round_mm(p[1]), round_mm(p[0])]);
        let mut features: Vec<serde_json::Value> = self
            .segments
            .iter()
            .map(|s| {
                serde_json::json!({
                    "type": "Feature",
                    "geometry": {"type": "LineString", "coordinates": [xy(s.ends_ne[0]), xy(s.ends_ne[1])]},
                    "properties": {"kind": "wall", "time_s": s.time_s, "wall_id": s.wall_id},
                })
            })
            .collect();
        features.push(serde_json::json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": self.track.iter().map(|&p| xy(p)).collect::<Vec<_>>()},
            "properties": {"kind": "track"},
        }));
        features.push(serde_json::json!({
            "type": "Feature",
            "geometry": {"type": "MultiPoint", "coordinates": self.points.iter().map(|&p| xy(p)).collect::<Vec<_>>()},
            "properties": {"kind": "wall_points"},
        }));
        let frame = if self.navigated {
            "local metric frame of the navigation: x east, y north (m)"
        } else {
            "local metric frame of the sonar (no navigation): x east, y north (m)"
        };
        let doc = serde_json::json!({
            "type": "FeatureCollection",
            "sonarwall_frame": frame,
            "features": features,
        });
        serde_json::to_writer(&mut *out, &doc).map_err(std::io::Error::other)?;
        writeln!(out)
    }
}

fn round_mm(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The map of a whole recording: one update per scan.
pub fn map_recording(
    rec: &mut dyn crate::source::file::Recording,
    params: Params,
) -> Result<TunnelMap, ReportError> {
    map_events(rec, params)
}

/// The map of a stream of events (a recording's, or held in memory): one update per scan.
pub fn map_events<E>(
    events: impl IntoIterator<Item = Result<crate::source::Event, E>>,
    params: Params,
) -> Result<TunnelMap, ReportError>
where
    ReportError: From<E>,
{
    let mut x = Extractor::new(params, Every::Scan).map_err(ReportError::Params)?;
    let mut map = TunnelMap::default();
    for ev in events {
        if x.push(&ev?).is_some() {
            map.add(x.engine().snapshot());
        }
    }
    if x.finish().is_some() {
        map.add(x.engine().snapshot());
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_dive_keeps_at_most_max_points_spread_over_its_whole_length() {
        let mut map = TunnelMap::default();
        // Two and a half times the cap, in updates of 200 points along a line.
        let updates = MAX_POINTS * 5 / 2 / 200;
        for u in 0..updates {
            map.extend(TunnelMap {
                points: (0..200).map(|k| [u as f64, k as f64]).collect(),
                track: vec![[u as f64, 0.0]],
                ..TunnelMap::default()
            });
            assert!(
                map.points.len() <= MAX_POINTS,
                "{} points",
                map.points.len()
            );
        }
        assert!(
            map.points.len() > MAX_POINTS / 2,
            "{} points",
            map.points.len()
        );
        // The first and the last updates are both still sampled.
        assert!(map.points.iter().any(|p| p[0] == 0.0));
        assert!(map.points.iter().any(|p| p[0] == (updates - 1) as f64));
        assert_eq!(map.track.len(), updates, "the track keeps every update");
    }
}
