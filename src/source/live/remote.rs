//! A remote sonarwall as a source (`view ws://HOST:PORT`): a reader thread connects to its
//! `--serve` server in the Foxglove WebSocket protocol, subscribes to the raw channels and decodes
//! them exactly as a recording replays ([`ChannelDecoder`]), so the second laptop on the boat
//! gets the same events as the first. The remote's own results (`/extraction`) and parameters
//! (`/params`) are kept as they arrive, for a viewer that shows what the remote extracted. When
//! the server goes, the reader retries with back-off until it returns.

use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

use super::channel::EventSender;
use super::now_s;
use super::serial::{SourceState, SourceStatus};
use crate::engine::Params;
use crate::protocol::foxglove_ws::{self, ServerText};
use crate::source::file::ReadOptions;
use crate::source::file::channel_decode::ChannelDecoder;
use crate::source::record::{EXTRACTION, PARAMS};
use crate::source::{Event, Ping};

/// Silence after which a connected server counts as stalled.
const STALL: Duration = Duration::from_secs(2);
/// First and longest wait between connection attempts.
const BACKOFF: (f64, f64) = (0.25, 4.0);
/// How long one read waits before the stop flag is looked at again.
const POLL: Duration = Duration::from_millis(100);

/// Topics subscribed to: the raw ones, the results and the parameters.
const TOPICS: &[&str] = &[
    crate::source::record::RAW,
    crate::source::record::PING,
    crate::source::record::HEADING,
    crate::source::record::VEHICLE,
    crate::source::record::NAV,
    PARAMS,
    EXTRACTION,
];

/// What the remote extracted last, as it sent it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RemoteResults {
    /// `/extraction` messages received (a new one changes this).
    pub count: u64,
    /// The newest `/extraction` message (the `extract` JSON line) and its log time (ns: the
    /// time of the ping it follows).
    pub extraction: Option<(u64, Vec<u8>)>,
    /// The remote's parameters, as last published.
    pub params: Option<Params>,
    /// How many `/params` messages that took.
    pub params_count: u64,
}

/// A running remote reader; dropping it stops the thread.
pub struct RemoteHandle {
    /// The address connected to.
    pub url: String,
    status: Arc<Mutex<SourceStatus>>,
    results: Arc<Mutex<RemoteResults>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl RemoteHandle {
    /// The connection's state and counters.
    pub fn status(&self) -> SourceStatus {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// What the remote extracted last.
    pub fn results(&self) -> RemoteResults {
        self.results.lock().map(|r| r.clone()).unwrap_or_default()
    }
}

impl Drop for RemoteHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Checks a viewer address: `ws://HOST:PORT`.
pub fn parse_remote(url: &str) -> Result<String, String> {
    let rest = url
        .strip_prefix("ws://")
        .ok_or_else(|| format!("{url}: expected ws://HOST:PORT (a sonarwall --serve address)"))?;
    let (host, port) = rest
        .trim_end_matches('/')
        .rsplit_once(':')
        .ok_or_else(|| format!("{url}: expected a port after the host (ws://HOST:PORT)"))?;
    if host.is_empty() || port.parse::<u16>().is_err() {
        return Err(format!("{url}: expected ws://HOST:PORT with a port number"));
    }
    Ok(url.trim_end_matches('/').to_string())
}

/// Starts reading the server at `url` (`ws://HOST:PORT`) into `tx`.
pub fn spawn_remote(url: &str, tx: EventSender) -> Result<RemoteHandle, String> {
    let url = parse_remote(url)?;
    let status = Arc::new(Mutex::new(SourceStatus {
        state: SourceState::Connecting,
        ..SourceStatus::default()
    }));
    let results = Arc::new(Mutex::new(RemoteResults::default()));
    let stop = Arc::new(AtomicBool::new(false));
    let mut reader = Reader {
        url: url.clone(),
        tx,
        status: status.clone(),
        results: results.clone(),
        stop: stop.clone(),
    };
    let thread = std::thread::Builder::new()
        .name("remote viewer".into())
        .spawn(move || reader.run())
        .map_err(|e| e.to_string())?;
    Ok(RemoteHandle {
        url,
        status,
        results,
        stop,
        thread: Some(thread),
    })
}

type Socket = WebSocket<MaybeTlsStream<TcpStream>>;

struct Reader {
    url: String,
    tx: EventSender,
    status: Arc<Mutex<SourceStatus>>,
    results: Arc<Mutex<RemoteResults>>,
    stop: Arc<AtomicBool>,
}

impl Reader {
    fn set(&self, f: impl FnOnce(&mut SourceStatus)) {
        if let Ok(mut s) = self.status.lock() {
            f(&mut s);
        }
    }

    fn run(&mut self) {
        let mut attempt = 0u32;
        while !self.stop.load(Ordering::Relaxed) {
            self.set(|s| s.state = SourceState::Connecting);
            match self.connect() {
                Ok(ws) => {
                    attempt = 0;
                    self.set(|s| {
                        s.connections += 1;
                        s.last_error = None;
                        s.state = SourceState::Stalled;
                    });
                    if let Err(e) = self.serve(ws) {
                        self.set(|s| s.last_error = Some(e));
                    }
                }
                Err(e) => self.set(|s| s.last_error = Some(e)),
            }
            if self.stop.load(Ordering::Relaxed) {
                break;
            }
            attempt += 1;
            let wait_s = (BACKOFF.0 * 2f64.powi(attempt.min(8) as i32 - 1)).min(BACKOFF.1);
            self.set(|s| s.state = SourceState::Reconnecting { attempt, wait_s });
            let until = Instant::now() + Duration::from_secs_f64(wait_s);
            while Instant::now() < until && !self.stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        self.set(|s| s.state = SourceState::Stopped);
    }

    fn connect(&self) -> Result<Socket, String> {
        let mut last = String::new();
        for proto in foxglove_ws::SUBPROTOCOLS {
            let mut req = self
                .url
                .as_str()
                .into_client_request()
                .map_err(|e| format!("{}: {e}", self.url))?;
            req.headers_mut().insert(
                "Sec-WebSocket-Protocol",
                tungstenite::http::HeaderValue::from_static(proto),
            );
            match tungstenite::connect(req) {
                Ok((ws, _)) => {
                    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
                        s.set_read_timeout(Some(POLL))
                            .map_err(|e| format!("{}: {e}", self.url))?;
                    }
                    return Ok(ws);
                }
                Err(e) => last = format!("{}: {e}", self.url),
            }
        }
        Err(last)
    }

    /// Reads one connection until it ends or the reader is stopped.
    fn serve(&mut self, mut ws: Socket) -> Result<(), String> {
        let mut dec = ChannelDecoder::new(&ReadOptions::default());
        // Subscription id → channel id and topic.
        let mut subs: std::collections::HashMap<u32, (u64, String)> = Default::default();
        let mut next_sub = 1u32;
        let mut resubscribed = 0u32;
        let mut last_data = Instant::now();
        let mut name = String::new();
        let mut offset = 0u64;
        while !self.stop.load(Ordering::Relaxed) {
            let msg = match ws.read() {
                Ok(m) => m,
                Err(tungstenite::Error::Io(e))
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    if last_data.elapsed() > STALL {
                        self.set(|s| s.state = SourceState::Stalled);
                    }
                    continue;
                }
                Err(e) => return Err(format!("{}: {e}", self.url)),
            };
            match msg {
                Message::Text(t) => match foxglove_ws::parse_text(&t) {
                    Ok(ServerText::ServerInfo { name: n }) => {
                        name = n;
                        let what = format!("{name} at {}", self.url);
                        self.set(|s| s.device = Some(what));
                    }
                    Ok(ServerText::Advertise(chans)) => {
                        let mut want = Vec::new();
                        for c in chans.iter().filter(|c| TOPICS.contains(&c.topic.as_str())) {
                            dec.channel(c.id, &c.topic, &c.metadata);
                            want.push((next_sub, c.id));
                            subs.insert(next_sub, (c.id, c.topic.clone()));
                            next_sub += 1;
                        }
                        if !want.is_empty() {
                            ws.send(Message::Text(foxglove_ws::subscribe(&want).into()))
                                .map_err(|e| format!("{}: {e}", self.url))?;
                        }
                    }
                    Ok(ServerText::Unadvertise(ids)) => {
                        for id in ids {
                            dec.remove(id);
                            subs.retain(|_, (c, _)| *c != id);
                        }
                    }
                    Ok(ServerText::Status { level, message }) if level >= 2 => {
                        // A subscription the server lost to its own race (see
                        // `refused_channel`): subscribe again, a bounded number of times.
                        let lost = foxglove_ws::refused_channel(&message).and_then(|ch| {
                            subs.iter()
                                .find(|(_, (c, _))| *c == ch)
                                .map(|(&sub, (c, topic))| (sub, *c, topic.clone()))
                        });
                        match lost {
                            Some((old, ch, topic))
                                if resubscribed < foxglove_ws::MAX_RESUBSCRIBE =>
                            {
                                resubscribed += 1;
                                // The server registers a channel a moment after advertising
                                // it (later still on a loaded machine): ask again after a
                                // growing pause, not at once (16 asks in 2.7 s at most).
                                std::thread::sleep(std::time::Duration::from_millis(
                                    20 * u64::from(resubscribed),
                                ));
                                subs.remove(&old);
                                subs.insert(next_sub, (ch, topic));
                                let again = foxglove_ws::subscribe(&[(next_sub, ch)]);
                                next_sub += 1;
                                ws.send(Message::Text(again.into()))
                                    .map_err(|e| format!("{}: {e}", self.url))?;
                            }
                            _ => self.set(|s| s.last_error = Some(format!("{name}: {message}"))),
                        }
                    }
                    Ok(_) => {}
                    Err(e) => self.set(|s| s.last_error = Some(format!("{}: {e}", self.url))),
                },
                Message::Binary(b) => {
                    self.set(|s| s.bytes += b.len() as u64);
                    let Some(m) = foxglove_ws::parse_binary(&b) else {
                        continue;
                    };
                    let Some((ch, topic)) = subs.get(&m.subscription) else {
                        continue;
                    };
                    last_data = Instant::now();
                    match topic.as_str() {
                        EXTRACTION => {
                            if let Ok(mut r) = self.results.lock() {
                                r.count += 1;
                                r.extraction = Some((m.log_time_ns, m.payload.to_vec()));
                            }
                        }
                        PARAMS => {
                            if let Ok(p) = serde_json::from_slice::<Params>(m.payload)
                                && let Ok(mut r) = self.results.lock()
                                && r.params.as_ref() != Some(&p)
                            {
                                r.params = Some(p);
                                r.params_count += 1;
                            }
                        }
                        _ => {
                            dec.message(*ch, m.log_time_ns, m.payload, offset);
                            offset += m.payload.len() as u64;
                            self.forward(&mut dec);
                        }
                    }
                }
                Message::Close(_) => return Err(format!("{}: the server closed", self.url)),
                _ => {}
            }
        }
        let _ = ws.close(None);
        Ok(())
    }

    fn forward(&mut self, dec: &mut ChannelDecoder) {
        while let Some(ev) = dec.queue.pop_front() {
            if let Event::Ping(Ping { .. }) = &ev {
                let stats = dec.stats(0);
                self.set(|s| {
                    s.pings += 1;
                    s.last_ping_s = Some(now_s());
                    s.state = SourceState::Streaming;
                    s.decode = stats.decode;
                });
            }
            if !self.tx.send(ev) {
                self.stop.store(true, Ordering::Relaxed);
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;
    use tungstenite::handshake::server::{Request, Response};

    /// The channel id the fake server advertises.
    const PING_CHANNEL: u64 = 7;

    /// The id of the (first) subscription in a client's subscribe request.
    fn subscription_id(text: &str) -> Option<u32> {
        let v: serde_json::Value = serde_json::from_str(text).ok()?;
        (v["op"] == "subscribe").then_some(())?;
        v["subscriptions"][0]["id"].as_u64().map(|id| id as u32)
    }

    /// A server that refuses the first subscription as the Foxglove SDK does when the
    /// subscribe overtakes its registration of the channel, then sends one ping on the
    /// second; it returns the subscription ids it saw.
    fn refusing_server(listener: TcpListener, payload: Vec<u8>) -> Vec<u32> {
        let Ok((stream, _)) = listener.accept() else {
            return Vec::new();
        };
        let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
        let echo = |req: &Request, mut resp: Response| {
            if let Some(p) = req.headers().get("Sec-WebSocket-Protocol") {
                resp.headers_mut()
                    .insert("Sec-WebSocket-Protocol", p.clone());
            }
            Ok(resp)
        };
        let Ok(mut ws) = tungstenite::accept_hdr(stream, echo) else {
            return Vec::new();
        };
        let ping = foxglove_ws::AdvertisedChannel {
            id: PING_CHANNEL,
            topic: crate::source::record::PING.into(),
            encoding: "json".into(),
            schema_name: String::new(),
            metadata: Default::default(),
        };
        let mut seen = Vec::new();
        if ws
            .send(Message::Text(foxglove_ws::encode_advertise(&[ping]).into()))
            .is_err()
        {
            return seen;
        }
        // Bounded: each read waits at most 10 s, and the client closes when the test ends.
        while let Ok(msg) = ws.read() {
            let Message::Text(t) = msg else {
                continue;
            };
            let Some(id) = subscription_id(&t) else {
                continue;
            };
            seen.push(id);
            let reply = if seen.len() == 1 {
                let refusal = format!("Unknown channel ID: {PING_CHANNEL}");
                Message::Text(foxglove_ws::encode_status(2, &refusal).into())
            } else {
                Message::Binary(foxglove_ws::encode_message_data(id, 1, &payload).into())
            };
            if ws.send(reply).is_err() {
                break;
            }
        }
        seen
    }

    #[test]
    fn a_subscription_the_server_lost_is_made_again() {
        let scene = crate::source::sim::Scene::rectangular_pool();
        let model = crate::source::sim::EchoModel::default();
        let ping = crate::source::sim::Simulator::new(scene, model, 1)
            .find_map(|ev| match ev {
                Event::Ping(p) => Some(p),
                _ => None,
            })
            .expect("the pool pings");
        let json = crate::source::record::PingJson::from_ping(&ping);
        let payload = serde_json::to_vec(&json).expect("ping as JSON");
        let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port");
        let port = listener.local_addr().expect("its address").port();
        let server = std::thread::spawn(move || refusing_server(listener, payload));

        let (tx, rx) = super::super::channel::event_channel(64);
        let viewer = spawn_remote(&format!("ws://127.0.0.1:{port}"), tx).expect("a viewer");
        let deadline = Instant::now() + Duration::from_secs(10);
        let got = loop {
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(Event::Ping(p)) => break p,
                Ok(_) => {}
                Err(_) => assert!(
                    Instant::now() < deadline,
                    "no ping after the refusal: {:?}",
                    viewer.status()
                ),
            }
        };
        assert_eq!(got.intensities, ping.intensities);
        let status = viewer.status();
        assert_eq!(status.pings, 1);
        assert_eq!(status.last_error, None, "a refusal made good is no error");
        drop(viewer);
        let seen = server.join().expect("the server thread");
        assert_eq!(seen.len(), 2, "one refused subscription, one made again");
        assert_ne!(seen[0], seen[1], "the second subscription has a new id");
    }

    #[test]
    fn viewer_addresses_are_websocket_urls_with_a_port() {
        assert_eq!(
            parse_remote("ws://127.0.0.1:8765/"),
            Ok("ws://127.0.0.1:8765".into())
        );
        assert!(parse_remote("127.0.0.1:8765").is_err());
        assert!(parse_remote("ws://host").is_err());
        assert!(parse_remote("ws://:1").is_err());
    }
}
