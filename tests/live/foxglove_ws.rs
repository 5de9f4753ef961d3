//! `live --headless --serve ws://127.0.0.1:PORT` on a fake Tritech head over a pty, watched by
//! WebSocket clients written here in the Foxglove WebSocket protocol: two clients get the
//! channel advertisements with their schema names and the messages they subscribed to, decoded
//! with the `foxglove` crate's own types; a third connecting and dropping mid-stream disturbs
//! neither them nor the run.

#![cfg(unix)]

use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use foxglove::Decode;
use foxglove::messages::SceneUpdate;
use serialport::{SerialPort, TTYPort};
use sonarwall::perf::fake_heads::tritech_on_pty;
use sonarwall::protocol::foxglove_ws;
use sonarwall::source::sim::wire::load_scene;
use sonarwall::source::sim::{EchoModel, Simulator};
use sonarwall::source::{Event, Ping};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

use crate::common;

/// The pool, one revolution per 200 pings, from a vehicle holding still.
fn pool_pings() -> Vec<Ping> {
    let mut scene = load_scene("pool").expect("scene");
    for w in &mut scene.trajectory {
        w.heading_deg = 0.0;
        w.ne = [0.0, 0.0];
    }
    scene.duration_s = 10.0;
    Simulator::new(scene, EchoModel::default(), 5)
        .filter_map(|e| match e {
            Event::Ping(p) => Some(p),
            _ => None,
        })
        .collect()
}

/// The benchmark's fake Tritech head on a pty, answering each mtSendData after 4 ms with the
/// pool: the slave end, the stop flag and the head's thread.
fn pool_head() -> (TTYPort, Arc<AtomicBool>, std::thread::JoinHandle<()>) {
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let stop = Arc::new(AtomicBool::new(false));
    let (sent, _) = crossbeam_channel::unbounded();
    let head = tritech_on_pty(
        master,
        pool_pings(),
        Duration::from_millis(4),
        sent,
        stop.clone(),
    );
    (slave, stop, head)
}

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

/// Reads a `live --serve` child's stderr until it says where it serves: the URL, and the rest
/// of its stderr (kept open so the child never blocks on it).
fn serving_url(child: &mut std::process::Child) -> (String, BufReader<std::process::ChildStderr>) {
    let mut err = BufReader::new(child.stderr.take().expect("stderr"));
    loop {
        let mut line = String::new();
        assert!(
            err.read_line(&mut line).expect("stderr") > 0,
            "live ended before serving"
        );
        if let Some(u) = line
            .trim()
            .strip_prefix("sonarwall: serving the Foxglove WebSocket protocol on ")
        {
            return (u.to_string(), err);
        }
    }
}

/// Connects with the SDK subprotocol, falling back to the older name; returns the client and the
/// subprotocol the server chose.
fn connect(url: &str) -> (Client, String) {
    for proto in ["foxglove.sdk.v1", "foxglove.websocket.v1"] {
        let mut req = url.into_client_request().expect("request");
        req.headers_mut()
            .insert("Sec-WebSocket-Protocol", proto.parse().expect("header"));
        if let Ok((ws, resp)) = tungstenite::connect(req) {
            if let MaybeTlsStream::Plain(s) = ws.get_ref() {
                let _ = s.set_read_timeout(Some(Duration::from_secs(5)));
            }
            let chosen = resp
                .headers()
                .get("Sec-WebSocket-Protocol")
                .and_then(|v| v.to_str().ok())
                .unwrap_or("")
                .to_string();
            return (ws, chosen);
        }
    }
    panic!("no Foxglove WebSocket server at {url}");
}

/// Reads until the advertisement of every channel named in `want`; returns topic → (id, schema).
fn advertised(ws: &mut Client, want: &[&str]) -> std::collections::BTreeMap<String, (u64, String)> {
    let mut chans = std::collections::BTreeMap::new();
    let t = Instant::now();
    while !want.iter().all(|w| chans.contains_key(*w)) {
        assert!(t.elapsed().as_secs() < 20, "advertised only {chans:?}");
        let Ok(Message::Text(text)) = ws.read() else {
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        if v["op"] == "advertise" {
            for c in v["channels"].as_array().into_iter().flatten() {
                chans.insert(
                    c["topic"].as_str().unwrap_or("").to_string(),
                    (
                        c["id"].as_u64().unwrap_or(0),
                        c["schemaName"].as_str().unwrap_or("").to_string(),
                    ),
                );
            }
        }
    }
    chans
}

/// Subscribes `sub` to channel `chan`.
fn subscribe(ws: &mut Client, sub: u64, chan: u64) {
    let msg = serde_json::json!({"op":"subscribe","subscriptions":[{"id":sub,"channelId":chan}]});
    ws.send(Message::Text(msg.to_string().into()))
        .expect("subscribe");
}

/// Reads `n` message-data frames of subscription `sub`; returns their payloads.
fn messages(ws: &mut Client, sub: u32, n: usize) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    let t = Instant::now();
    while out.len() < n {
        assert!(t.elapsed().as_secs() < 30, "only {} messages", out.len());
        let Ok(Message::Binary(b)) = ws.read() else {
            continue;
        };
        // op 1 = message data: u32 subscription id, u64 timestamp, payload.
        if b.len() >= 13 && b[0] == 1 && u32::from_le_bytes([b[1], b[2], b[3], b[4]]) == sub {
            out.push(b[13..].to_vec());
        }
    }
    out
}

#[test]
fn two_viewers_watch_a_live_dive_and_a_third_that_drops_disturbs_nothing() {
    let (slave, stop, head) = pool_head();
    let mut child = Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args([
            "live",
            "--headless",
            "--protocol",
            "tritech",
            "--seconds",
            "25",
            "--sonar",
        ])
        .arg(slave.name().expect("pty name"))
        .args(["--serve", "ws://127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("live");
    let (url, _err) = serving_url(&mut child);
    assert!(url.starts_with("ws://127.0.0.1:"), "{url}");
    let want = ["/walls", "/sonar/sweep", "/tf", "/target", "/extraction"];
    let mut clients: Vec<Client> = Vec::new();
    for _ in 0..2 {
        let (mut ws, proto) = connect(&url);
        assert!(proto.starts_with("foxglove."), "subprotocol {proto}");
        let ch = advertised(&mut ws, &want);
        assert_eq!(ch["/walls"].1, "foxglove.SceneUpdate");
        assert_eq!(ch["/sonar/sweep"].1, "foxglove.PointCloud");
        assert_eq!(ch["/tf"].1, "foxglove.FrameTransform");
        assert_eq!(ch["/target"].1, "sonarwall.Target");
        subscribe(&mut ws, 1, ch["/walls"].0);
        subscribe(&mut ws, 2, ch["/target"].0);
        clients.push(ws);
    }
    for ws in &mut clients {
        let scenes = messages(ws, 1, 20);
        let last = SceneUpdate::decode(&scenes[scenes.len() - 1][..]).expect("a SceneUpdate");
        assert!(last.entities.iter().any(|e| e.id == "vehicle"));
    }
    // A third viewer comes, subscribes and vanishes mid-stream.
    {
        let (mut ws, _) = connect(&url);
        let ch = advertised(&mut ws, &want);
        subscribe(&mut ws, 1, ch["/sonar/sweep"].0);
        let _ = messages(&mut ws, 1, 5);
        drop(ws); // no close handshake: the connection just goes
    }
    // The other two go on: the walls of the pool arrive, the target too.
    for ws in &mut clients {
        let scenes = messages(ws, 1, 200);
        let last = SceneUpdate::decode(&scenes[scenes.len() - 1][..]).expect("a SceneUpdate");
        let walls = last
            .entities
            .iter()
            .filter(|e| e.id.starts_with("wall-"))
            .count();
        assert!(walls >= 4, "{walls} walls after the drop");
        let targets = messages(ws, 2, 5);
        let t: serde_json::Value = serde_json::from_slice(&targets[4]).expect("target JSON");
        assert_eq!(t["valid"], true, "{t}");
    }
    drop(clients);
    let _ = child.kill();
    let out = child.wait_with_output().expect("live output");
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    drop(slave);
    let lines = String::from_utf8_lossy(&out.stdout).lines().count();
    assert!(lines >= 1, "the run kept printing its lines");
}

/// A live pipeline on the fake head over a pty, serving at a free loopback port.
struct Served {
    pipeline: sonarwall::runtime::LivePipeline,
    stop: Arc<AtomicBool>,
    head: std::thread::JoinHandle<()>,
    _slave: TTYPort,
    url: String,
}

fn serve_pool(control: bool) -> Served {
    use sonarwall::source::live::SerialConfig;
    use sonarwall::source::live::heading::HeadingInput;
    let (slave, stop, head) = pool_head();
    let pipeline = sonarwall::runtime::live::start(sonarwall::runtime::LiveConfig {
        serial: SerialConfig {
            port: slave.name().expect("pty name"),
            baud: 115_200,
            protocol: sonarwall::source::WireProtocol::Tritech,
            configure: None,
            options: Default::default(),
        },
        heading: HeadingInput::None,
        dvl: None,
        params: sonarwall::engine::Params::default(),
        every: sonarwall::report::Every::Scan,
        controller: None,
        record: None,
        forward: false,
        serve: Some("ws://127.0.0.1:0".into()),
        serve_control: control,
        drive: None,
    })
    .expect("pipeline");
    let port = pipeline.engine.serve_port.expect("serving");
    Served {
        pipeline,
        stop,
        head,
        _slave: slave,
        url: format!("ws://127.0.0.1:{port}"),
    }
}

impl Served {
    fn finish(self) {
        drop(self.pipeline);
        self.stop.store(true, Ordering::Relaxed);
        let _ = self.head.join();
    }
}

#[test]
fn a_second_console_shows_the_remote_walls() {
    use sonarwall::ui::StartSource;
    let served = serve_pool(false);
    let mut h = common::console(StartSource::Remote(served.url.clone()), 1366.0, 768.0);
    let t = Instant::now();
    loop {
        h.run_steps(1);
        let s = h.state().session.as_ref().expect("session");
        if s.len() > 400 && s.snapshot().walls.len() >= 4 {
            break;
        }
        assert!(
            t.elapsed().as_secs() < 60,
            "the viewer has {} pings and {} walls; {:?}",
            s.len(),
            s.snapshot().walls.len(),
            s.live_status()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let s = h.state().session.as_ref().expect("session");
    assert!(s.is_remote());
    let (st, _) = s.live_status().expect("a live source");
    assert_eq!(
        st.state,
        sonarwall::source::live::SourceState::Streaming,
        "{st:?}"
    );
    assert!(
        st.device
            .as_deref()
            .is_some_and(|d| d.contains("sonarwall"))
    );
    // The walls shown are the remote's: its ids and lines.
    let remote = served
        .pipeline
        .engine
        .latest
        .lock()
        .expect("latest")
        .clone()
        .expect("the remote extracted");
    let shown = s.snapshot();
    for w in &shown.walls {
        let r = remote
            .walls
            .iter()
            .find(|r| r.id == w.id)
            .unwrap_or_else(|| panic!("wall {} is not one of the remote's", w.id));
        assert!((r.line.rho_m - w.line.rho_m).abs() < 0.1, "{r:?} vs {w:?}");
    }
    assert_eq!(
        shown.target.map(|t| t.id),
        remote.target.map(|t| t.id),
        "the remote's target"
    );
    // Drawn on the sweep, and listed in the inspector with the remote's target id.
    h.run_steps(2);
    let drawn = drawn_walls(&h);
    assert!(drawn >= 4, "{drawn} walls drawn");
    let tid = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.snapshot().target)
        .expect("target")
        .id;
    use egui_kittest::kittest::Queryable;
    let _ = h.get_by_label(&format!("{tid} target"));
    // Paused, the viewer's own engine takes the remote's parameters and finds the walls too.
    h.state_mut().command(sonarwall::console::Command::Pause);
    h.run_steps(2);
    let s = h.state().session.as_ref().expect("session");
    assert!(
        s.snapshot().walls.len() >= 4,
        "paused: {:?}",
        s.snapshot().walls.len()
    );
    drop(h);
    served.finish();
}

/// Wall segments drawn on the sweep (3-px line segments).
fn drawn_walls(h: &egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp>) -> usize {
    h.output()
        .shapes
        .iter()
        .filter(|cs| matches!(&cs.shape, egui::Shape::LineSegment { stroke, .. } if stroke.width == 3.0))
        .count()
}

/// Sends a parameter change; returns the server's answer (parameterValues or status).
fn set_threshold(ws: &mut Client, value: i64) -> serde_json::Value {
    let msg = serde_json::json!({"op":"setParameters","id":"t1",
        "parameters":[{"name":"filter.threshold","value":value}]});
    ws.send(Message::Text(msg.to_string().into()))
        .expect("send");
    let t = Instant::now();
    loop {
        assert!(t.elapsed().as_secs() < 10, "no answer to setParameters");
        if let Ok(Message::Text(text)) = ws.read() {
            let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
            if v["op"] == "parameterValues" || v["op"] == "status" {
                return v;
            }
        }
    }
}

#[test]
fn clients_change_parameters_only_with_serve_control() {
    // Read-only: the server refuses, the engine keeps its threshold.
    let served = serve_pool(false);
    let (mut ws, _) = connect(&served.url);
    let v = set_threshold(&mut ws, 97);
    assert_eq!(v["op"], "status", "{v}");
    assert_eq!(v["level"], 2, "an error: {v}");
    drop(ws);
    served.finish();
    // With control: the change is answered, reaches the engine, and goes out on /params.
    let served = serve_pool(true);
    let (mut ws, _) = connect(&served.url);
    let ch = advertised(&mut ws, &["/params"]);
    subscribe(&mut ws, 1, ch["/params"].0);
    let v = set_threshold(&mut ws, 97);
    assert_eq!(v["op"], "parameterValues", "{v}");
    assert_eq!(v["parameters"][0]["name"], "filter.threshold");
    assert_eq!(v["parameters"][0]["value"], 97);
    let t = Instant::now();
    loop {
        let p = messages(&mut ws, 1, 1);
        let params: sonarwall::engine::Params = serde_json::from_slice(&p[0]).expect("params");
        if params.filter.threshold == 97 {
            break;
        }
        assert!(
            t.elapsed().as_secs() < 20,
            "the change never reached /params"
        );
    }
    // A value out of range is refused and the answer keeps the value in force.
    let v = set_threshold(&mut ws, 999);
    assert_eq!(v["parameters"][0]["value"], 97, "{v}");
    drop(ws);
    served.finish();
}

#[test]
fn a_console_serves_the_replay_it_plays() {
    use sonarwall::console::{Command as C, Session};
    let mut s = Session::demo(sonarwall::engine::Params::default()).expect("demo");
    s.command(C::Serve(Some(("ws://127.0.0.1:0".into(), false))));
    assert_eq!(s.take_error(), None);
    let (url, _) = s.serving().expect("serving");
    let (mut ws, _) = connect(&url);
    if let MaybeTlsStream::Plain(t) = ws.get_ref() {
        t.set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
    }
    s.command(C::Speed(10.0));
    s.command(C::Play);
    // Channels come as they appear (the raw one with the first frame): subscribe as advertised.
    let (mut raw, mut lines, mut first_raw) = (0usize, Vec::<serde_json::Value>::new(), None);
    let mut subscribed = std::collections::BTreeMap::new();
    let mut topic_of = std::collections::BTreeMap::new();
    let mut next_sub = 1u64;
    let t = Instant::now();
    while raw < 100 || lines.is_empty() {
        assert!(
            t.elapsed().as_secs() < 30,
            "{raw} raw frames, {} lines; subscribed to {subscribed:?}",
            lines.len()
        );
        s.tick(0.02);
        match ws.read() {
            Ok(Message::Text(text)) => {
                let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
                // A subscribe that overtook the server's registration of a channel it had
                // just advertised is refused (the SDK's race): subscribe again, as a viewer does.
                if let Some(ch) = v["message"].as_str().and_then(foxglove_ws::refused_channel)
                    && let Some(topic) = topic_of.get(&ch).cloned()
                {
                    subscribe(&mut ws, next_sub, ch);
                    subscribed.insert(topic, next_sub);
                    next_sub += 1;
                }
                for c in v["channels"].as_array().into_iter().flatten() {
                    let topic = c["topic"].as_str().unwrap_or("").to_string();
                    if (topic == "/sonar/raw" || topic == "/extraction")
                        && !subscribed.contains_key(&topic)
                    {
                        let (sub, id) = (next_sub, c["id"].as_u64().expect("id"));
                        next_sub += 1;
                        subscribe(&mut ws, sub, id);
                        topic_of.insert(id, topic.clone());
                        assert!(
                            topic != "/sonar/raw" || c["metadata"]["protocol"] == "tritech",
                            "the raw channel names its protocol: {c}"
                        );
                        subscribed.insert(topic, sub);
                    }
                }
            }
            Ok(Message::Binary(b)) if b.len() > 13 => {
                let sub = u64::from(u32::from_le_bytes([b[1], b[2], b[3], b[4]]));
                if Some(&sub) == subscribed.get("/sonar/raw") {
                    raw += 1;
                    first_raw.get_or_insert(b[13..].to_vec());
                } else if Some(&sub) == subscribed.get("/extraction") {
                    lines.push(serde_json::from_slice(&b[13..]).expect("an extraction line"));
                }
            }
            _ => {}
        }
    }
    // The raw frames are the recording's own bytes: a Tritech frame starts with '@'.
    assert_eq!(first_raw.and_then(|b| b.first().copied()), Some(b'@'));
    let last = &lines[lines.len() - 1];
    assert!(
        last["walls"].as_array().is_some_and(|w| !w.is_empty()),
        "{last}"
    );
    s.command(C::Serve(None));
    assert!(s.serving().is_none());
}

/// A viewer that subscribes to every `/extraction` channel as it is advertised (again, when the
/// server refuses a subscription in its advertise/register race) and collects the lines.
struct ExtractionViewer {
    ws: Client,
    topic_of: std::collections::BTreeMap<u64, String>,
    next_sub: u64,
    subs: std::collections::BTreeSet<u64>,
}

impl ExtractionViewer {
    fn connect(url: &str) -> Self {
        let (ws, _) = connect(url);
        if let MaybeTlsStream::Plain(t) = ws.get_ref() {
            t.set_read_timeout(Some(Duration::from_millis(10)))
                .expect("timeout");
        }
        Self {
            ws,
            topic_of: Default::default(),
            next_sub: 1,
            subs: Default::default(),
        }
    }

    fn subscribe(&mut self, chan: u64) {
        subscribe(&mut self.ws, self.next_sub, chan);
        self.subs.insert(self.next_sub);
        self.next_sub += 1;
    }

    /// The extraction lines that arrived since the last call.
    fn poll(&mut self) -> Vec<serde_json::Value> {
        let mut out = Vec::new();
        for _ in 0..200 {
            match self.ws.read() {
                Ok(Message::Text(text)) => {
                    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
                    if let Some(ch) = v["message"].as_str().and_then(foxglove_ws::refused_channel)
                        && self.topic_of.contains_key(&ch)
                    {
                        self.subscribe(ch);
                    }
                    for c in v["channels"].as_array().into_iter().flatten() {
                        let (topic, id) = (c["topic"].as_str().unwrap_or(""), c["id"].as_u64());
                        if let Some(id) = id.filter(|_| topic == "/extraction")
                            && !self.topic_of.contains_key(&id)
                        {
                            self.topic_of.insert(id, topic.to_string());
                            self.subscribe(id);
                        }
                    }
                }
                Ok(Message::Binary(b)) if b.len() > 13 && b[0] == 1 => {
                    let sub = u64::from(u32::from_le_bytes([b[1], b[2], b[3], b[4]]));
                    if self.subs.contains(&sub) {
                        out.push(serde_json::from_slice(&b[13..]).expect("an extraction line"));
                    }
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
        out
    }
}

/// The ρ of each wall, to the centimetre, in order.
fn wall_rhos(line: &serde_json::Value) -> Vec<i64> {
    let mut v: Vec<i64> = line["walls"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|w| w["rho_m"].as_f64())
        .map(|r| (r * 100.0).round() as i64)
        .collect();
    v.sort();
    v
}

/// The same walls, each ρ within a centimetre (the line rounds ρ; the snapshot does not).
fn same_walls(a: &[i64], b: &[i64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1)
}

#[test]
fn a_console_serves_on_the_same_port_across_three_changes_of_source() {
    use common::tcp_head::{TcpHead, pool_pings, tritech_at};
    use sonarwall::console::{Command as C, LiveStart};
    use sonarwall::source::live::heading::HeadingInput;
    use sonarwall::ui::{ServeRequest, StartSource};
    let mut h = common::console(StartSource::Demo, 1366.0, 768.0);
    h.state_mut().serve(Some(ServeRequest {
        spec: "ws://127.0.0.1:0".into(),
        control: false,
    }));
    h.run_steps(1);
    let served = |h: &egui_kittest::Harness<'static, sonarwall::ui::ConsoleApp>| {
        h.state().session.as_ref().and_then(|s| s.serving())
    };
    let (url, _) = served(&h).expect("serving the demo");
    let mut viewer = ExtractionViewer::connect(&url);
    let heads = [
        TcpHead::start(pool_pings(), Duration::from_millis(3)),
        TcpHead::start(pool_pings(), Duration::from_millis(3)),
    ];
    let live = |head: &TcpHead| {
        StartSource::Live(Box::new(LiveStart::new(
            tritech_at(head.addr),
            HeadingInput::None,
        )))
    };
    let sources = [
        None,
        Some(live(&heads[0])),
        Some(StartSource::Simulator("tunnel".into())),
        Some(live(&heads[1])),
    ];
    let mut previous: Option<Vec<i64>> = None;
    for (k, source) in sources.into_iter().enumerate() {
        if let Some(src) = source {
            h.state_mut().open(src);
        }
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
        h.state_mut().command(C::Speed(10.0));
        h.state_mut().command(C::Play);
        assert_eq!(
            served(&h).map(|s| s.0),
            Some(url.clone()),
            "source {k} is served at the same address"
        );
        // A line with the walls this source shows reaches the viewer connected from the start.
        let t = Instant::now();
        let shown = loop {
            assert!(
                t.elapsed().as_secs() < 60,
                "source {k}: no line with its walls reached the viewer"
            );
            h.run_steps(1);
            let s = h.state().session.as_ref().expect("session");
            let now: Vec<i64> = {
                let mut v: Vec<i64> = s
                    .snapshot()
                    .walls
                    .iter()
                    .map(|w| (w.line.rho_m * 100.0).round() as i64)
                    .collect();
                v.sort();
                v
            };
            if now.len() < 2 || previous.as_ref() == Some(&now) {
                continue;
            }
            if viewer
                .poll()
                .iter()
                .any(|l| same_walls(&wall_rhos(l), &now))
            {
                break now;
            }
        };
        assert_ne!(previous.as_ref(), Some(&shown));
        previous = Some(shown);
    }
    assert!(served(&h).is_some_and(|(_, clients)| clients >= 1));
}

#[test]
fn a_served_moving_dive_grows_the_tunnel_map_in_the_viewer() {
    use sonarwall::console::{Command, Session};
    use sonarwall::engine::Params;
    let dir = std::env::temp_dir().join(format!("sonarwall-served-map-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("dive.mcap");
    common::simulate_mcap(common::moving_pool(30.0), 4, &path);
    let mut s = Session::open(&path, Params::default()).expect("open");
    s.command(Command::Pause);
    s.command(Command::Home);
    s.command(Command::Serve(Some(("ws://127.0.0.1:0".into(), false))));
    assert_eq!(s.take_error(), None);
    let (url, _) = s.serving().expect("serving");
    let (mut ws, _) = connect(&url);
    let ch = advertised(&mut ws, &["/map"]);
    assert_eq!(ch["/map"].1, "foxglove.SceneUpdate");
    subscribe(&mut ws, 1, ch["/map"].0);
    // The dive played at 8×: a map entity every 5 s of it.
    std::thread::sleep(Duration::from_millis(300));
    s.command(Command::Play);
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(6) && !s.at_end() {
        s.tick(0.08);
        std::thread::sleep(Duration::from_millis(10));
    }
    let maps = messages(&mut ws, 1, 3);
    let mut ids = std::collections::BTreeSet::new();
    for m in &maps {
        let u = SceneUpdate::decode(&m[..]).expect("a SceneUpdate");
        assert!(u.deletions.is_empty(), "the map accumulates");
        for e in &u.entities {
            assert!(ids.insert(e.id.clone()), "a new entity each time");
            assert_eq!(e.frame_id, "world");
            for p in e.lines.iter().flat_map(|l| &l.points) {
                assert!(
                    (p.x - 70.0).abs() < 8.0 && (p.y - 40.0).abs() < 8.0,
                    "{p:?}"
                );
            }
        }
    }
    drop(ws);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Resident memory of process `pid` (bytes), from /proc.
#[cfg(target_os = "linux")]
fn rss_of(pid: u32) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/statm"))
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4096)
}

/// Datagrams received on `sock` until `stop`: their arrival times.
fn count_datagrams(
    sock: std::net::UdpSocket,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<Vec<Instant>> {
    std::thread::spawn(move || {
        let _ = sock.set_read_timeout(Some(Duration::from_millis(50)));
        let mut buf = [0u8; 65536];
        let mut at = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            if sock.recv(&mut buf).is_ok() {
                at.push(Instant::now());
            }
        }
        at
    })
}

/// The bound on what three viewers that never read may add to the server's resident memory:
/// each one's queue holds at most `serve::MESSAGE_BACKLOG` messages (the README's figure).
#[cfg(target_os = "linux")]
const SLOW_VIEWERS_RSS_BOUND: u64 = 64 << 20;

#[cfg(target_os = "linux")]
#[test]
fn viewers_that_never_read_keep_the_server_bounded_and_the_controller_at_its_rate() {
    let (slave, stop, head) = pool_head();
    let ctl = std::net::UdpSocket::bind("127.0.0.1:0").expect("controller socket");
    let ctl_addr = ctl.local_addr().expect("addr");
    let ctl_stop = Arc::new(AtomicBool::new(false));
    let datagrams = count_datagrams(ctl, ctl_stop.clone());
    let mut child = Command::new(env!("CARGO_BIN_EXE_sonarwall"))
        .args(["live", "--headless", "--protocol", "tritech"])
        .args(["--seconds", "45", "--sonar"])
        .arg(slave.name().expect("pty name"))
        .args(["--serve", "ws://127.0.0.1:0"])
        .arg("--controller")
        .arg(format!("udp://{ctl_addr}"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("live");
    let (url, mut err) = serving_url(&mut child);
    // Keep draining stderr so the child never blocks on it.
    let drain = std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut rest);
        rest
    });
    let pid = child.id();
    // The controller's rate with no viewer: 4 s once it streams.
    std::thread::sleep(Duration::from_secs(4));
    let rss_before = rss_of(pid);
    let t_quiet = Instant::now();
    std::thread::sleep(Duration::from_secs(4));
    let quiet = (t_quiet, Instant::now());
    // Three viewers subscribe to every channel and never read again.
    let mut viewers = Vec::new();
    for _ in 0..3 {
        let (mut ws, _) = connect(&url);
        let ch = advertised(&mut ws, &["/walls", "/sonar/sweep", "/tf", "/target"]);
        for (sub, (id, _)) in ch.values().enumerate() {
            subscribe(&mut ws, sub as u64 + 1, *id);
        }
        viewers.push(ws);
    }
    let mut samples = Vec::new();
    let t_slow = Instant::now();
    while t_slow.elapsed() < Duration::from_secs(24) {
        samples.push(rss_of(pid));
        std::thread::sleep(Duration::from_millis(500));
    }
    let slow = (t_slow + Duration::from_secs(8), Instant::now());
    let rss_peak = samples.iter().copied().max().unwrap_or(0);
    let late = &samples[samples.len() / 2..];
    let late_growth = late.iter().max().unwrap_or(&0) - late.iter().min().unwrap_or(&0);
    let _ = child.kill();
    let _ = child.wait();
    let _ = drain.join();
    ctl_stop.store(true, Ordering::Relaxed);
    stop.store(true, Ordering::Relaxed);
    let _ = head.join();
    drop(viewers);
    drop(slave);
    let times = datagrams.join().expect("counter");
    let rate = |(a, b): (Instant, Instant)| {
        times.iter().filter(|&&t| t >= a && t < b).count() as f64 / (b - a).as_secs_f64()
    };
    let (r_quiet, r_slow) = (rate(quiet), rate(slow));
    eprintln!(
        "controller {r_quiet:.1}/s alone, {r_slow:.1}/s with three stuck viewers; resident \
         {} MB before, {} MB at most, {} kB growth over the last 12 s",
        rss_before >> 20,
        rss_peak >> 20,
        late_growth >> 10
    );
    assert!(r_quiet > 1.0, "the controller was fed: {r_quiet:.1}/s");
    assert!(
        r_slow >= 0.8 * r_quiet,
        "stuck viewers slowed the controller: {r_slow:.1}/s from {r_quiet:.1}/s"
    );
    assert!(
        rss_peak.saturating_sub(rss_before) <= SLOW_VIEWERS_RSS_BOUND,
        "three stuck viewers added {} MB (bound {} MB)",
        rss_peak.saturating_sub(rss_before) >> 20,
        SLOW_VIEWERS_RSS_BOUND >> 20
    );
    assert!(
        late_growth <= 8 << 20,
        "memory still grew by {} MB in the last 12 s",
        late_growth >> 20
    );
}

#[test]
fn a_remote_viewer_keeps_its_clock_and_the_vehicle_s_track_across_a_change_of_source() {
    use common::tcp_head::{TcpHead, pool_pings, tritech_at};
    use sonarwall::console::{Command as C, LiveStart, Session};
    use sonarwall::source::live::heading::HeadingInput;
    use sonarwall::ui::{ServeRequest, StartSource};
    // A console on a live head (times since 1970) serving; a viewer of its extraction lines
    // and a second console watching it.
    let head = TcpHead::start(pool_pings(), Duration::from_millis(3));
    let live = StartSource::Live(Box::new(LiveStart::new(
        tritech_at(head.addr),
        HeadingInput::None,
    )));
    let mut h = common::console(live, 1366.0, 768.0);
    h.state_mut().serve(Some(ServeRequest {
        spec: "ws://127.0.0.1:0".into(),
        control: false,
    }));
    h.run_steps(1);
    let (url, _) = h
        .state()
        .session
        .as_ref()
        .and_then(|s| s.serving())
        .expect("serving");
    let mut lines = ExtractionViewer::connect(&url);
    let mut viewer = Session::remote(&url, sonarwall::engine::Params::default()).expect("viewer");
    let t = Instant::now();
    while viewer.len() < 100 {
        assert!(t.elapsed().as_secs() < 60, "the viewer got no live pings");
        h.run_steps(1);
        viewer.tick(0.02);
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = lines.poll();
    // The console opens the demo (a moving dive with navigation, times from 0 s).
    h.state_mut().open(StartSource::Demo);
    h.state_mut().command(C::Speed(10.0));
    h.state_mut().command(C::Play);
    let before = viewer.len();
    let (mut times, mut tracked) = (Vec::new(), false);
    let t = Instant::now();
    while times.len() < 20 || !tracked {
        assert!(
            t.elapsed().as_secs() < 90,
            "after the change: {} lines ({:?}…), the viewer's track {tracked}",
            times.len(),
            times.first()
        );
        h.run_steps(1);
        viewer.tick(0.02);
        times.extend(
            lines
                .poll()
                .iter()
                .filter(|l| l["position_ne"].is_array())
                .filter_map(|l| l["time_s"].as_f64()),
        );
        tracked = viewer.len() > before + 100 && viewer.trail(5.0).len() >= 2;
        std::thread::sleep(Duration::from_millis(10));
    }
    // The demo's lines count from its first ping, as `extract` prints them: 0–80 s.
    assert!(
        times.iter().all(|t| (0.0..=81.0).contains(t)),
        "times after the change {:?}",
        &times[..times.len().min(5)]
    );
    // The viewer places the demo's pings where the vehicle was: its navigation came through,
    // and the track of the last 5 s runs north (the demo swims north at 8 cm/s).
    let trail = viewer.trail(5.0);
    let first = trail.first().expect("a track");
    assert!(
        (-0.8..-0.1).contains(&first[0]) && first[1].abs() < 0.2,
        "the viewer's vehicle 5 s ago, from where it is now: {first:?}"
    );
    drop(viewer);
    drop(h);
}
