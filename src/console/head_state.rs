//! What the sonar panel shows of a live head: the settings it starts from (the head's own, as
//! its pings report them, until the operator changes one) and the settings asked of it that it
//! has not taken. A head can ignore a command (a Micron in a mode that keeps its own settings, a
//! Ping360 firmware that clamps a value, a link that lost the command); the panel must not show
//! the setting asked for as if it were in force.

use crate::source::live::ScanConfig;
use crate::source::{DeviceMeta, WireProtocol};

/// Pings after a command before a setting the head still does not report counts as not taken
/// (a Micron takes a new setting at its next scan line; a Ping360 at its next transmission).
pub const SETTLE_PINGS: usize = 12;

/// One setting asked of the head that its pings do not report.
#[derive(Debug, Clone, PartialEq)]
pub struct Untaken {
    /// The setting, as the panel labels it.
    pub setting: &'static str,
    /// What was asked, as the panel shows it.
    pub asked: String,
    /// What the head reports.
    pub reported: String,
}

/// The panel's view of the head.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadState {
    /// The settings the controls show: what was asked once something was sent, else the head's
    /// own where it reports them.
    pub shown: ScanConfig,
    /// Settings sent that the head has not taken after [`SETTLE_PINGS`] pings.
    pub untaken: Vec<Untaken>,
    /// A command was sent and fewer than [`SETTLE_PINGS`] pings have come since.
    pub waiting: bool,
}

/// Ranges offered (m), as a sonar's range selector lists them.
pub const RANGES_M: &[f64] = &[
    1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 75.0,
];

/// A range a head reports (bins × bin length: 10.169 m for a 10 m setting) as the setting it
/// is: the offered range within 3 % of it, else to the decimetre.
pub fn range_setting_text(r: f64) -> String {
    match RANGES_M.iter().find(|&&s| (r - s).abs() <= 0.03 * s) {
        Some(&s) => range_text(s),
        None => range_text((r * 10.0).round() / 10.0),
    }
}

/// A range as the head's settings are: to the centimetre, without trailing zeros ("10 m",
/// "7.5 m", "10.17 m").
pub fn range_text(r: f64) -> String {
    let s = format!("{r:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s} m")
}

/// The head's state from the scan asked (`asked`, `sent`), the head's newest report and the
/// pings that came since the last command.
pub fn head_state(
    protocol: WireProtocol,
    asked: &ScanConfig,
    sent: bool,
    head: Option<&DeviceMeta>,
    pings_since_sent: usize,
) -> HeadState {
    let mut shown = *asked;
    if !sent && let Some(d) = head {
        if let Some(r) = d.range_m {
            shown.range_m = r;
        }
        if let Some(g) = d.gain {
            shown.gain = g.round().clamp(0.0, 255.0) as u8;
        }
        if let Some(s) = d.step_deg {
            shown.step_deg = s;
        }
        shown.sector_deg = d.sector_deg;
    }
    let waiting = sent && pings_since_sent < SETTLE_PINGS;
    let untaken = match head {
        Some(d) if sent && !waiting => untaken(protocol, asked, d),
        _ => Vec::new(),
    };
    HeadState {
        shown,
        untaken,
        waiting,
    }
}

/// The settings in `asked` that `d` reports otherwise (what a head does not report is not
/// judged).
fn untaken(protocol: WireProtocol, asked: &ScanConfig, d: &DeviceMeta) -> Vec<Untaken> {
    let mut out = Vec::new();
    // A head reports its range as bins × bin length: within 3 % (or 0.25 m) is the range asked.
    if let Some(r) = d.range_m
        && (r - asked.range_m).abs() > (0.03 * asked.range_m).max(0.25)
    {
        out.push(Untaken {
            setting: "range",
            asked: range_text(asked.range_m),
            reported: range_text(r),
        });
    }
    // A Ping360 takes gain 0–2: a larger value asked is its high gain, and is taken as 2.
    // Its three settings are judged exactly; a Micron's 0–255 within one.
    let gain = asked.device_gain(protocol);
    let slack = if protocol == WireProtocol::Ping360 {
        0.5
    } else {
        1.0
    };
    if let Some(g) = d.gain
        && (g - f64::from(gain)).abs() > slack
    {
        out.push(Untaken {
            setting: "gain",
            asked: gain.to_string(),
            reported: format!("{g:.0}"),
        });
    }
    if let Some(s) = d.step_deg
        && (s - asked.step_deg).abs() > 0.01
    {
        out.push(Untaken {
            setting: "step",
            asked: format!("{:.3}°", asked.step_deg),
            reported: format!("{s:.3}°"),
        });
    }
    let sector = |s: Option<(f64, f64)>| match s {
        Some((l, r)) => format!("{l:.0}°…{r:.0}°"),
        None => "full circle".into(),
    };
    let same_sector = match (asked.sector_deg, d.sector_deg) {
        (None, None) => true,
        (Some(a), Some(b)) => (a.0 - b.0).abs() <= 1.0 && (a.1 - b.1).abs() <= 1.0,
        _ => false,
    };
    // A head that reports no sector at all says nothing of it (a Ping360 has no sector field).
    if !same_sector && (d.sector_deg.is_some() || protocol == WireProtocol::Tritech) {
        out.push(Untaken {
            setting: "sector",
            asked: sector(asked.sector_deg),
            reported: sector(d.sector_deg),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn head(range: f64, gain: f64, step: f64) -> DeviceMeta {
        DeviceMeta {
            range_m: Some(range),
            gain: Some(gain),
            step_deg: Some(step),
            ..DeviceMeta::default()
        }
    }

    #[test]
    fn before_any_command_the_controls_show_the_head_s_own_settings() {
        let d = head(12.0, 58.0, 1.8);
        let s = head_state(
            WireProtocol::Tritech,
            &ScanConfig::default(),
            false,
            Some(&d),
            0,
        );
        assert_eq!(
            (s.shown.range_m, s.shown.gain, s.shown.step_deg),
            (12.0, 58, 1.8)
        );
        assert!(s.untaken.is_empty() && !s.waiting);
    }

    #[test]
    fn a_setting_the_head_has_not_taken_is_named_once_it_had_time_to() {
        let asked = ScanConfig {
            range_m: 10.0,
            gain: 58,
            step_deg: 0.9,
            ..ScanConfig::default()
        };
        let d = head(12.0, 58.0, 1.8);
        let early = head_state(WireProtocol::Tritech, &asked, true, Some(&d), 3);
        assert!(early.waiting && early.untaken.is_empty());
        let late = head_state(WireProtocol::Tritech, &asked, true, Some(&d), SETTLE_PINGS);
        let names: Vec<&str> = late.untaken.iter().map(|u| u.setting).collect();
        assert_eq!(names, ["range", "step"]);
        assert_eq!(late.untaken[0].asked, "10 m");
        assert_eq!(late.untaken[0].reported, "12 m");
        // Taken: the head reports bins × bin length, a little off the round value.
        let taken = head(10.169, 58.0, 0.9);
        let s = head_state(WireProtocol::Tritech, &asked, true, Some(&taken), 40);
        assert!(s.untaken.is_empty(), "{:?}", s.untaken);
        assert_eq!(range_text(10.169), "10.17 m");
        assert_eq!(range_text(7.5), "7.5 m");
        assert_eq!(range_setting_text(10.169), "10 m");
        assert_eq!(range_setting_text(50.689), "50 m");
        assert_eq!(range_setting_text(12.34), "12.3 m");
    }

    #[test]
    fn a_ping360_s_gain_is_judged_in_its_own_three_settings() {
        // Asked 60 (a Micron's kind of value): the head takes it as its high gain, 2.
        let asked = ScanConfig {
            range_m: 12.0,
            gain: 60,
            step_deg: 1.8,
            ..ScanConfig::default()
        };
        let high = head(12.0, 2.0, 1.8);
        let s = head_state(WireProtocol::Ping360, &asked, true, Some(&high), 40);
        assert!(s.untaken.is_empty(), "{:?}", s.untaken);
        // Asked normal (1), reporting low (0): not taken.
        let normal = ScanConfig { gain: 1, ..asked };
        let low = head(12.0, 0.0, 1.8);
        let s = head_state(WireProtocol::Ping360, &normal, true, Some(&low), 40);
        let names: Vec<&str> = s.untaken.iter().map(|u| u.setting).collect();
        assert_eq!(names, ["gain"]);
        assert_eq!(
            (s.untaken[0].asked.as_str(), s.untaken[0].reported.as_str()),
            ("1", "0")
        );
    }
}
