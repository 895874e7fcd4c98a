//! `orient calibrate allan`: overlapping Allan deviation and the noise terms an orientation
//! filter needs (IEEE Std 952-1997 Annex C; El-Sheimy, Hou, Niu 2008).

use super::imu::sibling;
use super::recording::{Needs, Recording, moved_at};
use crate::cmd::common::InputOpts;
use crate::progress;
use anyhow::{Context, Result, bail};
use orient_calib::allan::{
    AllanPoint, NoiseIdentification, allan_deviation, identify_noise, log_spaced_taus,
};
use orient_io::log::units::ColumnUnit;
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

/// One axis' curve and noise terms.
struct AxisResult {
    points: Vec<AllanPoint>,
    noise: NoiseIdentification,
}

fn analyse(
    rec: &Recording,
    pick: impl Fn(usize, usize) -> f64,
    what: &str,
    points_per_decade: usize,
) -> Result<Vec<AxisResult>> {
    let n = rec.len();
    // 9 clusters at the longest τ: the last, nearly single-cluster points are too noisy.
    let taus = log_spaced_taus(rec.rate_hz, n, points_per_decade, 9);
    if taus.len() < 3 {
        bail!(
            "{}: {n} samples at {:.2} Hz are too few for an Allan deviation; record the sensor \
             at rest for at least several minutes (hours to see the bias instability)",
            rec.path.display(),
            rec.rate_hz
        );
    }
    let bar = progress::for_count(3, &format!("Allan deviation ({what})"));
    let mut out = Vec::new();
    for axis in 0..3 {
        let samples: Vec<f64> = (0..n).map(|i| pick(i, axis)).collect();
        let points = allan_deviation(&samples, rec.rate_hz, &taus)
            .with_context(|| format!("{what} axis {axis}"))?;
        let noise = identify_noise(&points).with_context(|| format!("{what} axis {axis}"))?;
        out.push(AxisResult { points, noise });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "—".to_string(), |v| format!("{v:.prec$}"))
}

/// What differs between the gyro and the accelerometer reports.
struct Report {
    /// Heading of the block.
    sensor: &'static str,
    /// Name of the filter setting on the last line.
    setting: &'static str,
    /// Label of the random-walk term in raw units.
    random_walk: &'static str,
    /// The per-axis line in physical units, after `axis: ` (the bias-instability τ and the
    /// upper-bound remark are passed in).
    physical: fn(&AxisResult, f64, &str) -> String,
}

const GYRO: Report = Report {
    sensor: "gyroscope",
    setting: "gyro",
    random_walk: "rate random walk",
    physical: |r, tau, ub| {
        let g = r.noise.gyro();
        format!(
            "white noise {} °/s/√Hz = ARW {} °/√h; bias instability {:.3} °/h at τ {}{ub}; rate random walk {} °/h/√h",
            opt(g.arw_rad_s_sqrt_hz.map(f64::to_degrees), 5),
            opt(g.arw_deg_sqrt_h, 4),
            g.bias_instability_deg_h,
            fmt_tau(tau),
            opt(g.rrw_deg_h_sqrt_h, 2)
        )
    },
};

const ACCEL: Report = Report {
    sensor: "accelerometer",
    setting: "accelerometer",
    random_walk: "random walk",
    physical: |r, tau, ub| {
        let a = r.noise.accel();
        format!(
            "white noise {} µg/√Hz = VRW {} m/s/√h; bias instability {:.1} µg at τ {}{ub}; acceleration random walk {} m/s³/√Hz",
            opt(a.vrw_ug_sqrt_hz, 1),
            opt(a.vrw_m_s_sqrt_h, 5),
            a.bias_instability_ug,
            fmt_tau(tau),
            opt(a.arw_m_s3_sqrt_hz, 7)
        )
    },
};

/// A τ for a report line: milliseconds below a second, else seconds.
fn fmt_tau(tau: f64) -> String {
    if tau < 1.0 {
        format!("{:.0} ms", tau * 1e3)
    } else {
        format!("{tau:.0} s")
    }
}

fn print_noise(rep: &Report, res: &[AxisResult], physical: bool, unit: &str, rate: f64) {
    say!(
        "{} (τ from {:.3} s to {:.1} s):",
        rep.sensor,
        res[0].points[0].tau_s,
        res[0].points.last().map_or(0.0, |p| p.tau_s)
    );
    for (axis, r) in ["x", "y", "z"].iter().zip(res) {
        let b = &r.noise.bias_instability;
        let ub = if b.upper_bound {
            " (upper bound: still falling)"
        } else if b.tau_s <= r.points[0].tau_s {
            " (not identified: the curve rises from the shortest τ)"
        } else {
            ""
        };
        let line = if physical {
            (rep.physical)(r, b.tau_s, ub)
        } else {
            format!(
                "white noise {} {unit}/√Hz; bias instability {:.4e} {unit} at τ {}{ub}; {} {} {unit}/√s",
                opt(r.noise.white.map(|f| f.coefficient), 5),
                b.value,
                fmt_tau(b.tau_s),
                rep.random_walk,
                opt(r.noise.rate_random_walk.map(|f| f.coefficient), 6)
            )
        };
        say!("  {axis}: {line}");
    }
    let n: Vec<f64> = res
        .iter()
        .filter_map(|r| r.noise.white.map(|f| f.coefficient))
        .collect();
    if !n.is_empty() {
        let mean = n.iter().sum::<f64>() / n.len() as f64;
        if rep.setting == "gyro" && unit == "rad/s" {
            // The EKF's setting is in °/s/√Hz: give the value and the line to pass.
            let dps = mean.to_degrees();
            say!(
                "  filter settings: gyro noise density {dps:.3e} °/s/√Hz (mean of the axes; \
                 {mean:.3e} rad/s/√Hz = {:.3e} °/s per sample at {rate:.1} Hz): \
                 orient fuse … --set gyro_noise_dps_rt_hz={dps:.4e}",
                dps * rate.sqrt()
            );
            return;
        }
        say!(
            "  filter settings: {} noise density {:.3e} {unit}/√Hz (mean of the axes) = {:.3e} {unit} per sample at {rate:.1} Hz",
            rep.setting,
            mean,
            mean * rate.sqrt()
        );
    }
}

fn plot(
    path: &Path,
    res: &[AxisResult],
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

fn json_of(res: &[AxisResult], unit: &str) -> serde_json::Value {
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

/// Runs `orient calibrate allan`.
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
    let mut export_terms: [Option<orient_calib::noise_export::SensorNoise>; 2] = [None, None];
    anyhow::ensure!(
        a.points_per_decade > 0,
        "--points-per-decade must be at least 1"
    );
    let needs = Needs {
        acc: accel,
        gyr: gyro,
        temp: false,
    };
    let (mut rec, cal) = match &a.cal {
        Some(p) => {
            let f = orient_io::calfile::CalFile::load(p)
                .with_context(|| format!("calibration {}", p.display()))?;
            let model = f
                .to_model()
                .with_context(|| format!("calibration {}", p.display()))?;
            // Read in the calibration's raw units unless --units says otherwise; a header
            // unit that contradicts them is refused.
            let ro = a.input_opts.read_options()?.sensors_optional();
            let reader = crate::cmd::common::open_log_with_cal(&a.input, &a.input_opts, ro, &f, p)?;
            (
                Recording::from_reader(&a.input, reader, needs)?,
                Some(model),
            )
        }
        None => (Recording::read(&a.input, &a.input_opts, needs)?, None),
    };
    if let Some(m) = &cal {
        for i in 0..rec.len() {
            let t = rec.temp_c[i];
            let t = t.is_finite().then_some(t);
            let a_c = m.accel.correct(&rec.acc[i], t);
            rec.gyr[i] = m.gyro.correct(&rec.gyr[i], &a_c, t);
            rec.acc[i] = a_c;
        }
        // Calibrated output is SI.
        rec.units.acc = orient_io::log::AccUnit::default();
        rec.units.gyr = orient_io::log::GyrUnit::default();
    }
    let dur = rec.len() as f64 / rec.rate_hz;
    say!(
        "{}: {} samples, {:.1} s at {:.2} Hz",
        rec.path.display(),
        rec.len(),
        dur,
        rec.rate_hz
    );
    if rec.has_acc
        && let Some(t) = moved_at(&rec.acc, &rec.t_s, rec.rate_hz)
    {
        if !a.allow_motion {
            bail!(
                "{}: the sensor moved or tilted near t = {t:.1} s: the Allan deviation of a \
                 moving sensor measures the motion, not the noise. Record it still (on a solid \
                 surface) or cut the log to the still part; --allow-motion analyses it anyway",
                rec.path.display()
            );
        }
        say!(
            "warning: the sensor moved or tilted near t = {t:.1} s: the Allan deviation assumes \
             rest; record it still (on a solid surface) or cut the log to the still part"
        );
    }
    let mut json = serde_json::Map::new();
    if gyro {
        let res = analyse(&rec, |i, k| rec.gyr[i][k], "gyro", a.points_per_decade)?;
        let u = rec.units.gyr;
        let physical = !u.is_raw();
        // The reader delivers physical units in SI.
        let unit = if physical {
            "rad/s".to_string()
        } else {
            u.to_string()
        };
        print_noise(&GYRO, &res, physical, &unit, rec.rate_hz);
        export_terms[0] = physical.then(|| sensor_noise(&res)).flatten();
        if let Some(p) = &a.plot {
            let (unit, k) = if physical {
                ("°/s".to_string(), 1f64.to_degrees())
            } else {
                (unit.clone(), 1.0)
            };
            plot(
                p,
                &res,
                format!("Gyro Allan deviation: {}", rec.path.display()),
                &unit,
                k,
                rec.len(),
                rec.rate_hz,
            )?;
        }
        json.insert("gyro".into(), json_of(&res, &unit));
    }
    if accel {
        let res = analyse(
            &rec,
            |i, k| rec.acc[i][k],
            "accelerometer",
            a.points_per_decade,
        )?;
        let u = rec.units.acc;
        let physical = !u.is_raw();
        let unit = if physical {
            "m/s²".to_string()
        } else {
            u.to_string()
        };
        print_noise(&ACCEL, &res, physical, &unit, rec.rate_hz);
        export_terms[1] = physical.then(|| sensor_noise(&res)).flatten();
        if let Some(p) = &a.plot {
            let path = if gyro { sibling(p, "accel") } else { p.clone() };
            plot(
                &path,
                &res,
                format!("Accelerometer Allan deviation: {}", rec.path.display()),
                &unit,
                1.0,
                rec.len(),
                rec.rate_hz,
            )?;
        }
        json.insert("accel".into(), json_of(&res, &unit));
    }
    if dur < 600.0 {
        say!(
            "note: {dur:.0} s is short for noise identification: the bias instability needs hours \
             of rest to show; treat it as an upper bound"
        );
    }
    if let (Some(f), Some(out)) = (&a.export, &a.output) {
        export(&a, f, out, export_terms, rec.rate_hz)?;
    }
    if let Some(p) = &a.json {
        let mut text = serde_json::to_string_pretty(&serde_json::Value::Object(json))?;
        text.push('\n');
        std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?;
        eprintln!("JSON written to {}", p.display());
    }
    Ok(())
}

/// The mean terms of the three axes, for an export.
fn sensor_noise(res: &[AxisResult]) -> Option<orient_calib::noise_export::SensorNoise> {
    let axes: Vec<_> = res
        .iter()
        .map(|r| (&r.noise, r.points.as_slice()))
        .collect();
    orient_calib::noise_export::SensorNoise::from_axes(&axes)
}

/// Writes `--export FORMAT -o FILE`.
fn export(
    a: &Args,
    format: &str,
    out: &Path,
    terms: [Option<orient_calib::noise_export::SensorNoise>; 2],
    rate_hz: f64,
) -> Result<()> {
    use orient_calib::noise_export::{ExportFormat, ImuNoiseParams, render};
    let fmt = ExportFormat::parse(format)
        .ok_or_else(|| anyhow::anyhow!("--export: unknown format `{format}`"))?;
    let [Some(gyro), Some(accel)] = terms else {
        bail!(
            "--export {format}: the log gives no white-noise term for the {} in physical units \
             (raw counts need --cal; a white noise needs the -1/2 slope at short τ)",
            if terms[0].is_none() {
                "gyro"
            } else {
                "accelerometer"
            }
        );
    };
    let topic = match &a.export_topic {
        Some(t) => t.clone(),
        // (A bag is opened again for its topic name: only the reader knows which it chose.)
        None => orient_io::bag::detect(&a.input)
            .and_then(|_| {
                orient_io::log::LogReader::open(&a.input, &a.input_opts.read_options().ok()?).ok()
            })
            .and_then(|r| r.bag().map(|b| b.imu.clone()))
            .unwrap_or_else(|| "/imu0".into()),
    };
    let p = ImuNoiseParams {
        gyro,
        accel,
        rate_hz,
        topic,
        source: format!("{}", a.input.display()),
    };
    let text = render(fmt, &p);
    let mut file = orient_io::atomic::AtomicFile::create(out)
        .with_context(|| format!("cannot create {}", out.display()))?;
    std::io::Write::write_all(&mut file, text.as_bytes())
        .and_then(|_| file.commit())
        .with_context(|| format!("cannot write {}", out.display()))?;
    say!("{format} noise parameters written to {}", out.display());
    Ok(())
}
