//! Every tunable of the extraction pipeline in one serialisable struct, so the console's sliders,
//! a TOML file and the CLI all speak the same language.

use serde::{Deserialize, Serialize};

/// Which bin of the detected run of bright bins becomes the wall point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WallPick {
    /// The bin at which the run reached `run_length` (Algorithm 1 line 11, literally).
    #[default]
    Paper,
    /// The first bin of that run: the nearest edge of the echo.
    LeadingEdge,
    /// The brightest bin of the contiguous echo containing the candidate.
    Peak,
}

/// Which least-squares line fit is used for windows and refits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// Arras/Siegwart polar least squares, the paper's eqs. 3–4.
    #[default]
    Polar,
    /// Orthogonal (total) least squares on north/east coordinates.
    Xy,
}

/// Which subtractive clustering variant groups the window lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ClusterMethod {
    /// The paper's Algorithm 3: growing radius, stop below a fraction of the first potential.
    #[default]
    Growing,
    /// Chiu's classic form: fixed radius, squash factor, accept and reject ratios.
    Chiu,
}

/// Stage 1, Algorithm 1: finding the wall bin in one ping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// Initial threshold on intensity (0–255); a bin counts only when strictly above it.
    pub threshold: u8,
    /// Initial maxVal (0–255); the threshold becomes maxVal + `threshold_margin` after a run.
    pub initial_max: u8,
    /// Number of consecutive bins above threshold that make a wall candidate (bins).
    pub run_length: u32,
    /// Added to maxVal to form the new threshold after a run (intensity units).
    pub threshold_margin: u8,
    /// Bins closer than this are ignored: the transducer's near-field ringing (m).
    pub min_range_m: f64,
    /// Bins farther than this are ignored, when set (m).
    pub max_range_m: Option<f64>,
    /// Which bin of the run becomes the wall point (default `peak`; the paper's is `paper`).
    pub pick: WallPick,
    /// Skip near-field ringing: a bright run that starts at the first bin considered and
    /// decays is not a wall (default on; the paper has no such rule).
    pub skip_ringing: bool,
}

impl Default for FilterParams {
    fn default() -> Self {
        Self {
            threshold: 50,
            initial_max: 55,
            run_length: 3,
            threshold_margin: 5,
            min_range_m: 0.3,
            max_range_m: None,
            // Deviation from the paper (README, "Defaults"): the echo's peak is an unbiased range
            // estimate, the third bright bin is biased outwards by about half the echo width.
            pick: WallPick::Peak,
            // Deviation from the paper (README, "Defaults"): on the real V4LOG the ringing
            // reaches past the 0.3 m gate and becomes a wall at ρ ≈ 0.15 m.
            skip_ringing: true,
        }
    }
}

/// Stage 2: the scan buffer of pings at their exact global bearings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BufferParams {
    /// The head's step between pings (deg); unset means the step each ping reports, or the
    /// change of head angle between pings. It scales the replacement tolerance and gap limit.
    #[serde(alias = "slot_deg")]
    pub step_deg: Option<f64>,
    /// Step used when neither `step_deg`, the sonar nor the head angles give one (deg).
    #[serde(alias = "fallback_slot_deg")]
    pub fallback_step_deg: f64,
    /// Points older than this, relative to the newest ping, are dropped, when set (s).
    pub max_age_s: Option<f64>,
    /// Added to heading + head angle to form the global bearing: the sonar's mounting yaw (deg).
    pub mount_offset_deg: f64,
}

impl Default for BufferParams {
    fn default() -> Self {
        Self {
            step_deg: None,
            fallback_step_deg: 1.8,
            max_age_s: None,
            mount_offset_deg: 0.0,
        }
    }
}

/// Stage 3: the small-window line fits. A window is centred on a wall point and gathers its
/// nearest neighbours in bearing: at least `window_points` of them (the paper's WindowSize of
/// consecutive readings), and every point within ±`window_deg`/2, never further than
/// ±`max_window_deg`/2 and never across a gap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitParams {
    /// Line fit used for windows and for the cluster refits.
    pub method: FitMethod,
    /// Points a window gathers, nearest in bearing first (points).
    #[serde(alias = "window")]
    pub window_points: usize,
    /// A window also takes every point within this angular width, centred (deg); 0 = count only.
    pub window_deg: f64,
    /// A window never reaches further than this angular width, centred (deg).
    pub max_window_deg: f64,
    /// Fewest wall points for a fit when a gap or `max_window_deg` cuts a window short.
    pub min_points: usize,
    /// Two neighbouring points farther apart than this many times the beam's advance per ping
    /// (or the step, if larger) are separated by a gap (×).
    pub gap_factor: f64,
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            method: FitMethod::Polar,
            window_points: 7,
            // README, "Windows by angle": 12° holds the paper's 7 points at 1.8° steps and
            // averages over the same arc at finer steps, where 7 points span only 1.6°.
            window_deg: 12.0,
            max_window_deg: 30.0,
            min_points: 5,
            // Two pings in a row may be lost (dropped, or no echo) without breaking a window.
            gap_factor: 3.5,
        }
    }
}

/// Stage 4: the paper's outlier rule on window fits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutlierParams {
    /// A fit is rejected when one point lies farther than this from its eq. 2 prediction (m).
    pub max_point_error_m: f64,
    /// A fit is rejected when the mean squared point error exceeds this (m²).
    pub max_mse_m2: f64,
    /// A fit is rejected when one point carries more than this share of the squared error (0–1),
    /// when set; meaningful only with clearly non-zero error, so it applies above `max_mse_m2 / 4`.
    pub max_error_share: Option<f64>,
    /// A fit is rejected when a beam meets the line more obliquely than this (deg from normal).
    pub max_incidence_deg: f64,
}

impl Default for OutlierParams {
    fn default() -> Self {
        Self {
            max_point_error_m: 0.15,
            max_mse_m2: 0.004,
            max_error_share: None,
            max_incidence_deg: 80.0,
        }
    }
}

/// Stage 5: subtractive clustering of the accepted (ρ, α).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClusterParams {
    /// Growing (Algorithm 3, the paper's) or Chiu's classic form (the default).
    pub method: ClusterMethod,
    /// Growing: first radius in the normalised (ρ, α) unit square.
    pub start_radius: f64,
    /// Growing: the radius is multiplied by this after each cluster (Chen: 1.5; Chiu: 1.25).
    pub radius_growth: f64,
    /// Growing: stop when the best remaining potential is below this fraction of the first (Chen: 0.25).
    pub stop_ratio: f64,
    /// Chiu: the fixed neighbourhood radius rₐ in the normalised square.
    pub chiu_radius: f64,
    /// Chiu: the subtraction radius is `squash` × rₐ.
    pub chiu_squash: f64,
    /// Chiu: a candidate above this fraction of the first potential is always accepted.
    pub chiu_accept: f64,
    /// Chiu: clustering stops when the best candidate is below this fraction.
    pub chiu_reject: f64,
    /// ρ is divided by this to enter the unit square (m); unset means the data's own ρ range
    /// (the paper's "bound inside a unit hypercube"). α always enters as α/360°, circularly.
    pub rho_scale_m: Option<f64>,
    /// A cluster centre needs at least this potential, whatever the first: about the number of
    /// agreeing window lines around it (0 = only the relative rules, as in the paper).
    pub min_potential: f64,
    /// Safety bound on the number of clusters per scan.
    pub max_clusters: usize,
    /// Clusters with fewer window fits than this give no wall.
    pub min_members: usize,
}

impl Default for ClusterParams {
    fn default() -> Self {
        Self {
            // Deviation from the paper (README, "Defaults"): with many walls (the well scene) the
            // growing radius reaches across walls and swallows them; Chiu's fixed radius does not.
            method: ClusterMethod::Chiu,
            start_radius: 0.05,
            radius_growth: 1.5,
            stop_ratio: 0.25,
            chiu_radius: 0.05,
            chiu_squash: 1.5,
            chiu_accept: 0.5,
            // Deviation from Chiu's 0.15 (README, "Defaults"): a short wall beside a long one
            // (a side passage in a tunnel) has less than 15 % of the long wall's potential;
            // the refit's point and span minimums keep stray lines out instead.
            chiu_reject: 0.03,
            rho_scale_m: None,
            // Not in the paper: with the low cut-off, the last rounds of Chiu's search find
            // only lone window lines (corners, clutter) whose walls the refit drops anyway;
            // stopping there changes no result on the sweeps and saves most of the rounds.
            min_potential: 2.5,
            max_clusters: 64,
            min_members: 1,
        }
    }
}

/// Stage 6: refitting each cluster over all its wall points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefitParams {
    /// Fewest wall points a cluster needs to become a wall (points).
    pub min_points: usize,
    /// When set, points farther than this from the first refit are dropped and the line is
    /// refitted once (m): removes windows' stray points that the clustering swept in.
    pub trim_m: Option<f64>,
    /// When set, the final refit weights each point by its expected error: range noise
    /// `range_sigma_m` and a bearing uncertainty of this (deg: beam width and heading noise),
    /// which displaces a point along the wall's normal by r·σ·sin(incidence). Unset: equal
    /// weights, as in the paper.
    pub bearing_sigma_deg: Option<f64>,
    /// Range noise of a wall point for the weighting (m).
    pub range_sigma_m: f64,
    /// Walls spanning less bearing than this (after merging) are dropped (deg): a rock or a
    /// piece of debris narrower than a window is not a wall to follow; 0 = keep all.
    pub min_span_deg: f64,
    /// Walls of which less than this length is seen (their pieces summed, after merging) are
    /// dropped (m): a boulder against a wall, 0.3–0.4 m across, spans many degrees close by but
    /// is no wall to follow; 0 = keep all.
    pub min_length_m: f64,
}

impl Default for RefitParams {
    fn default() -> Self {
        Self {
            min_points: 3,
            // Deviation from the paper (README, "Defaults"): windows that straddle a corner
            // bring the neighbouring wall's first points into the union; dropping points over
            // 8 cm from the first refit removes that bias.
            trim_m: Some(0.08),
            // Deviation from the paper (README, "Defaults"): with the lower cluster cut-off,
            // rocks a few beams wide form clusters of their own.
            min_span_deg: 8.0,
            // Deviation from the paper (README, "Defaults"; the paper names distance weights
            // as future work): oblique points far away carry most of the bearing noise.
            bearing_sigma_deg: Some(1.0),
            range_sigma_m: 0.02,
            // Deviation from the paper (README, "Defaults"): boulders against the walls.
            min_length_m: 0.42,
        }
    }
}

/// Stage 6b: merging refitted walls that are one line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeParams {
    /// Merge walls that are the same line (off = the paper: one wall per cluster).
    pub enabled: bool,
    /// Two walls are one line when their normals differ by at most this (deg) …
    pub max_alpha_deg: f64,
    /// … and every segment end of each lies within this of the other's line (m).
    pub max_distance_m: f64,
    /// A wall of which at least this share of points lies on larger walls (within
    /// `max_distance_m` of their lines, inside their extent) is dropped: a corner's bevel.
    pub max_explained: f64,
}

impl Default for MergeParams {
    fn default() -> Self {
        Self {
            // Deviation from the paper (README, "Defaults"): one line may fall into several
            // clusters, which become duplicate walls.
            enabled: true,
            max_alpha_deg: 4.0,
            max_distance_m: 0.12,
            max_explained: 0.6,
        }
    }
}

/// Wall identity from one extraction to the next.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackParams {
    /// A wall keeps the id of a wall of the last extraction within this ρ distance (m) …
    pub max_rho_m: f64,
    /// … and this α difference (deg).
    pub max_alpha_deg: f64,
    /// A wall not seen for this long loses its id (s).
    pub keep_s: f64,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            max_rho_m: 0.4,
            max_alpha_deg: 8.0,
            keep_s: 20.0,
        }
    }
}

/// Stage 7: choosing the wall the controller follows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TargetParams {
    /// Sector start in robot-relative degrees, clockwise from forward, in (−180, 180].
    pub sector_min_deg: f64,
    /// Sector end; a sector with min > max wraps through astern.
    pub sector_max_deg: f64,
    /// Hysteresis: the current target stays the target while its ρ is within this of the
    /// nearest wall's (m); 0 = the paper's rule, always the nearest.
    pub switch_margin_m: f64,
}

impl Default for TargetParams {
    fn default() -> Self {
        Self {
            sector_min_deg: 0.0,
            sector_max_deg: 90.0,
            switch_margin_m: 0.0,
        }
    }
}

/// Alarms for the operator (and the controller): a wall too close, the target lost, the target
/// switched. They do not change the extraction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AlarmParams {
    /// A wall segment nearer the sonar than this, at any bearing (m).
    pub near_m: f64,
    /// Revolutions (or sweeps) without a wall in the target sector before "target lost".
    pub lost_revolutions: u32,
}

impl Default for AlarmParams {
    fn default() -> Self {
        Self {
            near_m: 0.5,
            lost_revolutions: 2,
        }
    }
}

/// Where the vehicle's motion comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MotionChoice {
    /// The navigation's positions when pings carry them, else the sweep's estimate.
    Auto,
    /// The sweep's estimate; positions from a navigation source are ignored.
    Sweep,
    /// The navigation's positions only; without them the vehicle stands still (the default
    /// until a seek in the console rebuilds the sweep's estimate as continuous play has it).
    #[default]
    Nav,
    /// The vehicle stands still, as the paper assumes; positions are ignored.
    None,
}

impl MotionChoice {
    /// Its name, as in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            MotionChoice::Auto => "auto",
            MotionChoice::Sweep => "sweep",
            MotionChoice::Nav => "nav",
            MotionChoice::None => "none",
        }
    }

    /// The pings' own positions are used.
    pub fn uses_nav(self) -> bool {
        matches!(self, MotionChoice::Auto | MotionChoice::Nav)
    }

    /// The sweep may be the source (when pings carry no position, for `auto`).
    pub fn uses_sweep(self) -> bool {
        matches!(self, MotionChoice::Auto | MotionChoice::Sweep)
    }
}

/// The vehicle's motion (the engine's motion module): positions from navigation, or the velocity
/// estimated from how the echoes of two revolutions sit on the walls, or none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionParams {
    /// Where the motion comes from: auto (navigation when pings carry positions, else the
    /// sweep), sweep, nav or none.
    pub source: MotionChoice,
    /// Revolutions of echoes the estimate looks back over (two see every wall twice).
    pub window_revs: f64,
    /// The fastest the vehicle may go (m/s); no estimate exceeds it.
    pub max_speed_mps: f64,
    /// σ of the still prior (m/s): how far the walls must pull the estimate from zero.
    pub prior_sigma_mps: f64,
    /// An axis whose velocity σ is above this is reported unobservable (and taken still).
    pub observable_sigma_mps: f64,
    /// Farthest an echo may lie from its wall and still count (m).
    pub gate_m: f64,
}

impl Default for MotionParams {
    fn default() -> Self {
        Self {
            source: MotionChoice::Nav,
            window_revs: 2.0,
            max_speed_mps: 2.0,
            prior_sigma_mps: 0.3,
            observable_sigma_mps: 0.05,
            gate_m: 0.3,
        }
    }
}

/// The whole pipeline's configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Algorithm 1.
    pub filter: FilterParams,
    /// Scan buffer.
    pub buffer: BufferParams,
    /// Window fits.
    pub fit: FitParams,
    /// Outlier rejection.
    pub outlier: OutlierParams,
    /// Subtractive clustering.
    pub cluster: ClusterParams,
    /// Cluster refits.
    pub refit: RefitParams,
    /// Merging walls that are one line.
    pub merge: MergeParams,
    /// Wall ids.
    pub track: TrackParams,
    /// Target selection.
    pub target: TargetParams,
    /// Alarms.
    pub alarms: AlarmParams,
    /// Motion from the sweep.
    pub motion: MotionParams,
}

/// Why a parameter set cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamsError(pub String);

impl std::fmt::Display for ParamsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ParamsError {}

/// The largest parameter file read (bytes): a whole set is under 4 kB; 700 000 unknown keys
/// once took 326 MB to parse.
pub const MAX_TOML_BYTES: usize = 1 << 20;

impl Params {
    /// The paper's values taken literally: every number the paper states, and this crate's
    /// defaults where the paper states none (window size and outlier limits). Windows are the
    /// paper's "consecutive readings": a count, no angular width; no ringing rule, no merging, no
    /// motion (the vehicle stands still, as the paper assumes).
    pub fn paper() -> Self {
        let mut p = Self::default();
        p.filter.pick = WallPick::Paper;
        p.filter.skip_ringing = false;
        p.fit.window_deg = 0.0;
        p.refit.trim_m = None;
        p.cluster.method = ClusterMethod::Growing;
        p.merge.enabled = false;
        p.motion.source = MotionChoice::None;
        p.cluster.min_potential = 0.0;
        p.refit.min_span_deg = 0.0;
        p.refit.bearing_sigma_deg = None;
        p.refit.min_length_m = 0.0;
        p
    }

    /// Parses a TOML document; missing keys take their defaults, unknown keys are an error.
    pub fn from_toml(text: &str) -> Result<Self, ParamsError> {
        if text.len() > MAX_TOML_BYTES {
            return Err(ParamsError(format!(
                "a parameter file of {} bytes: at most {MAX_TOML_BYTES} are read (a whole set \
                 is under 4 kB)",
                text.len()
            )));
        }
        let p: Params = toml::from_str(text).map_err(|e| ParamsError(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// Refuses NaN and infinities with the key's name: the range checks work on a JSON view
    /// of the set, where a NaN reads as an unset optional key (or "must be set").
    pub fn check_finite(&self) -> Result<(), ParamsError> {
        let tree = toml::Value::try_from(self).map_err(|e| ParamsError(e.to_string()))?;
        let Some(sections) = tree.as_table() else {
            return Ok(());
        };
        for (section, keys) in sections {
            for (key, v) in keys.as_table().into_iter().flatten() {
                if let Some(x) = v.as_float()
                    && !x.is_finite()
                {
                    return Err(ParamsError(format!(
                        "{section}.{key}: must be a finite number, not {x}"
                    )));
                }
            }
        }
        Ok(())
    }

    /// Renders as TOML, for saving what the operator tuned.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_infinities_are_refused_by_their_key() {
        for (text, key) in [
            ("[refit]\ntrim_m = nan\n", "refit.trim_m"),
            ("[filter]\nmax_range_m = inf\n", "filter.max_range_m"),
            ("[buffer]\nmax_age_s = -inf\n", "buffer.max_age_s"),
            (
                "[outlier]\nmax_error_share = nan\n",
                "outlier.max_error_share",
            ),
            ("[cluster]\nrho_scale_m = nan\n", "cluster.rho_scale_m"),
            ("[filter]\nmin_range_m = nan\n", "filter.min_range_m"),
        ] {
            let e = Params::from_toml(text).expect_err(key);
            assert!(e.0.starts_with(key) && e.0.contains("finite"), "{key}: {e}");
        }
        let big = format!("# {}\n", "x".repeat(MAX_TOML_BYTES));
        assert!(
            Params::from_toml(&big)
                .expect_err("too big")
                .0
                .contains("at most")
        );
    }

    #[test]
    fn paper_preset_has_the_papers_numbers() {
        let p = Params::paper();
        assert_eq!(p.filter.threshold, 50);
        assert_eq!(p.filter.initial_max, 55);
        assert_eq!(p.filter.run_length, 3);
        assert_eq!(p.filter.threshold_margin, 5);
        assert_eq!(p.filter.min_range_m, 0.3);
        assert_eq!(p.filter.pick, WallPick::Paper);
        assert_eq!(p.cluster.start_radius, 0.05);
        assert_eq!(p.cluster.radius_growth, 1.5);
        assert_eq!(p.cluster.stop_ratio, 0.25);
        assert_eq!(p.cluster.method, ClusterMethod::Growing);
        assert_eq!(p.refit.trim_m, None);
        assert!(!p.filter.skip_ringing && !p.merge.enabled);
        assert_eq!(p.fit.window_deg, 0.0, "windows of consecutive readings");
        assert_eq!(p.target.switch_margin_m, 0.0);
        assert_eq!(
            (p.target.sector_min_deg, p.target.sector_max_deg),
            (0.0, 90.0)
        );
    }

    #[test]
    fn toml_round_trip_and_partial_files() {
        let mut p = Params::default();
        p.fit.method = FitMethod::Xy;
        p.filter.max_range_m = Some(12.5);
        let back = Params::from_toml(&p.to_toml()).expect("round trip");
        assert_eq!(back, p);
        let partial = Params::from_toml("[fit]\nwindow_points = 9\n").expect("partial");
        assert_eq!(partial.fit.window_points, 9);
        // Files written before windows were angular still load.
        let old = Params::from_toml("[buffer]\nslot_deg = 0.9\n").expect("alias");
        assert_eq!(old.buffer.step_deg, Some(0.9));
        assert_eq!(partial.filter, FilterParams::default());
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = Params::from_toml("[fit]\nwindow_points = 9\nmin_points = 12\n").unwrap_err();
        assert!(e.0.starts_with("fit.min_points"), "{e}");
        let e = Params::from_toml("[fit]\nwindoww = 9\n").unwrap_err();
        assert!(e.0.contains("windoww"), "{e}");
    }
}
