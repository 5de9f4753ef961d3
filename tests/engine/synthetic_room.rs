//! Ground truth: a rectangular room rendered ping by ping (written here, independent of the
//! crate's simulator) while the vehicle turns; the engine must recover every wall and the target.

use sonarwall::engine::params::{ClusterMethod, FitMethod, WallPick};
use sonarwall::engine::{Engine, Params, PingIn, Snapshot};
use sonarwall::geom::bearing_diff;

/// True walls in the global frame as (ρ, α): north 4 m, east 5 m, south 3 m, west 2.5 m.
const WALLS: [(f64, f64); 4] = [(4.0, 0.0), (5.0, 90.0), (3.0, 180.0), (2.5, 270.0)];
const BIN: f64 = 0.02;
const BINS: usize = 500;

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        (0..12).map(|_| self.next()).sum::<f64>() - 6.0
    }
}

/// Nearest wall along a beam: (range, incidence in degrees).
fn ray(bearing_deg: f64) -> Option<(f64, f64)> {
    WALLS
        .iter()
        .filter_map(|&(rho, alpha)| {
            let c = (bearing_deg - alpha).to_radians().cos();
            (c > 1e-6).then(|| (rho / c, c.acos().to_degrees()))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// One profile: near-field ringing, background speckle, the wall echo (weaker at oblique
/// incidence, with range jitter), a multipath ghost behind it and, on some beams, a rock.
fn profile(bearing_deg: f64, rng: &mut Lcg) -> Vec<u8> {
    let mut v: Vec<f64> = (0..BINS).map(|_| 15.0 + 25.0 * rng.next()).collect();
    for (b, x) in v.iter_mut().enumerate().take(12) {
        *x = 230.0 - 15.0 * b as f64;
    }
    let echo = |v: &mut Vec<f64>, range: f64, amp: f64, width: f64| {
        let c = range / BIN;
        for (b, x) in v.iter_mut().enumerate() {
            let d = (b as f64 - c) / width;
            if d.abs() < 4.0 {
                *x += amp * (-0.5 * d * d).exp();
            }
        }
    };
    if let Some((r, inc)) = ray(bearing_deg) {
        let amp = 200.0 * inc.to_radians().cos().powf(0.7) * (0.8 + 0.2 * rng.next());
        let r = r + 0.015 * rng.gauss();
        echo(&mut v, r, amp, 1.6);
        echo(&mut v, r * 1.35, amp * 0.45, 2.0);
    }
    // A rock 1.2 m out on bearings 200–204°: a short bright return before the west wall.
    if (200.0..204.0).contains(&bearing_deg) {
        echo(&mut v, 1.2, 240.0, 1.2);
    }
    v.into_iter().map(|x| x.clamp(0.0, 255.0) as u8).collect()
}

/// Runs 1.5 revolutions of 200 steps at 10 pings/s while the heading turns from 30° at 4°/s.
fn run(params: Params) -> (Snapshot, f64) {
    let mut engine = Engine::new(params).expect("params");
    let mut rng = Lcg(7);
    let mut heading = 0.0;
    for i in 0..300 {
        let t = i as f64 * 0.1;
        heading = 30.0 + 4.0 * t;
        let head = (i % 200) as f64 * 1.8;
        let prof = profile(heading + head, &mut rng);
        engine
            .push(&PingIn {
                time_s: t,
                head_angle_deg: head,
                heading_deg: heading,
                bin_length_m: BIN,
                intensities: &prof,
                step_deg: Some(1.8),
                position_ne: None,
            })
            .expect("finite ping");
    }
    (engine.snapshot().clone(), heading)
}

fn describe(s: &Snapshot) -> String {
    s.walls
        .iter()
        .map(|w| {
            format!(
                "({:.3} m, {:.2}°, {} pts, rms {:.3})",
                w.line.rho_m, w.line.alpha_deg, w.points, w.rms_m
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn check(params: Params, label: &str) {
    let (s, _heading) = run(params);
    for &(rho, alpha) in &WALLS {
        let found = s.walls.iter().any(|w| {
            (w.line.rho_m - rho).abs() <= 0.10 && bearing_diff(w.line.alpha_deg, alpha) <= 2.0
        });
        assert!(
            found,
            "{label}: wall ({rho}, {alpha}) not found; walls: {}",
            describe(&s)
        );
    }
    for w in s.walls.iter().filter(|w| w.points >= 12) {
        let real = WALLS.iter().any(|&(r, a)| {
            (w.line.rho_m - r).abs() <= 0.10 && bearing_diff(w.line.alpha_deg, a) <= 2.0
        });
        assert!(
            real,
            "{label}: spurious wall {:?}; walls: {}",
            w.line,
            describe(&s)
        );
    }
    // The vehicle ends heading 149.6°: α_r of the walls is −149.6, −59.6, 30.4, 120.4, so the
    // front-right target is the south wall (3 m, 180°).
    let t = s
        .target
        .unwrap_or_else(|| panic!("{label}: no target; walls {}", describe(&s)));
    assert!(
        (t.rho_m - 3.0).abs() <= 0.10 && bearing_diff(t.alpha_deg, 180.0) <= 2.0,
        "{label}: {t:?}"
    );
    // By hand: the south wall's normal (180°) seen from a heading of 149.6° is 30.4° to the
    // right of the bow.
    assert!(
        (t.alpha_robot_deg - 30.4).abs() <= 2.0,
        "{label}: α_r {:.2}°, the south wall is at +30.4°",
        t.alpha_robot_deg
    );
}

#[test]
fn default_params_recover_the_room() {
    check(Params::default(), "default");
}

#[test]
fn paper_params_recover_the_room() {
    check(Params::paper(), "paper");
}

#[test]
fn every_method_combination_recovers_the_room() {
    for fit in [FitMethod::Polar, FitMethod::Xy] {
        for method in [ClusterMethod::Growing, ClusterMethod::Chiu] {
            for pick in [WallPick::Paper, WallPick::LeadingEdge, WallPick::Peak] {
                let mut p = Params::default();
                p.fit.method = fit;
                p.cluster.method = method;
                p.filter.pick = pick;
                check(p, &format!("{fit:?}/{method:?}/{pick:?}"));
            }
        }
    }
}

#[test]
fn set_params_reextracts_the_same_scan() {
    let (s, _) = run(Params::default());
    let mut p = Params::default();
    p.filter.threshold = 250; // nothing passes: the buffered scan must empty at once
    let mut engine = Engine::new(Params::default()).expect("params");
    let mut rng = Lcg(7);
    for i in 0..300 {
        let t = i as f64 * 0.1;
        let head = (i % 200) as f64 * 1.8;
        let prof = profile(30.0 + 4.0 * t + head, &mut rng);
        let ping = PingIn {
            time_s: t,
            head_angle_deg: head,
            heading_deg: 30.0 + 4.0 * t,
            bin_length_m: BIN,
            intensities: &prof,
            step_deg: Some(1.8),
            position_ne: None,
        };
        engine.push(&ping).expect("ping");
    }
    assert_eq!(engine.snapshot().walls.len(), s.walls.len());
    let blind = engine.set_params(p).expect("valid").clone();
    assert!(blind.points.is_empty() && blind.walls.is_empty() && blind.target.is_none());
    let back = engine.set_params(Params::default()).expect("valid");
    assert_eq!(
        back.walls, s.walls,
        "restoring the parameters restores the walls exactly"
    );
}

/// Mean |Δρ| and |Δα| of the four walls (each matched to its nearest extracted wall).
fn mean_errors(s: &Snapshot) -> (f64, f64) {
    let mut sums = (0.0, 0.0);
    for &(rho, alpha) in &WALLS {
        let w = s
            .walls
            .iter()
            .filter(|w| bearing_diff(w.line.alpha_deg, alpha) < 10.0)
            .min_by(|a, b| {
                (a.line.rho_m - rho)
                    .abs()
                    .total_cmp(&(b.line.rho_m - rho).abs())
            })
            .expect("every wall found");
        sums.0 += (w.line.rho_m - rho).abs() / 4.0;
        sums.1 += bearing_diff(w.line.alpha_deg, alpha) / 4.0;
    }
    sums
}

#[test]
fn defaults_are_more_accurate_than_the_paper_preset() {
    // The only default that departs from the paper is the wall bin (echo peak instead of the
    // third bright bin); ground truth must show it pays.
    let (paper, _) = run(Params::paper());
    let (default, _) = run(Params::default());
    let (pe, de) = (mean_errors(&paper), mean_errors(&default));
    assert!(
        de.0 < pe.0,
        "mean |Δρ|: default {:.4} m vs paper {:.4} m",
        de.0,
        pe.0
    );
    assert!(
        de.1 <= pe.1 + 0.05,
        "mean |Δα|: default {:.3}° vs paper {:.3}°",
        de.1,
        pe.1
    );
}
