//! `orient calibrate ferraris`: the 6-position + 3-turn closed form (Ferraris, Grimaldi, Parvis,
//! Sensors and Materials 7(5), 1995).

use super::output::CalOutput;
use super::recording::{Needs, Recording, fmt_matrix, fmt_vec};
use crate::cmd::common::InputOpts;
use anyhow::{Context, Result, bail};
use orient_calib::ferraris::{FerrarisConfig, FerrarisSections, ferraris};
use orient_core::models::ImuModel;
use orient_io::calfile::CalFile;
use orient_io::log::LogUnits;
use orient_io::log::units::ColumnUnit;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The long help of the subcommand (set on the subcommand, where the short help is too).
pub const LONG_ABOUT: &str = "Accelerometer and gyro calibration by the 6-position + 3-turn procedure of \
Ferraris, Grimaldi and Parvis (1995): accelerometer scale K_a, misalignment R_a, bias b_a; gyro \
scale K_g, misalignment R_g, bias b_g and g-sensitivity K_ga (AN-1008's C_ag).

Record: six static holds of a few seconds, each with one axis pointing up and then down (x_p, x_a, \
y_p, y_a, z_p, z_a: p = the axis reads +g), and one full turn about each axis held vertical (x_rot, \
y_rot, z_rot), resting before and after the turn. The sections file names the sample ranges, as \
imucal's section lists do:

  {\"x_p\": {\"start\": 540, \"end\": 1271}, \"x_a\": {...}, ..., \"z_rot\": {\"start\": 9205, \"end\": 9512}}

(row indices, end exclusive; or \"start_s\"/\"end_s\" in seconds of the time column). If every p \
hold reads -g on its axis the sections are read with that convention (reported). The turn angle \
is ±360° with the sign the gyro measured, unless --turn-deg is given.";

/// Arguments of `orient calibrate ferraris`.
#[derive(clap::Args)]
pub struct Args {
    /// The recording (CSV with acc_* and gyr_* columns; --rate for files without time).
    pub input: PathBuf,
    /// The sections file (JSON): sample ranges of x_p, x_a, y_p, y_a, z_p, z_a, x_rot, y_rot, z_rot.
    #[arg(long, value_name = "FILE.json")]
    pub sections: PathBuf,
    #[command(flatten)]
    pub input_opts: InputOpts,
    #[command(flatten)]
    pub out: CalOutput,
    /// Local magnitude of gravity, m/s².
    #[arg(long, value_name = "M_S2", default_value_t = orient_core::STANDARD_GRAVITY)]
    pub gravity: f64,
    /// Angle of each turn as the gyro sees it, degrees (default: ±360 by the measured sign).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub turn_deg: Option<f64>,
}

const STATIC: [&str; 6] = ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"];
const TURNS: [&str; 3] = ["x_rot", "y_rot", "z_rot"];

/// Reads the sections file into sample ranges (in the order of [`STATIC`] then [`TURNS`]).
fn sections(path: &Path, rec: &Recording) -> Result<Vec<Range<usize>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let n = rec.len();
    let index_of_time = |t: f64| rec.t_s.partition_point(|&x| x < t);
    STATIC
        .iter()
        .chain(&TURNS)
        .map(|&name| {
            let s = &v[name];
            if s.is_null() {
                bail!(
                    "{}: no section `{name}`; the file needs all of {} and {}",
                    path.display(),
                    STATIC.join(", "),
                    TURNS.join(", ")
                );
            }
            let (start, end) = match (s["start"].as_u64(), s["end"].as_u64()) {
                (Some(a), Some(b)) => (a as usize, b as usize),
                _ => match (s["start_s"].as_f64(), s["end_s"].as_f64()) {
                    (Some(a), Some(b)) => (index_of_time(a), index_of_time(b)),
                    _ => bail!(
                        "{}: section `{name}` needs \"start\" and \"end\" (row indices) or \
                         \"start_s\" and \"end_s\" (seconds)",
                        path.display()
                    ),
                },
            };
            if start >= end || end > n {
                bail!(
                    "{}: section `{name}` = {start}..{end} is empty or beyond the {n} rows of {}",
                    path.display(),
                    rec.path.display()
                );
            }
            Ok(start..end)
        })
        .collect()
}

/// Runs `orient calibrate ferraris`.
pub fn run(a: Args) -> Result<()> {
    a.out.check(
        &[
            Some(("input log", a.input.as_path())),
            Some(("sections", a.sections.as_path())),
        ],
        &[],
    )?;
    anyhow::ensure!(
        a.gravity.is_finite() && a.gravity > 0.0,
        "--gravity must be positive m/s², not {}",
        a.gravity
    );
    let rec = super::recording::read(
        &a.input,
        &a.input_opts,
        Needs {
            acc: true,
            gyr: true,
            temp: false,
        },
    )?;
    let r = sections(&a.sections, &rec)?;
    let mean = |v: &[orient_core::Vector3<f64>]| {
        v.iter().sum::<orient_core::Vector3<f64>>() / v.len() as f64
    };
    // Which sense are the p holds? Each axis must read more in its p hold than in its a hold.
    let mut signs = [0.0; 3];
    for (k, s) in signs.iter_mut().enumerate() {
        let p = mean(&rec.acc[r[2 * k].clone()]);
        let q = mean(&rec.acc[r[2 * k + 1].clone()]);
        let d = p - q;
        if d.iamax() != k {
            bail!(
                "{}: the holds {} and {} differ most on axis {} rather than {}: each pair must \
                 hold the {} axis up and down (check the section ranges)",
                a.sections.display(),
                STATIC[2 * k],
                STATIC[2 * k + 1],
                ["x", "y", "z"][d.iamax()],
                ["x", "y", "z"][k],
                ["x", "y", "z"][k]
            );
        }
        *s = d[k].signum();
    }
    let gravity = if signs.iter().all(|&s| s > 0.0) {
        a.gravity
    } else if signs.iter().all(|&s| s < 0.0) {
        say!("note: every p hold reads -g on its axis; using that convention");
        -a.gravity
    } else {
        bail!(
            "{}: the p holds read +g on some axes and -g on others ({:?}); define every p hold \
             the same way (the axis reads +g) and swap the others",
            a.sections.display(),
            signs
        );
    };
    let acc_static: [&[_]; 6] = std::array::from_fn(|i| &rec.acc[r[i].clone()]);
    let gyr_static: [&[_]; 6] = std::array::from_fn(|i| &rec.gyr[r[i].clone()]);
    let acc_rot: [&[_]; 3] = std::array::from_fn(|i| &rec.acc[r[6 + i].clone()]);
    let gyr_rot: [&[_]; 3] = std::array::from_fn(|i| &rec.gyr[r[6 + i].clone()]);
    let turn_angle = match a.turn_deg {
        Some(d) => d.to_radians(),
        None => {
            // The sign of the integrated rate about each turn's own axis, bias removed.
            let bias = gyr_static
                .iter()
                .map(|s| mean(s))
                .sum::<orient_core::Vector3<f64>>()
                / 6.0;
            let sums: Vec<f64> = (0..3)
                .map(|k| gyr_rot[k].iter().map(|w| w[k] - bias[k]).sum::<f64>())
                .collect();
            if !(sums.iter().all(|&s| s > 0.0) || sums.iter().all(|&s| s < 0.0)) {
                say!(
                    "warning: the turns have different senses (integrated rates {sums:?}); \
                     taking the sign of the x turn — give --turn-deg if that is wrong"
                );
            }
            sums[0].signum() * std::f64::consts::TAU
        }
    };
    let cfg = FerrarisConfig {
        gravity_m_s2: gravity,
        turn_angle,
        rate_hz: rec.rate_hz,
    };
    let cal = ferraris(
        &FerrarisSections {
            acc_static,
            gyr_static,
            acc_rot,
            gyr_rot,
        },
        &cfg,
    )
    .with_context(|| format!("Ferraris calibration of {}", rec.path.display()))?;
    // With a gyro in physical units the scale must be near 1: a turn section that is not a
    // whole turn (a wrong section list, a turn cut short) shows up as an absurd scale.
    if !rec.units.gyr.is_raw() {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let sc = cal.k_g[(k, k)];
            if !(0.8..=1.25).contains(&sc) {
                bail!(
                    "{}: the {axis} turn integrates to {:.1}° instead of {:.1}° (gyro scale \
                     {sc:.3}): the {axis}_rot section is not one whole turn, or --turn-deg is \
                     wrong; check the section list",
                    rec.path.display(),
                    (turn_angle * sc).to_degrees(),
                    turn_angle.to_degrees()
                );
            }
        }
    }
    let (au, gu) = (
        super::recording::value_unit(rec.units.acc),
        super::recording::value_unit(rec.units.gyr),
    );
    say!(
        "Ferraris calibration: {} samples at {:.2} Hz, turns of {:+.1}°",
        rec.len(),
        rec.rate_hz,
        turn_angle.to_degrees()
    );
    say!(
        "  accelerometer K_a diag {} {au} per m/s²",
        fmt_vec(&cal.k_a.diagonal())
    );
    say!("  accelerometer R_a {}", fmt_matrix(&cal.r_a));
    say!("  accelerometer b_a {} {au}", fmt_vec(&cal.b_a));
    say!(
        "  gyro K_g diag {} {gu} per rad/s",
        fmt_vec(&cal.k_g.diagonal())
    );
    say!("  gyro R_g {}", fmt_matrix(&cal.r_g));
    say!("  gyro b_g {} {gu}", fmt_vec(&cal.b_g));
    say!("  gyro K_ga {} {gu} per m/s²", fmt_matrix(&cal.k_ga));
    let mg = 1000.0 / orient_core::STANDARD_GRAVITY;
    let worst = cal
        .static_norm_residual_m_s2
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    say!(
        "  |a| - g of the calibrated holds, mg: {}",
        cal.static_norm_residual_m_s2
            .iter()
            .zip(STATIC)
            .map(|(v, n)| format!("{n} {:+.2}", v * mg))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if worst * mg > 10.0 {
        say!(
            "  warning: a hold is {:.1} mg off gravity: the sensor moved during it or the \
             section is wrong — re-check the ranges",
            worst * mg
        );
    }
    let model = ImuModel {
        accel: cal.accel_model()?,
        gyro: cal.gyro_model()?,
        ..ImuModel::identity()
    };
    let mut file = a.out.base_file()?;
    let units = LogUnits {
        acc: rec.units.acc,
        gyr: rec.units.gyr,
        ..LogUnits::default()
    };
    let full = CalFile::from_model(&model, &units);
    file.accelerometer = full.accelerometer;
    file.gyroscope = full.gyroscope;
    a.out.save(
        file,
        format!(
            "orient calibrate ferraris (6 positions + 3 turns of {})",
            rec.path.display()
        ),
    )
}
