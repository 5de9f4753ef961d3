//! Click-to-explain: what the engine did with one wall point, stage by stage, with the numbers
//! that decided. Algorithm 1 found it (bin, range, intensity); a window centred on it was fitted
//! (its points, its line, its errors); eq. 2 accepted or rejected that window (which rule, the
//! value against its limit); clustering put the window's line in a cluster or in none (the
//! cluster's size and potential); the refit made it part of a wall or of none. This is how an
//! engineer in the pool learns which slider to move.

use crate::engine::outlier::RejectReason;
use crate::engine::{Params, Snapshot};

/// The window centred on the point.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowStory {
    /// Index of the fit in the snapshot's fits.
    pub fit: usize,
    /// Indices (into the snapshot's wall points) of the points it was fitted to.
    pub points: Vec<usize>,
    /// Eq. 2's verdict: `None` accepted, else why it was dropped.
    pub rejected: Option<RejectReason>,
}

/// What the engine did with one wall point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointStory {
    /// Index of the point in the snapshot's wall points.
    pub point: usize,
    /// The window centred on it, if one was fitted.
    pub window: Option<WindowStory>,
    /// The cluster its window's line joined (index into the snapshot's clusters).
    pub cluster: Option<usize>,
    /// Indices (into the snapshot's walls) of the walls it is a point of.
    pub walls: Vec<usize>,
    /// The story in words, one line per stage.
    pub lines: Vec<String>,
}

/// The wall point of ping `ping` in `snap`, if it has one.
pub fn point_of_ping(snap: &Snapshot, ping: u64) -> Option<usize> {
    snap.points.iter().position(|p| p.ping == ping)
}

/// What the engine did with wall point `i` of `snap`, extracted with `p`.
pub fn explain_point(snap: &Snapshot, p: &Params, i: usize) -> Option<PointStory> {
    let pt = snap.points.get(i)?;
    let n = snap.points.len();
    let mut lines = vec![format!(
        "1 · Algorithm 1: ping {} at {:.1}°, wall bin {} ({:.2} m), intensity {}",
        pt.ping + 1,
        pt.bearing_deg,
        pt.bin,
        pt.range_m,
        pt.intensity
    )];
    let fit_index = snap.fits.iter().position(|f| f.center == pt.entry);
    let window = fit_index.map(|k| {
        let f = &snap.fits[k];
        WindowStory {
            fit: k,
            points: f.positions(i, n).collect(),
            rejected: f.rejected,
        }
    });
    let Some(w) = &window else {
        lines.push(
            "3 · window fit: no window is centred on this point (fewer neighbours than \
             fit.min_points within the window width, or a gap beside it)"
                .into(),
        );
        lines.push(walls_line(snap, i, &[]));
        return Some(PointStory {
            point: i,
            window,
            cluster: None,
            walls: walls_of(snap, i),
            lines,
        });
    };
    let f = &snap.fits[w.fit];
    let seen = snap.line_seen(&f.line);
    lines.push(format!(
        "3 · window fit: {} points from {:.1}° to {:.1}°; line ρ {:.2} m, α {:.1}°",
        f.len(),
        f.from_deg,
        f.to_deg,
        seen.rho_m,
        seen.alpha_deg
    ));
    lines.push(verdict_line(snap, f.rejected, f.mse_m2, f.max_error_m, p));
    let cluster = snap.fit_cluster.get(w.fit).copied().flatten();
    lines.push(match (f.rejected, cluster) {
        (Some(_), _) => "5 · clustering: not clustered (its window was rejected)".into(),
        (None, None) => format!(
            "5 · clustering: no cluster took its line ({} clusters; cluster.* sets their \
             radius and how many)",
            snap.clusters.len()
        ),
        (None, Some(c)) => {
            let cl = &snap.clusters[c];
            let centre = snap.line_seen(&cl.center_line);
            format!(
                "5 · clustering: joined cluster {c}: {} window lines, centre ρ {:.2} m, α \
                 {:.1}°, potential {:.2}",
                cl.members.len(),
                centre.rho_m,
                centre.alpha_deg,
                cl.potential
            )
        }
    });
    lines.push(walls_line(
        snap,
        i,
        &cluster.into_iter().collect::<Vec<_>>(),
    ));
    Some(PointStory {
        point: i,
        window,
        cluster,
        walls: walls_of(snap, i),
        lines,
    })
}

/// Eq. 2's verdict on a window, the deciding value against its limit.
fn verdict_line(
    snap: &Snapshot,
    rejected: Option<RejectReason>,
    mse: f64,
    max_err: f64,
    p: &Params,
) -> String {
    let o = &p.outlier;
    let ping_of = |entry: usize| {
        snap.points.iter().find(|q| q.entry == entry).map_or_else(
            || "a point".to_string(),
            |q| format!("the point of ping {}", q.ping + 1),
        )
    };
    match rejected {
        None => format!(
            "4 · eq. 2: accepted: largest error {max_err:.3} m ≤ {:.3} m \
             (outlier.max_point_error_m), mean squared error {mse:.5} m² ≤ {:.5} m² \
             (outlier.max_mse_m2)",
            o.max_point_error_m, o.max_mse_m2
        ),
        Some(RejectReason::PointError { entry, error_m }) => format!(
            "4 · eq. 2: rejected: {} lies {error_m:.3} m from where eq. 2 predicts it, over \
             {:.3} m (outlier.max_point_error_m)",
            ping_of(entry),
            o.max_point_error_m
        ),
        Some(RejectReason::MeanSquaredError { mse_m2 }) => format!(
            "4 · eq. 2: rejected: mean squared error {mse_m2:.5} m², over {:.5} m² \
             (outlier.max_mse_m2)",
            o.max_mse_m2
        ),
        Some(RejectReason::Grazing {
            entry,
            incidence_deg,
        }) => format!(
            "4 · eq. 2: rejected: the beam of {} meets the line at {incidence_deg:.1}° from \
             its normal, over {:.1}° (outlier.max_incidence_deg): too oblique to predict",
            ping_of(entry),
            o.max_incidence_deg
        ),
        Some(RejectReason::ErrorShare { entry, share }) => format!(
            "4 · eq. 2: rejected: {} carries {:.0} % of the squared error, over {:.0} % \
             (outlier.max_error_share)",
            ping_of(entry),
            share * 100.0,
            o.max_error_share.unwrap_or(1.0) * 100.0
        ),
    }
}

/// The walls point `i` is a point of.
fn walls_of(snap: &Snapshot, i: usize) -> Vec<usize> {
    snap.walls
        .iter()
        .enumerate()
        .filter(|(_, w)| w.members.contains(&i))
        .map(|(k, _)| k)
        .collect()
}

/// The refit's line: the wall the point became, or why it is in none.
fn walls_line(snap: &Snapshot, i: usize, clusters: &[usize]) -> String {
    let walls = walls_of(snap, i);
    if walls.is_empty() {
        let from_cluster = snap.walls.iter().find(|w| clusters.contains(&w.cluster));
        return match from_cluster {
            Some(w) => format!(
                "6 · refit: wall {} came from its cluster, but this point lies off its line \
                 (the refit keeps the points near the cluster's line)",
                w.id
            ),
            None if clusters.is_empty() => "6 · refit: in no wall".into(),
            None => "6 · refit: its cluster made no wall (too few points, or shorter than \
                     refit.min_length_m)"
                .into(),
        };
    }
    walls
        .iter()
        .map(|&k| {
            let w = &snap.walls[k];
            format!(
                "6 · refit: wall {}: {} points in {} segment{}, ρ {:.2} m, α {:.1}°, rms {:.3} m",
                w.id,
                w.points,
                w.segments.len(),
                if w.segments.len() == 1 { "" } else { "s" },
                w.line.rho_m,
                w.line.alpha_deg,
                w.rms_m
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}
