//! The MCAP output of `orient fuse` (`-o OUT.mcap`): what the CSV estimate writer writes, as
//! ROS 2 messages a robot stack and Foxglove read.
//!
//! | topic | schema (encoding) | per input row |
//! |---|---|---|
//! | [`IMU_TOPIC`] | `sensor_msgs/msg/Imu` (`ros2msg`, CDR) | orientation (x, y, z, w), its covariance, gyro minus the bias estimate, accelerometer |
//! | [`DIAG_TOPIC`] | `diagnostic_msgs/msg/DiagnosticArray` (`ros2msg`, CDR) | the filter flags, σ and bias as key/values; level WARN when a sample was rejected, the accelerometer or magnetometer refused, a gap or saturation seen |
//! | [`TF_TOPIC`] | `foxglove.FrameTransform` (`jsonschema`, JSON) | the attitude as the transform parent → `imu_link`, for Foxglove's 3-D panel |
//!
//! Frames (REP-103, REP-105, REP-145): the orientation is that of the sensor frame
//! (`frame_id` [`CHILD_FRAME`]; orient does not know the robot's body frame, so it takes the
//! sensor axes as they are — mount them FLU, or publish the `base_link` → `imu_link` transform)
//! relative to the earth frame of the run: ROS expects ENU (`orient fuse --frame enu`), parent
//! frame `map`; with NED (the default) or NWU the parent is `map_ned` / `map_nwu`
//! (REP-105's suffix convention), and the quaternion is still sensor to earth. Converting NED to
//! ENU: `q_enu = q(ENU←NED) ⊗ q_ned` with `q(ENU←NED) = (w 0, x √½, y √½, z 0)`, the half turn
//! about the north-east diagonal that swaps x and y and flips z
//! ([`orient_core::frame::EarthFrame::convert`]).
//!
//! Covariances: `orientation_covariance` is `diag(σ_roll², σ_pitch², σ_yaw²)` (rad²) from the
//! filter's 1-σ outputs (ROS asks for rotations about x, y, z; roll/pitch/yaw σ are that to
//! first order); a filter without covariance writes all zeros, which ROS reads as "unknown".
//! The angular-velocity and acceleration covariances are zero (unknown). Stamps: the input
//! row's time in ns (`sec` = ⌊t⌋, `nanosec` = the rest); log time the same, clamped at 0.

use super::msgs::{self, ImuMsg};
use crate::atomic::AtomicFile;
use crate::log::LogError;
use mcap::write::NoSeek;
use orient_core::ImuSample;
use orient_core::filter::Estimate;
use orient_core::frame::EarthFrame;
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The fused `sensor_msgs/msg/Imu` topic.
pub const IMU_TOPIC: &str = "/orient/imu";
/// The flags topic.
pub const DIAG_TOPIC: &str = "/orient/diagnostics";
/// The `foxglove.FrameTransform` topic.
pub const TF_TOPIC: &str = "/orient/transform";
/// The sensor frame.
pub const CHILD_FRAME: &str = "imu_link";

/// The parent frame id for an earth frame.
pub fn parent_frame(frame: EarthFrame) -> &'static str {
    match frame {
        EarthFrame::Enu => "map",
        EarthFrame::Ned => "map_ned",
        EarthFrame::Nwu => "map_nwu",
    }
}

/// The JSON schema of `foxglove.FrameTransform` (Foxglove schema documentation:
/// timestamp, parent_frame_id, child_frame_id, translation, rotation).
pub const FRAME_TRANSFORM_SCHEMA: &str = r#"{"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"title":"foxglove.Quaternion","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}"#;

/// A `foxglove.FrameTransform` in JSON: `child` relative to `parent` at `stamp_ns` (a
/// negative stamp is clamped to 0, the schema's times are unsigned), no translation, the
/// rotation `xyzw` (x, y, z, w: the schema's order) written in full (shortest text that reads
/// back to the same `f64`).
pub fn frame_transform_json(stamp_ns: i64, parent: &str, child: &str, xyzw: [f64; 4]) -> String {
    let sec = stamp_ns.div_euclid(1_000_000_000).max(0);
    let nsec = if stamp_ns < 0 {
        0
    } else {
        stamp_ns.rem_euclid(1_000_000_000)
    };
    format!(
        r#"{{"timestamp":{{"sec":{sec},"nsec":{nsec}}},"parent_frame_id":"{parent}","child_frame_id":"{child}","translation":{{"x":0,"y":0,"z":0}},"rotation":{{"x":{:?},"y":{:?},"z":{:?},"w":{:?}}}}}"#,
        xyzw[0], xyzw[1], xyzw[2], xyzw[3]
    )
}

type Sink = mcap::Writer<NoSeek<BufWriter<AtomicFile>>>;

/// Writes fused estimates to an MCAP file (atomically: the file appears on
/// [`Self::finish`]).
pub struct McapEstimateWriter {
    w: Sink,
    path: PathBuf,
    frame: EarthFrame,
    imu: u16,
    diag: u16,
    tf: u16,
    seq: u32,
}

impl McapEstimateWriter {
    /// Creates `path` for estimates in `frame`.
    pub fn create(path: &Path, frame: EarthFrame) -> Result<Self, LogError> {
        let err = |e: mcap::McapError| mcap_error(path, e);
        let file = AtomicFile::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            action: "create".into(),
            source,
        })?;
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("orient ", env!("CARGO_PKG_VERSION")))
            .disable_seeking(true)
            .create(NoSeek::new(BufWriter::with_capacity(1 << 16, file)))
            .map_err(err)?;
        let none = BTreeMap::new();
        let s_imu = w
            .add_schema(
                "sensor_msgs/msg/Imu",
                "ros2msg",
                msgs::imu_schema().as_bytes(),
            )
            .map_err(err)?;
        let s_diag = w
            .add_schema(
                "diagnostic_msgs/msg/DiagnosticArray",
                "ros2msg",
                msgs::diagnostics_schema().as_bytes(),
            )
            .map_err(err)?;
        let s_tf = w
            .add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                FRAME_TRANSFORM_SCHEMA.as_bytes(),
            )
            .map_err(err)?;
        let imu = w.add_channel(s_imu, IMU_TOPIC, "cdr", &none).map_err(err)?;
        let diag = w
            .add_channel(s_diag, DIAG_TOPIC, "cdr", &none)
            .map_err(err)?;
        let tf = w.add_channel(s_tf, TF_TOPIC, "json", &none).map_err(err)?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
            frame,
            imu,
            diag,
            tf,
            seq: 0,
        })
    }

    /// One row: the estimate `e` made from the (calibrated) `sample` at time `t_s`.
    pub fn write(
        &mut self,
        t_s: f64,
        e: &Estimate<f64>,
        sample: &ImuSample<f64>,
    ) -> Result<(), LogError> {
        let stamp_ns = (t_s * 1e9).round() as i64;
        let log_time = stamp_ns.max(0) as u64;
        let q = e.q.quaternion();
        let xyzw = [q.i, q.j, q.k, q.w];
        let mut cov = [0.0; 9];
        if let Some(s) = e.sigma_rpy {
            for k in 0..3 {
                cov[4 * k] = s[k] * s[k];
            }
        }
        let bias = e.gyro_bias.unwrap_or_else(orient_core::Vector3::zeros);
        let gyr = sample.gyr - bias;
        let imu = ImuMsg {
            stamp_ns,
            frame_id: CHILD_FRAME,
            orientation_xyzw: xyzw,
            orientation_covariance: cov,
            angular_velocity: [gyr.x, gyr.y, gyr.z],
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: [sample.acc.x, sample.acc.y, sample.acc.z],
            linear_acceleration_covariance: [0.0; 9],
        };
        let f = e.flags;
        let flags = [
            ("rest", f.rest),
            ("acc_rejected", f.acc_rejected),
            ("mag_disturbed", f.mag_disturbed),
            ("time_gap", f.time_gap),
            ("gyro_saturated", f.gyro_saturated),
            ("sample_rejected", f.sample_rejected),
        ];
        let mut values: Vec<(&str, String)> = flags
            .iter()
            .map(|(k, b)| (*k, if *b { "1" } else { "0" }.to_string()))
            .collect();
        let deg = |v: Option<orient_core::Vector3<f64>>, i: usize| {
            v.map_or(String::new(), |v| format!("{:?}", v[i].to_degrees()))
        };
        for (i, k) in ["sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"]
            .into_iter()
            .enumerate()
        {
            values.push((k, deg(e.sigma_rpy, i)));
        }
        for (i, k) in ["bias_x_dps", "bias_y_dps", "bias_z_dps"]
            .into_iter()
            .enumerate()
        {
            values.push((k, deg(e.gyro_bias, i)));
        }
        let warn: Vec<&str> = flags[1..]
            .iter()
            .filter(|(_, b)| *b)
            .map(|(k, _)| *k)
            .collect();
        let (level, message) = if warn.is_empty() {
            (0, "ok".to_string())
        } else {
            (1, warn.join(", "))
        };
        let diag = msgs::encode_diagnostics(
            stamp_ns,
            CHILD_FRAME,
            level,
            "orient fuse",
            &message,
            &values,
        );
        let tf = frame_transform_json(stamp_ns, parent_frame(self.frame), CHILD_FRAME, xyzw);
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        for (ch, data) in [
            (self.imu, imu.encode()),
            (self.diag, diag),
            (self.tf, tf.into_bytes()),
        ] {
            self.w
                .write_to_known_channel(
                    &mcap::records::MessageHeader {
                        channel_id: ch,
                        sequence: seq,
                        log_time,
                        publish_time: log_time,
                    },
                    &data,
                )
                .map_err(|e| mcap_error(&self.path, e))?;
        }
        Ok(())
    }

    /// Writes the summary and makes the file appear at its path.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.w.finish().map_err(|e| mcap_error(&self.path, e))?;
        let buf = self.w.into_inner().into_inner();
        let file = buf.into_inner().map_err(|e| LogError::Io {
            path: self.path.clone(),
            action: "write".into(),
            source: e.into_error(),
        })?;
        file.commit().map_err(|source| LogError::Io {
            path: self.path.clone(),
            action: "commit".into(),
            source,
        })
    }
}

fn mcap_error(path: &Path, e: mcap::McapError) -> LogError {
    match e {
        mcap::McapError::Io(source) => LogError::Io {
            path: path.to_path_buf(),
            action: "write".into(),
            source,
        },
        e => LogError::Bag {
            path: path.to_path_buf(),
            message: format!("writing MCAP: {e}"),
        },
    }
}
