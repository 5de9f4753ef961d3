//! The console publishing what it shows over the Foxglove WebSocket protocol (`view --serve`,
//! `live --serve`, the Serve menu): every ping it steps through goes out with its heading and,
//! once per frame, the extraction on screen — the same channels `live --headless --serve`
//! publishes, so Foxglove or a second console (`view ws://…`) watches a replay or a live dive
//! alike. With control allowed, a client's parameter change reaches the console as if the
//! operator had made it.

use std::sync::Arc;

use crossbeam_channel::Receiver;

use super::playback::Playback;
use crate::engine::{Params, Snapshot};
use crate::geom::global_bearing;
use crate::runtime::serve::Served;
use crate::source::{Event, Heading};

/// Most pings sent for one step forward; a longer jump (a seek) sends only the ping shown.
const MAX_CATCH_UP: usize = 2000;

/// A running server fed by the console.
pub struct Serving {
    served: Served,
    control: Option<Receiver<Params>>,
    published: Option<usize>,
    /// The parameters of a new source, published with its first ping (in its clock).
    params_due: Option<Params>,
    /// The address asked for (`ws://HOST:PORT`).
    pub spec: String,
}

impl Serving {
    /// Starts serving at `spec`; with `control`, clients may change the parameters.
    pub fn start(spec: &str, params: &Params, control: bool) -> Result<Self, String> {
        let (tx, rx) = crossbeam_channel::unbounded::<Params>();
        let apply: crate::runtime::serve::ApplyParams = Box::new(move |p| {
            let _ = tx.send(p);
        });
        let served = Served::start(spec, params, control.then_some(apply))?;
        Ok(Self {
            served,
            control: control.then_some(rx),
            published: None,
            params_due: None,
            spec: spec.to_string(),
        })
    }

    /// The address clients connect to (the port the server got, when 0 was asked for).
    pub fn url(&self) -> String {
        let host = crate::runtime::serve::parse_serve(&self.spec)
            .map(|(h, _)| h)
            .unwrap_or_else(|_| "127.0.0.1".into());
        format!("ws://{host}:{}", self.served.port())
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        self.served.clients()
    }

    /// Publishes the pings from the last one sent up to the one shown, then `shown`'s walls.
    pub fn publish(&mut self, playback: &Playback, shown: &Snapshot) {
        let Some(i) = playback.index() else {
            return;
        };
        if self.published == Some(i) {
            return;
        }
        let from = match self.published {
            Some(p) if p < i && i - p <= MAX_CATCH_UP => p + 1,
            _ => i,
        };
        self.published = Some(i);
        if self.served.clients() == 0 {
            return;
        }
        let tl = &playback.timeline;
        if let (Some(p), Some(ping)) = (self.params_due.take(), tl.pings.get(from)) {
            self.served.params(ping.time_s, &p);
        }
        let mount = playback.engine.params().buffer.mount_offset_deg;
        for k in from..=i {
            let (Some(p), Some(&h)) = (tl.pings.get(k), tl.heading_at.get(k)) else {
                continue;
            };
            // The navigation fixes since the previous ping sent, as recorded: a viewer places
            // the pings where the vehicle was, as this console does.
            let after = k
                .checked_sub(1)
                .and_then(|j| tl.pings.get(j))
                .map_or(f64::NEG_INFINITY, |q| q.time_s);
            let first = tl.navs.partition_point(|n| n.time_s <= after);
            for n in tl.navs[first..].iter().take_while(|n| n.time_s <= p.time_s) {
                self.served.event(&Event::Nav(*n), None);
            }
            self.served.event(
                &Event::Heading(Heading {
                    time_s: p.time_s,
                    degrees: h,
                }),
                None,
            );
            let beam = crate::report::foxglove::Beam {
                bearing_deg: global_bearing(h, p.head_angle_deg, mount),
                position_ne: tl.position_at.get(k).copied().flatten().unwrap_or([0.0; 2]),
            };
            self.served.event(&Event::Ping(p.clone()), Some(beam));
        }
        self.served.update(Arc::new(shown.clone()));
    }

    /// The console opened another source: what it shows is published from its first ping
    /// shown, with its parameters; the port and the clients stay.
    pub fn new_source(&mut self, params: &Params) {
        self.published = None;
        self.served.new_source();
        self.params_due = Some(params.clone());
    }

    /// The operator changed the parameters.
    pub fn params(&self, time_s: f64, p: &Params) {
        self.served.params(time_s, p);
    }

    /// A parameter change a client asked for, when control is allowed.
    pub fn take_control(&self) -> Option<Params> {
        let rx = self.control.as_ref()?;
        rx.try_iter().last()
    }
}
