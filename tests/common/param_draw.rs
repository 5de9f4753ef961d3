//! Whole parameter sets drawn from the parameter table: every key from its bounds (just inside
//! open ones) or anywhere on its slider, so that budget tests cover combinations.

use serde_json::Value;
use sonarwall::engine::Params;
use sonarwall::engine::param_table::{Kind, PARAMS, set};

/// A value for one parameter: its bounds (just inside open ones), or anywhere on its slider.
fn draw(kind: &Kind, r: &mut impl FnMut() -> f64) -> Value {
    let pick = r();
    match *kind {
        Kind::Int { lo, hi, ui } => {
            let x = if pick < 0.25 {
                lo
            } else if pick < 0.5 {
                hi
            } else {
                ui.0 + ((ui.1 - ui.0) as f64 * r()).round() as i64
            };
            Value::from(x)
        }
        Kind::Real {
            lo,
            lo_open,
            hi,
            hi_open,
            ui,
            optional,
            ..
        } => {
            if optional.is_some() && pick < 0.2 {
                return Value::Null;
            }
            let near = |b: f64, open: bool, toward: f64| {
                if open { b + (toward - b) * 1e-6 } else { b }
            };
            let x = if pick < 0.4 && lo.is_finite() {
                near(lo, lo_open, ui.1.max(lo + 1.0))
            } else if pick < 0.6 && hi.is_finite() {
                near(hi, hi_open, ui.0)
            } else if pick < 0.6 {
                1e6
            } else {
                ui.0 + (ui.1 - ui.0) * r()
            };
            Value::from(x)
        }
        Kind::Bool => Value::from(pick < 0.5),
        Kind::Choice(names) => {
            Value::from(names[((names.len() as f64 * pick) as usize).min(names.len() - 1)])
        }
    }
}

/// Uniform numbers in [0, 1) from `seed` (xorshift).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Parameters drawn key by key from `seed`; a draw the rules between keys refuse is skipped.
pub fn params(seed: u64) -> Params {
    let mut r = uniform(seed);
    let mut p = Params::default();
    for m in PARAMS {
        if let Ok(next) = set(&p, m.key, draw(&m.kind, &mut r)) {
            p = next;
        }
    }
    p
}

/// A value for one parameter from its whole accepted range, not only its slider: a real on a
/// log scale across every decade the range allows (1e-300 to 1e300 for an unbounded one), its
/// exact bounds, or anywhere on its slider; a whole number anywhere in `lo..=hi` on a log
/// scale, or a bound.
fn draw_full(kind: &Kind, r: &mut impl FnMut() -> f64) -> Value {
    let pick = r();
    match *kind {
        Kind::Int { lo, hi, ui } => {
            let x = if pick < 0.2 {
                lo
            } else if pick < 0.3 {
                hi
            } else if pick < 0.6 {
                ui.0 + ((ui.1 - ui.0) as f64 * r()).round() as i64
            } else {
                let span = (hi - lo + 1) as f64;
                lo + (span.powf(r()) - 1.0).floor() as i64
            };
            Value::from(x.clamp(lo, hi))
        }
        Kind::Real {
            lo,
            lo_open,
            hi,
            hi_open,
            ui,
            optional,
            ..
        } => {
            if optional.is_some() && pick < 0.15 {
                return Value::Null;
            }
            let inside = |x: f64| {
                let above = if lo_open { x > lo } else { x >= lo };
                let below = if hi_open { x < hi } else { x <= hi };
                x.is_finite() && above && below
            };
            let x = if pick < 0.3 {
                // Every decade the range allows, either sign where it allows one.
                let (a, b) = (lo.max(-1e300), hi.min(1e300));
                let magnitude = 10f64.powf(-300.0 + 600.0 * r());
                let candidates = [magnitude, -magnitude, a + magnitude, b - magnitude];
                candidates[(r() * 4.0) as usize % 4]
            } else if pick < 0.45 {
                if lo_open {
                    lo + f64::MIN_POSITIVE.max(lo.abs() * 1e-15)
                } else {
                    lo
                }
            } else if pick < 0.55 {
                if hi.is_finite() {
                    if hi_open { hi - hi.abs() * 1e-15 } else { hi }
                } else {
                    1e300
                }
            } else {
                ui.0 + (ui.1 - ui.0) * r()
            };
            if inside(x) {
                Value::from(x)
            } else {
                Value::from(ui.0 + (ui.1 - ui.0) * r())
            }
        }
        // On or off, one of the names: their whole range is what the slider offers.
        Kind::Bool | Kind::Choice(_) => draw(kind, r),
    }
}

/// Parameters drawn key by key from `seed` over every key's whole accepted range
/// ([`draw_full`]); a draw the rules between keys refuse is skipped. Every set is one the
/// parameter table accepts.
pub fn params_full_range(seed: u64) -> Params {
    let mut r = uniform(seed);
    let mut p = Params::default();
    for m in PARAMS {
        // About a third of the keys at a time, so most sets still find walls for the later
        // stages to work on, and the extremes meet every stage.
        if r() < 0.35
            && let Ok(next) = set(&p, m.key, draw_full(&m.kind, &mut r))
        {
            p = next;
        }
    }
    p
}
