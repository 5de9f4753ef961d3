//! `score` and `tune`: a recording's walls against a pool's truth, and the parameters that
//! score best; `simulate --truth` writes a scene's truth in the same format.

use std::path::Path;

use sonarwall::calibration::{
    RevolutionScore, Score, Tolerances, Truth, TuneSpec, score_events, truth_path, tune,
};
use sonarwall::engine::Params;
use sonarwall::source::Event;

use super::Failure;
use super::args::InputArgs;
use super::inputs::{load_params, open_to_extract};

/// Every event of a recording, in memory (a pool session is small; `tune` passes over it many
/// times).
fn load_events(file: &Path, input: &InputArgs) -> Result<Vec<Event>, Failure> {
    let mut rec = open_to_extract(file, input)?;
    let mut out = Vec::new();
    for ev in rec.as_mut() {
        out.push(ev.map_err(|e| Failure::Input(e.to_string()))?);
    }
    Ok(out)
}

/// The truth given, or the one beside the recording.
fn load_truth(file: &Path, truth: Option<&Path>) -> Result<Truth, Failure> {
    let path = truth.map_or_else(|| truth_path(file), Path::to_path_buf);
    if truth.is_none() && !path.exists() {
        return Err(Failure::Usage(format!(
            "no --truth given and no {} beside the recording",
            path.display()
        )));
    }
    Truth::load(&path).map_err(Failure::Input)
}

/// The matching tolerances from the command line, checked.
pub fn tolerances(rho_m: f64, alpha_deg: f64, min_beams: usize) -> Result<Tolerances, Failure> {
    if !(rho_m.is_finite() && rho_m > 0.0 && alpha_deg.is_finite() && alpha_deg > 0.0) {
        return Err(Failure::Usage(format!(
            "--rho-tol {rho_m} --alpha-tol {alpha_deg}: expected positive numbers"
        )));
    }
    Ok(Tolerances {
        rho_m,
        alpha_deg,
        min_beams,
    })
}

/// One row of the table.
fn row(k: usize, r: &RevolutionScore, truth: &Truth) -> String {
    let (dr, da) = r.worst();
    let name = |i: usize| truth.wall_name(i);
    let missed: Vec<String> = r
        .expected
        .iter()
        .filter(|m| m.found.is_none())
        .map(|m| name(m.truth))
        .collect();
    let mut why = Vec::new();
    if !missed.is_empty() {
        why.push(format!("missed {}", missed.join(", ")));
    }
    if !r.false_walls.is_empty() {
        let ids: Vec<String> = r.false_walls.iter().map(u64::to_string).collect();
        why.push(format!("false wall {}", ids.join(", ")));
    }
    if !r.target_ok {
        why.push(format!(
            "target {} (truth {})",
            match r.found_target {
                None => "none".to_string(),
                Some(None) => "on no truth wall".to_string(),
                Some(Some(i)) => name(i),
            },
            r.truth_target.map_or_else(|| "none".to_string(), name)
        ));
    }
    format!(
        "{:>4} {:>9.2} {:>7} {:>8} {:>5} {:>5} {:>6} {:>9.3} {:>9.2}  {}{}",
        k + 1,
        r.time_s,
        r.ping,
        r.expected.len(),
        r.expected.len() - r.missed(),
        r.false_walls.len(),
        if r.target_ok { "right" } else { "WRONG" },
        dr,
        da,
        if r.pass { "pass" } else { "FAIL" },
        if why.is_empty() {
            String::new()
        } else {
            format!("  {}", why.join("; "))
        }
    )
}

/// Prints a score's table and its summary line.
fn print_score(score: &Score, truth: &Truth) {
    println!(
        "{:>4} {:>9} {:>7} {:>8} {:>5} {:>5} {:>6} {:>9} {:>9}  verdict",
        "rev", "time_s", "ping", "expected", "found", "false", "target", "max_dρ_m", "max_dα_°"
    );
    for (k, r) in score.revolutions.iter().enumerate() {
        println!("{}", row(k, r, truth));
    }
    println!("{}", score.summary().line());
}

/// `score`: exit status 0 only when every revolution passes.
pub fn score(
    file: &Path,
    truth: Option<&Path>,
    params: Option<&Path>,
    tol: Tolerances,
    input: &InputArgs,
) -> Result<(), Failure> {
    let truth = load_truth(file, truth)?;
    let params = load_params(params, input.motion)?;
    let events = load_events(file, input)?;
    let score = score_events(&events, &params, &truth, &tol).map_err(Failure::Usage)?;
    print_score(&score, &truth);
    if score.all_pass() {
        Ok(())
    } else {
        let s = score.summary();
        Err(Failure::Input(format!(
            "{}: {} of {} revolutions fail",
            file.display(),
            s.revolutions - s.passed,
            s.revolutions
        )))
    }
}

/// `tune` as the command line gives it.
pub struct TuneCli<'a> {
    /// The recording.
    pub file: &'a Path,
    /// Its truth.
    pub truth: Option<&'a Path>,
    /// The starting parameters.
    pub params: Option<&'a Path>,
    /// `--keys`.
    pub keys: Option<&'a str>,
    /// `--budget` (s).
    pub budget: f64,
    /// `--evals`.
    pub evals: usize,
    /// `--seed`.
    pub seed: u64,
    /// `--holdout`.
    pub holdout: Option<&'a Path>,
    /// `--holdout-truth`.
    pub holdout_truth: Option<&'a Path>,
    /// `--out`.
    pub out: &'a Path,
    /// The tolerances.
    pub tol: super::args::TolArgs,
}

/// `tune`: the command line checked, then [`tune_command`].
pub fn tune_cli(a: TuneCli<'_>, input: &InputArgs) -> Result<(), Failure> {
    let keys = match a.keys {
        Some(k) => sonarwall::calibration::tune::parse_keys(k).map_err(Failure::Usage)?,
        None => sonarwall::calibration::tune::DEFAULT_KEYS.to_vec(),
    };
    if !(a.budget.is_finite() && a.budget > 0.0) || a.evals == 0 {
        return Err(Failure::Usage(
            "--budget and --evals must be positive".into(),
        ));
    }
    let tol = tolerances(a.tol.rho_tol, a.tol.alpha_tol, a.tol.min_beams)?;
    tune_command(
        TuneArgs {
            file: a.file,
            truth: a.truth,
            params: a.params,
            spec: TuneSpec {
                keys,
                evals: a.evals,
                budget_s: a.budget,
                seed: a.seed,
            },
            holdout: a.holdout.map(|h| (h, a.holdout_truth)),
            out: a.out,
            tol,
        },
        input,
    )
}

/// What `tune` is asked.
pub struct TuneArgs<'a> {
    /// The recording.
    pub file: &'a Path,
    /// Its truth (default beside it).
    pub truth: Option<&'a Path>,
    /// The starting parameters (default the defaults).
    pub params: Option<&'a Path>,
    /// The search.
    pub spec: TuneSpec,
    /// A second recording to score the best set on, with its truth.
    pub holdout: Option<(&'a Path, Option<&'a Path>)>,
    /// Where the best set goes.
    pub out: &'a Path,
    /// Matching tolerances.
    pub tol: Tolerances,
}

/// `tune`: searches, writes the best set, compares it with the starting one.
pub fn tune_command(a: TuneArgs<'_>, input: &InputArgs) -> Result<(), Failure> {
    if a.out.exists() {
        return Err(Failure::Usage(format!(
            "{} exists: give another --out (a parameter file is never written over)",
            a.out.display()
        )));
    }
    let truth = load_truth(a.file, a.truth)?;
    let start = load_params(a.params, input.motion)?;
    let events = load_events(a.file, input)?;
    // The holdout is read before the search, so a bad one fails in a second, not after it.
    let holdout = match a.holdout {
        Some((file, truth)) => Some((file, load_truth(file, truth)?, load_events(file, input)?)),
        None => None,
    };
    let mut last_report = std::time::Instant::now();
    let r = tune(&events, &truth, &a.tol, &start, &a.spec, |p| {
        if last_report.elapsed().as_secs_f64() > 2.0 {
            last_report = std::time::Instant::now();
            eprintln!(
                "  {} / {} evaluations · best: {}",
                p.done,
                p.planned,
                p.best_summary.line()
            );
        }
        true
    })
    .map_err(Failure::Usage)?;
    sonarwall::source::user_files::create_new(a.out, r.best.to_toml().as_bytes())
        .map_err(Failure::Input)?;
    println!("start: {}", r.start_score.summary().line());
    println!("best:  {}", r.best_score.summary().line());
    for (k, old, new) in &r.changed {
        println!("  {k}: {old} -> {new}");
    }
    println!(
        "{} evaluations{}; best set written to {}",
        r.evals,
        if r.budget_hit {
            " (the time budget ended the search: the result depends on this machine's speed)"
        } else {
            ""
        },
        a.out.display()
    );
    if let Some((file, ht, hev)) = holdout {
        let with = |p: &Params| score_events(&hev, p, &ht, &a.tol).map_err(Failure::Usage);
        println!("holdout {}:", file.display());
        println!("  start: {}", with(&start)?.summary().line());
        println!("  best:  {}", with(&r.best)?.summary().line());
    }
    Ok(())
}

/// Writes the truth of a simulated scene (`Truth::of_scene`); `revolutions` keeps the
/// simulator's own per-revolution truth beside it.
pub fn write_scene_truth(
    scene: &sonarwall::source::sim::Scene,
    first_ping_s: f64,
    revolutions: &[sonarwall::source::sim::truth::TruthRevolution],
    path: &Path,
) -> Result<(), Failure> {
    let truth = Truth::of_scene(scene, first_ping_s);
    let mut v = serde_json::to_value(&truth).map_err(|e| Failure::Input(e.to_string()))?;
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "revolutions".into(),
            serde_json::to_value(revolutions).map_err(|e| Failure::Input(e.to_string()))?,
        );
    }
    let text = serde_json::to_string_pretty(&v).map_err(|e| Failure::Input(e.to_string()))?;
    sonarwall::source::user_files::replace(path, (text + "\n").as_bytes()).map_err(Failure::Input)
}
