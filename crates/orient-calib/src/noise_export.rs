//! IMU noise parameters in the files visual-inertial and robot estimators read: Kalibr's
//! `imu.yaml`, OpenVINS' `kalibr_imu_chain.yaml`, the IMU block of a VINS-Fusion config, and
//! the `sensor_msgs/Imu` covariances robot_localization takes.
//!
//! The numbers come from an Allan analysis ([`crate::allan`], IEEE Std 952-1997 Annex C):
//!
//! * **noise density** σ_c (continuous time): the white-noise coefficient `N`, the Allan
//!   deviation of slope −½ at τ = 1 s — gyro rad/s/√Hz, accelerometer m/s²/√Hz;
//! * **random walk** σ_bc (continuous time, the bias' diffusion): the rate-random-walk
//!   coefficient `K`, slope +½ at τ = 3 s — gyro rad/s²/√Hz, accelerometer m/s³/√Hz. Where the
//!   curve shows no +½ slope (a recording of minutes rather than hours), the value written is
//!   the upper bound `σ(τ_max)·√(3/τ_max)` of the +½ line through the last point, and the file
//!   says so.
//!
//! Discrete time at the sampling rate f (Kalibr wiki, *IMU Noise Model*): the per-sample white
//! noise is `σ_d = σ_c·√f`, the per-sample bias step `σ_bd = σ_bc/√f`; a variance (a
//! covariance entry) is `σ_d² = σ_c²·f`.

use crate::allan::NoiseIdentification;

/// The formats [`render`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    /// Kalibr `imu.yaml`.
    Kalibr,
    /// OpenVINS `kalibr_imu_chain.yaml` (OpenCV YAML).
    OpenVins,
    /// VINS-Fusion config keys `acc_n`, `gyr_n`, `acc_w`, `gyr_w`, `g_norm` (OpenCV YAML).
    Vins,
    /// robot_localization: the per-message covariances of `sensor_msgs/Imu`.
    RobotLocalization,
}

impl ExportFormat {
    /// The names the command line takes.
    pub const NAMES: [&'static str; 4] = ["kalibr", "openvins", "vins", "robot-localization"];

    /// Parses one of [`Self::NAMES`].
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "kalibr" => Some(Self::Kalibr),
            "openvins" => Some(Self::OpenVins),
            "vins" => Some(Self::Vins),
            "robot-localization" => Some(Self::RobotLocalization),
            _ => None,
        }
    }
}

/// One sensor's continuous-time terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Noise density σ_c (gyro rad/s/√Hz, accelerometer m/s²/√Hz).
    pub density: f64,
    /// Random walk σ_bc (gyro rad/s²/√Hz, accelerometer m/s³/√Hz).
    pub random_walk: f64,
    /// True when the random walk is the upper bound from the longest τ (not identified).
    pub random_walk_upper_bound: bool,
}

impl SensorNoise {
    /// The mean over the axes of the identified terms (`None` when no axis has a white-noise
    /// fit). `points` are each axis' curve, for the upper bound of the random walk.
    pub fn from_axes(axes: &[(&NoiseIdentification, &[crate::allan::AllanPoint])]) -> Option<Self> {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let white: Vec<f64> = axes
            .iter()
            .filter_map(|(n, _)| n.white.map(|f| f.coefficient))
            .collect();
        if white.is_empty() {
            return None;
        }
        let rrw: Vec<f64> = axes
            .iter()
            .filter_map(|(n, _)| n.rate_random_walk.map(|f| f.coefficient))
            .collect();
        let (random_walk, upper) = if rrw.len() == axes.len() {
            (mean(&rrw), false)
        } else {
            let bounds: Vec<f64> = axes
                .iter()
                .filter_map(|(_, p)| p.last().map(|p| p.adev * (3.0 / p.tau_s).sqrt()))
                .collect();
            (mean(&bounds), true)
        };
        Some(Self {
            density: mean(&white),
            random_walk,
            random_walk_upper_bound: upper,
        })
    }
}

/// What an export needs.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuNoiseParams {
    /// Gyroscope terms.
    pub gyro: SensorNoise,
    /// Accelerometer terms.
    pub accel: SensorNoise,
    /// Sampling rate of the analysed log, Hz.
    pub rate_hz: f64,
    /// The IMU topic to name in the file (Kalibr `rostopic`, VINS `imu_topic`).
    pub topic: String,
    /// Where the numbers came from (a line of the file's comments).
    pub source: String,
}

fn rw_note(s: &SensorNoise) -> &'static str {
    if s.random_walk_upper_bound {
        " (UPPER BOUND: the recording is too short to show the random walk)"
    } else {
        ""
    }
}

/// Kalibr's six IMU keys (OpenVINS reads the same), each line indented by `indent`.
fn kalibr_keys(p: &ImuNoiseParams, indent: &str) -> String {
    let (g, a) = (&p.gyro, &p.accel);
    [
        format!(
            "accelerometer_noise_density: {:.6e}  # m/s^2/sqrt(Hz)",
            a.density
        ),
        format!(
            "accelerometer_random_walk: {:.6e}  # m/s^3/sqrt(Hz){}",
            a.random_walk,
            rw_note(a)
        ),
        format!(
            "gyroscope_noise_density: {:.6e}  # rad/s/sqrt(Hz)",
            g.density
        ),
        format!(
            "gyroscope_random_walk: {:.6e}  # rad/s^2/sqrt(Hz){}",
            g.random_walk,
            rw_note(g)
        ),
        format!("rostopic: {}", p.topic),
        format!("update_rate: {:.6}  # Hz", p.rate_hz),
    ]
    .iter()
    .map(|l| format!("{indent}{l}\n"))
    .collect()
}

/// The file text of `format`.
pub fn render(format: ExportFormat, p: &ImuNoiseParams) -> String {
    let (g, a, f) = (&p.gyro, &p.accel, p.rate_hz);
    let mut s = String::new();
    let common = format!(
        "# IMU noise from `orient calibrate allan` ({}), sampled at {f:.6} Hz.\n\
         # Continuous-time values (Allan deviation: density = white-noise coefficient N at \
         tau = 1 s,\n\
         # random walk = rate-random-walk coefficient K, slope +1/2, read at tau = 3 s).\n\
         # Discrete time at rate f: white noise per sample sigma_d = density * sqrt(f), bias step\n\
         # per sample sigma_bd = random_walk / sqrt(f); a variance is sigma_d^2 = density^2 * f.\n\
         # At {f:.6} Hz: gyro sigma_d = {:.6e} rad/s, accel sigma_d = {:.6e} m/s^2.\n",
        p.source,
        g.density * f.sqrt(),
        a.density * f.sqrt()
    );
    match format {
        ExportFormat::Kalibr => {
            s.push_str("# Kalibr imu.yaml (kalibr_calibrate_imu_camera --imu FILE).\n");
            s.push_str(&common);
            s.push_str(&kalibr_keys(p, ""));
        }
        ExportFormat::OpenVins => {
            s.push_str("%YAML:1.0\n");
            s.push_str(
                "# OpenVINS kalibr_imu_chain.yaml (the file the estimator config's \
                 relative_config_imu names).\n",
            );
            s.push_str(&common);
            s.push_str("# T_i_b: IMU to body, identity (orient does not know the body frame).\n");
            s.push_str(
                "imu0:\n  T_i_b:\n    - [1.0, 0.0, 0.0, 0.0]\n    - [0.0, 1.0, 0.0, 0.0]\n    \
                 - [0.0, 0.0, 1.0, 0.0]\n    - [0.0, 0.0, 0.0, 1.0]\n",
            );
            s.push_str(&kalibr_keys(p, "  "));
            s.push_str("  time_offset: 0.0\n  model: \"kalibr\"\n");
        }
        ExportFormat::Vins => {
            s.push_str("%YAML:1.0\n");
            s.push_str("# VINS-Fusion: the IMU block of the estimator config (merge into it).\n");
            s.push_str(&common);
            s.push_str(
                "# acc_n/gyr_n are the noise densities, acc_w/gyr_w the random walks, both in\n\
                 # continuous time as Kalibr reports them; VINS's own comments call them standard\n\
                 # deviations. Real systems often need them inflated (unmodelled vibration,\n\
                 # temperature): start with these and raise them if the estimate is overconfident.\n",
            );
            s.push_str(&format!(
                "imu: 1\nimu_topic: \"{}\"\n\
                 acc_n: {:.6e}  # m/s^2/sqrt(Hz)\n\
                 gyr_n: {:.6e}  # rad/s/sqrt(Hz)\n\
                 acc_w: {:.6e}  # m/s^3/sqrt(Hz){}\n\
                 gyr_w: {:.6e}  # rad/s^2/sqrt(Hz){}\n\
                 g_norm: 9.80665  # m/s^2, standard gravity (use the local value if known)\n",
                p.topic,
                a.density,
                g.density,
                a.random_walk,
                rw_note(a),
                g.random_walk,
                rw_note(g),
            ));
        }
        ExportFormat::RobotLocalization => {
            let gv = g.density * g.density * f;
            let av = a.density * a.density * f;
            s.push_str(
                "# robot_localization reads each sensor_msgs/Imu message's covariances (its\n\
                 # ekf/ukf nodes have no IMU noise parameters): these are the DISCRETE-TIME\n\
                 # variances of one sample, sigma_d^2 = density^2 * f, to put in the driver's\n\
                 # angular_velocity_covariance and linear_acceleration_covariance (row major,\n\
                 # 3x3, about x, y, z). `orient fuse -o OUT.mcap` fills orientation_covariance\n\
                 # from its own 1-sigma outputs.\n",
            );
            s.push_str(&common);
            s.push_str(&format!(
                "# Gyro bias drift: random walk {:.6e} rad/s^2/sqrt(Hz){}; over a filter step dt it\n\
                 # adds a variance of random_walk^2 * dt, a guide for process_noise_covariance\n\
                 # (robot_localization has no bias states: the drift shows as angular-velocity error).\n",
                g.random_walk,
                rw_note(g)
            ));
            let diag =
                |v: f64| format!("[{v:.6e}, 0.0, 0.0, 0.0, {v:.6e}, 0.0, 0.0, 0.0, {v:.6e}]");
            s.push_str(&format!(
                "angular_velocity_covariance: {}  # (rad/s)^2\n\
                 linear_acceleration_covariance: {}  # (m/s^2)^2\n",
                diag(gv),
                diag(av)
            ));
        }
    }
    signed_exponents(&s)
}

/// `1.5e0` → `1.5e+0`: YAML 1.1 (PyYAML, which Kalibr uses) reads a float only with a signed
/// exponent; Rust writes negative exponents signed already.
fn signed_exponents(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len() + 8);
    for (i, ch) in s.char_indices() {
        out.push(ch);
        if ch == 'e'
            && i > 0
            && b[i - 1].is_ascii_digit()
            && b.get(i + 1).is_some_and(u8::is_ascii_digit)
        {
            out.push('+');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ImuNoiseParams {
        ImuNoiseParams {
            gyro: SensorNoise {
                density: 1.7e-4,
                random_walk: 2e-6,
                random_walk_upper_bound: false,
            },
            accel: SensorNoise {
                density: 2e-3,
                random_walk: 3e-5,
                random_walk_upper_bound: true,
            },
            rate_hz: 100.0,
            topic: "/imu/data_raw".into(),
            source: "test".into(),
        }
    }

    #[test]
    fn every_format_has_its_keys() {
        let p = params();
        let k = render(ExportFormat::Kalibr, &p);
        for key in [
            "accelerometer_noise_density: 2.000000e-3",
            "gyroscope_noise_density: 1.700000e-4",
            "gyroscope_random_walk: 2.000000e-6",
            "rostopic: /imu/data_raw",
            "update_rate: 100",
            "UPPER BOUND",
        ] {
            assert!(k.contains(key), "{key}\n{k}");
        }
        let o = render(ExportFormat::OpenVins, &p);
        assert!(
            o.starts_with("%YAML:1.0\n") && o.contains("imu0:\n  T_i_b:"),
            "{o}"
        );
        assert!(o.contains("  model: \"kalibr\""), "{o}");
        let v = render(ExportFormat::Vins, &p);
        for key in [
            "acc_n: 2.0",
            "gyr_n: 1.7",
            "acc_w: 3.0",
            "gyr_w: 2.0",
            "g_norm:",
        ] {
            assert!(v.contains(key), "{key}\n{v}");
        }
        // σ_d² = σ_c²·f: (1.7e-4)²·100 = 2.89e-6.
        let r = render(ExportFormat::RobotLocalization, &p);
        assert!(
            r.contains("angular_velocity_covariance: [2.890000e-6"),
            "{r}"
        );
        assert!(
            r.contains("linear_acceleration_covariance: [4.000000e-4"),
            "{r}"
        );
        assert_eq!(
            signed_exponents("x: 1.5e0, y: 2e-3 density"),
            "x: 1.5e+0, y: 2e-3 density"
        );
    }
}
