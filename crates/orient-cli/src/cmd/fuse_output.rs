//! Where `orient fuse` writes: the CSV estimate writer, or for an output ending in `.mcap` the
//! ROS 2 MCAP writer of [`orient_io::bag::mcap_out`] (`sensor_msgs/msg/Imu` with the fused
//! orientation and its covariance, the flags as `diagnostic_msgs/msg/DiagnosticArray`, a
//! `foxglove.FrameTransform` for Foxglove's 3-D panel).

use super::fuse::EstimateWriter;
use anyhow::Result;
use orient_core::ImuSample;
use orient_core::filter::Estimate;
use orient_core::frame::EarthFrame;
use orient_io::bag::mcap_out::McapEstimateWriter;
use std::path::Path;

/// The output of `orient fuse`, chosen by the output's extension.
pub enum FuseOutput {
    /// CSV rows ([`super::fuse::header`]).
    Csv(Box<EstimateWriter>),
    /// ROS 2 messages in MCAP.
    Mcap(Box<McapEstimateWriter>),
}

/// True when `path` names an MCAP output.
pub fn is_mcap(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

impl FuseOutput {
    /// Creates the output for estimates in `frame`.
    pub fn create(path: &Path, frame: EarthFrame) -> Result<Self> {
        if is_mcap(path) {
            Ok(Self::Mcap(Box::new(McapEstimateWriter::create(
                path, frame,
            )?)))
        } else {
            Ok(Self::Csv(Box::new(EstimateWriter::create(path, frame)?)))
        }
    }

    /// One row: the estimate `e` from the calibrated `sample` at `t_s`.
    pub fn write(&mut self, t_s: f64, e: &Estimate<f64>, sample: &ImuSample<f64>) -> Result<()> {
        match self {
            Self::Csv(w) => w.write(t_s, e),
            Self::Mcap(w) => Ok(w.write(t_s, e, sample)?),
        }
    }

    /// Completes the file.
    pub fn finish(self) -> Result<()> {
        match self {
            Self::Csv(w) => {
                let w = *w;
                w.finish()
            }
            Self::Mcap(w) => {
                let w = *w;
                Ok(w.finish()?)
            }
        }
    }
}
