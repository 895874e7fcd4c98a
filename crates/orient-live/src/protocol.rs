//! The messages of the Foxglove WebSocket protocol v1 that a publishing server needs, from the
//! specification (`foxglove/ws-protocol`, `docs/spec.md`, "Foxglove WebSocket protocol v1"):
//!
//! - the subprotocol [`SUBPROTOCOL`] (`foxglove.websocket.v1`), which the client offers in the
//!   `Sec-WebSocket-Protocol` header of the handshake and the server must select ("Protocol
//!   overview");
//! - from the server, JSON text messages with a field `op`: *Server Info* (always sent first,
//!   [`server_info`]), *Advertise* (the channels, at least one sent on connection,
//!   [`advertise`]) and *Status* ([`status`]);
//! - from the server, binary *Message Data* ([`message_data`]): opcode `0x01`, the
//!   subscription id (`uint32`), the receive time stamp in nanoseconds (`uint64`), then the
//!   payload, integers little-endian ("Binary messages");
//! - from the client, *Subscribe* (`subscriptions`: `id` chosen by the client, `channelId`
//!   from an Advertise) and *Unsubscribe* (`subscriptionIds`), parsed by [`parse_client`].
//!
//! This server declares no optional capability (no client publishing, parameters, services or
//! time messages), so every other client request is answered with an error *Status* and
//! otherwise ignored.

use serde_json::{Value, json};

/// The WebSocket subprotocol of the specification's version 1.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The opcode of a binary *Message Data* frame from the server.
pub const OP_MESSAGE_DATA: u8 = 0x01;

/// Bytes before the payload in a *Message Data* frame: opcode, subscription id, time stamp.
pub const MESSAGE_DATA_HEADER: usize = 1 + 4 + 8;

/// A channel the server publishes: topic, message encoding and schema (spec, "Advertise").
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Unique id within the server.
    pub id: u32,
    /// The topic, e.g. `/orient/transform`.
    pub topic: String,
    /// The message encoding (`json` for every channel of orient).
    pub encoding: String,
    /// The schema's name, e.g. `foxglove.FrameTransform`.
    pub schema_name: String,
    /// The schema itself (a JSON schema for the `json` encoding).
    pub schema: String,
    /// The schema's encoding (`jsonschema`).
    pub schema_encoding: String,
}

/// The *Server Info* message: `name`, no optional capability, no encodings for client
/// publishing, a `sessionId` that tells a reconnecting client whether the server restarted.
pub fn server_info(name: &str, session_id: &str, metadata: &[(&str, String)]) -> String {
    let meta: serde_json::Map<String, Value> = metadata
        .iter()
        .map(|(k, v)| (k.to_string(), Value::String(v.clone())))
        .collect();
    json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": meta,
        "sessionId": session_id,
    })
    .to_string()
}

/// The *Advertise* message for `channels`.
pub fn advertise(channels: &[Channel]) -> String {
    let list: Vec<Value> = channels
        .iter()
        .map(|c| {
            json!({
                "id": c.id,
                "topic": c.topic,
                "encoding": c.encoding,
                "schemaName": c.schema_name,
                "schema": c.schema,
                "schemaEncoding": c.schema_encoding,
            })
        })
        .collect();
    json!({ "op": "advertise", "channels": list }).to_string()
}

/// Level of a *Status* message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// 0.
    Info,
    /// 1.
    Warning,
    /// 2.
    Error,
}

/// A *Status* message (`level` 0 info, 1 warning, 2 error).
pub fn status(level: Level, message: &str) -> String {
    let level = match level {
        Level::Info => 0,
        Level::Warning => 1,
        Level::Error => 2,
    };
    json!({ "op": "status", "level": level, "message": message }).to_string()
}

/// A binary *Message Data* frame: `0x01`, `subscription` (u32 LE), `log_time_ns` (u64 LE),
/// `payload`.
///
/// ```
/// let f = orient_live::protocol::message_data(7, 1_500_000_000, b"{}");
/// assert_eq!(f[0], 0x01);
/// assert_eq!(u32::from_le_bytes(f[1..5].try_into().unwrap()), 7);
/// assert_eq!(u64::from_le_bytes(f[5..13].try_into().unwrap()), 1_500_000_000);
/// assert_eq!(&f[13..], b"{}");
/// ```
pub fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut f = Vec::with_capacity(MESSAGE_DATA_HEADER + payload.len());
    f.push(OP_MESSAGE_DATA);
    f.extend_from_slice(&subscription.to_le_bytes());
    f.extend_from_slice(&log_time_ns.to_le_bytes());
    f.extend_from_slice(payload);
    f
}

/// The parts of a *Message Data* frame, or `None` when it is too short or has another opcode.
pub fn parse_message_data(frame: &[u8]) -> Option<(u32, u64, &[u8])> {
    if frame.len() < MESSAGE_DATA_HEADER || frame[0] != OP_MESSAGE_DATA {
        return None;
    }
    let sub = u32::from_le_bytes(frame[1..5].try_into().ok()?);
    let t = u64::from_le_bytes(frame[5..13].try_into().ok()?);
    Some((sub, t, &frame[MESSAGE_DATA_HEADER..]))
}

/// One subscription a client asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Subscription {
    /// The id the client chose; it comes back in every *Message Data* frame.
    pub id: u32,
    /// The channel, from an Advertise.
    pub channel: u32,
}

/// A text message from a client, as far as this server understands it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ClientMessage {
    /// `subscribe`.
    Subscribe(Vec<Subscription>),
    /// `unsubscribe`.
    Unsubscribe(Vec<u32>),
    /// A well-formed message with another `op` (a capability this server does not declare).
    Unsupported(String),
}

/// Parses a client's text message; the error says what is wrong with it (for a *Status*
/// reply).
///
/// ```
/// use orient_live::protocol::{ClientMessage, Subscription, parse_client};
/// let m = parse_client(r#"{"op":"subscribe","subscriptions":[{"id":0,"channelId":3}]}"#);
/// assert_eq!(m.unwrap(), ClientMessage::Subscribe(vec![Subscription { id: 0, channel: 3 }]));
/// assert!(parse_client("not json").is_err());
/// ```
pub fn parse_client(text: &str) -> Result<ClientMessage, String> {
    let v: Value =
        serde_json::from_str(text).map_err(|e| format!("the message is not JSON: {e}"))?;
    let op = v
        .get("op")
        .and_then(Value::as_str)
        .ok_or("the message has no string field `op`")?;
    let u32_of = |v: &Value, what: &str| -> Result<u32, String> {
        v.as_u64()
            .and_then(|n| u32::try_from(n).ok())
            .ok_or_else(|| format!("{op}: `{what}` must be an integer from 0 to 4294967295"))
    };
    match op {
        "subscribe" => {
            let subs = v
                .get("subscriptions")
                .and_then(Value::as_array)
                .ok_or("subscribe: no array `subscriptions`")?;
            let mut out = Vec::with_capacity(subs.len());
            for s in subs {
                let id = u32_of(s.get("id").unwrap_or(&Value::Null), "id")?;
                let channel = u32_of(s.get("channelId").unwrap_or(&Value::Null), "channelId")?;
                out.push(Subscription { id, channel });
            }
            Ok(ClientMessage::Subscribe(out))
        }
        "unsubscribe" => {
            let ids = v
                .get("subscriptionIds")
                .and_then(Value::as_array)
                .ok_or("unsubscribe: no array `subscriptionIds`")?;
            let ids = ids
                .iter()
                .map(|i| u32_of(i, "subscriptionIds"))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(ClientMessage::Unsubscribe(ids))
        }
        other => Ok(ClientMessage::Unsupported(other.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn server_info_and_advertise_have_the_fields_of_the_spec() {
        let info: Value = serde_json::from_str(&server_info("orient", "42", &[])).unwrap();
        assert_eq!(info["op"], "serverInfo");
        assert_eq!(info["name"], "orient");
        assert!(info["capabilities"].as_array().unwrap().is_empty());
        assert_eq!(info["sessionId"], "42");
        let ch = Channel {
            id: 3,
            topic: "/t".into(),
            encoding: "json".into(),
            schema_name: "foxglove.FrameTransform".into(),
            schema: "{}".into(),
            schema_encoding: "jsonschema".into(),
        };
        let adv: Value = serde_json::from_str(&advertise(&[ch])).unwrap();
        assert_eq!(adv["op"], "advertise");
        let c = &adv["channels"][0];
        assert_eq!(c["id"], 3);
        assert_eq!(c["topic"], "/t");
        assert_eq!(c["encoding"], "json");
        assert_eq!(c["schemaName"], "foxglove.FrameTransform");
        assert_eq!(c["schemaEncoding"], "jsonschema");
    }

    #[test]
    fn message_data_round_trips_and_is_little_endian() {
        let f = message_data(0x0102_0304, 0x0A0B_0C0D_0E0F_1011, b"xyz");
        assert_eq!(
            &f[..13],
            &[
                1, 4, 3, 2, 1, 0x11, 0x10, 0x0F, 0x0E, 0x0D, 0x0C, 0x0B, 0x0A
            ]
        );
        assert_eq!(
            parse_message_data(&f),
            Some((0x0102_0304, 0x0A0B_0C0D_0E0F_1011, &b"xyz"[..]))
        );
        assert_eq!(parse_message_data(&f[..12]), None);
        let mut other = f.clone();
        other[0] = 2;
        assert_eq!(parse_message_data(&other), None);
    }

    #[test]
    fn client_messages_parse_or_say_what_is_wrong() {
        assert_eq!(
            parse_client(r#"{"op":"unsubscribe","subscriptionIds":[1,2]}"#).unwrap(),
            ClientMessage::Unsubscribe(vec![1, 2])
        );
        assert_eq!(
            parse_client(r#"{"op":"getParameters","parameterNames":[]}"#).unwrap(),
            ClientMessage::Unsupported("getParameters".into())
        );
        let e = parse_client(r#"{"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]}"#)
            .unwrap_err();
        assert!(e.contains("`id`"), "{e}");
        let e = parse_client(r#"{"op":"subscribe","subscriptions":[{"id":1}]}"#).unwrap_err();
        assert!(e.contains("channelId"), "{e}");
        assert!(parse_client(r#"{"op":"subscribe"}"#).is_err());
        assert!(
            parse_client(r#"{"subscriptions":[]}"#)
                .unwrap_err()
                .contains("op")
        );
        assert!(parse_client("[1,2]").is_err());
        assert!(
            parse_client("\u{0}garbage")
                .unwrap_err()
                .contains("not JSON")
        );
    }
}
