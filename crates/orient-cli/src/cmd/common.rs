//! Options shared by several subcommands: how to read an input log.

use anyhow::{Context, Result};
use orient::{EarthFrame, FILTERS, FuseOptions};
use orient_io::log::ReadOptions;
use std::path::PathBuf;

/// The filter and what it takes from the log, as `orient fuse` and `orient replay` read them.
#[derive(clap::Args, Clone, Debug)]
pub struct FuseFlags {
    /// The filter.
    #[arg(long, default_value = "ekf", value_parser = clap::builder::PossibleValuesParser::new(FILTERS))]
    pub filter: String,
    /// Earth frame of the output attitude.
    #[arg(long, default_value = "ned", value_parser = ["ned", "enu", "nwu"])]
    pub frame: String,
    /// Earth frame of the log's reference quaternions (default: the output frame).
    #[arg(long, value_parser = ["ned", "enu", "nwu"])]
    pub ref_frame: Option<String>,
    /// Apply this calibration file to the raw log first.
    #[arg(long, value_name = "FILE")]
    pub cal: Option<PathBuf>,
    /// Ignore the magnetometer (6D: heading from the gyro only).
    #[arg(long)]
    pub no_mag: bool,
    /// Ignore velocity columns (vel_n_m_s, vel_e_m_s, vel_d_m_s or the ENU/NWU set) that
    /// would otherwise aid the EKF against sustained accelerations.
    #[arg(long)]
    pub no_aid: bool,
    /// EKF setting override FIELD=VALUE (repeatable); see the EKF settings documentation.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
}

impl FuseFlags {
    /// The pipeline's options these flags (and `smooth`) describe.
    pub fn options(&self, smooth: bool) -> Result<FuseOptions> {
        let frame = parse_frame(&self.frame)?;
        let ref_frame = match &self.ref_frame {
            Some(f) => parse_frame(f)?,
            None => frame,
        };
        Ok(FuseOptions {
            filter: self.filter.clone(),
            frame,
            ref_frame: Some(ref_frame),
            use_mag: !self.no_mag,
            aid: !self.no_aid,
            smooth,
            settings: self.set.clone(),
        })
    }
}

/// `ned`, `enu` or `nwu`.
pub fn parse_frame(s: &str) -> Result<EarthFrame> {
    EarthFrame::parse(s).with_context(|| format!("unknown frame `{s}` (ned, enu, nwu)"))
}

/// How to read an input log.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct InputOpts {
    /// Units of the input columns, overriding header suffixes, e.g. `gyr=deg_s,acc=g,mag=gauss`
    /// (gyr: rad_s|deg_s|counts; acc: m_s2|g|mg|counts; mag: ut|gauss|mgauss|nt|norm|counts;
    /// t: s|ms|us).
    #[arg(long, value_name = "SPEC")]
    pub units: Option<String>,
    /// Map the canonical column names to the file's headers, e.g. `acc_x=AccX,gyr=gyro_`
    /// (a group prefix maps all three axes).
    #[arg(long, value_name = "SPEC")]
    pub columns: Option<String>,
    /// Sampling rate, Hz, for files without a time column (time = row index / rate).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Robot recordings (.mcap, .db3, .bag): the sensor_msgs/Imu topic to read (default: the
    /// only one).
    #[arg(long, value_name = "TOPIC")]
    pub imu_topic: Option<String>,
    /// Robot recordings: the sensor_msgs/MagneticField topic (default: the only one, if any).
    #[arg(long, value_name = "TOPIC")]
    pub mag_topic: Option<String>,
}

impl InputOpts {
    /// What these flags say, for the library.
    pub fn spec(&self) -> orient::InputSpec {
        orient::InputSpec {
            units: self.units.clone(),
            columns: self.columns.clone(),
            rate: self.rate,
            imu_topic: self.imu_topic.clone(),
            mag_topic: self.mag_topic.clone(),
        }
    }

    /// The reader options these flags describe.
    pub fn read_options(&self) -> Result<ReadOptions> {
        self.spec().read_options()
    }
}

/// Prints the time gaps a reader found (never hidden), at most a few in full, and warns when
/// the time stamps give an implausible rate ([`orient::input::gap_warnings`]).
pub fn report_gaps(reader: &orient_io::log::LogReader) {
    for w in orient::input::gap_warnings(reader) {
        eprintln!("{w}");
    }
}

/// Opens a raw log to be read with a calibration file, see
/// [`orient::input::open_log_with_cal`].
pub fn open_log_with_cal(
    input: &std::path::Path,
    opts: &InputOpts,
    ro: ReadOptions,
    cal: &orient_io::calfile::CalFile,
    cal_path: &std::path::Path,
) -> Result<orient_io::log::LogReader> {
    orient::input::open_log_with_cal(input, &opts.spec(), ro, cal, cal_path)
}

pub use orient::input::correct_checked;
