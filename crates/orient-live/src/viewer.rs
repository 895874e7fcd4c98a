//! A minimal client of the Foxglove WebSocket protocol, what the test suites (and a script
//! that wants to check a live view without Foxglove) connect with: the handshake offering
//! `foxglove.websocket.v1`, *Server Info* and *Advertise* read, *Subscribe* sent, *Message
//! Data* frames collected until the server closes.

use crate::protocol::{self, SUBPROTOCOL};
use anyhow::{Context, Result, bail};
use serde_json::Value;
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

/// A channel as advertised.
#[derive(Clone, Debug, PartialEq)]
pub struct Advertised {
    /// Channel id.
    pub id: u32,
    /// Topic.
    pub topic: String,
    /// Message encoding.
    pub encoding: String,
    /// Schema name.
    pub schema_name: String,
    /// The schema text.
    pub schema: String,
}

/// One *Message Data* frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Received {
    /// The subscription id it came with.
    pub subscription: u32,
    /// Its time stamp, ns.
    pub log_time_ns: u64,
    /// The payload (JSON text for orient's channels).
    pub payload: String,
}

/// A connected client.
pub struct Viewer {
    ws: WebSocket<TcpStream>,
    /// The *Server Info* message.
    pub server_info: Value,
    /// The channels of the first *Advertise*.
    pub channels: Vec<Advertised>,
}

impl Viewer {
    /// Connects to `addr`, offering the subprotocol, and reads *Server Info* and *Advertise*;
    /// every read waits at most `timeout`.
    pub fn connect(addr: SocketAddr, timeout: Duration) -> Result<Self> {
        let stream = TcpStream::connect(addr).with_context(|| format!("connecting to {addr}"))?;
        stream.set_read_timeout(Some(timeout))?;
        stream.set_write_timeout(Some(timeout))?;
        let mut req = format!("ws://{addr}/").into_client_request()?;
        req.headers_mut()
            .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse()?);
        let (ws, resp) = match tungstenite::client(req, stream) {
            Ok(r) => r,
            Err(tungstenite::HandshakeError::Failure(e)) => bail!("handshake with {addr}: {e}"),
            Err(tungstenite::HandshakeError::Interrupted(_)) => {
                bail!("handshake with {addr}: timed out")
            }
        };
        let chosen = resp
            .headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok());
        if chosen != Some(SUBPROTOCOL) {
            bail!("the server selected the subprotocol {chosen:?}, not {SUBPROTOCOL}");
        }
        let mut v = Self {
            ws,
            server_info: Value::Null,
            channels: Vec::new(),
        };
        v.server_info = v.next_text()?;
        if v.server_info["op"] != "serverInfo" {
            bail!("the first message is not serverInfo: {}", v.server_info);
        }
        let adv = v.next_text()?;
        if adv["op"] != "advertise" {
            bail!("the second message is not advertise: {adv}");
        }
        for c in adv["channels"]
            .as_array()
            .context("advertise without channels")?
        {
            let s = |k: &str| {
                c[k].as_str()
                    .map(String::from)
                    .context(format!("channel {k}"))
            };
            v.channels.push(Advertised {
                id: c["id"].as_u64().context("channel id")? as u32,
                topic: s("topic")?,
                encoding: s("encoding")?,
                schema_name: s("schemaName")?,
                schema: s("schema")?,
            });
        }
        Ok(v)
    }

    /// The id of the channel of `topic`.
    pub fn channel(&self, topic: &str) -> Option<u32> {
        self.channels
            .iter()
            .find(|c| c.topic == topic)
            .map(|c| c.id)
    }

    /// Sends *Subscribe* with `(subscription id, channel id)` pairs.
    pub fn subscribe(&mut self, subs: &[(u32, u32)]) -> Result<()> {
        let list: Vec<Value> = subs
            .iter()
            .map(|(id, ch)| serde_json::json!({"id": id, "channelId": ch}))
            .collect();
        let m = serde_json::json!({"op": "subscribe", "subscriptions": list});
        self.send_text(&m.to_string())
    }

    /// Subscribes to every advertised channel, with the channel id as subscription id.
    pub fn subscribe_all(&mut self) -> Result<()> {
        let subs: Vec<(u32, u32)> = self.channels.iter().map(|c| (c.id, c.id)).collect();
        self.subscribe(&subs)
    }

    /// Sends a text message as it is.
    pub fn send_text(&mut self, text: &str) -> Result<()> {
        Ok(self.ws.send(Message::text(text))?)
    }

    /// The next text message, as JSON.
    pub fn next_text(&mut self) -> Result<Value> {
        loop {
            match self.ws.read()? {
                Message::Text(t) => return Ok(serde_json::from_str(t.as_str())?),
                Message::Ping(_) | Message::Pong(_) => {}
                other => bail!("expected a text message, got {other:?}"),
            }
        }
    }

    /// The WebSocket underneath (to send what a well-behaved client would not).
    pub fn ws_mut(&mut self) -> &mut WebSocket<TcpStream> {
        &mut self.ws
    }

    /// Every *Message Data* frame until the server closes the connection, for at most
    /// `limit`; a text message on the way (a *Status*) is an error.
    pub fn collect(&mut self, limit: Duration) -> Result<Vec<Received>> {
        let mut out = Vec::new();
        let end = Instant::now() + limit;
        loop {
            if Instant::now() >= end {
                bail!(
                    "the server did not close within {limit:?} ({} frames)",
                    out.len()
                );
            }
            match self.ws.read() {
                Ok(Message::Binary(b)) => {
                    let (subscription, log_time_ns, payload) = protocol::parse_message_data(&b)
                        .context("a binary message that is not Message Data")?;
                    out.push(Received {
                        subscription,
                        log_time_ns,
                        payload: String::from_utf8(payload.to_vec())?,
                    });
                }
                Ok(Message::Close(_)) | Err(tungstenite::Error::ConnectionClosed) => {
                    return Ok(out);
                }
                Ok(Message::Text(t)) => bail!("unexpected text message: {t}"),
                Ok(_) => {}
                Err(e) => return Err(e).context(format!("after {} frames", out.len())),
            }
        }
    }
}

/// The rotation (w, x, y, z) of a `foxglove.FrameTransform` payload, read from the numbers'
/// text with Rust's correctly rounded parser (serde_json's default one may miss by an ulp),
/// so that it compares exactly with a CSV's.
pub fn rotation_wxyz(payload: &str) -> Option<[f64; 4]> {
    let rot = &payload[payload.find("\"rotation\"")?..];
    let num = |k: &str| -> Option<f64> {
        let at = rot.find(&format!("\"{k}\":"))? + k.len() + 3;
        let end = rot[at..].find([',', '}'])?;
        rot[at..at + end].trim().parse().ok()
    };
    Some([num("w")?, num("x")?, num("y")?, num("z")?])
}
