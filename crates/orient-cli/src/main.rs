//! `orient`: raw MEMS IMU data to calibrated measurements and orientation.
//!
//! Conventions (also in `orient --help` and docs/conventions.md): quaternions (w, x, y, z),
//! Hamilton, sensor-to-earth; Euler angles yaw-pitch-roll Z-Y-X (CH Robotics AN-1005); earth
//! frame NED unless `--frame enu`; SI units after calibration (rad/s, m/s², µT).

#[macro_use]
mod report;
mod cmd;
mod progress;
mod signals;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

const ABOUT: &str = "orient: raw MEMS IMU data to calibrated measurements and orientation.

Conventions: quaternions are (w, x, y, z), Hamilton, sensor-to-earth; Euler angles are \
yaw-pitch-roll (Z-Y-X, CH Robotics AN-1005) in degrees in output files; the earth frame is NED \
(north-east-down) unless --frame enu is given. Logs are CSV with a header; columns without a unit \
suffix are s, rad/s, m/s² and µT (the BROAD layout); suffixes such as gyr_x_deg_s, acc_x_g, mag_x_gauss \
declare other units.";

#[derive(Parser)]
#[command(name = "orient", version, about = ABOUT, long_about = ABOUT)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fuse the bundled real IMU log and score every filter against its optical reference.
    #[command(long_about = cmd::demo::LONG_ABOUT)]
    Demo(cmd::demo::Args),
    /// Apply a calibration file to a raw log (AN-1008 eq. 5, 9, 12) and write the corrected log.
    #[command(long_about = cmd::apply::LONG_ABOUT)]
    Apply(cmd::apply::Args),
    /// Simulate an IMU log with its ground truth and true calibration.
    #[command(long_about = cmd::simulate::LONG_ABOUT)]
    Simulate(cmd::simulate::Args),
    /// Fuse gyro, accelerometer and magnetometer into orientation (one attitude per row).
    #[command(long_about = cmd::fuse::LONG_ABOUT)]
    Fuse(cmd::fuse::Args),
    /// Replay a log live to Foxglove (fused as `orient fuse` does, at the pace of its time stamps).
    #[command(long_about = cmd::replay::LONG_ABOUT)]
    Replay(cmd::replay::Args),
    /// Benchmarks: score filters on BROAD-format trials with ground truth.
    #[command(subcommand)]
    Bench(cmd::bench::Bench),
    /// Determine calibration terms from recordings and write a calibration file.
    #[command(subcommand)]
    Calibrate(cmd::calibrate::Calibrate),
    /// Talk to a CH Robotics / Redshift Labs UM7 (UM6, GP9 for decoding): read, configure, emulate.
    #[command(subcommand)]
    Device(cmd::device::Device),
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`orient demo | head`) would panic;
    // the default action ends the process quietly, as every command-line tool does.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_DFL before any thread starts is sound.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    signals::install();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Apply(a) => cmd::apply::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Calibrate(c) => cmd::calibrate::run(c),
        Command::Fuse(a) => cmd::fuse::run(a),
        Command::Replay(a) => cmd::replay::run(a),
        Command::Bench(b) => cmd::bench::run(b),
        Command::Device(d) => cmd::device::run(d),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", orient::error_text(&e));
            ExitCode::FAILURE
        }
    }
}
