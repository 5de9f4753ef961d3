//! Everything one extraction produced, stage by stage, so the console can draw each stage and a
//! test can check each one without re-running the pipeline.

use std::time::Duration;

use super::clustering::Cluster;
use super::line_fit::Line;
use super::refit::Wall;
use super::target::Target;
use super::window_fit::WindowFit;

/// The wall point of one buffered ping (stage 1 placed by stage 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPoint {
    /// Buffer entry of the ping.
    pub entry: usize,
    /// Exact global bearing of the ping (deg).
    pub bearing_deg: f64,
    /// Range of the wall bin (m).
    pub range_m: f64,
    /// North of the frame's origin (m): of the sonar, or of the anchor when the vehicle moves
    /// (as the vehicle sees it: [`Snapshot::point_ne`]).
    pub north: f64,
    /// East of the frame's origin (m).
    pub east: f64,
    /// The wall bin.
    pub bin: usize,
    /// Its intensity.
    pub intensity: u8,
    /// Time of the ping (s).
    pub time_s: f64,
    /// Running number of the ping.
    pub ping: u64,
}

/// Wall-clock time spent per stage of the last extraction.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimings {
    /// Algorithm 1 on the new ping(s).
    pub filter: Duration,
    /// Window fits and outlier checks.
    pub fits: Duration,
    /// Subtractive clustering.
    pub clustering: Duration,
    /// Cluster refits.
    pub refit: Duration,
    /// Target selection.
    pub target: Duration,
    /// Everything, from ping in to snapshot out.
    pub total: Duration,
}

/// The result of the latest extraction.
#[derive(Debug, Clone, Default)]
pub struct Snapshot {
    /// Time of the newest ping (s).
    pub time_s: f64,
    /// Pings taken in since the engine started or was reset.
    pub pings: u64,
    /// Vehicle heading at the newest ping (deg).
    pub heading_deg: f64,
    /// Head angle of the newest ping (deg, clockwise from forward).
    pub head_angle_deg: f64,
    /// Global bearing of the newest ping as the engine placed it (heading + head angle + mount
    /// offset, deg): where a display draws the beam.
    pub bearing_deg: f64,
    /// The nominal step between pings the extraction used (deg).
    pub step_deg: f64,
    /// Pings in the scan buffer, with or without a wall.
    pub buffered: usize,
    /// Wall points in ascending bearing: the point sequence windows are made from.
    pub points: Vec<WallPoint>,
    /// Every window fit, accepted or rejected, in ascending bearing of its centre.
    pub fits: Vec<WindowFit>,
    /// Clusters of accepted fits; `members` and `center` index into `fits`.
    pub clusters: Vec<Cluster>,
    /// For each fit, the cluster it belongs to.
    pub fit_cluster: Vec<Option<usize>>,
    /// Refitted walls, one per line, each with its id.
    pub walls: Vec<Wall>,
    /// The wall the controller should follow.
    pub target: Option<Target>,
    /// The vehicle's position at the newest ping (ground frame, north, east; m), when a
    /// navigation source gave one.
    pub position_ne: Option<[f64; 2]>,
    /// Where the frame the points, window fits and clusters are kept in has its origin,
    /// relative to the vehicle at the newest ping (north, east; m): zero without navigation.
    /// Walls and the target are already as the vehicle sees them.
    pub origin_ne: [f64; 2],
    /// Time spent per stage.
    pub timings: StageTimings,
    /// Where the vehicle's motion came from at this extraction.
    pub motion_source: super::motion::MotionSource,
    /// The motion estimated from the sweep (velocity, σ, observable axes), when that is the
    /// source and the walls gave an estimate.
    pub motion: Option<super::motion::MotionEstimate>,
}

impl Snapshot {
    /// A wall point as the vehicle sees it now (north, east of the sonar; m).
    pub fn point_ne(&self, p: &WallPoint) -> [f64; 2] {
        [p.north + self.origin_ne[0], p.east + self.origin_ne[1]]
    }

    /// A wall point's range and compass bearing as the vehicle sees it now (m, deg): the
    /// ping's own without navigation.
    pub fn point_polar(&self, p: &WallPoint) -> (f64, f64) {
        if self.origin_ne == [0.0; 2] {
            return (p.range_m, p.bearing_deg);
        }
        let [n, e] = self.point_ne(p);
        (n.hypot(e), crate::geom::bearing_of([n, e]))
    }

    /// The ends of a window fit's line as the vehicle sees it now (north, east; m): its first
    /// and last points projected onto it. `None` when the points are not in this snapshot.
    pub fn fit_ends(&self, f: &WindowFit) -> Option<[[f64; 2]; 2]> {
        let line = self.line_seen(&f.line);
        let a = line.alpha_deg.to_radians();
        let (c, s) = (a.cos(), a.sin());
        let end = |bearing: f64| {
            let i = self.points.partition_point(|p| p.bearing_deg < bearing);
            let p = self.points.get(i).filter(|p| p.bearing_deg == bearing)?;
            let [n, e] = self.point_ne(p);
            let d = n * c + e * s - line.rho_m;
            Some([n - d * c, e - d * s])
        };
        Some([end(f.from_deg)?, end(f.to_deg)?])
    }

    /// A window fit's or cluster centre's line as the vehicle sees it now.
    pub fn line_seen(&self, l: &Line) -> Line {
        if self.origin_ne == [0.0; 2] {
            *l
        } else {
            super::ground_frame::shift_line(l, self.origin_ne)
        }
    }

    /// Number of fits the outlier rule accepted.
    pub fn accepted_fits(&self) -> usize {
        self.fits.iter().filter(|f| f.rejected.is_none()).count()
    }
}
