//! What the console says of the vehicle's navigation: the status bar's line and the track drawn
//! on the sweep.

use super::Session;

/// Most points of the vehicle trail drawn on the sweep.
pub const TRAIL_POINTS: usize = 400;

impl Session {
    /// The tunnel's map and how far it is built (0–1): live, what the dive has shown so far; a
    /// recording, the whole-recording pass's (the pass runs in the background). `None` before
    /// a pass has started.
    pub fn tunnel_map(&self) -> Option<(&crate::report::tunnel_map::TunnelMap, f64)> {
        if let Some(f) = self.follower() {
            return Some((f.map(), 1.0));
        }
        self.history_pass.as_ref().map(|h| (h.map(), h.progress()))
    }

    /// The vehicle's navigation as the status bar says it: a live DVL's line; else, when the
    /// dive has positions, the fixes held and where the vehicle is at the ping shown (with a
    /// warning when that ping's position is older than the fixes allow). `None` without
    /// navigation.
    pub fn nav_status(&self) -> Option<(String, bool)> {
        let tl = &self.playback.timeline;
        // Fixes the pairing doubted: the position may be wrong, and the operator is told why.
        let refused = tl
            .nav_refusals()
            .describe()
            .map(|r| format!(" · nav: {r}"))
            .unwrap_or_default();
        if let Some(d) = self.follower().and_then(super::LiveFollower::dvl_status) {
            let now = crate::source::live::now_s();
            let stale = d
                .last_nav_s
                .is_none_or(|t| now - t > crate::source::nav_track::STALE_AFTER_S);
            return Some((format!("{}{refused}", d.describe(now)), stale));
        }
        if tl.navs.is_empty() {
            return None;
        }
        let shown = self.snapshot();
        let at = shown
            .position_ne
            .map(|p| format!(" · vehicle at {:.2} N, {:.2} E", p[0], p[1]))
            .unwrap_or_default();
        // Fixes are in recorded order: time order but for damaged input.
        let newest_fix = tl
            .navs
            .partition_point(|n| n.time_s <= shown.time_s)
            .checked_sub(1)
            .map(|k| shown.time_s - tl.navs[k].time_s);
        let stale = newest_fix.is_none_or(|a| a > crate::source::nav_track::STALE_AFTER_S);
        let age = match newest_fix {
            Some(a) if stale => format!(" · STALE: last fix {a:.1} s before this ping"),
            Some(_) => String::new(),
            None => " · no fix before this ping".into(),
        };
        Some((
            format!("navigation: {} fixes{at}{age}{refused}", tl.navs.len()),
            stale,
        ))
    }

    /// The vehicle's track over the last `seconds` up to the ping shown, as seen from where it
    /// is now (north, east; m), oldest first and at most [`TRAIL_POINTS`] of it; empty without
    /// navigation.
    pub fn trail(&self, seconds: f64) -> Vec<[f64; 2]> {
        let tl = &self.playback.timeline;
        let Some(i) = self.index() else {
            return Vec::new();
        };
        let Some(Some(now)) = tl.position_at.get(i) else {
            return Vec::new();
        };
        let t_now = tl.pings.get(i).map_or(0.0, |p| p.time_s);
        let first = (0..=i)
            .rev()
            .take_while(|&k| tl.pings.get(k).is_some_and(|p| t_now - p.time_s <= seconds))
            .last()
            .unwrap_or(i);
        let step = ((i - first) / TRAIL_POINTS).max(1);
        (first..=i)
            .step_by(step)
            .filter_map(|k| tl.position_at.get(k).copied().flatten())
            .map(|p| [p[0] - now[0], p[1] - now[1]])
            .collect()
    }
}
