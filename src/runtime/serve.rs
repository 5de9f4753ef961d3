//! `--serve ws://HOST:PORT`: the dive published live over the Foxglove WebSocket protocol (the
//! `foxglove` crate's server), so any number of Foxglove apps — or a second laptop on the boat —
//! watch the same channels a recording carries (`/sonar/sweep`, `/walls`, `/tf`, `/target`,
//! `/extraction`). Clients are read-only: the server offers no parameters, services or client
//! publishing. It binds only the address given (127.0.0.1 unless a LAN address is asked for).

use std::sync::Arc;

use foxglove::messages::{FrameTransform, PointCloud, SceneUpdate};
use foxglove::{
    Channel, ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

use crate::engine::Snapshot;
use crate::report::foxglove::{
    SWEEP, SWEEP_FLOOR, TARGET, TARGET_SCHEMA, TF, WALLS, frame_transform, scene_update,
    sweep_cloud, target_json,
};
use crate::report::json::{EXTRACTION_SCHEMA, ExtractLine};
use crate::source::Ping;
use crate::source::event::to_ns;

/// Reads `ws://HOST:PORT` (a bare `HOST:PORT` too); the host must be given.
pub fn parse_serve(spec: &str) -> Result<(String, u16), String> {
    let rest = spec.strip_prefix("ws://").unwrap_or(spec);
    let rest = rest.trim_end_matches('/');
    let (host, port) = rest
        .rsplit_once(':')
        .ok_or_else(|| format!("{spec}: expected ws://HOST:PORT (e.g. ws://127.0.0.1:8765)"))?;
    let port = port
        .parse::<u16>()
        .map_err(|_| format!("{spec}: expected a port number after the last ':'"))?;
    if host.is_empty() {
        return Err(format!(
            "{spec}: expected a host (127.0.0.1 for this machine only)"
        ));
    }
    Ok((host.trim_matches(['[', ']']).to_string(), port))
}

/// What the engine thread hands to the publisher thread.
enum Publish {
    Ping(Ping, f64),
    Update(Arc<Snapshot>),
    Line(f64, String),
}

/// Updates queued for the publisher; when viewers or the network fall behind, newer updates
/// are dropped rather than slowing the engine.
const PUBLISH_QUEUE: usize = 256;

/// A running server and its publisher thread. The engine thread only queues what to publish:
/// encoding and sending happen on the publisher, so viewers cannot delay the controller.
pub struct Served {
    tx: Option<crossbeam_channel::Sender<Publish>>,
    port: u16,
    clients: Arc<dyn Fn() -> usize + Send + Sync>,
    thread: Option<std::thread::JoinHandle<()>>,
    /// Updates dropped because the publisher was behind.
    pub dropped: std::sync::atomic::AtomicU64,
}

/// The server's channels, owned by the publisher thread.
struct Channels {
    /// Kept alive: channels and the server refer to it weakly.
    _ctx: Arc<Context>,
    sweep: Channel<PointCloud>,
    walls: Channel<SceneUpdate>,
    tf: Channel<FrameTransform>,
    target: Arc<RawChannel>,
    extraction: Arc<RawChannel>,
}

fn json_channel(
    ctx: &Arc<Context>,
    topic: &str,
    name: &str,
    schema: &str,
) -> Result<Arc<RawChannel>, String> {
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("json")
        .schema(Schema::new(name, "jsonschema", schema.as_bytes().to_vec()))
        .build_raw()
        .map_err(|e| e.to_string())
}

impl Served {
    /// Starts a server on `spec` (`ws://HOST:PORT`; port 0 picks a free one).
    pub fn start(spec: &str) -> Result<Self, String> {
        let (host, port) = parse_serve(spec)?;
        let ctx = Context::new();
        let ch = Channels {
            sweep: ChannelBuilder::new(SWEEP)
                .context(&ctx)
                .build::<PointCloud>(),
            walls: ChannelBuilder::new(WALLS)
                .context(&ctx)
                .build::<SceneUpdate>(),
            tf: ChannelBuilder::new(TF)
                .context(&ctx)
                .build::<FrameTransform>(),
            target: json_channel(&ctx, TARGET, "sonarwall.Target", TARGET_SCHEMA)?,
            extraction: json_channel(
                &ctx,
                crate::source::record::EXTRACTION,
                "sonarwall.Extraction",
                EXTRACTION_SCHEMA,
            )?,
            _ctx: ctx.clone(),
        };
        let server = WebSocketServer::new()
            .name("sonarwall")
            .context(&ctx)
            .bind(host, port)
            .start_blocking()
            .map_err(|e| format!("{spec}: {e}"))?;
        let port = server.port();
        let server = Arc::new(std::sync::Mutex::new(Some(server)));
        let count = server.clone();
        let clients: Arc<dyn Fn() -> usize + Send + Sync> = Arc::new(move || {
            count
                .lock()
                .ok()
                .and_then(|s| s.as_ref().map(WebSocketServerHandle::client_count))
                .unwrap_or(0)
        });
        let (tx, rx) = crossbeam_channel::bounded::<Publish>(PUBLISH_QUEUE);
        let thread = std::thread::Builder::new()
            .name("foxglove publisher".into())
            .spawn(move || {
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

    /// One ping's echoes at its global bearing.
    pub fn ping(&self, p: &Ping, bearing_deg: f64) {
        if self.clients() > 0 {
            self.queue(Publish::Ping(p.clone(), bearing_deg));
        }
    }

    /// The walls, transform and target of the newest snapshot (every ping, live).
    pub fn update(&self, s: Arc<Snapshot>) {
        if self.clients() > 0 {
            self.queue(Publish::Update(s));
        }
    }

    /// An extraction line when one is due.
    pub fn line(&self, time_s: f64, line: &ExtractLine) {
        if self.clients() > 0 {
            self.queue(Publish::Line(time_s, line.to_json()));
        }
    }
}

impl Channels {
    fn publish(&self, p: Publish) {
        match p {
            Publish::Ping(p, bearing) => {
                if self.sweep.has_sinks() {
                    self.sweep
                        .log_with_time(&sweep_cloud(&p, bearing, SWEEP_FLOOR), to_ns(p.time_s));
                }
            }
            Publish::Update(s) => {
                let t = to_ns(s.time_s);
                if self.walls.has_sinks() {
                    self.walls.log_with_time(&scene_update(&s), t);
                }
                self.tf
                    .log_with_time(&frame_transform(s.time_s, s.heading_deg), t);
                if let Ok(j) = serde_json::to_vec(&target_json(&s)) {
                    self.target
                        .log_with_meta(&j, PartialMetadata { log_time: Some(t) });
                }
            }
            Publish::Line(t, json) => self.extraction.log_with_meta(
                json.as_bytes(),
                PartialMetadata {
                    log_time: Some(to_ns(t)),
                },
            ),
        }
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
        assert!(parse_serve("ws://:8765").is_err());
        assert!(parse_serve("ws://localhost").is_err());
        assert!(parse_serve("ws://h:port").is_err());
    }
}
