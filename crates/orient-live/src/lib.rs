//! orient's live view: a server of the Foxglove WebSocket protocol (`foxglove.websocket.v1`,
//! the specification `docs/spec.md` of the `foxglove/ws-protocol` repository) on the loopback
//! interface, which Foxglove connects to ("Open connection" → "Foxglove WebSocket" →
//! `ws://127.0.0.1:8765`).
//!
//! [`Live`] publishes the channels of [`channels`]: the fused attitude as a
//! `foxglove.FrameTransform` (the 3-D panel), the Euler angles, σ, gyro bias and flags (plots),
//! the samples as read, and the magnetometer samples so far as a `foxglove.PointCloud` (the
//! calibration-coverage view: a shell that fills in as the sensor is turned). It is an
//! [`EstimateSink`], so the pipeline that writes `orient fuse`'s CSV feeds it unchanged; the
//! samples come through [`Live::publish_sample`] (they are read before the calibration, which
//! the sink's samples have been through).
//!
//! The protocol is implemented here ([`protocol`], [`server`]) on the synchronous `tungstenite`
//! WebSocket crate rather than with the Foxglove SDK crate, whose asynchronous stack would
//! triple the build (see the crate's README).
//!
//! ```no_run
//! use orient_live::{Live, LiveOptions};
//! let live = Live::start(orient_live::server::parse_addr("127.0.0.1:8765")?, LiveOptions::default(),
//!     std::sync::Arc::new(|note: &str| eprintln!("foxglove: {note}")))?;
//! eprintln!("listening on {}", live.url());
//! live.wait_for_subscriber(None, &|| false);
//! // … live.publish_sample(&sample); fuser.push(&sample, None, None, None, &mut live.clone())?; …
//! let stats = live.close();
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod channels;
pub mod magcloud;
pub mod protocol;
pub mod server;
pub mod viewer;

use anyhow::Result;
use channels::RawUnits;
use magcloud::MagCloud;
use orient::sink::EstimateSink;
use orient::{EarthFrame, Estimate, ImuSample};
use server::{Log, Overflow, Server, ServerOptions, Stats};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How the live view runs.
#[derive(Clone, Debug)]
pub struct LiveOptions {
    /// Earth frame of the estimates (names the parent frame of the transforms).
    pub frame: EarthFrame,
    /// Units of the samples given to [`Live::publish_sample`] (the raw channel's field names).
    pub units: RawUnits,
    /// A full client queue: drop (live device) or wait (replay).
    pub overflow: Overflow,
    /// Most magnetometer points kept for the cloud.
    pub mag_points: usize,
    /// A client that takes nothing for this long is disconnected.
    pub stall_timeout: Duration,
    /// Shown by Foxglove as the server's name.
    pub name: String,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self {
            frame: EarthFrame::Ned,
            units: RawUnits::default(),
            overflow: Overflow::Drop,
            mag_points: 4000,
            stall_timeout: Duration::from_secs(5),
            name: "orient".into(),
        }
    }
}

/// The point cloud goes out at most this often (sample time) while it grows…
const MAG_PERIOD_S: f64 = 0.2;
/// …and at least this often while it does not (for viewers that subscribed late).
const MAG_REFRESH_S: f64 = 1.0;

struct MagState {
    cloud: MagCloud,
    changed: bool,
    last_pub: Option<f64>,
    last_t: f64,
}

struct Inner {
    server: Server,
    frame: EarthFrame,
    units: RawUnits,
    mag: Mutex<MagState>,
}

/// The running live view; clones share it (one can be the pipeline's sink while another
/// publishes the samples).
#[derive(Clone)]
pub struct Live {
    inner: Arc<Inner>,
}

impl Live {
    /// Listens on `addr` (loopback only; port 0: the system picks one, see
    /// [`Live::local_addr`]). `log` receives one line per connection event.
    pub fn start(addr: SocketAddr, opts: LiveOptions, log: Log) -> Result<Self> {
        let sopts = ServerOptions {
            name: opts.name.clone(),
            channels: channels::channels(&opts.units),
            overflow: opts.overflow,
            stall_timeout: opts.stall_timeout,
            metadata: vec![
                ("frame".into(), opts.frame.name().into()),
                (
                    "convention".into(),
                    "quaternion w,x,y,z Hamilton sensor-to-earth".into(),
                ),
            ],
            ..ServerOptions::default()
        };
        let server = Server::bind(addr, sopts, log)?;
        Ok(Self {
            inner: Arc::new(Inner {
                server,
                frame: opts.frame,
                units: opts.units,
                mag: Mutex::new(MagState {
                    cloud: MagCloud::new(opts.mag_points),
                    changed: false,
                    last_pub: None,
                    last_t: 0.0,
                }),
            }),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.inner.server.local_addr()
    }

    /// `ws://ADDR` for Foxglove's connection dialog.
    pub fn url(&self) -> String {
        format!("ws://{}", self.local_addr())
    }

    /// The server underneath.
    pub fn server(&self) -> &Server {
        &self.inner.server
    }

    /// Waits until a viewer subscribes to a channel (true), `timeout` passes or `stop`
    /// returns true (false); `None` waits without limit.
    pub fn wait_for_subscriber(&self, timeout: Option<Duration>, stop: &dyn Fn() -> bool) -> bool {
        self.inner.server.wait_for_subscriber(timeout, stop)
    }

    /// Publishes a sample as read on the raw channel and adds its magnetometer reading to the
    /// cloud (published when it grew, at most every 0.2 s of sample time).
    pub fn publish_sample(&self, s: &ImuSample<f64>) {
        let srv = &self.inner.server;
        let t_ns = log_time(s.t_s);
        if srv.has_subscribers(channels::RAW) {
            let msg = channels::raw_json(s, &self.inner.units);
            srv.publish(channels::RAW, t_ns, msg.as_bytes());
        }
        let mut m = self.inner.mag.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(v) = s.mag {
            m.changed |= m.cloud.add([v.x, v.y, v.z]);
        }
        m.last_t = s.t_s;
        let due = match m.last_pub {
            None => m.changed,
            Some(t) => {
                let dt = (s.t_s - t).abs();
                (m.changed && dt >= MAG_PERIOD_S) || dt >= MAG_REFRESH_S
            }
        };
        if due && !m.cloud.points().is_empty() {
            self.send_cloud(&mut m);
        }
    }

    fn send_cloud(&self, m: &mut MagState) {
        let srv = &self.inner.server;
        let t = m.last_t;
        m.last_pub = Some(t);
        m.changed = false;
        if srv.has_subscribers(channels::MAG_POINTS) {
            let cloud = channels::point_cloud_json(t, m.cloud.points());
            srv.publish(channels::MAG_POINTS, log_time(t), cloud.as_bytes());
        }
        if srv.has_subscribers(channels::MAG_FRAME_CHANNEL) {
            let tf = channels::mag_frame_json(t, self.inner.frame);
            srv.publish(channels::MAG_FRAME_CHANNEL, log_time(t), tf.as_bytes());
        }
    }

    /// Publishes an estimate: the transform and the attitude message.
    pub fn publish_estimate(&self, t_s: f64, e: &Estimate<f64>) {
        let srv = &self.inner.server;
        let t_ns = log_time(t_s);
        if srv.has_subscribers(channels::TRANSFORM) {
            let tf = channels::transform_json(t_s, e.frame, &e.q);
            srv.publish(channels::TRANSFORM, t_ns, tf.as_bytes());
        }
        if srv.has_subscribers(channels::ATTITUDE) {
            let a = channels::attitude_json(t_s, e);
            srv.publish(channels::ATTITUDE, t_ns, a.as_bytes());
        }
    }

    /// Publishes the cloud if it changed since it last went out.
    pub fn flush(&self) {
        let mut m = self.inner.mag.lock().unwrap_or_else(|e| e.into_inner());
        if m.changed && !m.cloud.points().is_empty() {
            self.send_cloud(&mut m);
        }
    }

    /// The magnetometer points kept so far.
    pub fn mag_points(&self) -> usize {
        let m = self.inner.mag.lock().unwrap_or_else(|e| e.into_inner());
        m.cloud.points().len()
    }

    /// The server's counters.
    pub fn stats(&self) -> Stats {
        self.inner.server.stats()
    }

    /// Sends the last cloud, lets every viewer receive what is queued for it, closes the
    /// connections and stops listening (see [`Server::close`]).
    pub fn close(&self) -> Stats {
        self.flush();
        self.inner.server.close()
    }
}

/// A sample time as the *Message Data* time stamp, ns (negative → 0).
fn log_time(t_s: f64) -> u64 {
    channels::stamp_ns(t_s).max(0) as u64
}

/// The live view as the pipeline's output: each estimate goes out at once; `finish` sends the
/// last point cloud (the connections stay open until [`Live::close`]).
impl EstimateSink for Live {
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, _sample: &ImuSample<f64>) -> Result<()> {
        self.publish_estimate(t_s, e);
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<()> {
        self.flush();
        Ok(())
    }
}
