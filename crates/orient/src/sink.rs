//! Where estimates go: the [`EstimateSink`] trait, the CSV writer of `orient fuse`, the ROS 2
//! MCAP writer and an in-memory collector. Another output format is one more implementation
//! beside these (and one more arm in [`create_sink`]).

use anyhow::{Context, Result};
use orient_core::ImuSample;
use orient_core::attitude::{Euler, quat_to_wxyz};
use orient_core::filter::Estimate;
use orient_core::frame::EarthFrame;
use orient_io::atomic::AtomicFile;
use orient_io::bag::mcap_out::McapEstimateWriter;
use std::path::{Path, PathBuf};

/// Receives one estimate per fused sample, in order.
pub trait EstimateSink {
    /// One estimate at time `t_s`, made from the calibrated `sample` (sinks that write the
    /// corrected rates and accelerations, such as the ROS 2 MCAP one, need it).
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, sample: &ImuSample<f64>) -> Result<()>;
    /// Completes the output (a file appears only now); dropping a sink without it discards
    /// what a file sink wrote.
    fn finish(self: Box<Self>) -> Result<()>;
}

/// The six flags of an estimate in the order of the output columns: rest, acc_rejected,
/// mag_disturbed, time_gap, gyro_saturated, sample_rejected.
pub fn flag_values(e: &Estimate<f64>) -> [bool; 6] {
    let f = e.flags;
    [
        f.rest,
        f.acc_rejected,
        f.mag_disturbed,
        f.time_gap,
        f.gyro_saturated,
        f.sample_rejected,
    ]
}

/// The names of [`flag_values`].
pub const FLAG_NAMES: [&str; 6] = [
    "rest",
    "acc_rejected",
    "mag_disturbed",
    "time_gap",
    "gyro_saturated",
    "sample_rejected",
];

/// The column names of the output of `orient fuse` in `frame`.
///
/// ```
/// let h = orient::sink::header(orient::EarthFrame::Ned);
/// assert_eq!(&h[..5], ["t_s", "qw", "qx", "qy", "qz"]);
/// assert!(h.contains(&"lin_acc_d_m_s2".to_string()));
/// ```
pub fn header(frame: EarthFrame) -> Vec<String> {
    let e = match frame {
        EarthFrame::Ned => ["n", "e", "d"],
        EarthFrame::Enu => ["e", "n", "u"],
        EarthFrame::Nwu => ["n", "w", "u"],
    };
    let mut h: Vec<String> = [
        "t_s",
        "qw",
        "qx",
        "qy",
        "qz",
        "yaw_deg",
        "pitch_deg",
        "roll_deg",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(["sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"].map(String::from));
    h.extend(["bias_x_dps", "bias_y_dps", "bias_z_dps"].map(String::from));
    h.extend(["x", "y", "z"].map(|a| format!("lin_acc_{a}_m_s2")));
    h.extend(e.map(|a| format!("lin_acc_{a}_m_s2")));
    h.extend(FLAG_NAMES.map(String::from));
    h
}

/// Writes estimates as CSV rows of [`header`], atomically (the file appears complete on
/// [`EstimateSink::finish`], or not at all). Numbers are written in full (shortest text that
/// reads back to the same `f64`, exactly as `{:?}` writes it: [`orient_io::num::push_f64`]).
///
/// A row is formatted straight into one reused buffer that goes to the file every
/// [`CsvEstimateWriter::CHUNK`] bytes: no allocation per row or field, and no quoting pass (a
/// number, an empty field or a flag never needs quotes; the header is written by the CSV
/// writer, which quotes a name where CSV requires it).
pub struct CsvEstimateWriter {
    file: AtomicFile,
    path: PathBuf,
    buf: Vec<u8>,
}

impl CsvEstimateWriter {
    /// The rows are written to the file in pieces of about this many bytes.
    pub const CHUNK: usize = 1 << 16;

    /// Creates the output (temporary until [`CsvEstimateWriter::finish`]).
    pub fn create(path: &Path, frame: EarthFrame) -> Result<Self> {
        let file = AtomicFile::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut head = csv::Writer::from_writer(Vec::new());
        head.write_record(header(frame))
            .with_context(|| format!("cannot write {}", path.display()))?;
        let head = head
            .into_inner()
            .map_err(|e| anyhow::anyhow!("cannot write {}: {}", path.display(), e.error()))?;
        let mut buf = Vec::with_capacity(Self::CHUNK + 1024);
        buf.extend_from_slice(&head);
        Ok(Self {
            file,
            path: path.to_path_buf(),
            buf,
        })
    }

    /// Writes out the buffer.
    fn flush_buf(&mut self) -> Result<()> {
        use std::io::Write;
        self.file
            .write_all(&self.buf)
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        self.buf.clear();
        Ok(())
    }

    /// Completes the file.
    pub fn finish(mut self) -> Result<()> {
        self.flush_buf()?;
        self.file
            .commit()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// Appends `,` and each value (an empty field for each of `n` values when `None`).
fn push_fields(b: &mut Vec<u8>, values: Option<impl IntoIterator<Item = f64>>, n: usize) {
    match values {
        Some(vs) => {
            for v in vs {
                b.push(b',');
                orient_io::num::push_f64(b, v);
            }
        }
        None => b.extend(std::iter::repeat_n(b',', n)),
    }
}

impl EstimateSink for CsvEstimateWriter {
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, _sample: &ImuSample<f64>) -> Result<()> {
        let b = &mut self.buf;
        orient_io::num::push_f64(b, t_s);
        push_fields(b, Some(quat_to_wxyz(&e.q)), 4);
        push_fields(b, Some(Euler::from_quaternion(&e.q).to_degrees()), 3);
        let deg = |v: orient_core::Vector3<f64>| v.map(f64::to_degrees);
        push_fields(
            b,
            e.sigma_rpy.map(deg).as_ref().map(|v| v.iter().copied()),
            3,
        );
        push_fields(
            b,
            e.gyro_bias.map(deg).as_ref().map(|v| v.iter().copied()),
            3,
        );
        push_fields(b, Some(e.lin_acc_body.iter().copied()), 3);
        push_fields(b, Some(e.lin_acc_earth.iter().copied()), 3);
        for f in flag_values(e) {
            b.extend_from_slice(if f { b",1" } else { b",0" });
        }
        b.push(b'\n');
        if b.len() >= Self::CHUNK {
            self.flush_buf()?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<()> {
        CsvEstimateWriter::finish(*self)
    }
}

/// Keeps every estimate in memory, with its time.
#[derive(Clone, Debug, Default)]
pub struct EstimateVec {
    /// Time of each estimate, s.
    pub t_s: Vec<f64>,
    /// The estimates.
    pub estimates: Vec<Estimate<f64>>,
}

impl EstimateVec {
    /// An empty collector with room for `n` estimates.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            t_s: Vec::with_capacity(n),
            estimates: Vec::with_capacity(n),
        }
    }
}

impl EstimateSink for EstimateVec {
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, _sample: &ImuSample<f64>) -> Result<()> {
        self.t_s.push(t_s);
        self.estimates.push(*e);
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<()> {
        Ok(())
    }
}

/// ROS 2 MCAP output ([`orient_io::bag::mcap_out`]): `sensor_msgs/msg/Imu` with the fused
/// orientation and its covariance, the flags as `diagnostic_msgs/msg/DiagnosticArray`, and a
/// `foxglove.FrameTransform`.
impl EstimateSink for McapEstimateWriter {
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, sample: &ImuSample<f64>) -> Result<()> {
        Ok(McapEstimateWriter::write(self, t_s, e, sample)?)
    }

    fn finish(self: Box<Self>) -> Result<()> {
        Ok(McapEstimateWriter::finish(*self)?)
    }
}

/// True when `path` names an MCAP output (extension `.mcap`, any case).
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// The output for estimates in `frame`, chosen by the name: ROS 2 MCAP for `.mcap`, the CSV
/// of [`header`] otherwise.
pub fn create_sink(path: &Path, frame: EarthFrame) -> Result<Box<dyn EstimateSink>> {
    if is_mcap(path) {
        Ok(Box::new(McapEstimateWriter::create(path, frame)?))
    } else {
        Ok(Box::new(CsvEstimateWriter::create(path, frame)?))
    }
}
