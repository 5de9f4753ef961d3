//! The status bar: source and state, rates, decoder counters, data age, heading and timings.

use egui::{Color32, RichText, Ui};

use crate::console::Session;
use crate::source::live::heading_status::HeadingState;
use crate::source::live::{SourceState, now_s};

/// Frame-time statistics the app keeps (ms).
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameStats {
    /// Latest frame build time.
    pub last_ms: f32,
    /// 95th percentile over the recent frames.
    pub p95_ms: f32,
}

/// One item of the bar.
struct Item {
    text: String,
    color: Option<Color32>,
    hover: Option<String>,
}

impl Item {
    fn new(text: String) -> Self {
        Self {
            text,
            color: None,
            hover: None,
        }
    }
    fn hover(mut self, h: impl Into<String>) -> Self {
        self.hover = Some(h.into());
        self
    }
    fn warn(mut self) -> Self {
        self.color = Some(Color32::from_rgb(255, 170, 60));
        self
    }
}

/// Draws the bar: one line at any width. Items come in order of importance (source and state,
/// data age, heading, rates, counters, timings); those that do not fit are folded into "…",
/// whose hover lists them.
pub fn show(ui: &mut Ui, session: Option<&Session>, frames: FrameStats, age_s: Option<f64>) {
    let items = match session {
        Some(s) => items(s, frames, age_s),
        None => vec![Item::new("no source".into())],
    };
    ui.horizontal(|ui| {
        let font = egui::TextStyle::Body.resolve(ui.style());
        let gap = ui.spacing().item_spacing.x * 2.0 + 6.0;
        let more_w = 24.0;
        let mut left = ui.available_width();
        for (k, it) in items.iter().enumerate() {
            let w = ui.fonts_mut(|f| {
                f.layout_no_wrap(it.text.clone(), font.clone(), Color32::WHITE)
                    .size()
                    .x
            });
            let last = k + 1 == items.len();
            if w + gap + if last { 0.0 } else { more_w } > left && k > 0 {
                let rest: Vec<&str> = items[k..].iter().map(|i| i.text.as_str()).collect();
                ui.separator();
                ui.label("…").on_hover_text(rest.join("\n"));
                return;
            }
            if k > 0 {
                ui.separator();
            }
            let text = match it.color {
                Some(c) => RichText::new(&it.text).color(c),
                None => RichText::new(&it.text),
            };
            let r = ui.add(egui::Label::new(text).truncate());
            if let Some(h) = &it.hover {
                r.on_hover_text(h);
            }
            left -= w + gap;
        }
    });
}

fn items(s: &Session, frames: FrameStats, age_s: Option<f64>) -> Vec<Item> {
    let mut out = Vec::new();
    let live = s.live_status();
    let mode = if s.is_playing() {
        "following"
    } else {
        "paused"
    };
    let state = match &live {
        // A head that never sent a ping is waiting, not stale.
        Some((st, _)) if st.last_ping_s.is_none() => match st.state {
            SourceState::Reconnecting { .. } | SourceState::Stopped => {
                format!("{} · no ping yet · {mode}", st.state)
            }
            _ => format!("waiting for the head — no ping yet · {mode}"),
        },
        Some((st, _)) => format!("{} · {mode}", st.state),
        None if s.is_playing() => "playing".to_string(),
        None if s.at_end() => "end of recording".to_string(),
        None => "paused".to_string(),
    };
    // The name is cut, in full on hover (with what the device said of itself).
    let mut full = format!("{} ({}) · {state}", s.info.name, s.info.format);
    if let Some(d) = live.as_ref().and_then(|(st, _)| st.device.as_deref()) {
        full = format!("{full}\n{d}");
    }
    let name = super::display_bar::elide(&s.info.name, 40);
    out.push(Item::new(format!("{name} ({}) · {state}", s.info.format)).hover(full));
    // A live dive keeps the newest profiles only: an older ping shown is said to be empty.
    if s.index().is_some_and(|i| i < s.profiles_from()) {
        out.push(
            Item::new("profile not held (older than the live window: see the recording)".into())
                .warn()
                .hover(format!(
                    "a live session keeps the profiles of its newest {} pings in memory; \
                     the recording has every one",
                    crate::source::replay::LIVE_PROFILES
                )),
        );
    }
    let alarms = s.alarms();
    if !alarms.is_empty() {
        // The list on hover, newest first, each at its dive time (the timeline marks them too).
        const SHOWN: usize = 12;
        let mut list: Vec<String> = alarms
            .iter()
            .rev()
            .take(SHOWN)
            .map(|(i, a)| format!("{:.1} s: {a}", s.time_of(*i)))
            .collect();
        if alarms.len() > SHOWN {
            list.push(format!("… and {} earlier", alarms.len() - SHOWN));
        }
        out.push(
            Item::new(format!("alarms {}", alarms.len()))
                .warn()
                .hover(list.join("\n")),
        );
    }
    // Live: the age of the last ping received, paused or not; a recording: while playing.
    let age_s = match &live {
        Some((st, _)) => st.last_ping_s.map(|t| (now_s() - t).max(0.0)),
        None => age_s,
    };
    out.push(match age_s {
        Some(a) if a > crate::console::session::STALE_AFTER_S => {
            Item::new(format!("STALE: last ping {a:.1} s ago")).warn()
        }
        Some(a) => Item::new(format!("last ping {a:.1} s ago")),
        None => Item::new("last ping —".into()),
    });
    out.push(match s.heading_status() {
        Some(h) => {
            let now = now_s();
            let it = Item::new(h.describe(now));
            match h.state(now) {
                HeadingState::Streaming => it,
                _ => it.warn(),
            }
        }
        None if s.has_heading() => Item::new(format!("heading {:.1}°", s.snapshot().heading_deg)),
        None => Item::new("no heading".into()).hover(
            "the source gives no heading: bearings are head angles, north is the vehicle's \
             forward axis",
        ),
    });
    if let Some((line, stale)) = s.nav_status() {
        let it = Item::new(line);
        out.push(if stale { it.warn() } else { it });
    }
    if let Some((line, hover, warn)) = crate::console::motion_status::motion_status(s.snapshot()) {
        let it = Item::new(line).hover(hover);
        out.push(if warn { it.warn() } else { it });
    }
    let (pps, rev) = s.rates();
    out.push(Item::new(match rev {
        Some(rev) => format!("{pps:.1} pings/s · revolution {rev:.1} s"),
        // Not "0.0 s": no revolution has been completed to time.
        None => format!("{pps:.1} pings/s · first revolution"),
    }));
    let d = s.info.stats.decode;
    let dropped = live.as_ref().map_or(0, |l| l.1);
    if let Some((st, _)) = live
        .as_ref()
        .filter(|(st, _)| st.unanswered + st.unasked > 0)
    {
        out.push(
            Item::new(format!(
                "unanswered {} · unasked {}",
                st.unanswered, st.unasked
            ))
            .warn()
            .hover(
                "Ping360 transmissions whose profile never came (lost datagrams, asked again) ·                  profiles that came unasked (duplicated datagrams, kept as pings)",
            ),
        );
    }
    out.push(
        Item::new(format!(
            "skipped {} B · crc {} · bad {} · dropped {dropped}",
            d.bytes_skipped, d.checksum_errors, d.bad_messages
        ))
        .hover(
            "bytes skipped by the decoders · frames with a checksum error · well-framed but \
             inconsistent messages · events dropped because the engine fell behind",
        ),
    );
    if let Some((url, n)) = s.serving() {
        out.push(Item::new(format!("serving {url} · {n} viewers")));
    }
    out.push(
        Item::new(format!(
            "engine {:.0} µs · frame {:.1} ms",
            s.engine_us(),
            frames.last_ms
        ))
        .hover(format!(
            "engine time per ping {:.1} µs; frame build {:.1} ms, p95 {:.1} ms over recent frames",
            s.engine_us(),
            frames.last_ms,
            frames.p95_ms
        )),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::console::Command;

    #[test]
    fn the_alarm_count_lists_the_alarms_on_hover() {
        // The demo's vehicle passes walls 3-5 m away: a 5 m alarm distance is crossed.
        let mut p = crate::engine::Params::default();
        p.alarms.near_m = 5.0;
        let mut s = Session::demo(p).expect("demo");
        s.command(Command::Pause);
        s.command(Command::Home);
        for _ in 0..400 {
            if !s.alarms().is_empty() {
                break;
            }
            s.command(Command::Step(1));
        }
        let alarms = s.alarms();
        let (i, first) = *alarms.first().expect("an alarm");
        let frames = FrameStats {
            last_ms: 1.0,
            p95_ms: 1.0,
        };
        let item = items(&s, frames, None)
            .into_iter()
            .find(|it| it.text.starts_with("alarms "))
            .expect("the alarm count");
        assert_eq!(item.text, format!("alarms {}", alarms.len()));
        let line = format!("{:.1} s: {first}", s.time_of(i));
        let hover = item.hover.expect("a list on hover");
        assert!(hover.lines().any(|l| l == line), "{hover:?} lacks {line:?}");
    }
}
