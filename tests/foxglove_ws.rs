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
use sonarwall::source::sim::wire::load_scene;
use sonarwall::source::sim::{EchoModel, Simulator};
use sonarwall::source::{Event, Ping};
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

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

type Client = WebSocket<MaybeTlsStream<TcpStream>>;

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
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let stop = Arc::new(AtomicBool::new(false));
    // The benchmark's fake Tritech head, answering each mtSendData after 4 ms.
    let (sent, _) = crossbeam_channel::unbounded();
    let head = tritech_on_pty(
        master,
        pool_pings(),
        Duration::from_millis(4),
        sent,
        stop.clone(),
    );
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
    let mut err = BufReader::new(child.stderr.take().expect("stderr"));
    let url = loop {
        let mut line = String::new();
        assert!(
            err.read_line(&mut line).expect("stderr") > 0,
            "live ended before serving"
        );
        if let Some(u) = line
            .trim()
            .strip_prefix("sonarwall: serving the Foxglove WebSocket protocol on ")
        {
            break u.to_string();
        }
    };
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
