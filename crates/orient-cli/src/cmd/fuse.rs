//! `orient fuse`: a log in, one attitude per row out.

use super::common::{InputOpts, report_gaps};
use crate::filters::{FILTERS, FilterChoice};
use crate::progress;
use anyhow::{Context, Result, bail};
use orient_core::attitude::{Euler, quat_to_wxyz};
use orient_core::filter::Estimate;
use orient_core::frame::EarthFrame;
use orient_core::models::ImuModel;
use orient_core::{ImuSample, UnitQuaternion};
use orient_io::atomic::AtomicFile;
use orient_io::calfile::CalFile;
use orient_io::log::LogReader;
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
    /// The filter.
    #[arg(long, default_value = "ekf", value_parser = clap::builder::PossibleValuesParser::new(FILTERS))]
    pub filter: String,
    /// Earth frame of the output attitude.
    #[arg(long, default_value = "ned", value_parser = ["ned", "enu", "nwu"])]
    pub frame: String,
    /// Earth frame of the log's reference quaternions (default: the output frame).
    #[arg(long, value_parser = ["ned", "enu", "nwu"])]
    pub ref_frame: Option<String>,
    /// Apply this calibration file to the raw log first.
    #[arg(long, value_name = "FILE")]
    pub cal: Option<PathBuf>,
    /// Smooth offline (forward EKF + Rauch–Tung–Striebel backward pass; uses future samples).
    #[arg(long)]
    pub smooth: bool,
    /// Ignore the magnetometer (6D: heading from the gyro only).
    #[arg(long)]
    pub no_mag: bool,
    /// Ignore velocity columns (vel_n_m_s, vel_e_m_s, vel_d_m_s or the ENU/NWU set) that
    /// would otherwise aid the EKF against sustained accelerations.
    #[arg(long)]
    pub no_aid: bool,
    /// EKF setting override FIELD=VALUE (repeatable); see the EKF settings documentation.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    #[command(flatten)]
    pub input_opts: InputOpts,
}

/// The column names of the output.
pub fn header(frame: EarthFrame) -> Vec<String> {
    let e = match frame {
        EarthFrame::Ned => ["n", "e", "d"],
        EarthFrame::Enu => ["e", "n", "u"],
        EarthFrame::Nwu => ["n", "w", "u"],
    };
    let mut h: Vec<String> = [
        "t_s",
        "qw",
        "qx",
        "qy",
        "qz",
        "yaw_deg",
        "pitch_deg",
        "roll_deg",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(["sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"].map(String::from));
    h.extend(["bias_x_dps", "bias_y_dps", "bias_z_dps"].map(String::from));
    h.extend(["x", "y", "z"].map(|a| format!("lin_acc_{a}_m_s2")));
    h.extend(e.map(|a| format!("lin_acc_{a}_m_s2")));
    h.extend(
        [
            "rest",
            "acc_rejected",
            "mag_disturbed",
            "time_gap",
            "gyro_saturated",
            "sample_rejected",
        ]
        .map(String::from),
    );
    h
}

/// Writes estimates as rows of [`header`].
pub struct EstimateWriter {
    csv: csv::Writer<AtomicFile>,
    path: PathBuf,
    row: Vec<String>,
}

impl EstimateWriter {
    /// Creates the output (temporary until [`EstimateWriter::finish`]).
    pub fn create(path: &Path, frame: EarthFrame) -> Result<Self> {
        let file = AtomicFile::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut csv = csv::Writer::from_writer(file);
        csv.write_record(header(frame))
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self {
            csv,
            path: path.to_path_buf(),
            row: Vec::with_capacity(32),
        })
    }

    /// One row.
    pub fn write(&mut self, t_s: f64, e: &Estimate<f64>) -> Result<()> {
        let r = &mut self.row;
        r.clear();
        let num = |v: f64| format!("{v:?}");
        r.push(num(t_s));
        r.extend(quat_to_wxyz(&e.q).map(num));
        let eu = Euler::from_quaternion(&e.q).to_degrees();
        r.extend(eu.map(num));
        match e.sigma_rpy {
            Some(s) => r.extend(s.iter().map(|v| num(v.to_degrees()))),
            None => r.extend(std::iter::repeat_n(String::new(), 3)),
        }
        match e.gyro_bias {
            Some(b) => r.extend(b.iter().map(|v| num(v.to_degrees()))),
            None => r.extend(std::iter::repeat_n(String::new(), 3)),
        }
        r.extend(e.lin_acc_body.iter().map(|v| num(*v)));
        r.extend(e.lin_acc_earth.iter().map(|v| num(*v)));
        let f = e.flags;
        for b in [
            f.rest,
            f.acc_rejected,
            f.mag_disturbed,
            f.time_gap,
            f.gyro_saturated,
            f.sample_rejected,
        ] {
            r.push(if b { "1" } else { "0" }.into());
        }
        self.csv
            .write_record(&*r)
            .with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Completes the file.
    pub fn finish(self) -> Result<()> {
        let file = self
            .csv
            .into_inner()
            .map_err(|e| anyhow::anyhow!("cannot write {}: {}", self.path.display(), e.error()))?;
        file.commit()
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

/// Accumulates the run's statistics and, where the log has a reference, the BROAD errors.
#[derive(Default)]
pub struct Score {
    /// Rows fused.
    pub rows: u64,
    /// Rows counted in the error metrics.
    pub scored: u64,
    sq: [f64; 3],
    /// Flag counts: rest, acc_rejected, mag_disturbed, time_gap, gyro_saturated, sample_rejected.
    pub flags: [u64; 6],
    /// Whether any row had a movement column.
    pub has_movement: bool,
}

impl Score {
    /// Adds one estimate (in `frame`) with its reference (in `ref_frame`).
    pub fn add(
        &mut self,
        e: &Estimate<f64>,
        ref_q: Option<&UnitQuaternion<f64>>,
        movement: Option<bool>,
        ref_frame: EarthFrame,
    ) {
        self.rows += 1;
        let f = e.flags;
        for (i, b) in [
            f.rest,
            f.acc_rejected,
            f.mag_disturbed,
            f.time_gap,
            f.gyro_saturated,
            f.sample_rejected,
        ]
        .into_iter()
        .enumerate()
        {
            self.flags[i] += b as u64;
        }
        self.has_movement |= movement.is_some();
        if let Some(r) = ref_q
            && movement.unwrap_or(true)
        {
            let q = ref_frame.convert(e.frame, &e.q);
            let (t, h, i) = orient_bench::broad::sample_errors(&q, r);
            self.sq[0] += t * t;
            self.sq[1] += h * h;
            self.sq[2] += i * i;
            self.scored += 1;
        }
    }

    /// RMSE in degrees: total, heading, inclination.
    pub fn rmse_deg(&self) -> Option<[f64; 3]> {
        (self.scored > 0).then(|| {
            self.sq
                .map(|s| (s / self.scored as f64).sqrt().to_degrees())
        })
    }

    /// Prints the summary.
    pub fn print(&self, last: Option<&Estimate<f64>>, seconds: f64) {
        say!(
            "rows fused: {} ({:.0} ns per row including I/O)",
            self.rows,
            1e9 * seconds / self.rows.max(1) as f64
        );
        let names = [
            "at rest",
            "accelerometer rejected",
            "magnetic disturbance",
            "time gap",
            "gyro saturated",
            "sample rejected",
        ];
        for (n, c) in names.iter().zip(self.flags) {
            if c > 0 {
                say!(
                    "  {n}: {c} rows ({:.1} %)",
                    100.0 * c as f64 / self.rows.max(1) as f64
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
        if let Some([t, h, i]) = self.rmse_deg() {
            let over = if self.has_movement {
                "rows with movement = 1"
            } else {
                "all rows with a reference"
            };
            say!(
                "error against the reference ({} {over}): total {t:.2}°, heading {h:.2}°, inclination {i:.2}° RMSE",
                self.scored
            );
            if i > 90.0 {
                say!(
                    "  (an inclination error above 90° means the reference is in another earth \
                     frame than the output: pass --ref-frame enu|ned|nwu; BROAD's is enu)"
                );
            }
        }
    }
}

/// Reads the calibration file, if any, and the reader options it implies.
pub fn open_input(
    input: &Path,
    opts: &InputOpts,
    cal: Option<&Path>,
) -> Result<(LogReader, Option<ImuModel<f64>>)> {
    let ro = opts.read_options()?;
    match cal {
        Some(p) => {
            let cal = CalFile::load(p)?;
            let model = cal
                .to_model()
                .with_context(|| format!("calibration file {}", p.display()))?;
            let reader = super::common::open_log_with_cal(input, opts, ro, &cal, p)?;
            Ok((reader, Some(model)))
        }
        None => Ok((opts.open_log(input, &ro)?, None)),
    }
}

/// Refuses a log whose sensor columns are raw counts when no calibration converts them
/// (without `use_mag`, the magnetometer's columns do not matter).
pub fn refuse_raw_units(reader: &LogReader, input: &Path, use_mag: bool) -> Result<()> {
    use orient_io::log::units::ColumnUnit;
    let u = reader.units();
    let cols = reader.columns();
    let mag = use_mag && cols.mag.is_some() && u.mag.is_raw();
    if mag && u.mag == orient_io::log::MagUnit::Normalized && !(u.gyr.is_raw() || u.acc.is_raw()) {
        bail!(
            "{}: the magnetometer columns ({}) are unit-norm, without a field strength (the \
             UM7's processed magnetometer, as `orient device decode` and `device read` write \
             it): pass --no-mag to fuse without it, or write µT with `orient device decode \
             --mag-field-ut UT` (the local field, e.g. 50)",
            input.display(),
            cols.mag.as_ref().map_or(String::new(), |m| m.join(", "))
        );
    }
    let raw: Vec<&str> = [
        (cols.gyr.is_some() && u.gyr.is_raw(), "gyro"),
        (cols.acc.is_some() && u.acc.is_raw(), "accelerometer"),
        (mag, "magnetometer"),
    ]
    .into_iter()
    .filter_map(|(r, n)| r.then_some(n))
    .collect();
    if !raw.is_empty() {
        bail!(
            "{}: the {} columns are raw counts: pass --cal FILE with their calibration (made by \
             `orient calibrate imu` / `orient calibrate mag`), or --units if they are physical",
            input.display(),
            raw.join(" and ")
        );
    }
    Ok(())
}

/// Plausibility of the units: the median accelerometer norm over the first rows should be
/// near gravity and the field between 10 and 100 µT; otherwise a warning names the likely
/// cause (the filter's results would be meaningless).
#[derive(Default)]
struct UnitCheck {
    acc: Vec<f64>,
    mag: Vec<f64>,
}

impl UnitCheck {
    const ROWS: usize = 2000;

    fn add(&mut self, s: &ImuSample<f64>) {
        if self.acc.len() < Self::ROWS {
            self.acc.push(s.acc.norm());
            if let Some(m) = s.mag {
                self.mag.push(m.norm());
            }
        }
    }

    fn warn(mut self, input: &Path, use_mag: bool) {
        if !use_mag {
            self.mag.clear();
        }
        let median = |v: &mut Vec<f64>| {
            v.retain(|x| x.is_finite());
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        if let Some(a) = median(&mut self.acc)
            && !(4.0..20.0).contains(&a)
        {
            eprintln!(
                "warning: {}: the accelerometer's median magnitude is {a:.3} m/s², not about \
                 9.8: check its unit (--units acc=g|mg|m_s2, or --cal)",
                input.display()
            );
        }
        if let Some(m) = median(&mut self.mag)
            && !(10.0..100.0).contains(&m)
        {
            eprintln!(
                "warning: {}: the magnetometer's median magnitude is {m:.3} µT, outside the \
                 earth's 25-65 µT: check its unit (--units mag=gauss|mgauss|nt|ut, or --cal), \
                 or run with --no-mag",
                input.display()
            );
        }
    }
}

/// The earth frame of the log's velocity columns, if it has a complete set (see
/// [`super::simulate::velocity_columns`]).
pub fn velocity_frame(reader: &LogReader) -> Option<EarthFrame> {
    [EarthFrame::Ned, EarthFrame::Enu, EarthFrame::Nwu]
        .into_iter()
        .find(|f| {
            super::simulate::velocity_columns(*f)
                .iter()
                .all(|n| reader.columns().index_of(n).is_some())
        })
}

/// The velocity fix of a row (in `to`), `None` where its fields are empty.
pub fn velocity_fix(
    rec: &orient_io::log::Record,
    from: EarthFrame,
    to: EarthFrame,
    path: &Path,
) -> Result<Option<orient_core::Vector3<f64>>> {
    let mut v = orient_core::Vector3::zeros();
    for (i, name) in super::simulate::velocity_columns(from).iter().enumerate() {
        match rec.get_f64(name) {
            None => return Ok(None),
            Some(Ok(x)) => v[i] = x,
            Some(Err(_)) => bail!(
                "{}: line {}: column {name}: `{}` is not a number",
                path.display(),
                rec.line,
                rec.get(name).unwrap_or_default()
            ),
        }
    }
    Ok(Some(to.convert_vector(from, &v)))
}

fn parse_frame(s: &str) -> Result<EarthFrame> {
    EarthFrame::parse(s).with_context(|| format!("unknown frame `{s}` (ned, enu, nwu)"))
}

/// Runs `orient fuse`.
pub fn run(a: Args) -> Result<()> {
    let frame = parse_frame(&a.frame)?;
    let ref_frame = match &a.ref_frame {
        Some(f) => parse_frame(f)?,
        None => frame,
    };
    let choice = FilterChoice {
        name: a.filter.clone(),
        frame,
        use_mag: !a.no_mag,
        ekf_overrides: a.set.clone(),
    };
    if a.smooth && a.filter != "ekf" {
        bail!("--smooth works with the ekf filter only");
    }
    let mut filter = choice.build()?;
    super::paths::check(
        &[
            Some(("input log", &a.input)),
            a.cal.as_deref().map(|c| ("calibration", c)),
        ],
        &[Some(("output", &a.output))],
    )?;
    let (mut reader, model) = open_input(&a.input, &a.input_opts, a.cal.as_deref())?;
    if model.is_none() {
        refuse_raw_units(&reader, &a.input, !a.no_mag)?;
    }
    let aid_frame = velocity_frame(&reader).filter(|_| !a.no_aid);
    if aid_frame.is_some() && a.filter != "ekf" {
        eprintln!(
            "note: the log has velocity columns, but only the ekf filter uses them as an aid"
        );
    }
    if aid_frame.is_some() && a.filter == "ekf" && a.no_mag {
        eprintln!(
            "note: the velocity columns are ignored without the magnetometer: the aid needs \
             the heading to turn the earth-frame acceleration into the sensor frame"
        );
    }
    let aid_frame = aid_frame.filter(|_| a.filter == "ekf" && !a.no_mag);
    // The EKF itself (not behind the trait): velocity fixes aid it, and it reports the
    // magnetometer delay it estimated.
    let mut aided_ekf = if a.filter == "ekf" && !a.smooth {
        Some(orient_filters::ekf::Ekf::<f64>::new(choice.ekf_settings()?))
    } else {
        None
    };
    let mut delay_s: Option<f64> = None;
    let mut fixes = 0usize;
    let mut units = UnitCheck::default();
    // Hook (ros): CSV, or ROS 2 MCAP for an output ending in .mcap.
    let mut out = super::fuse_output::FuseOutput::create(&a.output, frame)?;
    let mut prog = progress::RowProgress::for_input(&a.input, "fuse");
    let mut score = Score::default();
    let start = Instant::now();
    let cal_path = a.cal.as_deref().unwrap_or(Path::new(""));
    let correct = |rec: &orient_io::log::Record| -> Result<ImuSample<f64>> {
        match model.as_ref() {
            Some(m) => super::common::correct_checked(m, rec, &a.input, cal_path),
            None => Ok(rec.sample),
        }
    };
    let mut last = None;
    if a.smooth {
        let mut smoother =
            orient_filters::smoother::RtsSmoother::<f64>::new(choice.smoother_settings()?);
        let mut meta = Vec::new();
        for rec in reader.by_ref() {
            let rec = rec?;
            if let Some(from) = aid_frame
                && let Some(v) = velocity_fix(&rec, from, frame, &a.input)?
            {
                smoother.aid_velocity(rec.sample.t_s, v);
                fixes += 1;
            }
            let sample = correct(&rec)?;
            units.add(&sample);
            smoother.push(&sample);
            meta.push((rec.sample.t_s, rec.ref_q, rec.movement, sample));
            prog.tick();
        }
        delay_s = Some(smoother.mag_delay_s());
        for (e, (t, r, m, s)) in smoother.finish().iter().zip(&meta) {
            out.write(*t, e, s)?;
            score.add(e, r.as_ref(), *m, ref_frame);
            last = Some(*e);
        }
    } else {
        for rec in reader.by_ref() {
            let rec = rec?;
            let sample = correct(&rec)?;
            units.add(&sample);
            let e = match aided_ekf.as_mut() {
                Some(ekf) => {
                    if let Some(from) = aid_frame
                        && let Some(v) = velocity_fix(&rec, from, frame, &a.input)?
                    {
                        ekf.aid_velocity(rec.sample.t_s, v);
                        fixes += 1;
                    }
                    orient_core::filter::OrientationFilter::update(ekf, &sample)
                }
                None => filter.update(&sample),
            };
            out.write(rec.sample.t_s, &e, &sample)?;
            score.add(&e, rec.ref_q.as_ref(), rec.movement, ref_frame);
            last = Some(e);
            prog.tick();
        }
    }
    prog.finish();
    if let Some(ekf) = aided_ekf.as_ref() {
        delay_s = Some(ekf.mag_delay_s());
    }
    if score.rows == 0 {
        bail!("{}: no data rows (only a header)", a.input.display());
    }
    out.finish()?;
    report_gaps(&reader);
    units.warn(&a.input, !a.no_mag);
    if let Some(f) = aid_frame {
        say!(
            "external aid: {fixes} velocity fixes ({} columns {})",
            f,
            super::simulate::velocity_columns(f).join(", ")
        );
    }
    let settings = if a.smooth {
        choice.smoother_settings()?
    } else {
        choice.ekf_settings()?
    };
    if let Some(d) = delay_s.filter(|_| !a.no_mag && settings.mag_delay_s.is_nan()) {
        say!(
            "magnetometer delay behind the gyro: {:.1} ms (estimated online from this log; \
             `--set mag_delay_s=SECONDS` fixes it)",
            d * 1e3
        );
    }
    say!(
        "{} -> {} ({}{}, frame {frame})",
        a.input.display(),
        a.output.display(),
        a.filter,
        if a.smooth { ", smoothed" } else { "" }
    );
    score.print(last.as_ref(), start.elapsed().as_secs_f64());
    Ok(())
}
