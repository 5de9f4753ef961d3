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

/// Parameters drawn key by key from `seed`; a draw the rules between keys refuse is skipped.
pub fn params(seed: u64) -> Params {
    let mut s = seed | 1;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut p = Params::default();
    for m in PARAMS {
        if let Ok(next) = set(&p, m.key, draw(&m.kind, &mut r)) {
            p = next;
        }
    }
    p
}
