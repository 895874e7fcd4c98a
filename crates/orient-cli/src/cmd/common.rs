//! Options shared by several subcommands: how to read an input log.

use anyhow::Result;
use orient_io::log::ReadOptions;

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
