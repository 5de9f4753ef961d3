//! `--serve ws://HOST:PORT`: the dive published live over the Foxglove WebSocket protocol (the
//! `foxglove` crate's server), so any number of Foxglove apps — or a second sonarwall in
//! `view ws://…` — watch the channels a recording carries: the raw ones (`/sonar/raw`,
//! `/sonar/ping`, `/heading`, `/vehicle`, `/params`, so a remote viewer decodes the dive as a
//! replay would) and the results (`/sonar/sweep`, `/walls`, `/tf`, `/target`, and `/extraction`
//! at every ping). Clients are read-only unless `--serve-control` offers the engine parameters
//! (Foxglove's Parameters panel). It binds only the address given (127.0.0.1 unless a LAN
//! address is asked for).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use foxglove::messages::{FrameTransform, PointCloud, SceneUpdate};
use foxglove::websocket::{
    AnyClient, Capability, GetParametersResponder, Parameter, ParameterHandler, ParameterValue,
    SetParametersResponder,
};
use foxglove::{
    Channel, ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

use crate::engine::Params;
use crate::engine::Snapshot;
use crate::engine::param_table::{self, PARAMS};
use crate::report::foxglove::{
    Beam, MAP, SWEEP, SWEEP_FLOOR, TARGET, TARGET_SCHEMA, TF, WALLS, frame_transform, map_update,
    scene_update, sweep_cloud, target_json,
};
use crate::report::json::{EXTRACTION_SCHEMA, ExtractLine};
use crate::source::event::to_ns;
use crate::source::record::{self, PingJson, VEHICLE_SCHEMA};
use crate::source::{Event, WireProtocol};

/// Reads `ws://HOST:PORT` (a bare `HOST:PORT` too); without a host (`ws://:8765`, `:8765`,
/// `8765`) it binds 127.0.0.1 — this machine only; a LAN address only when given.
pub fn parse_serve(spec: &str) -> Result<(String, u16), String> {
    let rest = spec.strip_prefix("ws://").unwrap_or(spec);
    let rest = rest.trim_end_matches('/');
    let (host, port) = rest.rsplit_once(':').unwrap_or(("", rest));
    let port = port.parse::<u16>().map_err(|_| {
        format!("{spec}: expected ws://HOST:PORT (e.g. ws://127.0.0.1:8765) or a port")
    })?;
    let host = host.trim_matches(['[', ']']);
    let host = if host.is_empty() { "127.0.0.1" } else { host };
    Ok((host.to_string(), port))
}

/// What the engine thread hands to the publisher thread.
enum Publish {
    /// An event as it went into the engine, with where a ping looked from.
    Event(Event, Option<Beam>),
    /// The snapshot after a ping.
    Update(Arc<Snapshot>),
    /// New parameters.
    Params(f64, Box<Params>),
    /// Another source follows (the console opened one): its clock starts afresh.
    NewSource,
}

/// How often a live dive's walls join the served map (s of the dive).
const MAP_EVERY_S: f64 = 5.0;

/// Updates queued for the publisher; when viewers or the network fall behind, newer updates
/// are dropped rather than slowing the engine.
const PUBLISH_QUEUE: usize = 1024;

/// Messages queued for each viewer (about 5 s of a fast head's pings, so a viewer on a link
/// that stalls for a moment loses nothing); a viewer that reads slower than the dive loses its
/// oldest (the SDK's policy), so one that never reads holds at most this many: three stuck
/// viewers add about 5 MB, and `tests/live/foxglove_ws.rs` pins 64 MB.
pub const MESSAGE_BACKLOG: usize = 1024;

/// How often the parameters are sent again for viewers that joined since (s of dive time).
const PARAMS_REPEAT_S: f64 = 1.0;

/// A running server and its publisher thread. The engine thread only queues what to publish:
/// encoding and sending happen on the publisher, so viewers cannot delay the controller.
pub struct Served {
    tx: Option<crossbeam_channel::Sender<Publish>>,
    port: u16,
    clients: Arc<dyn Fn() -> usize + Send + Sync>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// The parameters in force, as the control handler reads them.
    params: Arc<Mutex<Params>>,
    /// Updates dropped because the publisher was behind.
    pub dropped: std::sync::atomic::AtomicU64,
}

/// The server's channels, owned by the publisher thread.
struct Channels {
    /// Kept alive (channels and the server refer to it weakly); raw channels are added to it
    /// when their protocol first appears.
    ctx: Arc<Context>,
    sweep: Channel<PointCloud>,
    walls: Channel<SceneUpdate>,
    /// The tunnel's map (with navigation): an entity every [`MAP_EVERY_S`] of the dive.
    map: Channel<SceneUpdate>,
    /// Dive time of the last map entity sent (s).
    last_map_s: Option<f64>,
    tf: Channel<FrameTransform>,
    target: Arc<RawChannel>,
    extraction: Arc<RawChannel>,
    raw: BTreeMap<&'static str, Arc<RawChannel>>,
    ping: Arc<RawChannel>,
    heading: Arc<RawChannel>,
    vehicle: Arc<RawChannel>,
    nav: Arc<RawChannel>,
    params: Arc<RawChannel>,
    /// The parameters last published and when (dive time).
    last_params: Option<(f64, Vec<u8>)>,
    /// Time of the first ping (the `/extraction` lines count from it).
    t0: Option<f64>,
}

fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    name: &str,
    schema: Option<&str>,
) -> Result<Arc<RawChannel>, String> {
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("json")
        .schema(schema.map(|s| Schema::new(name, "jsonschema", s.as_bytes().to_vec())))
        .build_raw()
        .map_err(|e| e.to_string())
}

fn bytes_channel(
    ctx: &Arc<Context>,
    topic: &str,
    meta: BTreeMap<String, String>,
) -> Result<Arc<RawChannel>, String> {
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("application/octet-stream")
        .metadata(meta)
        .build_raw()
        .map_err(|e| e.to_string())
}

fn at(t_s: f64) -> PartialMetadata {
    PartialMetadata {
        log_time: Some(to_ns(t_s)),
    }
}

impl Served {
    /// Starts a server on `spec` (`ws://HOST:PORT`; port 0 picks a free one) publishing a dive
    /// extracted with `params`; with `control`, clients may change the parameters (each
    /// accepted change is handed to it).
    pub fn start(
        spec: &str,
        params: &Params,
        control: Option<ApplyParams>,
    ) -> Result<Self, String> {
        let (host, port) = parse_serve(spec)?;
        let ctx = Context::new();
        let ch = Channels {
            sweep: ChannelBuilder::new(SWEEP)
                .context(&ctx)
                .build::<PointCloud>(),
            walls: ChannelBuilder::new(WALLS)
                .context(&ctx)
                .build::<SceneUpdate>(),
            map: ChannelBuilder::new(MAP)
                .context(&ctx)
                .build::<SceneUpdate>(),
            last_map_s: None,
            tf: ChannelBuilder::new(TF)
                .context(&ctx)
                .build::<FrameTransform>(),
            target: json_channel(&ctx, TARGET, "sonarwall.Target", Some(TARGET_SCHEMA))?,
            extraction: json_channel(
                &ctx,
                record::EXTRACTION,
                "sonarwall.Extraction",
                Some(EXTRACTION_SCHEMA),
            )?,
            raw: BTreeMap::new(),
            ping: json_channel(&ctx, record::PING, "", None)?,
            heading: json_channel(&ctx, record::HEADING, "", None)?,
            vehicle: json_channel(
                &ctx,
                record::VEHICLE,
                "sonarwall.Vehicle",
                Some(VEHICLE_SCHEMA),
            )?,
            nav: json_channel(&ctx, record::NAV, "sonarwall.Nav", Some(record::NAV_SCHEMA))?,
            params: json_channel(&ctx, record::PARAMS, "", None)?,
            last_params: None,
            t0: None,
            ctx: ctx.clone(),
        };
        let shared = Arc::new(Mutex::new(params.clone()));
        let mut server = WebSocketServer::new()
            .name("sonarwall")
            .message_backlog_size(MESSAGE_BACKLOG)
            .context(&ctx)
            .bind(host, port);
        if let Some(c) = control {
            server = server
                .capabilities([Capability::Parameters])
                .parameter_handler(Arc::new(ParamsHandler {
                    params: shared.clone(),
                    apply: c,
                }));
        }
        let server = server
            .start_blocking()
            .map_err(|e| format!("{spec}: {e}"))?;
        let port = server.port();
        let server = Arc::new(Mutex::new(Some(server)));
        let count = server.clone();
        let clients: Arc<dyn Fn() -> usize + Send + Sync> = Arc::new(move || {
            count
                .lock()
                .ok()
                .and_then(|s| s.as_ref().map(WebSocketServerHandle::client_count))
                .unwrap_or(0)
        });
        let (tx, rx) = crossbeam_channel::bounded::<Publish>(PUBLISH_QUEUE);
        let mut ch = ch;
        let first = params.clone();
        let thread = std::thread::Builder::new()
            .name("foxglove publisher".into())
            .spawn(move || {
                ch.publish(Publish::Params(0.0, Box::new(first)));
                for p in rx {
                    ch.publish(p);
                }
                if let Some(s) = server.lock().ok().and_then(|mut s| s.take()) {
                    s.stop().wait_blocking();
                }
            })
            .map_err(|e| e.to_string())?;
        Ok(Self {
            tx: Some(tx),
            port,
            clients,
            thread: Some(thread),
            params: shared,
            dropped: Default::default(),
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Clients connected now.
    pub fn clients(&self) -> usize {
        (self.clients)()
    }

    fn queue(&self, p: Publish) {
        if let Some(tx) = &self.tx
            && tx.try_send(p).is_err()
        {
            self.dropped
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// An event as the engine took it; `beam` is where a ping looked from.
    pub fn event(&self, ev: &Event, beam: Option<Beam>) {
        if self.clients() > 0 && !matches!(ev, Event::Skipped(_)) {
            self.queue(Publish::Event(ev.clone(), beam));
        }
    }

    /// The walls, transform, target and extraction line of the newest snapshot (every ping).
    pub fn update(&self, s: Arc<Snapshot>) {
        if self.clients() > 0 {
            self.queue(Publish::Update(s));
        }
    }

    /// Another source follows on the same server (the console opened one): the extraction's
    /// clock starts again from its first ping.
    pub fn new_source(&self) {
        self.queue(Publish::NewSource);
    }

    /// The parameters changed (from the console, a file or a client).
    pub fn params(&self, time_s: f64, p: &Params) {
        if let Ok(mut cur) = self.params.lock() {
            *cur = p.clone();
        }
        self.queue(Publish::Params(time_s, Box::new(p.clone())));
    }
}

impl Channels {
    fn publish(&mut self, p: Publish) {
        match p {
            Publish::Event(ev, bearing) => self.event(&ev, bearing),
            Publish::Update(s) => {
                let t = to_ns(s.time_s);
                if self.walls.has_sinks() {
                    self.walls.log_with_time(&scene_update(&s), t);
                }
                // The map grows by the walls seen every few seconds of the dive (viewers keep
                // the entities; one that joins later sees the map from then on).
                if self
                    .last_map_s
                    .is_none_or(|l| s.time_s - l >= MAP_EVERY_S || s.time_s < l)
                    && let Some(m) = map_update(&s)
                {
                    self.map.log_with_time(&m, t);
                    self.last_map_s = Some(s.time_s);
                }
                self.tf
                    .log_with_time(&frame_transform(s.time_s, s.heading_deg, s.position_ne), t);
                if let Ok(j) = serde_json::to_vec(&target_json(&s)) {
                    self.target
                        .log_with_meta(&j, PartialMetadata { log_time: Some(t) });
                }
                let t0 = self.t0.unwrap_or(s.time_s);
                let line = ExtractLine::from_snapshot(&s, t0).to_json();
                self.extraction.log_with_meta(line.as_bytes(), at(s.time_s));
                // Viewers that joined since the last change learn the parameters in force.
                if let Some((when, json)) = &self.last_params
                    && (s.time_s - when).abs() >= PARAMS_REPEAT_S
                {
                    self.params.log_with_meta(json, at(s.time_s));
                    self.last_params = Some((s.time_s, json.clone()));
                }
            }
            Publish::Params(t, p) => {
                if let Ok(j) = serde_json::to_vec(&*p) {
                    self.params.log_with_meta(&j, at(t));
                    self.last_params = Some((t, j));
                }
            }
            Publish::NewSource => {
                // Times count from the new source's first ping; the map starts again.
                self.t0 = None;
                self.last_map_s = None;
            }
        }
    }

    /// The `/sonar/raw` channel of `protocol`, advertised with the first frame (one per
    /// protocol seen, as in a recording).
    fn raw_channel(&mut self, protocol: WireProtocol) -> Option<Arc<RawChannel>> {
        if let Some(c) = self.raw.get(protocol.name()) {
            return Some(c.clone());
        }
        let meta = BTreeMap::from([("protocol".to_string(), protocol.name().to_string())]);
        let c = bytes_channel(&self.ctx, record::RAW, meta).ok()?;
        self.raw.insert(protocol.name(), c.clone());
        Some(c)
    }

    fn event(&mut self, ev: &Event, bearing: Option<Beam>) {
        match ev {
            Event::Ping(p) => {
                self.t0.get_or_insert(p.time_s);
                match &p.device.frame {
                    Some(f) => {
                        if let Some(c) = self.raw_channel(f.protocol) {
                            c.log_with_meta(&f.bytes, at(p.time_s));
                        }
                    }
                    None => {
                        let j = PingJson::from_ping(p);
                        if let Ok(b) = serde_json::to_vec(&j) {
                            self.ping.log_with_meta(&b, at(p.time_s));
                        }
                    }
                }
                if let Some(b) = bearing
                    && self.sweep.has_sinks()
                {
                    self.sweep
                        .log_with_time(&sweep_cloud(p, b, SWEEP_FLOOR), to_ns(p.time_s));
                }
            }
            Event::Heading(h) => {
                let j = serde_json::json!({ "degrees": h.degrees }).to_string();
                self.heading.log_with_meta(j.as_bytes(), at(h.time_s));
            }
            Event::Vehicle(v) => {
                if let Ok(b) = serde_json::to_vec(v) {
                    self.vehicle.log_with_meta(&b, at(v.time_s));
                }
            }
            Event::Nav(n) => {
                if let Ok(b) = serde_json::to_vec(n) {
                    self.nav.log_with_meta(&b, at(n.time_s));
                }
            }
            Event::Skipped(_) => {}
        }
    }
}

/// `--serve-control`: the engine parameters as Foxglove parameters, named by their TOML keys
/// (`filter.threshold`, …); a change is checked like a loaded file and refused ones keep their
/// value.
struct ParamsHandler {
    params: Arc<Mutex<Params>>,
    apply: ApplyParams,
}

/// Where a client's accepted parameter change goes (the engine thread, or the console).
pub type ApplyParams = Box<dyn Fn(Params) + Send + Sync>;

/// A parameter's value in the protocol's types (None: an optional parameter that is off).
fn to_parameter(p: &Params, key: &str) -> Parameter {
    match param_table::get(p, key) {
        serde_json::Value::Bool(b) => Parameter::bool(key, b),
        serde_json::Value::Number(n) if n.is_i64() => {
            Parameter::integer(key, n.as_i64().unwrap_or(0))
        }
        serde_json::Value::Number(n) => Parameter::float64(key, n.as_f64().unwrap_or(0.0)),
        serde_json::Value::String(s) => Parameter::string(key, s),
        _ => Parameter::empty(key),
    }
}

/// The protocol's value as JSON for [`param_table::set`].
fn to_json(v: &ParameterValue) -> Option<serde_json::Value> {
    Some(match v {
        ParameterValue::Integer(i) => serde_json::json!(i),
        ParameterValue::Float64(f) => serde_json::json!(f),
        ParameterValue::Bool(b) => serde_json::json!(b),
        ParameterValue::String(s) => serde_json::json!(s),
        _ => return None,
    })
}

impl ParameterHandler for ParamsHandler {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let p = self.params.lock().map(|p| p.clone()).unwrap_or_default();
        let out = PARAMS
            .iter()
            .filter(|m| names.is_empty() || names.iter().any(|n| n == m.key))
            .map(|m| to_parameter(&p, m.key))
            .collect();
        responder.respond(out);
    }

    fn set(
        &self,
        _client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let Ok(mut cur) = self.params.lock() else {
            responder.respond(Vec::new());
            return;
        };
        let mut next = cur.clone();
        for q in &parameters {
            let v = q
                .value
                .as_ref()
                .and_then(to_json)
                .unwrap_or(serde_json::Value::Null);
            if let Ok(n) = param_table::set(&next, &q.name, v) {
                next = n;
            }
        }
        if next != *cur {
            *cur = next.clone();
            (self.apply)(next);
        }
        let out = parameters
            .iter()
            .map(|q| to_parameter(&cur, &q.name))
            .collect();
        responder.respond(out);
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        // Closing the queue ends the publisher, which stops the server.
        self.tx.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serve_addresses_need_a_host_and_a_port() {
        assert_eq!(
            parse_serve("ws://127.0.0.1:8765"),
            Ok(("127.0.0.1".into(), 8765))
        );
        assert_eq!(parse_serve("0.0.0.0:9000/"), Ok(("0.0.0.0".into(), 9000)));
        // No host: this machine only.
        assert_eq!(parse_serve("ws://:8765"), Ok(("127.0.0.1".into(), 8765)));
        assert_eq!(parse_serve("8765"), Ok(("127.0.0.1".into(), 8765)));
        assert!(parse_serve("ws://localhost").is_err());
        assert!(parse_serve("ws://h:port").is_err());
    }
}
