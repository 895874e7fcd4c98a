//! A synchronous server of the Foxglove WebSocket protocol ([`crate::protocol`]) on the
//! loopback interface: one thread accepts connections, one thread per client does the
//! WebSocket handshake (RFC 6455, through `tungstenite`), sends *Server Info* and *Advertise*,
//! handles *Subscribe*/*Unsubscribe*, and writes the *Message Data* frames [`Server::publish`]
//! queues for it.
//!
//! Robustness: a client that fails the handshake (no `foxglove.websocket.v1` subprotocol,
//! bytes that are not HTTP), sends frames that break RFC 6455, or disconnects, loses its own
//! connection and nothing else; a malformed or unsupported JSON request is answered with an
//! error *Status* and the connection stays. Each client has a bounded queue: with
//! [`Overflow::Drop`] (live sources) a full queue drops that client's message and counts it;
//! with [`Overflow::Wait`] (replays) the publisher waits, and a client that takes no message
//! for [`ServerOptions::stall_timeout`] is disconnected, so a stalled viewer cannot stop a run.

use crate::protocol::{self, Channel, ClientMessage, Level};
use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::collections::hash_map::Entry;
use std::io::ErrorKind;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TryRecvError, TrySendError};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tungstenite::http::{HeaderValue, StatusCode};
use tungstenite::protocol::WebSocketConfig;
use tungstenite::{Message, WebSocket};

/// The port Foxglove's WebSocket connection dialog proposes.
pub const DEFAULT_PORT: u16 = 8765;

/// The default address: `127.0.0.1:8765`.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Parses the address to listen on: `HOST:PORT`, `HOST` (port 8765) or `PORT` (on
/// 127.0.0.1); `localhost` is 127.0.0.1. Only loopback addresses (127.0.0.0/8, `::1`) are
/// accepted: the live view has no authentication and must not be reachable from the network.
///
/// ```
/// use orient_live::server::parse_addr;
/// assert_eq!(parse_addr("127.0.0.1:0").unwrap().to_string(), "127.0.0.1:0");
/// assert_eq!(parse_addr("9000").unwrap().to_string(), "127.0.0.1:9000");
/// assert_eq!(parse_addr("localhost").unwrap().to_string(), "127.0.0.1:8765");
/// assert!(parse_addr("0.0.0.0:8765").unwrap_err().to_string().contains("loopback"));
/// ```
pub fn parse_addr(text: &str) -> Result<SocketAddr> {
    let s = text.trim();
    if s.is_empty() {
        bail!("empty address for the live view: give HOST:PORT, e.g. {DEFAULT_ADDR}");
    }
    let addr: SocketAddr = if let Ok(port) = s.parse::<u16>() {
        SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
    } else if let Ok(a) = s.parse::<SocketAddr>() {
        a
    } else if let Ok(ip) = s
        .trim_start_matches('[')
        .trim_end_matches(']')
        .parse::<IpAddr>()
    {
        SocketAddr::new(ip, DEFAULT_PORT)
    } else {
        let (host, port) = match s.rsplit_once(':') {
            Some((h, p)) => (
                h,
                p.parse::<u16>().with_context(|| {
                    format!("`{text}`: the port `{p}` is not a number from 0 to 65535")
                })?,
            ),
            None => (s, DEFAULT_PORT),
        };
        if host.eq_ignore_ascii_case("localhost") {
            SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port)
        } else {
            // A host name: refused below unless it resolves to loopback addresses only.
            let found: Vec<SocketAddr> = (host, port)
                .to_socket_addrs()
                .with_context(|| format!("`{text}` is not an address (HOST:PORT)"))?
                .collect();
            match found.iter().find(|a| !a.ip().is_loopback()) {
                Some(a) => refuse(text, a.ip())?,
                None => *found
                    .first()
                    .with_context(|| format!("`{text}` resolves to no address"))?,
            }
        }
    };
    if !addr.ip().is_loopback() {
        refuse(text, addr.ip())?;
    }
    Ok(addr)
}

fn refuse(text: &str, ip: IpAddr) -> Result<SocketAddr> {
    bail!(
        "`{text}` ({ip}) is not a loopback address: the live view listens on 127.0.0.1 (or ::1) \
         only, since it has no authentication; to watch from another machine, forward the port \
         (e.g. `ssh -L {DEFAULT_PORT}:127.0.0.1:{DEFAULT_PORT} THIS_HOST`)"
    )
}

/// What the publisher does when a client's queue is full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overflow {
    /// Drop the message for that client and count it (a live device must not be held up).
    Drop,
    /// Wait until the client takes it (a replay at full speed paces itself to its viewers);
    /// a client that takes nothing for the stall timeout is disconnected.
    Wait,
}

/// How the server runs.
#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// Shown by the client (*Server Info* `name`).
    pub name: String,
    /// The channels advertised to every client.
    pub channels: Vec<Channel>,
    /// Policy for a full client queue.
    pub overflow: Overflow,
    /// Frames queued per client.
    pub queue: usize,
    /// A client that takes no frame (or whose socket accepts no byte) for this long is
    /// disconnected; also the time a handshake may take.
    pub stall_timeout: Duration,
    /// Clients served at once; more connections are closed at once.
    pub max_clients: usize,
    /// Key/values sent in *Server Info* `metadata`.
    pub metadata: Vec<(String, String)>,
}

impl Default for ServerOptions {
    fn default() -> Self {
        Self {
            name: "orient".into(),
            channels: Vec::new(),
            overflow: Overflow::Drop,
            queue: 4096,
            stall_timeout: Duration::from_secs(5),
            max_clients: 16,
            metadata: Vec::new(),
        }
    }
}

/// Counters of a server's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Clients that completed the handshake.
    pub clients: u64,
    /// Connections refused (failed handshake, too many clients).
    pub refused: u64,
    /// *Message Data* frames queued for clients.
    pub frames: u64,
    /// Frames dropped because a client's queue was full ([`Overflow::Drop`]).
    pub dropped: u64,
    /// Clients disconnected because they took nothing for the stall timeout.
    pub stalled: u64,
    /// Text requests answered with an error *Status* (malformed, unsupported, wrong ids).
    pub bad_requests: u64,
}

/// Receives the server's one-line notes (connections, refusals, errors).
pub type Log = Arc<dyn Fn(&str) + Send + Sync>;

/// A *Message Data* frame queued for one client.
type Out = Vec<u8>;

struct Client {
    id: u64,
    /// Channel id → subscription id.
    subs: HashMap<u32, u32>,
    tx: SyncSender<Out>,
}

struct Shared {
    opts: ServerOptions,
    info: String,
    advertise: String,
    clients: Mutex<Vec<Client>>,
    stop: AtomicBool,
    next_id: AtomicU64,
    connections: AtomicUsize,
    threads: Mutex<Vec<JoinHandle<()>>>,
    clients_total: AtomicU64,
    refused: AtomicU64,
    frames: AtomicU64,
    dropped: AtomicU64,
    stalled: AtomicU64,
    bad_requests: AtomicU64,
    log: Log,
}

impl Shared {
    fn clients(&self) -> MutexGuard<'_, Vec<Client>> {
        // A panic in another thread while it held the lock leaves the list usable.
        self.clients.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn note(&self, s: &str) {
        (self.log)(s)
    }
}

/// The running server. Methods take `&self`: one thread publishes while others wait on it.
pub struct Server {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Mutex<Option<JoinHandle<()>>>,
}

impl Server {
    /// Listens on `addr` (loopback only, see [`parse_addr`]; port 0 lets the system choose,
    /// [`Server::local_addr`] tells which).
    pub fn bind(addr: SocketAddr, opts: ServerOptions, log: Log) -> Result<Self> {
        if !addr.ip().is_loopback() {
            refuse(&addr.to_string(), addr.ip())?;
        }
        let listener = TcpListener::bind(addr).with_context(|| {
            format!(
                "cannot listen on {addr} (another program on that port? pick another with ADDR)"
            )
        })?;
        let addr = listener
            .local_addr()
            .context("the listening socket has no address")?;
        listener
            .set_nonblocking(true)
            .context("cannot make the listening socket non-blocking")?;
        let session = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let meta: Vec<(&str, String)> = opts
            .metadata
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        let shared = Arc::new(Shared {
            info: protocol::server_info(&opts.name, &session.to_string(), &meta),
            advertise: protocol::advertise(&opts.channels),
            opts,
            clients: Mutex::new(Vec::new()),
            stop: AtomicBool::new(false),
            next_id: AtomicU64::new(1),
            connections: AtomicUsize::new(0),
            threads: Mutex::new(Vec::new()),
            clients_total: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            frames: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            stalled: AtomicU64::new(0),
            bad_requests: AtomicU64::new(0),
            log,
        });
        let sh = shared.clone();
        let accept = std::thread::Builder::new()
            .name("foxglove-accept".into())
            .spawn(move || accept_loop(listener, sh))
            .context("cannot start the thread that accepts connections")?;
        Ok(Self {
            shared,
            addr,
            accept: Mutex::new(Some(accept)),
        })
    }

    /// The address the server listens on (with the port the system chose for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The advertised channels.
    pub fn channels(&self) -> &[Channel] {
        &self.shared.opts.channels
    }

    /// True when some client subscribes to `channel`.
    pub fn has_subscribers(&self, channel: u32) -> bool {
        self.subscribers(channel) > 0
    }

    /// How many clients subscribe to `channel`.
    pub fn subscribers(&self, channel: u32) -> usize {
        self.shared
            .clients()
            .iter()
            .filter(|c| c.subs.contains_key(&channel))
            .count()
    }

    /// True when some client subscribes to any channel.
    pub fn any_subscriber(&self) -> bool {
        self.shared.clients().iter().any(|c| !c.subs.is_empty())
    }

    /// Waits until a client subscribes to a channel (true), `timeout` passes or `stop`
    /// returns true (false). `None` waits without limit.
    pub fn wait_for_subscriber(&self, timeout: Option<Duration>, stop: &dyn Fn() -> bool) -> bool {
        let start = Instant::now();
        loop {
            if self.any_subscriber() {
                return true;
            }
            if stop() || timeout.is_some_and(|t| start.elapsed() >= t) {
                return false;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends `payload` on `channel` with the time stamp `log_time_ns` to every client that
    /// subscribes to it (each frame with that client's subscription id).
    pub fn publish(&self, channel: u32, log_time_ns: u64, payload: &[u8]) {
        let sh = &self.shared;
        let mut waiting: Vec<(u64, SyncSender<Out>, Vec<u8>)> = Vec::new();
        {
            let clients = sh.clients();
            for c in clients.iter() {
                let Some(&sub) = c.subs.get(&channel) else {
                    continue;
                };
                let frame = protocol::message_data(sub, log_time_ns, payload);
                match c.tx.try_send(frame) {
                    Ok(()) => {
                        sh.frames.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Full(f)) => match sh.opts.overflow {
                        Overflow::Drop => {
                            sh.dropped.fetch_add(1, Ordering::Relaxed);
                        }
                        Overflow::Wait => waiting.push((c.id, c.tx.clone(), f)),
                    },
                    // The client's thread ended; it removes its entry itself.
                    Err(TrySendError::Disconnected(_)) => {}
                }
            }
        }
        // Waiting without the lock: the client threads take it to handle subscriptions.
        for (id, tx, frame) in waiting {
            let deadline = Instant::now() + sh.opts.stall_timeout;
            let mut out = frame;
            loop {
                match tx.try_send(out) {
                    Ok(()) => {
                        sh.frames.fetch_add(1, Ordering::Relaxed);
                        break;
                    }
                    Err(TrySendError::Disconnected(_)) => break,
                    Err(TrySendError::Full(back)) => {
                        if Instant::now() >= deadline {
                            // Dropping the entry (and its sender) ends the client's thread.
                            if remove(sh, id) {
                                sh.stalled.fetch_add(1, Ordering::Relaxed);
                                sh.note(&format!(
                                    "client {id} took no message for {:.1} s: disconnected",
                                    sh.opts.stall_timeout.as_secs_f64()
                                ));
                            }
                            break;
                        }
                        out = back;
                        std::thread::sleep(Duration::from_micros(500));
                    }
                }
            }
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> Stats {
        let sh = &self.shared;
        Stats {
            clients: sh.clients_total.load(Ordering::Relaxed),
            refused: sh.refused.load(Ordering::Relaxed),
            frames: sh.frames.load(Ordering::Relaxed),
            dropped: sh.dropped.load(Ordering::Relaxed),
            stalled: sh.stalled.load(Ordering::Relaxed),
            bad_requests: sh.bad_requests.load(Ordering::Relaxed),
        }
    }

    /// Stops accepting, lets every client receive what is queued for it, closes the
    /// connections (a WebSocket close) and waits for the threads (at most the stall timeout
    /// and a second). Idempotent; also done on drop.
    pub fn close(&self) -> Stats {
        let sh = &self.shared;
        sh.stop.store(true, Ordering::SeqCst);
        let accept = self.accept.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(h) = accept {
            let _ = h.join();
        }
        // Without their senders the client threads drain their queues, then close.
        sh.clients().clear();
        let deadline = Instant::now() + sh.opts.stall_timeout + Duration::from_secs(1);
        let threads: Vec<JoinHandle<()>> =
            std::mem::take(&mut *sh.threads.lock().unwrap_or_else(|e| e.into_inner()));
        for h in threads {
            while !h.is_finished() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(5));
            }
            if h.is_finished() {
                let _ = h.join();
            }
        }
        self.stats()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.close();
    }
}

fn accept_loop(listener: TcpListener, sh: Arc<Shared>) {
    while !sh.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, peer)) => {
                if sh.connections.load(Ordering::SeqCst) >= sh.opts.max_clients {
                    sh.refused.fetch_add(1, Ordering::Relaxed);
                    sh.note(&format!(
                        "connection from {peer} refused: {} clients already",
                        sh.opts.max_clients
                    ));
                    drop(stream);
                    continue;
                }
                sh.connections.fetch_add(1, Ordering::SeqCst);
                let s2 = sh.clone();
                let spawned = std::thread::Builder::new()
                    .name("foxglove-client".into())
                    .spawn(move || {
                        connection(stream, peer, &s2);
                        s2.connections.fetch_sub(1, Ordering::SeqCst);
                    });
                match spawned {
                    Ok(h) => {
                        let mut threads = sh.threads.lock().unwrap_or_else(|e| e.into_inner());
                        threads.retain(|t| !t.is_finished());
                        threads.push(h);
                    }
                    Err(e) => {
                        sh.connections.fetch_sub(1, Ordering::SeqCst);
                        sh.note(&format!("cannot serve {peer}: no thread ({e})"));
                    }
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(10));
            }
            Err(e) => {
                sh.note(&format!("accepting a connection failed: {e}"));
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// True when the client offered the subprotocol (the header may list several, comma
/// separated, and may appear more than once).
fn offers_subprotocol(req: &Request) -> bool {
    req.headers()
        .get_all("Sec-WebSocket-Protocol")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|p| p.trim() == protocol::SUBPROTOCOL)
}

fn ws_config() -> WebSocketConfig {
    // Requests from a viewer are small JSON messages: 1 MiB bounds what a client can make
    // the server buffer. The write buffer is bounded too (a frame is at most a point cloud).
    WebSocketConfig::default()
        .read_buffer_size(16 * 1024)
        .max_message_size(Some(1 << 20))
        .max_frame_size(Some(1 << 20))
        .max_write_buffer_size(64 << 20)
}

fn connection(stream: TcpStream, peer: SocketAddr, sh: &Shared) {
    let stall = sh.opts.stall_timeout;
    let setup = stream
        .set_nonblocking(false)
        .and_then(|_| stream.set_read_timeout(Some(stall)))
        .and_then(|_| stream.set_write_timeout(Some(stall)))
        .and_then(|_| stream.set_nodelay(true));
    if let Err(e) = setup {
        sh.note(&format!("connection from {peer}: socket setup failed: {e}"));
        return;
    }
    let callback = |req: &Request, mut resp: Response| -> Result<Response, ErrorResponse> {
        if offers_subprotocol(req) {
            resp.headers_mut().insert(
                "Sec-WebSocket-Protocol",
                HeaderValue::from_static(protocol::SUBPROTOCOL),
            );
            Ok(resp)
        } else {
            let mut e = ErrorResponse::new(Some(format!(
                "this server speaks the Foxglove WebSocket protocol: offer the subprotocol {}\n",
                protocol::SUBPROTOCOL
            )));
            *e.status_mut() = StatusCode::BAD_REQUEST;
            Err(e)
        }
    };
    let mut ws = match tungstenite::accept_hdr_with_config(stream, callback, Some(ws_config())) {
        Ok(ws) => ws,
        Err(e) => {
            sh.refused.fetch_add(1, Ordering::Relaxed);
            sh.note(&format!(
                "connection from {peer} refused: {}",
                handshake_error(&e)
            ));
            return;
        }
    };
    let id = sh.next_id.fetch_add(1, Ordering::SeqCst);
    let (tx, rx) = std::sync::mpsc::sync_channel(sh.opts.queue.max(1));
    sh.clients().push(Client {
        id,
        subs: HashMap::new(),
        tx,
    });
    sh.clients_total.fetch_add(1, Ordering::Relaxed);
    sh.note(&format!("client {id} connected from {peer}"));
    let (why, stalled) = serve(&mut ws, id, &rx, sh);
    // A client the publisher already dropped as stalled is counted once, there.
    if remove(sh, id) && stalled {
        sh.stalled.fetch_add(1, Ordering::Relaxed);
    }
    sh.note(&format!("client {id} ({peer}): {why}"));
}

/// Removes a client's entry; false when it was already gone.
fn remove(sh: &Shared, id: u64) -> bool {
    let mut clients = sh.clients();
    let before = clients.len();
    clients.retain(|c| c.id != id);
    clients.len() < before
}

fn handshake_error<R: tungstenite::handshake::HandshakeRole>(
    e: &tungstenite::HandshakeError<R>,
) -> String {
    match e {
        tungstenite::HandshakeError::Interrupted(_) => "the handshake timed out".into(),
        tungstenite::HandshakeError::Failure(tungstenite::Error::Http(resp)) => format!(
            "answered HTTP {}: {}",
            resp.status(),
            String::from_utf8_lossy(resp.body().as_deref().unwrap_or_default()).trim()
        ),
        tungstenite::HandshakeError::Failure(e) => e.to_string(),
    }
}

fn is_timeout(e: &tungstenite::Error) -> bool {
    matches!(e, tungstenite::Error::Io(io)
        if matches!(io.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut))
}

/// Runs one client until it leaves, breaks the protocol or the server closes; says why it
/// ended, and whether it was because the client took no data for the stall timeout.
fn serve(
    ws: &mut WebSocket<TcpStream>,
    id: u64,
    rx: &Receiver<Out>,
    sh: &Shared,
) -> (String, bool) {
    for text in [&sh.info, &sh.advertise] {
        if let Err(e) = ws.send(Message::text(text.as_str())) {
            return (
                format!("lost before the channels were advertised ({e})"),
                false,
            );
        }
    }
    // Reads poll (1 ms) between batches of frames; writes block at most the stall timeout.
    if let Err(e) = ws
        .get_mut()
        .set_read_timeout(Some(Duration::from_millis(1)))
    {
        return (format!("socket setup failed: {e}"), false);
    }
    loop {
        // Outgoing: what the publisher queued, in order, up to a batch between reads.
        let mut closing = false;
        let mut batch = 0;
        let first = match rx.recv_timeout(Duration::from_millis(2)) {
            Ok(m) => Some(m),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => {
                closing = true;
                None
            }
        };
        let mut next = first;
        while let Some(f) = next.take() {
            if let Err(e) = ws.write(Message::binary(f)) {
                return write_failure(&e, sh.opts.stall_timeout);
            }
            batch += 1;
            if batch >= 1024 {
                break;
            }
            next = match rx.try_recv() {
                Ok(m) => Some(m),
                Err(TryRecvError::Empty) => None,
                Err(TryRecvError::Disconnected) => {
                    closing = true;
                    None
                }
            };
        }
        if batch > 0
            && let Err(e) = ws.flush()
        {
            return write_failure(&e, sh.opts.stall_timeout);
        }
        if closing {
            return (close(ws), false);
        }
        // Incoming: every complete message that has arrived.
        loop {
            match ws.read() {
                Ok(Message::Text(t)) => {
                    if let Some(reply) = request(t.as_str(), id, sh)
                        && let Err(e) = ws.send(Message::text(reply))
                    {
                        return write_failure(&e, sh.opts.stall_timeout);
                    }
                }
                Ok(Message::Binary(_)) => {
                    sh.bad_requests.fetch_add(1, Ordering::Relaxed);
                    let s = protocol::status(
                        Level::Error,
                        "binary messages from clients are not supported (this server declares \
                         no clientPublish or services capability)",
                    );
                    if let Err(e) = ws.send(Message::text(s)) {
                        return write_failure(&e, sh.opts.stall_timeout);
                    }
                }
                Ok(_) => {}
                Err(e) if is_timeout(&e) => break,
                Err(tungstenite::Error::ConnectionClosed) => return ("disconnected".into(), false),
                Err(tungstenite::Error::AlreadyClosed) => return ("disconnected".into(), false),
                Err(tungstenite::Error::Io(e)) if e.kind() == ErrorKind::ConnectionReset => {
                    return ("disconnected (connection reset)".into(), false);
                }
                Err(e) => return (format!("closed after a protocol error: {e}"), false),
            }
        }
    }
}

fn write_failure(e: &tungstenite::Error, stall: Duration) -> (String, bool) {
    if is_timeout(e) {
        (
            format!(
                "took no data for {:.1} s: disconnected",
                stall.as_secs_f64()
            ),
            true,
        )
    } else {
        let why = match e {
            tungstenite::Error::ConnectionClosed | tungstenite::Error::AlreadyClosed => {
                "disconnected".into()
            }
            e => format!("disconnected ({e})"),
        };
        (why, false)
    }
}

/// The server's end: a close frame, then the client's reply for at most a second.
fn close(ws: &mut WebSocket<TcpStream>) -> String {
    let _ = ws.close(None);
    let end = Instant::now() + Duration::from_secs(1);
    while Instant::now() < end {
        match ws.read() {
            Ok(_) => {}
            Err(e) if is_timeout(&e) => {
                let _ = ws.flush();
            }
            Err(_) => break,
        }
    }
    "closed at the end of the stream".into()
}

/// Handles a text request; the *Status* to answer with, if any.
fn request(text: &str, id: u64, sh: &Shared) -> Option<String> {
    let bad = |msg: String| {
        sh.bad_requests.fetch_add(1, Ordering::Relaxed);
        Some(protocol::status(Level::Error, &msg))
    };
    match protocol::parse_client(text) {
        Err(e) => bad(e),
        Ok(ClientMessage::Unsupported(op)) => bad(format!(
            "`{op}` is not supported: this server only publishes (no optional capability)"
        )),
        Ok(ClientMessage::Subscribe(subs)) => {
            let mut errors = Vec::new();
            {
                let mut clients = sh.clients();
                let c = clients.iter_mut().find(|c| c.id == id)?;
                for s in subs {
                    if !sh.opts.channels.iter().any(|ch| ch.id == s.channel) {
                        errors.push(format!(
                            "no channel {} (see the advertise message)",
                            s.channel
                        ));
                    } else if c.subs.values().any(|&v| v == s.id) {
                        errors.push(format!("subscription id {} is already in use", s.id));
                    } else if let Entry::Vacant(v) = c.subs.entry(s.channel) {
                        v.insert(s.id);
                    } else {
                        errors.push(format!("channel {} is already subscribed", s.channel));
                    }
                }
            }
            if errors.is_empty() {
                None
            } else {
                bad(format!("subscribe: {}", errors.join("; ")))
            }
        }
        Ok(ClientMessage::Unsubscribe(ids)) => {
            let mut unknown = Vec::new();
            {
                let mut clients = sh.clients();
                let c = clients.iter_mut().find(|c| c.id == id)?;
                for sid in ids {
                    let before = c.subs.len();
                    c.subs.retain(|_, v| *v != sid);
                    if c.subs.len() == before {
                        unknown.push(sid.to_string());
                    }
                }
            }
            if unknown.is_empty() {
                None
            } else {
                bad(format!(
                    "unsubscribe: no subscription {}",
                    unknown.join(", ")
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_outside_loopback_are_refused_with_the_reason() {
        for bad in [
            "0.0.0.0:8765",
            "0.0.0.0",
            "192.168.1.10:9000",
            "[::]:8765",
            "8.8.8.8",
        ] {
            let e = parse_addr(bad).unwrap_err().to_string();
            assert!(e.contains("not a loopback address"), "{bad}: {e}");
        }
        assert!(parse_addr("127.0.0.1:99999").is_err());
        assert!(parse_addr("").is_err());
        assert!(
            parse_addr("localhost:x")
                .unwrap_err()
                .to_string()
                .contains("port")
        );
        assert_eq!(parse_addr("[::1]:9").unwrap().to_string(), "[::1]:9");
        assert_eq!(
            parse_addr("127.0.0.2").unwrap().to_string(),
            "127.0.0.2:8765"
        );
        assert_eq!(parse_addr(" 127.0.0.1:0 ").unwrap().port(), 0);
    }

    #[test]
    fn binding_a_non_loopback_address_is_refused_even_when_parsed_elsewhere() {
        let a: SocketAddr = "0.0.0.0:0".parse().unwrap();
        let log: Log = Arc::new(|_| {});
        let e = Server::bind(a, ServerOptions::default(), log)
            .err()
            .unwrap();
        assert!(e.to_string().contains("loopback"), "{e}");
    }
}
