//! The client's side of the Foxglove WebSocket protocol (`foxglove.sdk.v1`, formerly
//! `foxglove.websocket.v1`), as far as a viewer needs it: the server's JSON text messages
//! (`serverInfo`, `advertise`, `unadvertise`, `status`), the client's `subscribe` and
//! `unsubscribe`, and the binary message-data frame (opcode 1: u32 subscription id, u64 log time
//! in ns, payload; little-endian). Encoders for the server's side are here too, for tests.

use std::collections::BTreeMap;

/// Subprotocols offered, newest first (the server picks one).
pub const SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.websocket.v1"];

/// Opcode of a message-data frame.
const MESSAGE_DATA: u8 = 1;
/// Opcode byte, subscription id and log time before the payload.
const HEADER: usize = 1 + 4 + 8;

/// One channel the server offers.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct AdvertisedChannel {
    /// Channel id, used to subscribe.
    pub id: u64,
    /// Topic (`/sonar/raw`, `/walls`, …).
    pub topic: String,
    /// Message encoding (`json`, `protobuf`, `application/octet-stream`, …).
    pub encoding: String,
    /// Schema name (`foxglove.SceneUpdate`, …); may be empty.
    #[serde(default)]
    pub schema_name: String,
    /// Channel metadata (`protocol` = `tritech` on `/sonar/raw`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub metadata: BTreeMap<String, String>,
}

/// A text message from the server.
#[derive(Debug, Clone, PartialEq)]
pub enum ServerText {
    /// The server's name and capabilities.
    ServerInfo {
        /// Server name.
        name: String,
    },
    /// Channels now offered.
    Advertise(Vec<AdvertisedChannel>),
    /// Channels withdrawn.
    Unadvertise(Vec<u64>),
    /// A status line (level 0 info, 1 warning, 2 error).
    Status {
        /// Level.
        level: u8,
        /// Text.
        message: String,
    },
    /// Anything a viewer does not need (parameters, services, time…).
    Other(String),
}

/// Parses a server text message; the error names what was wrong.
pub fn parse_text(text: &str) -> Result<ServerText, String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let op = v["op"]
        .as_str()
        .ok_or_else(|| "a text message without \"op\"".to_string())?;
    Ok(match op {
        "serverInfo" => ServerText::ServerInfo {
            name: v["name"].as_str().unwrap_or("").to_string(),
        },
        "advertise" => {
            let channels = v["channels"]
                .as_array()
                .ok_or_else(|| "advertise without \"channels\"".to_string())?;
            // A channel this client cannot read is left out, not a reason to drop the others.
            ServerText::Advertise(
                channels
                    .iter()
                    .filter_map(|c| serde_json::from_value(c.clone()).ok())
                    .collect(),
            )
        }
        "unadvertise" => ServerText::Unadvertise(
            v["channelIds"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(serde_json::Value::as_u64)
                .collect(),
        ),
        "status" => ServerText::Status {
            level: v["level"].as_u64().unwrap_or(0).min(2) as u8,
            message: v["message"].as_str().unwrap_or("").to_string(),
        },
        other => ServerText::Other(other.to_string()),
    })
}

/// The client's request for `(subscription id, channel id)` pairs.
pub fn subscribe(subs: &[(u32, u64)]) -> String {
    let list: Vec<serde_json::Value> = subs
        .iter()
        .map(|&(id, ch)| serde_json::json!({"id": id, "channelId": ch}))
        .collect();
    serde_json::json!({"op": "subscribe", "subscriptions": list}).to_string()
}

/// The channel of a subscription the server refused with the status "Unknown channel ID: N"
/// (the Foxglove SDK's words). For a channel it has just advertised this is a race inside the
/// server — it sends the advertisement before it registers the channel, so a quick subscribe
/// can arrive first — and the subscription is simply lost; the viewer subscribes again.
pub fn refused_channel(status_message: &str) -> Option<u64> {
    status_message
        .strip_prefix("Unknown channel ID: ")?
        .trim()
        .parse()
        .ok()
}

/// How many refused subscriptions a client makes again per connection; more means the channel
/// really is gone or the server keeps refusing.
pub const MAX_RESUBSCRIBE: u32 = 16;

/// The client's request to end subscriptions.
pub fn unsubscribe(ids: &[u32]) -> String {
    serde_json::json!({"op": "unsubscribe", "subscriptionIds": ids}).to_string()
}

/// One message of a subscribed channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageData<'a> {
    /// The subscription it belongs to.
    pub subscription: u32,
    /// Log time (ns).
    pub log_time_ns: u64,
    /// The message, in the channel's encoding.
    pub payload: &'a [u8],
}

/// Reads a binary frame; None when it is not message data or too short to be.
pub fn parse_binary(b: &[u8]) -> Option<MessageData<'_>> {
    if b.len() < HEADER || b[0] != MESSAGE_DATA {
        return None;
    }
    let sub = u32::from_le_bytes(b[1..5].try_into().ok()?);
    let t = u64::from_le_bytes(b[5..13].try_into().ok()?);
    Some(MessageData {
        subscription: sub,
        log_time_ns: t,
        payload: &b[HEADER..],
    })
}

/// The server's message-data frame (for tests and fakes).
pub fn encode_message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.push(MESSAGE_DATA);
    out.extend_from_slice(&subscription.to_le_bytes());
    out.extend_from_slice(&log_time_ns.to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// A server status line (for tests and fakes).
pub fn encode_status(level: u8, message: &str) -> String {
    serde_json::json!({"op": "status", "level": level, "message": message}).to_string()
}

/// The server's advertisement of `channels` (for tests and fakes).
pub fn encode_advertise(channels: &[AdvertisedChannel]) -> String {
    let list: Vec<serde_json::Value> = channels
        .iter()
        .map(|c| {
            let mut v = serde_json::to_value(c).unwrap_or_default();
            v["schema"] = serde_json::Value::String(String::new());
            v
        })
        .collect();
    serde_json::json!({"op": "advertise", "channels": list}).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw() -> AdvertisedChannel {
        AdvertisedChannel {
            id: 3,
            topic: "/sonar/raw".into(),
            encoding: "application/octet-stream".into(),
            schema_name: String::new(),
            metadata: BTreeMap::from([("protocol".into(), "tritech".into())]),
        }
    }

    #[test]
    fn advertisements_round_trip_with_their_metadata() {
        let text = encode_advertise(&[raw()]);
        assert_eq!(parse_text(&text), Ok(ServerText::Advertise(vec![raw()])));
    }

    #[test]
    fn an_unreadable_channel_leaves_the_others() {
        let text = r#"{"op":"advertise","channels":[{"id":"x"},{"id":4,"topic":"/walls","encoding":"protobuf","schemaName":"foxglove.SceneUpdate","schema":""}]}"#;
        let ServerText::Advertise(ch) = parse_text(text).expect("parses") else {
            panic!("not an advertisement");
        };
        assert_eq!(ch.len(), 1);
        assert_eq!(ch[0].topic, "/walls");
    }

    #[test]
    fn bad_text_is_an_error_not_a_panic() {
        assert!(parse_text("{").is_err());
        assert!(parse_text("{\"channels\":[]}").is_err());
        assert!(parse_text("{\"op\":\"advertise\"}").is_err());
        assert_eq!(
            parse_text(r#"{"op":"time","timestamp":5}"#),
            Ok(ServerText::Other("time".into()))
        );
    }

    #[test]
    fn message_data_round_trips_and_short_frames_are_refused() {
        let b = encode_message_data(7, 1_234_567_890, b"abc");
        assert_eq!(
            parse_binary(&b),
            Some(MessageData {
                subscription: 7,
                log_time_ns: 1_234_567_890,
                payload: b"abc"
            })
        );
        assert_eq!(parse_binary(&b[..12]), None);
        let mut other = b.clone();
        other[0] = 2; // time
        assert_eq!(parse_binary(&other), None);
        assert!(parse_binary(&encode_message_data(1, 0, b"")).is_some());
    }

    #[test]
    fn a_refused_subscription_names_its_channel() {
        let text = encode_status(2, "Unknown channel ID: 10");
        let Ok(ServerText::Status { level, message }) = parse_text(&text) else {
            panic!("not a status");
        };
        assert_eq!((level, refused_channel(&message)), (2, Some(10)));
        assert_eq!(refused_channel("Unknown channel ID: x"), None);
        assert_eq!(
            refused_channel("Client is already subscribed to channel 10"),
            None
        );
        assert_eq!(refused_channel(""), None);
    }

    #[test]
    fn subscriptions_are_what_the_protocol_names() {
        let v: serde_json::Value = serde_json::from_str(&subscribe(&[(1, 9)])).expect("json");
        assert_eq!(v["op"], "subscribe");
        assert_eq!(v["subscriptions"][0]["channelId"], 9);
        let v: serde_json::Value = serde_json::from_str(&unsubscribe(&[1])).expect("json");
        assert_eq!(v["subscriptionIds"][0], 1);
    }
}
