//! The fusion pipeline: samples (from a log or a stream) through the chosen filter, with the
//! calibration applied, velocity fixes aiding the EKF, the units checked, every estimate handed
//! to an [`EstimateSink`] and scored against the reference where there is one.
//!
//! `orient fuse` is [`LogFuse`] with a [`CsvEstimateWriter`](crate::sink::CsvEstimateWriter);
//! a stream of samples is [`Fuser::push`].

use crate::filters::FilterChoice;
use crate::input::{InputSpec, correct_checked, gap_warnings, refuse_raw_units};
use crate::score::{Score, UnitCheck};
use crate::sink::{EstimateSink, EstimateVec};
use crate::smooth_disk::{DiskSmoother, Meta, SPILL_SAMPLES};
use crate::velocity::{velocity_fix, velocity_frame};
use anyhow::{Result, bail};
use orient_core::filter::{Estimate, OrientationFilter};
use orient_core::frame::EarthFrame;
use orient_core::models::ImuModel;
use orient_core::{ImuSample, UnitQuaternion, Vector3};
use orient_filters::ekf::{Ekf, EkfSettings};
use orient_filters::smoother::{RtsSmoother, VelocityFix};
use orient_io::log::{LogReader, Record};
use std::path::{Path, PathBuf};

/// What to fuse with: the filter, the frames, and what to use of the input.
#[derive(Clone, Debug, PartialEq)]
pub struct FuseOptions {
    /// One of [`crate::FILTERS`] (default `ekf`).
    pub filter: String,
    /// Earth frame of the output attitude (default NED).
    pub frame: EarthFrame,
    /// Earth frame of the reference quaternions (default: the output frame).
    pub ref_frame: Option<EarthFrame>,
    /// Use the magnetometer (9D) or not (6D).
    pub use_mag: bool,
    /// Let velocity fixes aid the EKF (9D EKF only).
    pub aid: bool,
    /// Smooth offline: forward EKF and Rauch–Tung–Striebel backward pass (ekf only).
    pub smooth: bool,
    /// EKF settings `field=value` (the names of `orient fuse --set`, physical units).
    pub settings: Vec<String>,
}

impl Default for FuseOptions {
    fn default() -> Self {
        Self {
            filter: "ekf".into(),
            frame: EarthFrame::Ned,
            ref_frame: None,
            use_mag: true,
            aid: true,
            smooth: false,
            settings: Vec::new(),
        }
    }
}

impl FuseOptions {
    /// The filter these options describe.
    pub fn choice(&self) -> FilterChoice {
        FilterChoice {
            name: self.filter.clone(),
            frame: self.frame,
            use_mag: self.use_mag,
            ekf_overrides: self.settings.clone(),
        }
    }

    /// The EKF settings in force: the smoother's when smoothing, the forward filter's
    /// otherwise (both with the overrides).
    pub fn ekf_settings(&self) -> Result<EkfSettings> {
        if self.smooth {
            self.choice().smoother_settings()
        } else {
            self.choice().ekf_settings()
        }
    }
}

enum Engine {
    Any(Box<dyn OrientationFilter<f64>>),
    Ekf(Box<Ekf<f64>>),
    /// The smoother in memory, the samples it holds (time, reference, movement flag and
    /// calibrated sample, for the score and the sinks that write corrected rates) and the
    /// velocity fixes; past [`Fuser::spill_after`] samples it moves to files.
    Smoother(Box<RtsSmoother<f64>>, Vec<Meta>, Vec<VelocityFix<f64>>),
    /// The smoother on temporary files, for logs longer than memory allows.
    DiskSmoother(Box<DiskSmoother>),
}

/// The pipeline on a stream of samples (calibrated, in SI units): one [`Fuser::push`] per
/// sample, [`Fuser::finish`] at the end.
///
/// ```
/// use orient::{FuseOptions, Fuser, ImuSample, Vector3, sink::EstimateVec};
/// let mut fuser = Fuser::new(&FuseOptions::default()).unwrap();
/// let mut out = EstimateVec::default();
/// for i in 0..100 {
///     let s = ImuSample::new(i as f64 * 0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81))
///         .with_mag(Vector3::new(20.0, 0.0, 40.0));
///     fuser.push(&s, None, None, None, &mut out).unwrap();
/// }
/// let report = fuser.finish(&mut out, "synthetic").unwrap();
/// assert_eq!(report.score.rows, 100);
/// assert_eq!(out.estimates.len(), 100);
/// ```
pub struct Fuser {
    opts: FuseOptions,
    settings: EkfSettings,
    engine: Engine,
    ref_frame: EarthFrame,
    aid_frame: Option<EarthFrame>,
    fixes: usize,
    units: UnitCheck,
    score: Score,
    last: Option<Estimate<f64>>,
    spill: usize,
}

/// What a run produced besides the estimates.
#[derive(Clone, Debug)]
pub struct FuseReport {
    /// Rows, flag counts and the errors against the reference.
    pub score: Score,
    /// The last estimate.
    pub last: Option<Estimate<f64>>,
    /// The velocity fixes used.
    pub fixes: usize,
    /// The earth frame of the velocity columns that aided the EKF.
    pub aid_frame: Option<EarthFrame>,
    /// The magnetometer delay behind the gyro the EKF estimated online, s (`None` when it was
    /// fixed by the `mag_delay_s` setting or the magnetometer was not used).
    pub mag_delay_s: Option<f64>,
    /// The gyro scale-factor errors the causal EKF estimated online (x, y, z, fractions; the
    /// gyro reads `(1 + s)·ω`); for the smoother, those its first (causal) pass learnt and the
    /// smoothed pass applied. `None` for other filters, or when `gyro_scale_init` is 0.
    pub gyro_scale: Option<[f64; 3]>,
    /// Warnings about implausible units (`warning: …`, one line each).
    pub unit_warnings: Vec<String>,
    /// Warnings about the time stamps of a log (gaps, an implausible rate).
    pub gap_warnings: Vec<String>,
}

impl Fuser {
    /// The filter of `opts`, checked (a smoother other than the EKF, an unknown filter or
    /// setting are errors).
    pub fn new(opts: &FuseOptions) -> Result<Self> {
        if opts.smooth && opts.filter != "ekf" {
            bail!(
                "{} works with the ekf filter only",
                crate::options::flag("smooth")
            );
        }
        let choice = opts.choice();
        let filter = choice.build()?;
        let settings = opts.ekf_settings()?;
        let engine = if opts.filter != "ekf" {
            Engine::Any(filter)
        } else if opts.smooth {
            Engine::Smoother(Box::new(RtsSmoother::new(settings)), Vec::new(), Vec::new())
        } else {
            Engine::Ekf(Box::new(Ekf::new(settings)))
        };
        Ok(Self {
            opts: opts.clone(),
            settings,
            engine,
            ref_frame: opts.ref_frame.unwrap_or(opts.frame),
            aid_frame: None,
            fixes: 0,
            units: UnitCheck::default(),
            score: Score::default(),
            last: None,
            spill: SPILL_SAMPLES,
        })
    }

    /// When smoothing, the number of samples held in memory before the smoother moves to
    /// temporary files (bounded memory for logs of any length, the same estimates bit for
    /// bit; default 2¹⁸). For tests of the file path.
    #[doc(hidden)]
    pub fn spill_after(mut self, samples: usize) -> Self {
        self.spill = samples.max(1);
        self
    }

    /// The options it was made with.
    pub fn options(&self) -> &FuseOptions {
        &self.opts
    }

    /// Whether velocity fixes aid this filter (the 9D EKF, with `aid`).
    pub fn takes_velocity(&self) -> bool {
        self.opts.filter == "ekf" && self.opts.use_mag && self.opts.aid
    }

    /// One sample, with the velocity fix taken at its time (in the output frame) and the
    /// reference orientation (in the reference frame) and movement flag for the score. The
    /// estimate goes to `sink` at once, or, when smoothing, at [`Fuser::finish`].
    pub fn push(
        &mut self,
        sample: &ImuSample<f64>,
        velocity: Option<Vector3<f64>>,
        ref_q: Option<UnitQuaternion<f64>>,
        movement: Option<bool>,
        sink: &mut dyn EstimateSink,
    ) -> Result<()> {
        self.units.add(sample);
        let v = velocity.filter(|_| self.takes_velocity());
        let e = match &mut self.engine {
            Engine::Smoother(s, meta, aids) => {
                if let Some(v) = v {
                    s.aid_velocity(sample.t_s, v);
                    aids.push((meta.len(), sample.t_s, v));
                    self.fixes += 1;
                }
                s.push(sample);
                meta.push((sample.t_s, ref_q, movement, *sample));
                if meta.len() >= self.spill {
                    let held = std::mem::take(meta);
                    let smoother = std::mem::replace(s, Box::new(RtsSmoother::new(self.settings)));
                    let disk = DiskSmoother::spill(*smoother, &held, std::mem::take(aids))?;
                    self.engine = Engine::DiskSmoother(Box::new(disk));
                }
                return Ok(());
            }
            Engine::DiskSmoother(d) => {
                if let Some(v) = v {
                    d.aid_velocity(sample.t_s, v);
                    self.fixes += 1;
                }
                d.push(sample, ref_q, movement)?;
                return Ok(());
            }
            Engine::Ekf(ekf) => {
                if let Some(v) = v {
                    ekf.aid_velocity(sample.t_s, v);
                    self.fixes += 1;
                }
                OrientationFilter::update(ekf.as_mut(), sample)
            }
            Engine::Any(f) => f.update(sample),
        };
        sink.write(sample.t_s, &e, sample)?;
        self.score.add(&e, ref_q.as_ref(), movement, self.ref_frame);
        self.last = Some(e);
        Ok(())
    }

    /// Ends the stream: the smoother's estimates go to `sink`; `name` names the input in the
    /// unit warnings.
    pub fn finish(self, sink: &mut dyn EstimateSink, name: &str) -> Result<FuseReport> {
        let Self {
            opts,
            settings,
            engine,
            ref_frame,
            aid_frame,
            fixes,
            units,
            mut score,
            mut last,
            spill: _,
        } = self;
        let gyro_scale = match &engine {
            Engine::Ekf(ekf) if ekf.gyro_scale_estimated() => {
                let s = ekf.gyro_scale();
                Some([s.x, s.y, s.z])
            }
            Engine::Smoother(s, _, _) => s.gyro_scale().map(|s| [s.x, s.y, s.z]),
            Engine::DiskSmoother(d) => d.gyro_scale(),
            _ => None,
        };
        let delay_s = match engine {
            Engine::DiskSmoother(d) => {
                let delay = d.mag_delay_s();
                last = d.finish(sink, &mut score, ref_frame)?;
                Some(delay)
            }
            Engine::Smoother(s, meta, _) => {
                let d = s.mag_delay_s();
                for (e, (t, r, m, x)) in s.finish().iter().zip(&meta) {
                    sink.write(*t, e, x)?;
                    score.add(e, r.as_ref(), *m, ref_frame);
                    last = Some(*e);
                }
                Some(d)
            }
            Engine::Ekf(ekf) => Some(ekf.mag_delay_s()),
            Engine::Any(_) => None,
        };
        Ok(FuseReport {
            score,
            last,
            fixes,
            aid_frame,
            mag_delay_s: delay_s.filter(|_| opts.use_mag && settings.mag_delay_s.is_nan()),
            gyro_scale,
            unit_warnings: units.warnings(name, opts.use_mag),
            gap_warnings: Vec::new(),
        })
    }
}

/// Fuses samples already in memory (calibrated, SI units) into one estimate each.
///
/// ```
/// use orient::{FuseOptions, ImuSample, Vector3};
/// let samples: Vec<_> = (0..50)
///     .map(|i| ImuSample::new(i as f64 / 100.0, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.81)))
///     .collect();
/// let opts = FuseOptions { use_mag: false, ..Default::default() };
/// let (est, report) = orient::fuse_samples(&samples, &opts).unwrap();
/// assert_eq!(est.estimates.len(), 50);
/// assert!(report.score.rmse_deg().is_none()); // no reference
/// ```
pub fn fuse_samples(
    samples: &[ImuSample<f64>],
    opts: &FuseOptions,
) -> Result<(EstimateVec, FuseReport)> {
    let mut fuser = Fuser::new(opts)?;
    let mut out = EstimateVec::with_capacity(samples.len());
    for s in samples {
        fuser.push(s, None, None, None, &mut out)?;
    }
    let report = fuser.finish(&mut out, "samples")?;
    Ok((out, report))
}

/// A log opened for fusion: the reader, the calibration, the velocity columns found.
pub struct LogFuse {
    reader: LogReader,
    model: Option<ImuModel<f64>>,
    input: PathBuf,
    cal: Option<PathBuf>,
    fuser: Fuser,
    notes: Vec<String>,
}

impl LogFuse {
    /// Opens `input` (read as `spec` says, with the calibration file `cal`) for `fuser`. A log
    /// in raw counts without a calibration is refused; the log's velocity columns, if any,
    /// will aid the EKF.
    pub fn open(
        input: &Path,
        spec: &InputSpec,
        cal: Option<&Path>,
        mut fuser: Fuser,
    ) -> Result<Self> {
        let (reader, model) = spec.open(input, cal)?;
        let o = fuser.options().clone();
        if model.is_none() {
            refuse_raw_units(&reader, input, o.use_mag)?;
        }
        let mut notes = Vec::new();
        let found = velocity_frame(&reader).filter(|_| o.aid);
        if found.is_some() && o.filter != "ekf" {
            notes.push(
                "the log has velocity columns, but only the ekf filter uses them as an aid".into(),
            );
        }
        if found.is_some() && o.filter == "ekf" && !o.use_mag {
            notes.push(
                "the velocity columns are ignored without the magnetometer: the aid needs the \
                 heading to turn the earth-frame acceleration into the sensor frame"
                    .into(),
            );
        }
        fuser.aid_frame = found.filter(|_| fuser.takes_velocity());
        Ok(Self {
            reader,
            model,
            input: input.to_path_buf(),
            cal: cal.map(Path::to_path_buf),
            fuser,
            notes,
        })
    }

    /// Notes about the input (velocity columns that will not be used), one line each.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The reader (columns, units, rate).
    pub fn reader(&self) -> &LogReader {
        &self.reader
    }

    /// Reads every row, fuses it into `sink` (calling `tick` once per row) and reports; the
    /// sink is not finished. A log without data rows is an error.
    pub fn run(self, sink: &mut dyn EstimateSink, tick: &mut dyn FnMut()) -> Result<FuseReport> {
        self.run_observed(sink, &mut |_| Ok(()), tick)
    }

    /// [`LogFuse::run`], with `observe` called on each record as read (before the
    /// calibration) just before its sample is fused: a live view publishes the raw samples
    /// and paces a replay there. An error from `observe` ends the run with that error.
    pub fn run_observed(
        mut self,
        sink: &mut dyn EstimateSink,
        observe: &mut dyn FnMut(&Record) -> Result<()>,
        tick: &mut dyn FnMut(),
    ) -> Result<FuseReport> {
        let frame = self.fuser.opts.frame;
        let aid = self.fuser.aid_frame;
        let smooth = self.fuser.opts.smooth;
        let cal_path = self.cal.clone().unwrap_or_default();
        // One record, its buffers reused row after row.
        let mut row = Record::default();
        while let Some(read) = self.reader.read_into(&mut row) {
            read?;
            let rec = &row;
            let fix = |rec| match aid {
                Some(from) => velocity_fix(rec, from, frame, &self.input),
                None => Ok(None),
            };
            // The same order of checks as always: a smoothed run reads the velocity first.
            let velocity = if smooth { fix(rec)? } else { None };
            let sample = match self.model.as_ref() {
                Some(m) => correct_checked(m, rec, &self.input, &cal_path)?,
                None => rec.sample,
            };
            let velocity = if smooth { velocity } else { fix(rec)? };
            observe(rec)?;
            self.fuser
                .push(&sample, velocity, rec.ref_q, rec.movement, sink)?;
            tick();
        }
        let mut report = self.fuser.finish(sink, &self.input.display().to_string())?;
        if report.score.rows == 0 {
            bail!("{}: no data rows (only a header)", self.input.display());
        }
        report.gap_warnings = gap_warnings(&self.reader);
        Ok(report)
    }
}

/// `orient fuse` as a function: fuses the log `input` (read as `spec` says, calibrated by the
/// file `cal` if given) into `sink`, which it then finishes.
///
/// ```no_run
/// use orient::{FuseOptions, InputSpec, sink::CsvEstimateWriter};
/// use std::path::Path;
/// let opts = FuseOptions { frame: orient::EarthFrame::Enu, ..Default::default() };
/// let out = CsvEstimateWriter::create(Path::new("fused.csv"), opts.frame)?;
/// let report = orient::fuse_log(Path::new("trial.csv"), &InputSpec::default(), None, &opts, Box::new(out))?;
/// println!("{:?}", report.score.rmse_deg());
/// # Ok::<(), anyhow::Error>(())
/// ```
pub fn fuse_log(
    input: &Path,
    spec: &InputSpec,
    cal: Option<&Path>,
    opts: &FuseOptions,
    mut sink: Box<dyn EstimateSink>,
) -> Result<FuseReport> {
    let run = LogFuse::open(input, spec, cal, Fuser::new(opts)?)?;
    let report = run.run(sink.as_mut(), &mut || {})?;
    sink.finish()?;
    Ok(report)
}
