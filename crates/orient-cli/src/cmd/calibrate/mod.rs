//! `orient calibrate …`: determine the terms of the AN-1008 models from recordings and write
//! them to a calibration file.

pub mod allan;
pub mod ferraris;
pub mod gsens;
pub mod imu;
pub mod mag;
pub mod output;
pub mod recording;
pub mod thermal;
pub mod timing;

/// The calibration subcommands.
#[derive(clap::Subcommand)]
pub enum Calibrate {
    /// Magnetometer hard and soft iron (AN-1008 eq. 11) by ellipsoid fitting, optionally
    /// aligned to the accelerometer axes.
    #[command(long_about = mag::LONG_ABOUT)]
    Mag(mag::Args),
    /// Noise characterisation (Allan deviation): white noise, bias instability and rate random
    /// walk per axis, the numbers an orientation filter's noise settings need.
    #[command(long_about = allan::LONG_ABOUT)]
    Allan(allan::Args),
    /// Accelerometer and gyro bias, scale and misalignment from a multi-position session
    /// (Tedaldi et al. 2014).
    #[command(long_about = imu::LONG_ABOUT)]
    Imu(imu::Args),
    /// Accelerometer and gyro calibration by the 6-position + 3-turn procedure (Ferraris et
    /// al. 1995), including the gyro's g-sensitivity.
    #[command(long_about = ferraris::LONG_ABOUT)]
    Ferraris(ferraris::Args),
    /// Bias versus temperature polynomials from a static warm-up recording.
    #[command(long_about = thermal::LONG_ABOUT)]
    Thermal(thermal::Args),
    /// The gyro's acceleration sensitivity C_ag from static poses.
    #[command(long_about = gsens::LONG_ABOUT)]
    Gsens(gsens::Args),
    /// The magnetometer's delay behind the gyro, from motion data alone (no reference).
    #[command(long_about = timing::LONG_ABOUT)]
    Timing(timing::Args),
}

/// Runs a calibration subcommand.
pub fn run(c: Calibrate) -> anyhow::Result<()> {
    match c {
        Calibrate::Mag(a) => mag::run(a),
        Calibrate::Allan(a) => allan::run(a),
        Calibrate::Imu(a) => imu::run(a),
        Calibrate::Ferraris(a) => ferraris::run(a),
        Calibrate::Thermal(a) => thermal::run(a),
        Calibrate::Gsens(a) => gsens::run(a),
        Calibrate::Timing(a) => timing::run(a),
    }
}
