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
/// reads back to the same `f64`).
pub struct CsvEstimateWriter {
    csv: csv::Writer<AtomicFile>,
    path: PathBuf,
    row: Vec<String>,
}

impl CsvEstimateWriter {
    /// Creates the output (temporary until [`CsvEstimateWriter::finish`]).
    pub fn create(path: &Path, frame: EarthFrame) -> Result<Self> {
        let file = AtomicFile::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut csv = csv::Writer::from_writer(file);
        csv.write_record(header(frame))
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self {
            csv,
            path: path.to_path_buf(),
            row: Vec::with_capacity(32),
        })
    }

    /// Completes the file.
    pub fn finish(self) -> Result<()> {
        let file = self
            .csv
            .into_inner()
            .map_err(|e| anyhow::anyhow!("cannot write {}: {}", self.path.display(), e.error()))?;
        file.commit()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

impl EstimateSink for CsvEstimateWriter {
    fn write(&mut self, t_s: f64, e: &Estimate<f64>, _sample: &ImuSample<f64>) -> Result<()> {
        let r = &mut self.row;
        r.clear();
        let num = |v: f64| format!("{v:?}");
        r.push(num(t_s));
        r.extend(quat_to_wxyz(&e.q).map(num));
        let eu = Euler::from_quaternion(&e.q).to_degrees();
        r.extend(eu.map(num));
        match e.sigma_rpy {
            Some(s) => r.extend(s.iter().map(|v| num(v.to_degrees()))),
            None => r.extend(std::iter::repeat_n(String::new(), 3)),
        }
        match e.gyro_bias {
            Some(b) => r.extend(b.iter().map(|v| num(v.to_degrees()))),
            None => r.extend(std::iter::repeat_n(String::new(), 3)),
        }
        r.extend(e.lin_acc_body.iter().map(|v| num(*v)));
        r.extend(e.lin_acc_earth.iter().map(|v| num(*v)));
        for b in flag_values(e) {
            r.push(if b { "1" } else { "0" }.into());
        }
        self.csv
            .write_record(&*r)
            .with_context(|| format!("cannot write {}", self.path.display()))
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
