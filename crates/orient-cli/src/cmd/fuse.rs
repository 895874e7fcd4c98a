//! `orient fuse`: a log in, one attitude per row out.

use super::common::{FuseFlags, InputOpts};
use crate::progress;
use anyhow::Result;
use orient::sink::EstimateSink;
use orient::{EarthFrame, Estimate, Euler, Fuser, LogFuse, Score};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str = "Fuse gyro, accelerometer and magnetometer into orientation.

Input: a log (CSV, calibrated units or raw with --cal). Output: one row per input row with
  t_s, qw, qx, qy, qz            attitude quaternion, sensor-to-earth, Hamilton, w first
  yaw_deg, pitch_deg, roll_deg   Euler angles Z-Y-X (AN-1005) of that quaternion in the output frame
  sigma_roll_deg, sigma_pitch_deg, sigma_yaw_deg   1-sigma uncertainty (filters with a covariance)
  bias_x_dps, bias_y_dps, bias_z_dps                gyro-bias estimate (filters that estimate one)
  lin_acc_{x,y,z}_m_s2, lin_acc_{e,n,u or n,e,d}...  gravity-free acceleration, body and earth frame
  rest, acc_rejected, mag_disturbed, time_gap, gyro_saturated, sample_rejected   flags (0/1)
Empty fields mean the filter does not provide the quantity.

The earth frame is NED (x north, y east, z down) unless --frame enu. When the log has reference
quaternions (ref_qw..ref_qz, e.g. BROAD), the summary scores the estimate with the BROAD metrics
(total, heading and inclination RMSE over rows with movement = 1, or all rows without a movement
column); --ref-frame says which frame the reference is in (BROAD: enu).

Sustained accelerations (long turns of cars and aircraft) tilt every unaided AHRS. When the log
has velocity columns in an earth frame (vel_n_m_s, vel_e_m_s, vel_d_m_s; or vel_e_m_s, vel_n_m_s,
vel_u_m_s; filled on the rows of each GPS or odometry fix, empty elsewhere), the EKF removes the
acceleration they imply from the accelerometer before it corrects the tilt (9D only; --no-aid
ignores them). The EKF estimates how far the magnetometer lags the gyro from the log itself and
compensates it (the summary prints the estimate); --set mag_delay_s=SECONDS fixes it instead
(measure it with `orient calibrate timing`).

Filters: ekf (default: error-state quaternion EKF with gyro-bias states, accelerometer and
magnetometer weighted by their consistency with the gyro, heading-only magnetometer update with
disturbance rejection), madgwick, mahony,
complementary, chr-euler and chr-quaternion (the CH Robotics UM6/UM7 modes). EKF settings can be
changed with --set FIELD=VALUE, e.g. --set gyro_noise_dps_rt_hz=0.007 (the white-noise density
`orient calibrate allan` reports).";

/// Arguments of `orient fuse`.
#[derive(clap::Args)]
pub struct Args {
    /// The input log (CSV, or a ROS 2 .mcap/.db3 or ROS 1 .bag recording).
    pub input: PathBuf,
    /// The output (CSV; .mcap: ROS 2 sensor_msgs/Imu with the orientation and its
    /// covariance, the flags as diagnostics, a foxglove.FrameTransform), written atomically.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub fuse: FuseFlags,
    /// Smooth offline (forward EKF + Rauch–Tung–Striebel backward pass; uses future samples).
    #[arg(long)]
    pub smooth: bool,
    #[command(flatten)]
    pub input_opts: InputOpts,
}

/// The output of the estimates, chosen by the output's name (CSV today; another format is
/// one more arm here and one more [`EstimateSink`]).
pub fn create_sink(path: &Path, frame: EarthFrame) -> Result<Box<dyn EstimateSink>> {
    orient::sink::create_sink(path, frame)
}

/// Prints the summary of a run's score.
pub fn print_score(score: &Score, last: Option<&Estimate<f64>>, seconds: f64) {
    say!(
        "rows fused: {} ({:.0} ns per row including I/O)",
        score.rows,
        1e9 * seconds / score.rows.max(1) as f64
    );
    let names = [
        "at rest",
        "accelerometer rejected",
        "magnetic disturbance",
        "time gap",
        "gyro saturated",
        "sample rejected",
    ];
    for (n, c) in names.iter().zip(score.flags) {
        if c > 0 {
            say!(
                "  {n}: {c} rows ({:.1} %)",
                100.0 * c as f64 / score.rows.max(1) as f64
            );
        }
    }
    if let Some(e) = last {
        let [y, p, r] = Euler::from_quaternion(&e.q).to_degrees();
        say!(
            "final attitude ({}): yaw {y:.2}°, pitch {p:.2}°, roll {r:.2}°",
            e.frame
        );
        if let Some(s) = e.sigma_rpy {
            say!(
                "  1-sigma: roll {:.2}°, pitch {:.2}°, yaw {:.2}°",
                s.x.to_degrees(),
                s.y.to_degrees(),
                s.z.to_degrees()
            );
        }
    }
    if let Some([t, h, i]) = score.rmse_deg() {
        let over = if score.has_movement {
            "rows with movement = 1"
        } else {
            "all rows with a reference"
        };
        say!(
            "error against the reference ({} {over}): total {t:.2}°, heading {h:.2}°, inclination {i:.2}° RMSE",
            score.scored
        );
        if i > 90.0 {
            say!(
                "  (an inclination error above 90° means the reference is in another earth \
                 frame than the output: pass --ref-frame enu|ned|nwu; BROAD's is enu)"
            );
        }
    }
}

/// Runs `orient fuse`.
pub fn run(a: Args) -> Result<()> {
    let opts = a.fuse.options(a.smooth)?;
    let frame = opts.frame;
    let fuser = Fuser::new(&opts)?;
    super::paths::check(
        &[
            Some(("input log", &a.input)),
            a.fuse.cal.as_deref().map(|c| ("calibration", c)),
        ],
        &[Some(("output", &a.output))],
    )?;
    let spec = a.input_opts.spec();
    let job = LogFuse::open(&a.input, &spec, a.fuse.cal.as_deref(), fuser)?;
    for n in job.notes() {
        eprintln!("note: {n}");
    }
    let mut out = create_sink(&a.output, frame)?;
    let mut prog = progress::RowProgress::for_input(&a.input, "fuse");
    let start = Instant::now();
    let report = job.run(out.as_mut(), &mut || prog.tick());
    prog.finish();
    let report = report?;
    out.finish()?;
    for w in report.gap_warnings.iter().chain(&report.unit_warnings) {
        eprintln!("{w}");
    }
    if let Some(f) = report.aid_frame {
        say!(
            "external aid: {} velocity fixes ({} columns {})",
            report.fixes,
            f,
            orient::velocity::velocity_columns(f).join(", ")
        );
    }
    if let Some(d) = report.mag_delay_s {
        say!(
            "magnetometer delay behind the gyro: {:.1} ms (estimated online from this log; \
             `--set mag_delay_s=SECONDS` fixes it)",
            d * 1e3
        );
    }
    if let Some([x, y, z]) = report.gyro_scale {
        say!(
            "gyro scale-factor error: {:+.2} / {:+.2} / {:+.2} % (x / y / z, estimated online{}; \
             `--set gyro_scale_init=0` turns the estimate off)",
            x * 100.0,
            y * 100.0,
            z * 100.0,
            if a.smooth {
                ", applied by the smoother"
            } else {
                ""
            }
        );
    }
    say!(
        "{} -> {} ({}{}, frame {frame})",
        a.input.display(),
        a.output.display(),
        a.fuse.filter,
        if a.smooth { ", smoothed" } else { "" }
    );
    print_score(
        &report.score,
        report.last.as_ref(),
        start.elapsed().as_secs_f64(),
    );
    Ok(())
}
