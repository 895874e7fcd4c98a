//! `orient simulate`: a simulated raw log, its ground truth and the calibration that produced it.

use crate::progress;
use anyhow::{Context, Result};
use orient_core::models::ImuModel;
use orient_io::calfile::{CalFile, Metadata};
use orient_io::log::{LogUnits, LogWriter, WriteOptions};
use orient_sim::{SCENARIOS, SimConfig, Simulation};
use std::path::PathBuf;

/// The long help of the command (set on the subcommand, where clap reads it).
pub const LONG_ABOUT: &str =
    "Simulate an IMU: a raw log, its ground truth and the true calibration.

The raw log has the project's CSV layout (t_s, gyr_*_rad_s, acc_*_m_s2, mag_*_ut, temp_c) with the \
sensor errors of the chosen configuration applied (AN-1008 models, noise, bias instability, \
quantization, saturation, magnetic disturbances); its ref_q* columns hold the true sensor-to-earth \
attitude, so `orient fuse` can score itself against it. The truth file has the error-free rates, \
specific force and field at the same instants, and a `disturbed` flag. The calibration file is the \
model that distorted the data: `orient apply --cal` with it recovers the truth up to noise.

Scenarios (typical MEMS errors, magnetometer at 50 Hz): \
static = three 20 s poses joined by 2 s turns (level, rolled 30°, pitched -45° and turned 90°; \
for one still pose, for `calibrate allan`, write a configuration with a single pose); \
multipose = 36 poses over the sphere, 3 s each; ferraris = six positions and three 360° turns; \
rotations = ±90 °/s for 8 s about each axis; random = 60 s of random motion; \
vehicle = accelerate to 20 m/s, a 30 s coordinated turn at 0.3 g, brake; \
magnet = level at rest for 60 s with a magnet near the sensor from 20 s to 40 s. \
Phone failure modes (phone errors: residual biases, ±2 g accelerometer, 3 % soft iron, \
magnetometer 35 ms late; feed the raw log to `orient fuse` without --cal): \
gait-pocket = 2 min walk at 1.9 steps/s with four 90°/180° turns, the phone in a trouser pocket \
(thigh ±30°); gait-swinging = the same walk, the phone in a hand swinging ±35° on a 0.6 m arm; \
running = 2 min run at 2.8 steps/s (−1 g flight, +1.6 g stance), phone in the hand, the \
accelerometer clips at 2 g; attached-magnet = 2 min of random rotation, a magnet fixed to the \
phone (44 µT, sensor frame) from 40 s on. \
Or a TOML configuration (see crates/orient-sim/sim.example.toml, or --print-config).";

/// Arguments of `orient simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// A named scenario.
    #[arg(long, default_value = "random", conflicts_with = "config")]
    pub scenario: String,
    /// A TOML simulation configuration instead of a scenario.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Seed of every random draw (overrides the configuration's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Length, s (overrides the configuration's).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// IMU sample rate, Hz (overrides the configuration's).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Earth frame of the true attitude and of the field: ned, enu or nwu.
    #[arg(long)]
    pub frame: Option<String>,
    /// The raw log to write (CSV).
    #[arg(
        short,
        long,
        value_name = "FILE",
        required_unless_present = "print_config"
    )]
    pub output: Option<PathBuf>,
    /// Also write the ground truth (CSV).
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Also write the true calibration (TOML calibration file).
    #[arg(long, value_name = "FILE")]
    pub cal_out: Option<PathBuf>,
    /// Also write GPS-like velocity fixes into the raw log at this rate, Hz: columns
    /// vel_n_m_s, vel_e_m_s, vel_d_m_s (NED) or vel_e_m_s, vel_n_m_s, vel_u_m_s (ENU), filled
    /// on the rows nearest each fix and empty elsewhere; `orient fuse` uses them as the EKF's
    /// external aid against sustained accelerations.
    #[arg(long, value_name = "HZ")]
    pub gps_rate: Option<f64>,
    /// White noise of each simulated velocity fix, per axis, m/s.
    #[arg(long, value_name = "M_S", default_value_t = 0.05)]
    pub gps_noise_m_s: f64,
    /// Print the resolved configuration as TOML and exit.
    #[arg(long)]
    pub print_config: bool,
}

/// Names of the velocity columns in an earth frame (the order of the frame's axes).
pub use orient::velocity::velocity_columns;

fn config(a: &Args) -> Result<SimConfig> {
    let mut cfg = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            SimConfig::from_toml_str(&text)
                .with_context(|| format!("simulation configuration {}", p.display()))?
        }
        None => SimConfig::scenario(&a.scenario).with_context(|| {
            format!(
                "unknown scenario `{}` (known: {})",
                a.scenario,
                SCENARIOS.join(", ")
            )
        })?,
    };
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    if let Some(d) = a.duration {
        cfg.duration_s = Some(d);
    }
    if let Some(r) = a.rate {
        cfg.rate_hz = r;
    }
    if let Some(f) = &a.frame {
        cfg.earth.frame = orient_core::frame::EarthFrame::parse(f)
            .with_context(|| format!("--frame must be ned, enu or nwu, not `{f}`"))?;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Runs `orient simulate`.
pub fn run(a: Args) -> Result<()> {
    let cfg = config(&a)?;
    if a.print_config {
        print!("{}", cfg.to_toml_string()?);
        return Ok(());
    }
    if let Some(r) = a.gps_rate {
        anyhow::ensure!(
            r.is_finite() && r > 0.0 && r <= cfg.rate_hz,
            "--gps-rate must be a positive number of Hz at most the IMU rate ({} Hz), not {r}",
            cfg.rate_hz
        );
        anyhow::ensure!(
            a.gps_noise_m_s.is_finite() && a.gps_noise_m_s >= 0.0,
            "--gps-noise-m-s must be a non-negative number, not {}",
            a.gps_noise_m_s
        );
    }
    let frame = cfg.earth.frame;
    let sim = Simulation::new(cfg)?;
    let out = a.output.as_ref().context("--output is required")?;
    super::paths::check(
        &[a.config.as_deref().map(|c| ("--config", c))],
        &[
            Some(("-o", out.as_path())),
            a.truth.as_deref().map(|p| ("--truth", p)),
            a.cal_out.as_deref().map(|p| ("--cal-out", p)),
        ],
    )?;
    let mut raw_opts = WriteOptions {
        temp: true,
        ref_q: true,
        ..WriteOptions::default()
    };
    if a.gps_rate.is_some() {
        raw_opts = raw_opts.with_extra(velocity_columns(frame));
    }
    let mut gps_rng = <rand::rngs::ChaCha12Rng as rand::SeedableRng>::seed_from_u64(
        sim.config().seed ^ 0x6750_5f76_656c,
    );
    let mut next_fix_s = 0.0;
    let mut raw = LogWriter::create(out, &raw_opts)?;
    let mut truth = match &a.truth {
        Some(p) => Some(LogWriter::create(
            p,
            &WriteOptions {
                temp: true,
                ref_q: true,
                ..WriteOptions::default()
            }
            .with_extra(["disturbed"]),
        )?),
        None => None,
    };
    let bar = progress::for_count(sim.len() as u64, "simulate");
    for (i, s) in sim.samples().enumerate() {
        match a.gps_rate {
            Some(rate) if s.truth.t_s >= next_fix_s => {
                next_fix_s += 1.0 / rate;
                let noise = rand_distr::Normal::new(0.0, a.gps_noise_m_s)?;
                let v: Vec<Option<f64>> = s
                    .truth
                    .vel_m_s
                    .iter()
                    .map(|x| Some(x + rand_distr::Distribution::sample(&noise, &mut gps_rng)))
                    .collect();
                raw.write_sample_opt(&s.raw, Some(&s.truth.q), None, &v)?;
            }
            Some(_) => raw.write_sample_opt(&s.raw, Some(&s.truth.q), None, &[None; 3])?,
            None => raw.write_sample(&s.raw, Some(&s.truth.q), None, &[])?,
        }
        if let Some(w) = truth.as_mut() {
            let disturbed = if s.truth.disturbed { 1.0 } else { 0.0 };
            w.write_sample(&s.truth.as_sample(), Some(&s.truth.q), None, &[disturbed])?;
        }
        if i.is_multiple_of(4096) {
            bar.set_position(i as u64);
        }
    }
    bar.finish_and_clear();
    raw.finish()?;
    if let Some(w) = truth {
        w.finish()?;
    }
    if let Some(p) = &a.cal_out {
        write_cal(sim.model(), p, &sim)?;
    }
    eprintln!(
        "simulate: {} samples ({:.1} s at {} Hz, seed {}, frame {}) -> {}",
        sim.len(),
        sim.duration_s(),
        sim.config().rate_hz,
        sim.config().seed,
        sim.config().earth.frame,
        out.display()
    );
    Ok(())
}

fn write_cal(model: &ImuModel<f64>, path: &PathBuf, sim: &Simulation) -> Result<()> {
    let mut cal = CalFile::from_model(model, &LogUnits::default());
    cal.metadata = Metadata::now(format!(
        "orient simulate (seed {}): the true calibration",
        sim.config().seed
    ));
    cal.save(path)?;
    Ok(())
}
