//! A Foxglove WebSocket viewer for the latency benchmark: connects to a `--serve` server,
//! subscribes to every channel advertised and reads until stopped, as a Foxglove app watching
//! the dive would.

use std::net::TcpStream;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::protocol::foxglove_ws;
use tungstenite::client::IntoClientRequest;
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};

/// A viewer thread; `received` counts the message-data frames it read.
pub struct Viewer {
    stop: Arc<AtomicBool>,
    /// Message-data frames received.
    pub received: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

fn open(url: &str) -> Result<WebSocket<MaybeTlsStream<TcpStream>>, String> {
    let mut req = url.into_client_request().map_err(|e| e.to_string())?;
    req.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        tungstenite::http::HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (ws, _) = tungstenite::connect(req).map_err(|e| format!("{url}: {e}"))?;
    if let MaybeTlsStream::Plain(s) = ws.get_ref() {
        s.set_read_timeout(Some(Duration::from_millis(50)))
            .map_err(|e| e.to_string())?;
    }
    Ok(ws)
}

impl Viewer {
    /// Connects to `url` (`ws://127.0.0.1:PORT`) and starts reading.
    pub fn connect(url: &str) -> Result<Self, String> {
        let mut ws = open(url)?;
        let stop = Arc::new(AtomicBool::new(false));
        let received = Arc::new(AtomicU64::new(0));
        let (s2, r2) = (stop.clone(), received.clone());
        let thread = std::thread::spawn(move || {
            let (mut next_sub, mut resubscribed) = (1u64, 0u32);
            while !s2.load(Ordering::Relaxed) {
                match ws.read() {
                    Ok(Message::Text(t)) => {
                        let Ok(v) = serde_json::from_str::<serde_json::Value>(&t) else {
                            continue;
                        };
                        // Every channel advertised; and one whose subscription the server
                        // refused in its advertise/register race, again (a few times at most).
                        let refused = v["message"].as_str().and_then(foxglove_ws::refused_channel);
                        let ids: Vec<u64> = if v["op"] == "advertise" {
                            (v["channels"].as_array().into_iter().flatten())
                                .filter_map(|c| c["id"].as_u64())
                                .collect()
                        } else if let Some(ch) = refused
                            && resubscribed < foxglove_ws::MAX_RESUBSCRIBE
                        {
                            resubscribed += 1;
                            vec![ch]
                        } else {
                            continue;
                        };
                        let subs: Vec<serde_json::Value> = ids
                            .into_iter()
                            .map(|id| {
                                next_sub += 1;
                                serde_json::json!({"id": next_sub, "channelId": id})
                            })
                            .collect();
                        let msg = serde_json::json!({"op": "subscribe", "subscriptions": subs});
                        if ws.send(Message::Text(msg.to_string().into())).is_err() {
                            return;
                        }
                    }
                    Ok(Message::Binary(b)) if b.first() == Some(&1) => {
                        r2.fetch_add(1, Ordering::Relaxed);
                    }
                    Ok(_) => {}
                    Err(tungstenite::Error::Io(e))
                        if matches!(
                            e.kind(),
                            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                        ) => {}
                    Err(_) => return,
                }
            }
            let _ = ws.close(None);
        });
        Ok(Self {
            stop,
            received,
            thread: Some(thread),
        })
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
