//! `orient replay LOG --foxglove [ADDR]`: a log fused as `orient fuse` fuses it, published
//! live to Foxglove (the Foxglove WebSocket protocol, `orient-live`) at the pace of its time
//! stamps.

use super::common::{FuseFlags, InputOpts};
use anyhow::{Context, Result, bail};
use orient::{Fuser, LogFuse};
use orient_live::channels::RawUnits;
use orient_live::server::{DEFAULT_ADDR, Overflow, parse_addr};
use orient_live::{Live, LiveOptions};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str = "Replay a log to Foxglove, live: the log is fused as `orient fuse` fuses it \
(same filter, --cal, --frame, --set) and every row is published, when the wall clock reaches its \
time stamp (--speed 1), over the Foxglove WebSocket protocol (foxglove.websocket.v1) on \
127.0.0.1:8765 (--foxglove ADDR: another loopback address or port; port 0 picks a free one). \
In Foxglove: Open connection → Foxglove WebSocket → ws://127.0.0.1:8765.

Channels (JSON):
  /orient/transform  foxglove.FrameTransform  map_ned (NED; map for --frame enu, map_nwu for nwu) → imu_link,
                     the fused quaternion (w, x, y, z Hamilton, sensor-to-earth): the 3D panel
  /orient/attitude   orient.Attitude          quaternion, yaw/pitch/roll (°, Z-Y-X), 1-σ (°), gyro bias (°/s),
                     linear acceleration, the flags (0/1): the plot panel
  /imu/raw           orient.ImuRaw            each sample as read (before --cal), the unit in every field name
  /imu/mag_points    foxglove.PointCloud      the magnetometer samples so far (decimated, at most 4000 points)
                     in frame imu_mag: the calibration coverage, a shell that fills in as the sensor turns
  /imu/mag_frame     foxglove.FrameTransform  imu_mag at the earth frame's origin

The replay waits for a viewer to subscribe before it starts (--wait-for-client S limits the wait; \
0 starts at once), publishes the rows and ends at the end of the log, closing the connections. \
--speed 0 publishes as fast as the viewers take the messages (a viewer that takes nothing for 5 s \
is disconnected). Ctrl-C stops the replay.";

/// Arguments of `orient replay`.
#[derive(clap::Args)]
pub struct Args {
    /// The log to replay (CSV, or a ROS 2 .mcap/.db3 or ROS 1 .bag recording).
    pub input: PathBuf,
    /// Serve the Foxglove WebSocket protocol on ADDR (HOST:PORT, HOST or PORT; loopback only).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_value = DEFAULT_ADDR,
        default_missing_value = DEFAULT_ADDR)]
    pub foxglove: String,
    /// Replay speed: 1 real time, 10 ten times faster, 0 as fast as the viewers take it.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub speed: f64,
    /// Wait at most S seconds for a viewer to subscribe before starting (default: until one
    /// does; 0: start at once).
    #[arg(long, value_name = "S")]
    pub wait_for_client: Option<f64>,
    #[command(flatten)]
    pub fuse: FuseFlags,
    #[command(flatten)]
    pub input_opts: InputOpts,
}

/// Ctrl-C or SIGTERM during the replay.
#[derive(Debug)]
struct Stopped(&'static str);

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped by {}", self.0)
    }
}

impl std::error::Error for Stopped {}

fn check_stop() -> Result<()> {
    match crate::signals::stop_requested() {
        Some(sig) => Err(Stopped(sig).into()),
        None => Ok(()),
    }
}

/// Holds each row back until the wall clock reaches `(t − t₀) / speed` after the first.
struct Pace {
    speed: f64,
    start: Option<(Instant, f64)>,
}

impl Pace {
    fn wait(&mut self, t_s: f64) -> Result<()> {
        check_stop()?;
        if self.speed == 0.0 {
            return Ok(());
        }
        let (wall0, t0) = *self.start.get_or_insert((Instant::now(), t_s));
        let ahead = (t_s - t0) / self.speed;
        if !(ahead.is_finite() && ahead > 0.0) {
            return Ok(());
        }
        let due = wall0 + Duration::from_secs_f64(ahead.min(1e9));
        loop {
            let now = Instant::now();
            if now >= due {
                return Ok(());
            }
            std::thread::sleep((due - now).min(Duration::from_millis(50)));
            check_stop()?;
        }
    }
}

/// Runs `orient replay`.
pub fn run(a: Args) -> Result<()> {
    if !(a.speed.is_finite() && a.speed >= 0.0) {
        bail!(
            "--speed must be 0 (as fast as possible) or a positive factor, not {}",
            a.speed
        );
    }
    let wait = match a.wait_for_client {
        None => None,
        Some(s) if s.is_finite() && s >= 0.0 => Some(Duration::from_secs_f64(s.min(1e9))),
        Some(s) => bail!("--wait-for-client must be a number of seconds ≥ 0, not {s}"),
    };
    let addr = parse_addr(&a.foxglove).context("--foxglove")?;
    let opts = a.fuse.options(false)?;
    let frame = opts.frame;
    let fuser = Fuser::new(&opts)?;
    super::paths::check(
        &[
            Some(("input log", &a.input)),
            a.fuse.cal.as_deref().map(|c| ("calibration", c)),
        ],
        &[],
    )?;
    let job = LogFuse::open(&a.input, &a.input_opts.spec(), a.fuse.cal.as_deref(), fuser)?;
    for n in job.notes() {
        eprintln!("note: {n}");
    }
    let live_opts = LiveOptions {
        frame,
        units: RawUnits::of_log(&job.reader().units()),
        overflow: Overflow::Wait,
        name: format!("orient replay {}", a.input.display()),
        ..LiveOptions::default()
    };
    let live = Live::start(
        addr,
        live_opts,
        Arc::new(|note: &str| eprintln!("foxglove: {note}")),
    )?;
    // Ctrl-C from now on ends the replay cleanly (before the address is out, so a viewer
    // that reacts to it at once finds it so).
    crate::signals::stop_gracefully();
    eprintln!(
        "listening on {} (Foxglove: Open connection → Foxglove WebSocket → this URL)",
        live.url()
    );
    if wait != Some(Duration::ZERO) {
        eprintln!("waiting for a viewer to subscribe…");
        let stop = || crate::signals::stop_requested().is_some();
        if !live.wait_for_subscriber(wait, &stop) {
            live.close();
            if let Some(sig) = crate::signals::stop_requested() {
                say!("stopped by {sig} before a viewer subscribed");
                return Ok(());
            }
            bail!(
                "no viewer subscribed to {} within {:.1} s (--wait-for-client)",
                live.url(),
                wait.map_or(0.0, |w| w.as_secs_f64())
            );
        }
    }
    let mut pace = Pace {
        speed: a.speed,
        start: None,
    };
    let samples = live.clone();
    let mut observe = |rec: &orient::Record| -> Result<()> {
        pace.wait(rec.sample.t_s)?;
        samples.publish_sample(&rec.sample);
        Ok(())
    };
    let mut sink = live.clone();
    let start = Instant::now();
    let result = job.run_observed(&mut sink, &mut observe, &mut || {});
    let seconds = start.elapsed().as_secs_f64();
    let stats = live.close();
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            if let Some(s) = e.downcast_ref::<Stopped>() {
                say!(
                    "{s}: the replay ended early ({} viewer(s), {} messages sent)",
                    stats.clients,
                    stats.frames
                );
                return Ok(());
            }
            return Err(e);
        }
    };
    for w in report.gap_warnings.iter().chain(&report.unit_warnings) {
        eprintln!("{w}");
    }
    say!(
        "{} -> {}: {} rows in {seconds:.1} s ({}, frame {frame}, speed {}); {} viewer(s), {} messages sent, {} dropped, {} viewer(s) disconnected as stalled",
        a.input.display(),
        live.url(),
        report.score.rows,
        a.fuse.filter,
        if a.speed == 0.0 {
            "as fast as possible".to_string()
        } else {
            format!("{}×", a.speed)
        },
        stats.clients,
        stats.frames,
        stats.dropped,
        stats.stalled
    );
    super::fuse::print_score(&report.score, report.last.as_ref(), seconds);
    Ok(())
}
