//! `orient device`: talk to a CH Robotics / Redshift Labs UM7 (decode UM6 and GP9 captures too):
//! decode captures, log a live stream (optionally fused by one of the project's filters next to
//! the device's own attitude), read the configuration, send commands, write a calibration, and
//! emulate a UM7 on a pseudo-terminal.
//!
//! The protocol and the client live in `orient-protocol` / `orient-device` (UM7 datasheet rev
//! 1.6, "Binary packet structure" and the register map of `um7.svd`); this module only wires
//! them to files and the terminal.

use crate::progress;
use anyhow::{Context, Result, anyhow, bail};
use orient::sink::EstimateSink;
use orient::{FILTERS, FilterChoice};
use orient_calib::mag::{Um7BiasOrder, Um7ExportOptions, um7_listing, um7_registers};
use orient_core::UnitQuaternion;
use orient_core::attitude::{Euler, angle_between, quat_to_wxyz};
use orient_core::filter::OrientationFilter;
use orient_core::frame::EarthFrame;
use orient_core::models::MagModel;
use orient_device::capture::{StreamDecoder, decode_capture_as};
use orient_device::{
    CaptureDecode, CaptureSummary, Client, CommandOutcome, DeviceAttitude, DeviceError, DeviceKind,
    DeviceRecord, EmulatorConfig, EmulatorSample, Injection, MagUnit, SampleConfig, SampleSource,
    Um7Config, Um7Info,
};
use orient_io::calfile::CalFile;
use orient_io::log::{
    AccUnit, GyrUnit, LogReader, LogUnits, LogWriter, MagUnit as LogMagUnit, ReadOptions,
    WriteOptions,
};
use orient_live::channels::RawUnits;
use orient_live::server::{DEFAULT_ADDR, Overflow, parse_addr};
use orient_live::{Live, LiveOptions};
use orient_protocol::devices::um7::{self, BroadcastRates, health_rate_hz};
use orient_protocol::{Device as ProtocolDevice, Gp9, Um6, Um7, Um7Command};
use std::io::{BufRead, IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// `orient device …`.
#[derive(clap::Subcommand)]
pub enum Device {
    /// Decode a raw byte capture (garbage included) into the project's CSV and print a summary.
    #[command(long_about = DECODE_LONG_ABOUT)]
    Decode(DecodeArgs),
    /// Log a live stream to the project's CSV (device time stamps), optionally fused.
    #[command(long_about = READ_LONG_ABOUT)]
    Read(ReadArgs),
    /// Print firmware revision, build id and every configuration register (UM7).
    Info(PortArgs),
    /// Set the binary broadcast rates (UM7 CREG_COM_RATES1..6); unnamed rates keep their value.
    SetRates(SetRatesArgs),
    /// ZERO_GYROS: measure the gyro biases (keep the unit still).
    ZeroGyros(PortArgs),
    /// SET_MAG_REFERENCE: the current heading becomes north.
    SetMagRef(PortArgs),
    /// Write a calibration file (`orient calibrate …`) to CREG_MAG_CAL/BIAS and CREG_ACCEL_CAL/BIAS.
    #[command(long_about = WRITE_CAL_LONG_ABOUT)]
    WriteCal(WriteCalArgs),
    /// FLASH_COMMIT: save the configuration registers to flash (asks for confirmation).
    FlashCommit(DestructiveArgs),
    /// RESET_TO_FACTORY: restore the factory configuration (asks for confirmation).
    FactoryReset(DestructiveArgs),
    /// Emulate a UM7 on a pseudo-terminal, streaming a simulated scenario or a recorded log.
    #[command(long_about = EMULATE_LONG_ABOUT)]
    Emulate(EmulateArgs),
}

/// Runs `orient device …`.
pub fn run(d: Device) -> Result<()> {
    match d {
        Device::Decode(a) => decode(a),
        Device::Read(a) => read(a),
        Device::Info(a) => info(a),
        Device::SetRates(a) => set_rates(a),
        Device::ZeroGyros(a) => simple_command(&a, Um7Command::ZeroGyros),
        Device::SetMagRef(a) => simple_command(&a, Um7Command::SetMagReference),
        Device::WriteCal(a) => write_cal(a),
        Device::FlashCommit(a) => destructive(&a, Um7Command::FlashCommit),
        Device::FactoryReset(a) => destructive(&a, Um7Command::ResetToFactory),
        Device::Emulate(a) => emulate(a),
    }
}

// ---------------------------------------------------------------------------------------------
// Shared options
// ---------------------------------------------------------------------------------------------

const DEVICES: [&str; 3] = ["um7", "um6", "gp9"];

/// The serial port of a device.
#[derive(clap::Args, Clone, Debug)]
pub struct PortArgs {
    /// Serial port (e.g. /dev/ttyUSB0, COM3, or the pty `orient device emulate` prints).
    #[arg(long, value_name = "PORT")]
    pub port: String,
    /// Baud rate (UM7 factory setting: 115200).
    #[arg(long, default_value_t = 115_200, value_name = "B")]
    pub baud: u32,
    /// How long to wait for COMMAND_COMPLETE / COMMAND_FAILED or a register reply, s (each of
    /// up to three attempts).
    #[arg(long, default_value_t = 3.0, value_name = "S")]
    pub timeout: f64,
}

impl PortArgs {
    fn client(&self) -> Result<Client<Um7, impl Read + Write + use<>>> {
        let t = positive_secs(self.timeout, "--timeout")?;
        let mut c = Client::<Um7, _>::open(&self.port, self.baud)
            .with_context(|| format!("cannot open the UM7 on {}", self.port))?;
        c.command_timeout = t;
        c.register_timeout = t;
        Ok(c)
    }
}

fn positive_secs(v: f64, what: &str) -> Result<Duration> {
    if !(v.is_finite() && v > 0.0 && v < 1e9) {
        bail!("{what} must be a positive number of seconds, not {v}");
    }
    Ok(Duration::from_secs_f64(v))
}

fn parse_frame(s: &str) -> Result<EarthFrame> {
    EarthFrame::parse(s).with_context(|| format!("unknown frame `{s}` (ned, enu, nwu)"))
}

fn parse_device(s: &str) -> Result<DeviceKind> {
    s.parse::<DeviceKind>()
        .map_err(|e| anyhow!("--device: {e}"))
}

// ---------------------------------------------------------------------------------------------
// CSV output: the project's log layout plus device / filter attitude columns
// ---------------------------------------------------------------------------------------------

/// Names of the device-attitude columns.
pub const DEVICE_ATTITUDE_COLUMNS: [&str; 7] = [
    "dev_qw",
    "dev_qx",
    "dev_qy",
    "dev_qz",
    "dev_yaw_deg",
    "dev_pitch_deg",
    "dev_roll_deg",
];

/// Names of the columns of the project's filter (`read --fuse`).
pub const FUSE_ATTITUDE_COLUMNS: [&str; 7] = [
    "fuse_qw",
    "fuse_qx",
    "fuse_qy",
    "fuse_qz",
    "fuse_yaw_deg",
    "fuse_pitch_deg",
    "fuse_roll_deg",
];

/// The units the samples of `cfg` are in (the log writer passes them through unchanged).
fn log_units(cfg: &SampleConfig) -> LogUnits {
    match cfg.source {
        SampleSource::Raw => LogUnits {
            gyr: GyrUnit::Counts,
            acc: AccUnit::Counts,
            mag: LogMagUnit::Counts,
            ..LogUnits::default()
        },
        SampleSource::Processed => LogUnits {
            mag: match cfg.mag_unit {
                MagUnit::UnitNorm => LogMagUnit::Normalized,
                MagUnit::Microtesla { .. } => LogMagUnit::MicroTesla,
            },
            ..LogUnits::default()
        },
    }
}

fn sample_config(raw: bool, mag_field_ut: Option<f64>) -> Result<SampleConfig> {
    let mut cfg = SampleConfig::default();
    if raw {
        cfg.source = SampleSource::Raw;
    }
    if let Some(f) = mag_field_ut {
        if !(f.is_finite() && f > 0.0) {
            bail!("--mag-field-ut must be a positive field strength in µT, not {f}");
        }
        cfg.mag_unit = MagUnit::Microtesla { field_ut: f };
    }
    Ok(cfg)
}

/// The device attitude as the seven `dev_*` values, in `frame` (the device reports NED).
fn attitude_values(a: Option<&DeviceAttitude>, frame: EarthFrame) -> [Option<f64>; 7] {
    let mut v = [None; 7];
    let Some(a) = a else { return v };
    let to_frame = |q: &UnitQuaternion<f64>| frame.convert(EarthFrame::Ned, q);
    if let Some(q) = &a.quaternion {
        for (slot, x) in v[..4].iter_mut().zip(quat_to_wxyz(&to_frame(q))) {
            *slot = Some(x);
        }
    }
    if let Some(e) = &a.euler {
        let deg = if frame == EarthFrame::Ned {
            e.to_degrees()
        } else {
            Euler::from_quaternion(&to_frame(&e.to_quaternion())).to_degrees()
        };
        for (slot, x) in v[4..].iter_mut().zip(deg) {
            *slot = Some(x);
        }
    }
    v
}

fn estimate_values(q: &UnitQuaternion<f64>) -> [Option<f64>; 7] {
    let w = quat_to_wxyz(q);
    let e = Euler::from_quaternion(q).to_degrees();
    [w[0], w[1], w[2], w[3], e[0], e[1], e[2]].map(Some)
}

/// The device's attitude as a quaternion (from its quaternion, else its Euler angles), NED.
fn device_quaternion(a: Option<&DeviceAttitude>) -> Option<UnitQuaternion<f64>> {
    let a = a?;
    a.quaternion.or_else(|| a.euler.map(|e| e.to_quaternion()))
}

/// Receives records, writes rows, runs the optional filter and compares it with the device.
///
/// A record carries the device attitude received *before* its sample completed; the UM7 sends
/// the quaternion and Euler packets of a time step after its processed-data packet, so that
/// attitude is one step old. The sink therefore holds each record back until the next one:
/// when the next record's attitude has the held sample's time stamp (within the pairing
/// tolerance), the row gets that one.
struct RowSink {
    out: LogWriter,
    pending: Option<DeviceRecord>,
    tolerance_s: f64,
    /// Records received (rows written once the last one is flushed).
    received: u64,
    frame: EarthFrame,
    filter: Option<Box<dyn OrientationFilter<f64>>>,
    /// The live view (`--foxglove`): every sample, and the filter's estimates.
    live: Option<Live>,
    rows: u64,
    rows_with_attitude: u64,
    last_t: Option<f64>,
    non_monotonic: u64,
    compared: u64,
    diff_sq_sum: f64,
    diff_max: f64,
    last_diff: Option<f64>,
    extra: Vec<Option<f64>>,
}

impl RowSink {
    fn create(
        path: &Path,
        cfg: &SampleConfig,
        frame: EarthFrame,
        filter: Option<Box<dyn OrientationFilter<f64>>>,
        live: Option<Live>,
    ) -> Result<Self> {
        let mut extra: Vec<&str> = DEVICE_ATTITUDE_COLUMNS.to_vec();
        if filter.is_some() {
            extra.extend(FUSE_ATTITUDE_COLUMNS);
        }
        let opts = WriteOptions {
            units: log_units(cfg),
            temp: true,
            ..WriteOptions::default()
        }
        .with_extra(extra);
        Ok(Self {
            out: LogWriter::create(path, &opts)?,
            pending: None,
            tolerance_s: cfg.pair_tolerance_s,
            received: 0,
            frame,
            filter,
            live,
            rows: 0,
            rows_with_attitude: 0,
            last_t: None,
            non_monotonic: 0,
            compared: 0,
            diff_sq_sum: 0.0,
            diff_max: 0.0,
            last_diff: None,
            extra: Vec::with_capacity(14),
        })
    }

    fn push(&mut self, r: &DeviceRecord) -> Result<()> {
        self.received += 1;
        self.complete_last(r);
        if let Some(held) = self.pending.take() {
            self.write_row(&held)?;
        }
        self.pending = Some(*r);
        Ok(())
    }

    /// Gives the held row the attitude of `next` if that one has the held sample's time.
    fn complete_last(&mut self, next: &DeviceRecord) {
        let tol = self.tolerance_s;
        if let Some(held) = self.pending.as_mut() {
            let t = held.sample.t_s;
            let matches = |a: &Option<DeviceAttitude>| {
                a.and_then(|a| a.t_s)
                    .is_some_and(|ta| (ta - t).abs() <= tol)
            };
            if !matches(&held.attitude) && matches(&next.attitude) {
                held.attitude = next.attitude;
            }
        }
    }

    fn write_row(&mut self, r: &DeviceRecord) -> Result<()> {
        let s = &r.sample;
        if self.last_t.is_some_and(|t| s.t_s <= t) {
            self.non_monotonic += 1;
        }
        self.last_t = Some(s.t_s);
        self.extra.clear();
        let dev = attitude_values(r.attitude.as_ref(), self.frame);
        if dev.iter().any(Option::is_some) {
            self.rows_with_attitude += 1;
        }
        self.extra.extend(dev);
        if let Some(live) = &self.live {
            live.publish_sample(s);
        }
        if let Some(f) = self.filter.as_mut() {
            let e = f.update(s);
            if let Some(live) = self.live.as_mut() {
                EstimateSink::write(live, s.t_s, &e, s)?;
            }
            self.extra.extend(estimate_values(&e.q));
            if let Some(q) = device_quaternion(r.attitude.as_ref()) {
                let q = self.frame.convert(EarthFrame::Ned, &q);
                let d = angle_between(&q, &e.q).to_degrees();
                self.compared += 1;
                self.diff_sq_sum += d * d;
                self.diff_max = self.diff_max.max(d);
                self.last_diff = Some(d);
            }
        }
        self.out.write_sample_opt(s, None, None, &self.extra)?;
        self.rows += 1;
        Ok(())
    }

    fn finish(mut self, what: &str, filter_name: Option<&str>) -> Result<()> {
        if let Some(held) = self.pending.take() {
            self.write_row(&held)?;
        }
        let path = self.out.path().to_path_buf();
        let live = self.live.take().map(|l| (l.url(), l.close()));
        self.out.finish()?;
        say!(
            "{what} -> {}: {} rows ({} with the device's attitude, frame {})",
            path.display(),
            self.rows,
            self.rows_with_attitude,
            self.frame
        );
        if let Some((url, st)) = live {
            say!(
                "foxglove ({url}): {} viewer(s), {} messages sent, {} dropped (a viewer too slow for the stream)",
                st.clients,
                st.frames,
                st.dropped
            );
        }
        if self.non_monotonic > 0 {
            eprintln!(
                "warning: the device time stamp did not increase on {} row(s)",
                self.non_monotonic
            );
        }
        if let Some(name) = filter_name {
            if self.compared > 0 {
                say!(
                    "{name} vs device attitude over {} rows: RMS {:.2}°, max {:.2}°, last {:.2}°",
                    self.compared,
                    (self.diff_sq_sum / self.compared as f64).sqrt(),
                    self.diff_max,
                    self.last_diff.unwrap_or(0.0)
                );
            } else {
                say!("{name}: the device sent no attitude to compare with");
            }
        }
        Ok(())
    }
}

fn print_summary(s: &CaptureSummary) {
    say!(
        "packets decoded: {} (data {}, command complete {}, command failed {}, error reports {}, unknown registers {})",
        s.packets_decoded,
        s.data_packets,
        s.command_complete,
        s.command_failed,
        s.error_replies,
        s.unknown_packets
    );
    say!("samples: {}", s.samples);
    say!("bytes received: {}", s.bytes_total);
    say!("bytes skipped: {}", s.bytes_skipped);
    say!("checksum failures: {}", s.checksum_failures);
    say!("malformed headers: {}", s.malformed_headers);
}

// ---------------------------------------------------------------------------------------------
// decode
// ---------------------------------------------------------------------------------------------

/// The long help of `orient device decode` (set on the subcommand, where clap reads it).
pub const DECODE_LONG_ABOUT: &str =
    "Decode a raw byte capture of a UM7, UM6 or GP9 (garbage included).

Output: the project's CSV (t_s from the device's time stamps; gyr_*_rad_s, acc_*_m_s2, \
mag_*_norm — the device's unit-norm field, or mag_*_ut with --mag-field-ut —, temp_c) plus the \
device's own attitude in dev_qw..dev_qz and dev_yaw_deg/dev_pitch_deg/dev_roll_deg (sensor-to-NED; \
empty where the device had sent none yet). With --raw the raw registers are written as counts.

The summary counts packets decoded, bytes skipped and checksum failures. The command fails when \
the capture holds no sample at all; with --strict also when bytes were skipped.";

/// Arguments of `orient device decode`.
#[derive(clap::Args)]
pub struct DecodeArgs {
    /// The raw capture (bytes as received from the port).
    pub capture: PathBuf,
    /// The CSV to write.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Register map to decode with.
    #[arg(long, default_value = "um7", value_parser = clap::builder::PossibleValuesParser::new(DEVICES))]
    pub device: String,
    /// Write the raw registers (counts) instead of the processed ones.
    #[arg(long)]
    pub raw: bool,
    /// Local field strength, µT: write the magnetometer in µT instead of unit-norm.
    #[arg(long, value_name = "UT")]
    pub mag_field_ut: Option<f64>,
    /// Earth frame of the dev_* attitude columns (the device reports NED).
    #[arg(long, default_value = "ned", value_parser = ["ned", "enu", "nwu"])]
    pub frame: String,
    /// Fail when any byte was skipped (garbage, checksum failure, truncated packet).
    #[arg(long)]
    pub strict: bool,
}

fn decode(a: DecodeArgs) -> Result<()> {
    let device = parse_device(&a.device)?;
    let frame = parse_frame(&a.frame)?;
    let cfg = sample_config(a.raw, a.mag_field_ut)?;
    super::paths::check(
        &[Some(("capture", &a.capture))],
        &[Some(("output", &a.output))],
    )?;
    let bytes = std::fs::read(&a.capture)
        .with_context(|| format!("cannot read the capture {}", a.capture.display()))?;
    let dec: CaptureDecode = decode_capture_as(device, &bytes, &cfg);
    let tail = trailing_partial_packet(&bytes, &dec);
    if dec.records.is_empty() {
        print_summary(&dec.summary);
        bail!(
            "{}: no {} sample in {} bytes ({} packets decoded, {} checksum failures{}); is it a {} capture{}?",
            a.capture.display(),
            device_name(device),
            bytes.len(),
            dec.summary.packets_decoded,
            dec.summary.checksum_failures,
            tail.map(|n| format!(", ends inside a packet ({n} bytes)"))
                .unwrap_or_default(),
            device_name(device),
            if a.raw {
                " with raw data broadcasts"
            } else {
                ""
            }
        );
    }
    // --strict refuses before anything is written: the previous output stays untouched.
    if a.strict && dec.summary.bytes_skipped > 0 {
        print_summary(&dec.summary);
        bail!(
            "--strict: {} bytes skipped ({} checksum failures); {} not written",
            dec.summary.bytes_skipped,
            dec.summary.checksum_failures,
            a.output.display()
        );
    }
    let mut sink = RowSink::create(&a.output, &cfg, frame, None, None)?;
    for r in &dec.records {
        sink.push(r)?;
    }
    sink.finish(&a.capture.display().to_string(), None)?;
    print_summary(&dec.summary);
    if let Some(n) = tail {
        eprintln!("warning: the capture ends inside a packet (last {n} bytes not decoded)");
    }
    Ok(())
}

fn device_name(d: DeviceKind) -> &'static str {
    match d {
        DeviceKind::Um6 => "UM6",
        DeviceKind::Um7 => "UM7",
        DeviceKind::Gp9 => "GP9",
    }
}

/// Length of an unfinished packet at the end of the capture: the bytes after the last decoded
/// packet, when they hold a packet start (`snp`).
fn trailing_partial_packet(bytes: &[u8], dec: &CaptureDecode) -> Option<usize> {
    let end = dec
        .packets
        .last()
        .map(|p| {
            let len = match p.reply {
                orient_protocol::Reply::Data(d) => d.encoded_len(),
                _ => 7,
            };
            p.offset as usize + len
        })
        .unwrap_or(0)
        .min(bytes.len());
    let tail = &bytes[end..];
    let start = tail.windows(3).position(|w| w == b"snp").or_else(|| {
        // A start cut after one or two bytes.
        [&b"sn"[..], &b"s"[..]]
            .iter()
            .find(|p| tail.ends_with(p))
            .map(|p| tail.len() - p.len())
    })?;
    Some(tail.len() - start)
}

// ---------------------------------------------------------------------------------------------
// read
// ---------------------------------------------------------------------------------------------

/// The long help of `orient device read` (set on the subcommand, where clap reads it).
pub const READ_LONG_ABOUT: &str =
    "Log the stream of a UM7 (or UM6/GP9) to the project's CSV, row by row as it arrives.

Columns as `orient device decode` writes them (time = the device's own time stamps), plus, with \
--fuse FILTER, the attitude of the project's filter run on the same samples in \
fuse_qw..fuse_qz, fuse_yaw_deg/fuse_pitch_deg/fuse_roll_deg next to the device's dev_* columns; \
the summary gives the RMS angle between the two. --frame sets the earth frame of both.

Stops after --duration, --packets or --samples, when the port closes, or when stdin ends \
(Enter on a terminal), or on Ctrl-C (SIGINT) or SIGTERM; in every case the rows received are \
written and the summary says how the recording ended (a port that closes or is unplugged, \
reported by Linux as EIO, ends it too). A second Ctrl-C abandons the output file.

--foxglove [ADDR] also serves the stream live to Foxglove (the Foxglove WebSocket protocol on \
127.0.0.1:8765, or the loopback ADDR): each sample on /imu/raw (as the device sent it), the \
magnetometer samples so far on /imu/mag_points (the calibration coverage) and, with --fuse, the \
filter's attitude on /orient/transform and /orient/attitude (see `orient replay --help`). A \
viewer that cannot keep up loses messages, never the recording.

Note: the UM7's processed magnetometer is unit-norm (mag_*_norm); --mag-field-ut writes µT.";

/// Arguments of `orient device read`.
#[derive(clap::Args)]
pub struct ReadArgs {
    #[command(flatten)]
    pub port: PortArgs,
    /// Register map of the device.
    #[arg(long, default_value = "um7", value_parser = clap::builder::PossibleValuesParser::new(DEVICES))]
    pub device: String,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Stop after this many packets (any kind, checksum verified).
    #[arg(long, value_name = "N")]
    pub packets: Option<u64>,
    /// Stop after this many samples (rows).
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
    /// The CSV to write.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Also run this filter of the project on the stream and log its attitude.
    #[arg(long, value_name = "FILTER", value_parser = clap::builder::PossibleValuesParser::new(FILTERS))]
    pub fuse: Option<String>,
    /// Earth frame of the attitude columns (device and filter).
    #[arg(long, default_value = "ned", value_parser = ["ned", "enu", "nwu"])]
    pub frame: String,
    /// The filter ignores the magnetometer.
    #[arg(long)]
    pub no_mag: bool,
    /// EKF setting override FIELD=VALUE for --fuse ekf (repeatable).
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Write the raw registers (counts) instead of the processed ones (no --fuse).
    #[arg(long)]
    pub raw: bool,
    /// Local field strength, µT: write the magnetometer in µT instead of unit-norm.
    #[arg(long, value_name = "UT")]
    pub mag_field_ut: Option<f64>,
    /// Also serve the stream live to Foxglove on ADDR (loopback only; without ADDR
    /// 127.0.0.1:8765): the samples, the magnetometer cloud and, with --fuse, the attitude.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_ADDR)]
    pub foxglove: Option<String>,
    /// Fail when no packet arrives for this long, s.
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub idle_timeout: f64,
}

enum Stop {
    Limit,
    User,
    Signal(&'static str),
    Disconnected(String),
    /// A read error or the idle timeout after samples arrived: the rows are kept, the
    /// command fails.
    Failed(anyhow::Error),
}

fn read(a: ReadArgs) -> Result<()> {
    if a.duration.is_none() && a.packets.is_none() && a.samples.is_none() {
        bail!("give --duration S, --packets N or --samples N (or stop it through stdin)");
    }
    let duration = a
        .duration
        .map(|d| positive_secs(d, "--duration"))
        .transpose()?;
    let idle = positive_secs(a.idle_timeout, "--idle-timeout")?;
    let device = parse_device(&a.device)?;
    let frame = parse_frame(&a.frame)?;
    let cfg = sample_config(a.raw, a.mag_field_ut)?;
    let filter = match &a.fuse {
        Some(_) if a.raw => bail!("--fuse needs processed (SI) samples; drop --raw"),
        Some(name) => Some(
            FilterChoice {
                name: name.clone(),
                frame,
                use_mag: !a.no_mag,
                ekf_overrides: a.set.clone(),
            }
            .build()?,
        ),
        None if !a.set.is_empty() => bail!("--set applies to --fuse ekf only"),
        None => None,
    };
    let limits = Limits {
        duration,
        packets: a.packets,
        samples: a.samples,
        idle,
    };
    super::paths::check(&[], &[Some(("output", &a.output))])?;
    let live = match &a.foxglove {
        Some(addr) => {
            let opts = LiveOptions {
                frame,
                units: RawUnits::of_log(&log_units(&cfg)),
                overflow: Overflow::Drop,
                name: format!("orient device read {}", a.port.port),
                ..LiveOptions::default()
            };
            let addr = parse_addr(addr).context("--foxglove")?;
            let live = Live::start(addr, opts, Arc::new(|n: &str| eprintln!("foxglove: {n}")))?;
            eprintln!(
                "listening on {} (Foxglove: Open connection → Foxglove WebSocket → this URL)",
                live.url()
            );
            Some(live)
        }
        None => None,
    };
    let mut sink = RowSink::create(&a.output, &cfg, frame, filter, live)?;
    // Ctrl-C and SIGTERM end the recording like Enter: the rows so far are kept.
    crate::signals::stop_gracefully();
    let (summary, stop) = match device {
        DeviceKind::Um7 => stream::<Um7>(&a.port, &cfg, &limits, &mut sink)?,
        DeviceKind::Um6 => stream::<Um6>(&a.port, &cfg, &limits, &mut sink)?,
        DeviceKind::Gp9 => stream::<Gp9>(&a.port, &cfg, &limits, &mut sink)?,
    };
    if sink.received == 0 {
        print_summary(&summary);
        if let Stop::Failed(e) = stop {
            return Err(e);
        }
        bail!(
            "no sample from {} ({} packets decoded); does it broadcast {} data (see `orient device set-rates`)?",
            a.port.port,
            summary.packets_decoded,
            if a.raw { "raw" } else { "processed" }
        );
    }
    let rows = sink.received;
    let output = a.output.display();
    sink.finish(&a.port.port, a.fuse.as_deref())?;
    print_summary(&summary);
    match stop {
        Stop::Limit | Stop::User => {}
        Stop::Signal(sig) => say!("stopped: {sig}; {rows} rows kept in {output}"),
        Stop::Disconnected(why) => eprintln!(
            "note: {why} after {} packets (device unplugged or switched off?): the recording \
             ends there; {rows} rows kept in {output}",
            summary.packets_decoded
        ),
        Stop::Failed(e) => {
            return Err(e.context(format!(
                "the recording ended early; the {rows} rows received are in {output}"
            )));
        }
    }
    Ok(())
}

struct Limits {
    duration: Option<Duration>,
    packets: Option<u64>,
    samples: Option<u64>,
    idle: Duration,
}

/// Reads packets one by one and hands every completed sample to `sink` at once.
fn stream<D: ProtocolDevice>(
    port: &PortArgs,
    cfg: &SampleConfig,
    lim: &Limits,
    sink: &mut RowSink,
) -> Result<(CaptureSummary, Stop)> {
    let mut client = Client::<D, _>::open(&port.port, port.baud)
        .with_context(|| format!("cannot open the {} on {}", D::NAME, port.port))?;
    let mut dec = StreamDecoder::<D>::new(*cfg);
    let mut out = CaptureDecode::default();
    let user_stop = stdin_stop_flag("recording");
    let start = Instant::now();
    let mut last_packet = start;
    let mut packets = 0u64;
    let bar = match (lim.samples, lim.packets, lim.duration) {
        (Some(n), _, _) => progress::for_count(n, "samples"),
        (None, Some(n), _) => progress::for_count(n, "packets"),
        (None, None, Some(d)) => progress::for_count(d.as_secs().max(1), "seconds"),
        _ => progress::for_count(0, "reading"),
    };
    let stop = loop {
        if user_stop.load(Ordering::SeqCst) {
            break Stop::User;
        }
        if let Some(sig) = crate::signals::stop_requested() {
            break Stop::Signal(sig);
        }
        if lim.duration.is_some_and(|d| start.elapsed() >= d)
            || lim.packets.is_some_and(|n| packets >= n)
            || lim.samples.is_some_and(|n| sink.received >= n)
        {
            break Stop::Limit;
        }
        match client.next_packet(Duration::from_millis(50)) {
            Ok(Some(p)) => {
                last_packet = Instant::now();
                dec.push_packet(client.decoder_stats().bytes_in, &p, &mut out);
                packets += 1;
                out.packets.clear();
                for r in out.records.drain(..) {
                    sink.push(&r)?;
                }
                match (lim.samples, lim.packets) {
                    (Some(_), _) => bar.set_position(sink.received),
                    (None, Some(_)) => bar.set_position(packets),
                    _ => bar.set_position(start.elapsed().as_secs()),
                }
            }
            Ok(None) => {
                if last_packet.elapsed() >= lim.idle {
                    break Stop::Failed(anyhow::anyhow!(
                        "no packet from {} for {:.1} s ({} bytes received; is the device on, streaming and at {} baud?)",
                        port.port,
                        lim.idle.as_secs_f64(),
                        client.decoder_stats().bytes_in,
                        port.baud
                    ));
                }
            }
            Err(DeviceError::Disconnected(why)) => {
                break Stop::Disconnected(format!("the port {} closed ({why})", port.port));
            }
            Err(e) => {
                break Stop::Failed(
                    anyhow::Error::new(e).context(format!("reading {}", port.port)),
                );
            }
        }
    };
    bar.finish_and_clear();
    let summary = dec.summary_with(client.decoder_stats());
    if matches!(stop, Stop::Limit) {
        // The last row's attitude arrives after its sample: wait for one more sample (not
        // logged) to take it from, for at most half a second.
        let end = Instant::now() + Duration::from_millis(500);
        let mut extra = CaptureDecode::default();
        while Instant::now() < end && extra.records.is_empty() {
            match client.next_packet(Duration::from_millis(50)) {
                Ok(Some(p)) => dec.push_packet(0, &p, &mut extra),
                Ok(None) => {}
                Err(_) => break,
            }
        }
        if let Some(r) = extra.records.first() {
            sink.complete_last(r);
        }
    }
    Ok((summary, stop))
}

/// A flag set when stdin ends or (on a terminal) a line is entered; never set when stdin is
/// `/dev/null` or a regular file (those end at once and would stop everything immediately).
fn stdin_stop_flag(what: &str) -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let stdin = std::io::stdin();
    let terminal = stdin.is_terminal();
    let pipe = {
        use std::os::unix::fs::FileTypeExt;
        std::fs::metadata("/dev/stdin")
            .map(|m| m.file_type().is_fifo() || m.file_type().is_socket())
            .unwrap_or(false)
    };
    if !(terminal || pipe) {
        return flag;
    }
    if terminal {
        eprintln!("{what}; press Enter to stop");
    }
    let f = flag.clone();
    let spawned = std::thread::Builder::new()
        .name("stdin-watch".into())
        .spawn(move || {
            let mut line = String::new();
            let mut lock = std::io::stdin().lock();
            loop {
                line.clear();
                match lock.read_line(&mut line) {
                    Ok(0) | Err(_) => break,
                    Ok(_) if terminal => break,
                    Ok(_) => {}
                }
            }
            f.store(true, Ordering::SeqCst);
        });
    if spawned.is_err() {
        eprintln!("warning: cannot watch stdin; stop with the limits given");
    }
    flag
}

// ---------------------------------------------------------------------------------------------
// info, commands, rates, calibration
// ---------------------------------------------------------------------------------------------

fn info(a: PortArgs) -> Result<()> {
    let mut c = a.client()?;
    let i = c.info().context("GET_FW_REVISION")?;
    let conf = c
        .read_config()
        .context("reading the configuration registers")?;
    print!("{}", info_text(&a.port, &i, &conf));
    Ok(())
}

fn info_text(port: &str, i: &Um7Info, c: &Um7Config) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "UM7 on {port}");
    let _ = writeln!(s, "  firmware revision: {}", i.firmware);
    match i.build_id {
        Some((ma, mi, b)) => {
            let _ = writeln!(s, "  build id: {ma}.{mi}.{b}");
        }
        None => {
            let _ = writeln!(s, "  build id: not supported by this firmware");
        }
    }
    let _ = writeln!(
        s,
        "CREG_COM_SETTINGS 0x{:08X}: baud {}",
        c.com_settings,
        c.baud_rate
            .map(|b| b.to_string())
            .unwrap_or_else(|| "unknown code".into())
    );
    let r = &c.rates;
    let _ = writeln!(s, "broadcast rates (CREG_COM_RATES1-6), Hz:");
    let rows: [(&str, f64); 16] = [
        ("raw accel", r.raw_accel.into()),
        ("raw gyro", r.raw_gyro.into()),
        ("raw mag", r.raw_mag.into()),
        ("temperature", r.temperature.into()),
        ("all raw", r.all_raw.into()),
        ("processed accel", r.proc_accel.into()),
        ("processed gyro", r.proc_gyro.into()),
        ("processed mag", r.proc_mag.into()),
        ("all processed", r.all_proc.into()),
        ("quaternion", r.quaternion.into()),
        ("euler", r.euler.into()),
        ("position", r.position.into()),
        ("velocity", r.velocity.into()),
        ("pose", r.pose.into()),
        ("health", health_rate_hz(r.health_code)),
        ("gyro bias", r.gyro_bias.into()),
    ];
    for (name, hz) in rows {
        let _ = writeln!(s, "  {name:<16} {hz}");
    }
    let _ = writeln!(s, "CREG_COM_RATES7 (NMEA) 0x{:08X}", c.nmea_rates);
    let m = &c.misc;
    let _ = writeln!(
        s,
        "CREG_MISC_SETTINGS: EKF {}, magnetometer updates {}, zero gyros at start-up {}, PPS input {}",
        if m.quaternion_mode {
            "quaternion mode"
        } else {
            "Euler mode"
        },
        on_off(m.mag_updates),
        on_off(m.zero_gyros_at_startup),
        on_off(m.pps)
    );
    let v3 = |v: &[f32; 3]| format!("[{:.6}, {:.6}, {:.6}]", v[0], v[1], v[2]);
    let _ = writeln!(s, "home north/east/up: {}", v3(&c.home));
    let _ = writeln!(s, "gyro trim x/y/z: {}", v3(&c.gyro_trim));
    let _ = writeln!(s, "CREG_MAG_CAL (rows):");
    for row in &c.mag_cal {
        let _ = writeln!(s, "  {}", v3(row));
    }
    let _ = writeln!(s, "CREG_MAG_BIAS: {}", v3(&c.mag_bias));
    let _ = writeln!(s, "CREG_ACCEL_CAL (rows):");
    for row in &c.accel_cal {
        let _ = writeln!(s, "  {}", v3(row));
    }
    let _ = writeln!(s, "CREG_ACCEL_BIAS: {}", v3(&c.accel_bias));
    s
}

fn on_off(b: bool) -> &'static str {
    if b { "on" } else { "off" }
}

/// Sends a command and turns its outcome into a report or an error.
fn send_command(a: &PortArgs, cmd: Um7Command) -> Result<()> {
    let mut c = a.client()?;
    let started = Instant::now();
    let outcome = c.command(cmd).with_context(|| {
        format!(
            "{} on {} (no COMMAND_COMPLETE / COMMAND_FAILED)",
            cmd.name(),
            a.port
        )
    })?;
    match outcome {
        CommandOutcome::Completed => {
            say!(
                "{}: COMMAND_COMPLETE ({:.0} ms)",
                cmd.name(),
                started.elapsed().as_secs_f64() * 1e3
            );
            Ok(())
        }
        CommandOutcome::Failed => bail!("{}: the device answered COMMAND_FAILED", cmd.name()),
        CommandOutcome::Data(p) => bail!(
            "{}: the device answered with data (address 0x{:02X}) instead of COMMAND_COMPLETE",
            cmd.name(),
            p.address()
        ),
    }
}

fn simple_command(a: &PortArgs, cmd: Um7Command) -> Result<()> {
    if cmd == Um7Command::ZeroGyros {
        eprintln!("keep the unit still while the gyro biases are measured");
    }
    send_command(a, cmd)
}

/// Arguments of the commands that change the device for good.
#[derive(clap::Args)]
pub struct DestructiveArgs {
    #[command(flatten)]
    pub port: PortArgs,
    /// Do not ask for confirmation (needed when stdin is not a terminal).
    #[arg(long)]
    pub yes: bool,
}

fn destructive(a: &DestructiveArgs, cmd: Um7Command) -> Result<()> {
    let what = match cmd {
        Um7Command::FlashCommit => "overwrite the configuration saved in flash",
        Um7Command::ResetToFactory => "reset every configuration register to the factory values",
        _ => "send the command",
    };
    confirm(
        &format!("{} ({}) on {}", what, cmd.name(), a.port.port),
        a.yes,
    )?;
    send_command(&a.port, cmd)
}

fn confirm(what: &str, yes: bool) -> Result<()> {
    if yes {
        return Ok(());
    }
    if !std::io::stdin().is_terminal() {
        bail!("refusing to {what} without --yes: stdin is not a terminal, so nobody can confirm");
    }
    eprint!("about to {what}. Continue? [y/N] ");
    let _ = std::io::stderr().flush();
    let mut line = String::new();
    std::io::stdin()
        .read_line(&mut line)
        .context("reading the confirmation")?;
    match line.trim().to_ascii_lowercase().as_str() {
        "y" | "yes" => Ok(()),
        _ => bail!("cancelled"),
    }
}

/// Arguments of `orient device set-rates`.
#[derive(clap::Args)]
pub struct SetRatesArgs {
    #[command(flatten)]
    pub port: PortArgs,
    /// ALL_RAW_RATE, Hz (overrides the individual raw rates when non-zero).
    #[arg(long, value_name = "N")]
    pub raw_hz: Option<u8>,
    /// RAW_ACCEL_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub raw_accel_hz: Option<u8>,
    /// RAW_GYRO_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub raw_gyro_hz: Option<u8>,
    /// RAW_MAG_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub raw_mag_hz: Option<u8>,
    /// TEMP_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub temp_hz: Option<u8>,
    /// ALL_PROC_RATE, Hz (overrides the individual processed rates when non-zero).
    #[arg(long, value_name = "N")]
    pub processed_hz: Option<u8>,
    /// PROC_ACCEL_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub proc_accel_hz: Option<u8>,
    /// PROC_GYRO_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub proc_gyro_hz: Option<u8>,
    /// PROC_MAG_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub proc_mag_hz: Option<u8>,
    /// QUAT_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub quat_hz: Option<u8>,
    /// EULER_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub euler_hz: Option<u8>,
    /// POSITION_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub position_hz: Option<u8>,
    /// VELOCITY_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub velocity_hz: Option<u8>,
    /// POSE_RATE, Hz (overrides Euler and position when non-zero).
    #[arg(long, value_name = "N")]
    pub pose_hz: Option<u8>,
    /// GYRO_BIAS_RATE, Hz.
    #[arg(long, value_name = "N")]
    pub gyro_bias_hz: Option<u8>,
    /// HEALTH_RATE, Hz: 0 (off), 0.125, 0.25, 0.5, 1, 2 or 4.
    #[arg(long, value_name = "HZ")]
    pub health_hz: Option<f64>,
    /// Set every rate not named to 0 instead of keeping its current value.
    #[arg(long)]
    pub reset_others: bool,
}

fn health_code(hz: f64) -> Result<u8> {
    (0..=6u8)
        .find(|&c| (health_rate_hz(c) - hz).abs() < 1e-9)
        .with_context(|| {
            format!("--health-hz must be 0, 0.125, 0.25, 0.5, 1, 2 or 4 (the UM7 codes), not {hz}")
        })
}

fn apply_rates(a: &SetRatesArgs, base: BroadcastRates) -> Result<BroadcastRates> {
    let mut r = if a.reset_others {
        BroadcastRates::default()
    } else {
        base
    };
    let fields: [(Option<u8>, &mut u8); 15] = [
        (a.raw_hz, &mut r.all_raw),
        (a.raw_accel_hz, &mut r.raw_accel),
        (a.raw_gyro_hz, &mut r.raw_gyro),
        (a.raw_mag_hz, &mut r.raw_mag),
        (a.temp_hz, &mut r.temperature),
        (a.processed_hz, &mut r.all_proc),
        (a.proc_accel_hz, &mut r.proc_accel),
        (a.proc_gyro_hz, &mut r.proc_gyro),
        (a.proc_mag_hz, &mut r.proc_mag),
        (a.quat_hz, &mut r.quaternion),
        (a.euler_hz, &mut r.euler),
        (a.position_hz, &mut r.position),
        (a.velocity_hz, &mut r.velocity),
        (a.pose_hz, &mut r.pose),
        (a.gyro_bias_hz, &mut r.gyro_bias),
    ];
    let mut any = false;
    for (v, slot) in fields {
        if let Some(v) = v {
            *slot = v;
            any = true;
        }
    }
    if let Some(h) = a.health_hz {
        r.health_code = health_code(h)?;
        any = true;
    }
    if !any {
        bail!("name at least one rate, e.g. --processed-hz 100 --quat-hz 50");
    }
    Ok(r)
}

fn rates_text(r: &BroadcastRates) -> String {
    let groups: Vec<String> = r
        .active_groups()
        .map(|(g, hz)| format!("{g:?} {hz} Hz"))
        .collect();
    if groups.is_empty() {
        "nothing broadcast".into()
    } else {
        groups.join(", ")
    }
}

fn set_rates(a: SetRatesArgs) -> Result<()> {
    let mut c = a.port.client()?;
    let before = c.read_config().context("reading the current rates")?.rates;
    let rates = apply_rates(&a, before)?;
    c.set_broadcast_rates(&rates)
        .context("writing CREG_COM_RATES1-6")?;
    say!("CREG_COM_RATES1-6: COMMAND_COMPLETE");
    let after = c.read_config().context("reading the rates back")?.rates;
    say!("before: {}", rates_text(&before));
    say!("now:    {}", rates_text(&after));
    if after != rates {
        bail!("the rates read back differ from the rates written");
    }
    say!("(in RAM; `orient device flash-commit` keeps them after a power cycle)");
    Ok(())
}

/// The long help of `orient device write-cal` (set on the subcommand, where clap reads it).
pub const WRITE_CAL_LONG_ABOUT: &str =
    "Write a calibration file to the UM7's user calibration registers.

The file's magnetometer model (AN-1008 eq. 12: soft iron, hard iron, intrinsic terms) and \
accelerometer model (eq. 5) are folded into the UM7's affine corrections out = C (raw − bias) \
(CREG_MAG_CAL/CREG_MAG_BIAS, CREG_ACCEL_CAL/CREG_ACCEL_BIAS, float32; see \
orient_calib::mag::um7_registers). The UM7 outputs a unit-norm field and g: a magnetometer model \
in µT needs --mag-field-ut (the local field strength); accelerometer output is scaled m/s² → g. \
The registers are read back and compared; they live in RAM until `orient device flash-commit`.";

/// Arguments of `orient device write-cal`.
#[derive(clap::Args)]
pub struct WriteCalArgs {
    /// The calibration file (TOML, from `orient calibrate …`).
    pub file: PathBuf,
    #[command(flatten)]
    pub port: PortArgs,
    /// Local field strength, µT, to make the processed field unit-norm (not needed when the
    /// file's magnetometer unit is `norm`).
    #[arg(long, value_name = "UT")]
    pub mag_field_ut: Option<f64>,
    /// Whether the firmware subtracts the bias before the matrix (AN-1008 order, default) or after.
    #[arg(long, default_value = "subtract-then-multiply", value_parser = ["subtract-then-multiply", "multiply-then-subtract"])]
    pub bias_order: String,
    /// Print the register values only; do not open the port.
    #[arg(long)]
    pub dry_run: bool,
}

fn write_cal(a: WriteCalArgs) -> Result<()> {
    let cal = CalFile::load(&a.file)?;
    let model = cal
        .to_model()
        .with_context(|| format!("calibration file {}", a.file.display()))?;
    let want_mag = cal.magnetometer.is_some();
    let want_acc = cal.accelerometer.is_some();
    if !want_mag && !want_acc {
        bail!(
            "{} has neither a [magnetometer] nor an [accelerometer] section: nothing the UM7 can take",
            a.file.display()
        );
    }
    let mag_norm = cal
        .magnetometer
        .as_ref()
        .is_some_and(|m| m.unit == LogMagUnit::Normalized);
    let mag_scale = match (want_mag, mag_norm, a.mag_field_ut) {
        (false, _, _) | (true, true, None) => 1.0,
        (true, _, Some(f)) if f.is_finite() && f > 0.0 => 1.0 / f,
        (true, _, Some(f)) => bail!("--mag-field-ut must be a positive field strength, not {f}"),
        (true, false, None) => bail!(
            "the magnetometer model of {} outputs µT but the UM7's processed field is unit-norm: \
             give --mag-field-ut (the local field strength, µT)",
            a.file.display()
        ),
    };
    if cal.gyroscope.is_some() {
        eprintln!(
            "note: the UM7 has no user gyro calibration registers; the gyro section is not written"
        );
    }
    for (sensor, raw_is_counts) in [
        (
            "magnetometer",
            cal.magnetometer
                .as_ref()
                .is_none_or(|m| m.raw_unit == LogMagUnit::Counts),
        ),
        (
            "accelerometer",
            cal.accelerometer
                .as_ref()
                .is_none_or(|s| s.raw_unit == AccUnit::Counts),
        ),
    ] {
        if !raw_is_counts {
            eprintln!(
                "warning: the {sensor} model's raw unit is not counts; the UM7 applies these registers to its raw counts"
            );
        }
    }
    let opts = Um7ExportOptions {
        mag_scale,
        bias_order: if a.bias_order == "multiply-then-subtract" {
            Um7BiasOrder::MultiplyThenSubtract
        } else {
            Um7BiasOrder::SubtractThenMultiply
        },
        ..Um7ExportOptions::default()
    };
    let identity = MagModel::identity();
    let mag = if want_mag { &model.mag } else { &identity };
    let regs: Vec<_> = um7_registers(mag, want_acc.then_some(&model.accel), &opts)
        .context("computing the UM7 register values")?
        .into_iter()
        .filter(|r| {
            if r.address < um7::CREG_ACCEL_CAL {
                want_mag
            } else {
                want_acc
            }
        })
        .collect();
    print!("{}", um7_listing(&regs));
    if a.dry_run {
        return Ok(());
    }
    let mut c = a.port.client()?;
    // Two contiguous blocks of 12 words: 0x0F-0x1A (magnetometer), 0x1B-0x26 (accelerometer).
    for (start, name) in [
        (um7::CREG_MAG_CAL, "CREG_MAG_CAL/CREG_MAG_BIAS"),
        (um7::CREG_ACCEL_CAL, "CREG_ACCEL_CAL/CREG_ACCEL_BIAS"),
    ] {
        let words: Vec<u32> = regs
            .iter()
            .filter(|r| r.address >= start && r.address < start + 12)
            .map(|r| r.bits())
            .collect();
        if words.is_empty() {
            continue;
        }
        c.write_registers(start, false, &words)
            .with_context(|| format!("writing {name}"))?;
        let back = c
            .read_registers(start, words.len(), false)
            .with_context(|| format!("reading {name} back"))?;
        if back != words {
            bail!("{name}: the values read back differ from the values written");
        }
        say!("{name}: COMMAND_COMPLETE, read back equal");
    }
    say!("(in RAM; `orient device flash-commit` keeps them after a power cycle)");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// emulate
// ---------------------------------------------------------------------------------------------

/// The long help of `orient device emulate` (set on the subcommand, where clap reads it).
pub const EMULATE_LONG_ABOUT: &str = "Emulate a UM7 on a pseudo-terminal.

Prints the pty path (e.g. /dev/pts/7) on stdout as the first line, then streams the processed \
data, quaternion and Euler broadcasts of a simulated scenario (orient-sim, calibrated by its own \
true model, true attitude as the device's EKF) or of a recorded log (its ref_q* columns as the \
attitude), played forwards, then backwards (body rate negated) and so on with the time \
running on, and answers reads, writes and commands like the real \
device. Runs until --duration, Ctrl-C, or stdin ends (when stdin is a pipe or terminal); then \
prints what it sent on stderr.";

/// Arguments of `orient device emulate`.
#[derive(clap::Args)]
pub struct EmulateArgs {
    /// Use a pseudo-terminal (the only transport).
    #[arg(long, required = true)]
    pub pty: bool,
    /// A named orient-sim scenario.
    #[arg(long, default_value = "random", conflicts_with = "log")]
    pub scenario: String,
    /// Stream a recorded log (the project's CSV) instead.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Earth frame of the log's ref_q* columns (converted to the device's NED).
    #[arg(long, default_value = "ned", value_parser = ["ned", "enu", "nwu"])]
    pub log_frame: String,
    /// Broadcast rate of the processed data, quaternion and Euler packets, Hz (1-255); for a
    /// scenario also its sample rate. Default 100, or the log's rate.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<u32>,
    /// Write 1-24 garbage bytes before every N-th broadcast.
    #[arg(long, value_name = "N")]
    pub garbage_every: Option<u64>,
    /// Corrupt one byte of every N-th broadcast (a checksum failure for the reader).
    #[arg(long, value_name = "N")]
    pub corrupt_every: Option<u64>,
    /// Seed of the scenario and of the fault injection.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Stream as fast as the reader takes it instead of in real time.
    #[arg(long)]
    pub fast: bool,
    /// Answer this command with COMMAND_FAILED (repeatable), e.g. ZERO_GYROS.
    #[arg(long, value_name = "COMMAND")]
    pub fail_command: Vec<String>,
}

/// Plays a finite list of samples forwards, then backwards, and so on, with the time running
/// on: the motion stays continuous (a jump back to the start would be unphysical). Played
/// backwards, the attitude retraces its path, so the body rate changes sign while specific
/// force and field (functions of attitude and of the acceleration, which is even under time
/// reversal) stay as they are.
struct PingPong {
    samples: Arc<Vec<EmulatorSample>>,
    i: usize,
    backwards: bool,
    offset_s: f64,
}

impl PingPong {
    fn new(samples: Vec<EmulatorSample>) -> Self {
        Self {
            samples: Arc::new(samples),
            i: 0,
            backwards: false,
            offset_s: 0.0,
        }
    }
}

impl Iterator for PingPong {
    type Item = EmulatorSample;
    fn next(&mut self) -> Option<EmulatorSample> {
        let n = self.samples.len();
        let (t0, t1) = (self.samples.first()?.imu.t_s, self.samples.last()?.imu.t_s);
        if n < 2 {
            return None;
        }
        let mut s = self.samples[self.i];
        if self.backwards {
            s.imu.t_s = self.offset_s + (t1 - s.imu.t_s);
            s.imu.gyr = -s.imu.gyr;
            if self.i == 0 {
                self.backwards = false;
                self.offset_s += t1 - t0;
                self.i = 1;
            } else {
                self.i -= 1;
            }
        } else {
            s.imu.t_s = self.offset_s + (s.imu.t_s - t0);
            if self.i + 1 == n {
                self.backwards = true;
                self.offset_s += t1 - t0;
                self.i = n - 2;
            } else {
                self.i += 1;
            }
        }
        Some(s)
    }
}

/// Samples, field strength (µT) and nominal rate of the source.
fn emulator_source(a: &EmulateArgs) -> Result<(Vec<EmulatorSample>, f64, f64)> {
    if let Some(path) = &a.log {
        let frame = parse_frame(&a.log_frame)?;
        let recs = LogReader::open(path, &ReadOptions::default())?.read_all()?;
        if recs.len() < 2 {
            bail!("{}: at least two rows are needed", path.display());
        }
        let mut norms: Vec<f64> = recs
            .iter()
            .filter_map(|r| r.sample.mag.map(|m| m.norm()))
            .filter(|n| n.is_finite() && *n > 0.0)
            .collect();
        norms.sort_by(f64::total_cmp);
        let field = norms.get(norms.len() / 2).copied().unwrap_or(1.0);
        let span = recs[recs.len() - 1].sample.t_s - recs[0].sample.t_s;
        let rate = (recs.len() - 1) as f64 / span;
        if !(rate.is_finite() && rate > 0.0) {
            bail!("{}: the time stamps do not increase", path.display());
        }
        let samples = recs
            .iter()
            .map(|r| EmulatorSample {
                imu: r.sample,
                attitude: r.ref_q.map(|q| EarthFrame::Ned.convert(frame, &q)),
            })
            .collect();
        Ok((samples, field, rate))
    } else {
        let mut cfg = orient_sim::SimConfig::scenario(&a.scenario).with_context(|| {
            format!(
                "unknown scenario `{}` (known: {})",
                a.scenario,
                orient_sim::SCENARIOS.join(", ")
            )
        })?;
        cfg.seed = a.seed;
        if let Some(r) = a.rate {
            cfg.rate_hz = f64::from(r);
        }
        let sim = orient_sim::Simulation::new(cfg)?;
        let frame = sim.config().earth.frame;
        let field = sim.earth().mag_strength_ut;
        let model = *sim.model();
        let samples = sim
            .samples()
            .map(|s| EmulatorSample {
                imu: model.correct(&s.raw),
                attitude: Some(EarthFrame::Ned.convert(frame, &s.truth.q)),
            })
            .collect();
        Ok((samples, field, sim.config().rate_hz))
    }
}

fn parse_command(name: &str) -> Result<Um7Command> {
    let n = name.trim().to_ascii_uppercase().replace('-', "_");
    Um7Command::ALL
        .into_iter()
        .find(|c| c.name() == n)
        .with_context(|| {
            format!(
                "unknown UM7 command `{name}` (known: {})",
                Um7Command::ALL.map(|c| c.name()).join(", ")
            )
        })
}

fn emulate(a: EmulateArgs) -> Result<()> {
    debug_assert!(a.pty);
    let duration = a
        .duration
        .map(|d| positive_secs(d, "--duration"))
        .transpose()?;
    let fail_commands = a
        .fail_command
        .iter()
        .map(|c| parse_command(c))
        .collect::<Result<Vec<_>>>()?;
    let (samples, field_ut, source_rate) = emulator_source(&a)?;
    let rate = match a.rate {
        Some(r) => r,
        None => source_rate.round().clamp(1.0, 255.0) as u32,
    };
    let rate = u8::try_from(rate)
        .ok()
        .filter(|r| *r > 0)
        .with_context(|| format!("--rate must be 1-255 Hz (a UM7 rate register), not {rate}"))?;
    let cfg = EmulatorConfig {
        rates: BroadcastRates {
            all_proc: rate,
            quaternion: rate,
            euler: rate,
            health_code: 4,
            ..BroadcastRates::default()
        },
        fail_commands,
        realtime: !a.fast,
        mag_field_ut: field_ut,
        injection: Injection {
            garbage_every: a.garbage_every.filter(|&n| n > 0),
            corrupt_every: a.corrupt_every.filter(|&n| n > 0),
            seed: a.seed,
        },
        ..EmulatorConfig::default()
    };
    let n = samples.len();
    let source = match &a.log {
        Some(p) => p.display().to_string(),
        None => format!("scenario {}", a.scenario),
    };
    let handle = orient_device::commands::emulate(cfg, Box::new(PingPong::new(samples)))
        .context("starting the UM7 emulator")?;
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "{}", handle.port_path().display())?;
        out.flush()?;
    }
    eprintln!(
        "emulating a UM7 on {}: {source} ({n} samples, played forwards and backwards), {rate} Hz processed/quaternion/Euler, field {field_ut:.1} µT{}",
        handle.port_path().display(),
        if a.fast { ", as fast as read" } else { "" }
    );
    let stop = stdin_stop_flag("emulating");
    let start = Instant::now();
    while !stop.load(Ordering::SeqCst) && duration.is_none_or(|d| start.elapsed() < d) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let log = handle.stop();
    eprintln!(
        "emulator: {} broadcasts ({} corrupted, {} bytes), {} garbage bytes, {} good packets, {} requests answered, {} bad host checksums",
        log.broadcasts,
        log.corrupted_packets,
        log.corrupted_bytes,
        log.garbage_bytes,
        log.good_packets,
        log.requests,
        log.bad_checksums_received
    );
    Ok(())
}
