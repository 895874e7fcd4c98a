//! `orient calibrate allan`: overlapping Allan deviation and the noise terms an orientation
//! filter needs (IEEE Std 952-1997 Annex C; El-Sheimy, Hou, Niu 2008).

use super::imu::sibling;
use super::recording::Needs;
use crate::cmd::common::InputOpts;
use crate::progress;
use anyhow::{Context, Result, bail};
use orient::calibrate::{AllanAxis, AllanOptions, allan_with_progress};
use std::path::{Path, PathBuf};

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str =
    "Noise characterisation by the overlapping Allan deviation (IEEE Std 952-1997, \
Annex C) of each axis of a static recording.

Record: the sensor still (on a solid surface, away from vibration, temperature settled) for as \
long as you can: the bias instability shows at τ of 10-1000 s, so a few hours are needed to see \
it; shorter logs give it as an upper bound (the curve is still falling), which the report says. \
The log's mean is removed; slow temperature drift shows as rate random walk or a rate ramp.

Printed per axis: white noise (gyro: angle random walk in °/s/√Hz and °/√h; accelerometer: \
velocity random walk in µg/√Hz and m/s/√h), bias instability (°/h, µg) at the τ of the curve \
minimum, and rate random walk (°/h/√h; accelerometer m/s³/√Hz) where the curve shows it. These \
are the noise settings of the orientation filters (the per-sample standard deviation at rate f \
is the noise density × √f). No calibration file is written.";

/// Arguments of `orient calibrate allan`.
#[derive(clap::Args)]
pub struct Args {
    /// The static recording (CSV).
    pub input: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    /// The sensor: gyro, accel or both.
    #[arg(long, default_value = "gyro")]
    pub sensor: String,
    /// τ values per decade.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub points_per_decade: usize,
    /// Plot the curves with the identified noise lines (.png/.svg); with --sensor both the
    /// accelerometer goes to FILE-accel.EXT.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the curves and the identified terms as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Apply this calibration file first, so that a raw-count log is analysed in °/s and µg
    /// (the bias instability and noise are then those of the calibrated output).
    #[arg(long, value_name = "FILE")]
    pub cal: Option<PathBuf>,
    /// Analyse the log even though the sensor moved or tilted in it (the result then
    /// includes the motion).
    #[arg(long)]
    pub allow_motion: bool,
    /// Write the noise densities and random walks in the format an estimator reads
    /// (kalibr: imu.yaml; openvins: kalibr_imu_chain.yaml; vins: VINS-Fusion's acc_n, gyr_n,
    /// acc_w, gyr_w; robot-localization: the Imu message covariances); analyses gyro and
    /// accelerometer. Needs -o.
    #[arg(long, value_name = "FORMAT", value_parser = orient_calib::noise_export::ExportFormat::NAMES, requires = "output")]
    pub export: Option<String>,
    /// The file --export writes.
    #[arg(short, long, value_name = "FILE", requires = "export")]
    pub output: Option<PathBuf>,
    /// The IMU topic named in the exported file (Kalibr's rostopic); default: the topic read
    /// from a bag, else /imu0.
    #[arg(long, value_name = "TOPIC")]
    pub export_topic: Option<String>,
}

fn plot(
    path: &Path,
    res: &[AllanAxis],
    title: String,
    unit: &str,
    k: f64,
    n: usize,
    rate: f64,
) -> Result<()> {
    let curves = ["x", "y", "z"]
        .iter()
        .zip(res)
        .map(|(l, r)| orient_plot::AllanCurve {
            label: l.to_string(),
            tau_s: r.points.iter().map(|p| p.tau_s).collect(),
            adev: r.points.iter().map(|p| p.adev * k).collect(),
            clusters: r
                .points
                .iter()
                .map(|p| (n as f64 / (p.tau_s * rate)).floor().max(1.0))
                .collect(),
            fit: orient_plot::AllanNoiseFit {
                white_noise: r.noise.white.map(|f| f.coefficient * k),
                bias_instability: Some(r.noise.bias_instability.value * k),
                rate_random_walk: r.noise.rate_random_walk.map(|f| f.coefficient * k),
            },
        })
        .collect();
    let p = orient_plot::AllanDeviationPlot {
        title,
        unit: unit.to_string(),
        curves,
    };
    orient_plot::save(&p, path)?;
    eprintln!("plot written to {}", path.display());
    Ok(())
}

fn json_of(res: &[AllanAxis], unit: &str) -> serde_json::Value {
    let axes: Vec<serde_json::Value> = ["x", "y", "z"]
        .iter()
        .zip(res)
        .map(|(l, r)| {
            let b = &r.noise.bias_instability;
            serde_json::json!({
                "axis": l,
                "tau_s": r.points.iter().map(|p| p.tau_s).collect::<Vec<_>>(),
                "adev": r.points.iter().map(|p| p.adev).collect::<Vec<_>>(),
                "clusters": r.points.iter().map(|p| p.clusters).collect::<Vec<_>>(),
                "white_noise_per_sqrt_hz": r.noise.white.map(|f| f.coefficient),
                "bias_instability": b.value,
                "bias_instability_tau_s": b.tau_s,
                "bias_instability_upper_bound": b.upper_bound,
                "rate_random_walk_per_sqrt_s": r.noise.rate_random_walk.map(|f| f.coefficient),
                "model_q_n_b_k_r": r.noise.model,
            })
        })
        .collect();
    serde_json::json!({ "unit": unit, "axes": axes })
}

/// Runs `orient calibrate allan` ([`orient::calibrate::allan`]).
pub fn run(a: Args) -> Result<()> {
    super::recording::check_plot_paths([&a.plot])?;
    crate::cmd::paths::check(
        &[
            Some(("input log", a.input.as_path())),
            a.cal.as_deref().map(|p| ("calibration", p)),
        ],
        &[
            a.plot.as_deref().map(|p| ("--plot", p)),
            a.json.as_deref().map(|p| ("--json", p)),
            a.output.as_deref().map(|p| ("-o", p)),
        ],
    )?;
    let (gyro, accel) = match a.sensor.as_str() {
        "gyro" => (true, false),
        "accel" => (false, true),
        "both" => (true, true),
        s => bail!("--sensor must be gyro, accel or both, not `{s}`"),
    };
    // An export needs both sensors' terms.
    let (gyro, accel) = if a.export.is_some() {
        (true, true)
    } else {
        (gyro, accel)
    };
    anyhow::ensure!(
        a.points_per_decade > 0,
        "--points-per-decade must be at least 1"
    );
    let needs = Needs {
        acc: accel,
        gyr: gyro,
        temp: false,
    };
    let rec = match &a.cal {
        // Read in the calibration's raw units unless --units says otherwise; a header unit
        // that contradicts them is refused.
        Some(p) => {
            let f = orient_io::calfile::CalFile::load(p)
                .with_context(|| format!("calibration {}", p.display()))?;
            super::recording::read_calibrated(&a.input, &a.input_opts, needs, &f)?
        }
        None => super::recording::read(&a.input, &a.input_opts, needs)?,
    };
    let opts = AllanOptions {
        gyro,
        accel,
        points_per_decade: a.points_per_decade,
        allow_motion: a.allow_motion,
    };
    let mut bar: Option<indicatif::ProgressBar> = None;
    let res = allan_with_progress(&rec, &opts, &mut |what, axis| match axis {
        0 => bar = Some(progress::for_count(3, &format!("Allan deviation ({what})"))),
        3 => {
            if let Some(b) = bar.take() {
                b.inc(1);
                b.finish_and_clear();
            }
        }
        _ => {
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
    });
    if let Some(b) = bar.take() {
        b.finish_and_clear();
    }
    let res = res?;
    for line in &res.report {
        say!("{line}");
    }
    let mut json = serde_json::Map::new();
    for (s, key, title, k) in [
        (&res.gyro, "gyro", "Gyro", 1f64.to_degrees()),
        (&res.accel, "accel", "Accelerometer", 1.0),
    ] {
        let Some(s) = s else { continue };
        if let Some(p) = &a.plot {
            let path = if key == "accel" && res.gyro.is_some() {
                sibling(p, "accel")
            } else {
                p.clone()
            };
            // The gyro is plotted in °/s when physical.
            let (unit, k) = if s.physical && key == "gyro" {
                ("°/s".to_string(), k)
            } else {
                (s.unit.clone(), 1.0)
            };
            plot(
                &path,
                &s.axes,
                format!("{title} Allan deviation: {}", rec.path.display()),
                &unit,
                k,
                rec.len(),
                rec.rate_hz,
            )?;
        }
        json.insert(key.into(), json_of(&s.axes, &s.unit));
    }
    if let (Some(f), Some(out)) = (&a.export, &a.output) {
        let text = res.export(f, a.export_topic.as_deref())?;
        let mut file = orient_io::atomic::AtomicFile::create(out)
            .with_context(|| format!("cannot create {}", out.display()))?;
        std::io::Write::write_all(&mut file, text.as_bytes())
            .and_then(|_| file.commit())
            .with_context(|| format!("cannot write {}", out.display()))?;
        say!("{f} noise parameters written to {}", out.display());
    }
    if let Some(p) = &a.json {
        let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(json))?;
        text.push('\n');
        std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?;
        eprintln!("JSON written to {}", p.display());
    }
    Ok(())
}
