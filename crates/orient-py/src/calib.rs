//! The calibrations of `orient calibrate mag|imu|allan` ([`orient::calibrate`]) on arrays or
//! logs, each returning a result class with the fitted parameters as numpy arrays, the report
//! the command prints and, where the command writes a calibration file, a [`Calibration`].

use crate::{Calibration, OrientError, bad, rows3, vec1, work};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use orient::calibrate::{self as cal, AllanOptions, ImuOptions, MagOptions, StaticOptions};
use orient::orient_io::calfile::CalFile;
use orient::orient_io::log::units::ColumnUnit;
use orient::orient_io::log::{LogUnits, UnitOverrides};
use orient::{InputSpec, Vector3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

pyo3::create_exception!(
    _orient,
    CalibrationError,
    OrientError,
    "A calibration refused: the data cannot determine the parameters (too few samples or \
     orientations, a planar rotation, a moving sensor, …). The message says what to record \
     instead; `kind` is the class of the refusal where the fit names one ('degenerate', \
     'insufficient_data', 'insufficient_coverage', 'not_converged', 'invalid_input'), else None."
);

/// The class of a refusal, from the library's error kinds.
fn refusal_kind(e: &anyhow::Error) -> Option<&'static str> {
    use orient::calib::ErrorKind as K;
    use orient::calib::mag::MagCalErrorKind as M;
    e.chain().find_map(|c| {
        if let Some(c) = c.downcast_ref::<orient::calib::CalibError>() {
            return Some(match c.kind() {
                K::Degenerate => "degenerate",
                K::NotConverged => "not_converged",
                K::InsufficientData => "insufficient_data",
                K::InvalidInput => "invalid_input",
            });
        }
        if let Some(c) = c.downcast_ref::<orient::calib::mag::MagCalError>() {
            return Some(match c.kind() {
                M::Degenerate => "degenerate",
                M::InsufficientCoverage => "insufficient_coverage",
                M::NotConverged => "not_converged",
                _ => "invalid_input",
            });
        }
        c.downcast_ref::<orient::calib::allan::AllanError>()
            .map(|_| "insufficient_data")
    })
}

/// Runs a calibration without the GIL: a log or calibration file that cannot be read raises
/// `OrientError` (with file, line, column), any other refusal `CalibrationError`.
fn calibrate<T: Send>(py: Python<'_>, f: impl FnOnce() -> anyhow::Result<T> + Send) -> PyResult<T> {
    let mut kind = None;
    let mut input_error = false;
    let r = work(py, || {
        f().inspect_err(|e| {
            kind = refusal_kind(e);
            input_error = e.chain().any(|c| {
                c.is::<orient::orient_io::log::LogError>()
                    || c.is::<orient::orient_io::calfile::CalError>()
            });
        })
    });
    r.map_err(|err| {
        if input_error {
            return err;
        }
        let e =
            CalibrationError::new_err(err.value(py).str().map_or(String::new(), |s| s.to_string()));
        let v = e.value(py);
        let _ = v.setattr("kind", kind);
        for a in ["file", "line", "column"] {
            let _ = v.setattr(a, py.None());
        }
        e
    })
}

fn vectors(s: &[f64]) -> Vec<Vector3<f64>> {
    s.chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect()
}

fn units_of(spec: Option<&str>) -> PyResult<LogUnits> {
    let o = match spec {
        Some(s) => UnitOverrides::parse(s).map_err(|e| bad(format!("units: {e}")))?,
        None => UnitOverrides::default(),
    };
    Ok(LogUnits {
        time: o.time.unwrap_or_default(),
        gyr: o.gyr.unwrap_or_default(),
        acc: o.acc.unwrap_or_default(),
        mag: o.mag.unwrap_or_default(),
    })
}

fn spec(units: Option<String>, columns: Option<String>, rate_hz: Option<f64>) -> InputSpec {
    InputSpec {
        units,
        columns,
        rate: rate_hz,
        ..Default::default()
    }
}

fn vec3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

fn mat3<'py>(
    py: Python<'py>,
    m: &orient::orient_core::Matrix3<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<f64> = (0..3)
        .flat_map(|r| (0..3).map(move |c| m[(r, c)]))
        .collect();
    PyArray1::from_vec(py, rows).reshape([3, 3])
}

fn n3<'py>(py: Python<'py>, v: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = v.len() / 3;
    PyArray1::from_vec(py, v).reshape([n, 3])
}

/// A quality report's parameters as dicts.
fn parameters<'py>(
    py: Python<'py>,
    r: &orient::calib::QualityReport,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    r.parameters
        .iter()
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("name", &p.name)?;
            d.set_item("value", p.value)?;
            d.set_item("dilution", p.dilution)?;
            d.set_item("identifiable", p.identifiable)?;
            Ok(d)
        })
        .collect()
}

/// The base file of a calibration: `base`'s, else an empty one.
fn base_file(base: Option<PyRef<'_, Calibration>>) -> CalFile {
    base.map_or_else(CalFile::new, |b| b.file.clone())
}

/// Writes `make(base)` to `path` (atomically) and returns it: `base` defaults to the file at
/// `path` if it exists (its other sections are kept), as `-o FILE` of the command line.
fn save_file(
    py: Python<'_>,
    path: PathBuf,
    base: Option<PyRef<'_, Calibration>>,
    make: impl FnOnce(CalFile) -> CalFile + Send,
) -> PyResult<Calibration> {
    let base = base.map(|b| b.file.clone());
    work(py, || {
        let base = match base {
            Some(b) => b,
            None if path.exists() => CalFile::load(&path)?,
            None => CalFile::new(),
        };
        let file = make(base);
        file.save(&path)?;
        Calibration::from_file(CalFile::load(&path)?)
    })
}

/// The part every calibration result has: the report the command prints and the warnings
/// about the input (the base class of `MagCalibration`, `ImuCalibration`, `AllanResult`).
#[pyclass(
    module = "orient._orient",
    frozen,
    subclass,
    name = "CalibrationReport"
)]
pub struct Report {
    lines: Vec<String>,
    input_warnings: Vec<String>,
}

#[pymethods]
impl Report {
    /// The lines the command prints.
    #[getter]
    fn report_lines(&self) -> Vec<String> {
        self.lines.clone()
    }
    /// The report the command prints, one text.
    #[getter]
    fn report(&self) -> String {
        self.lines.join("\n")
    }
    fn __str__(&self) -> String {
        self.report()
    }
    /// Warnings about the input's time stamps (gaps, an implausible rate).
    #[getter]
    fn input_warnings(&self) -> Vec<String> {
        self.input_warnings.clone()
    }
}

/// A result class over its [`Report`].
fn with_report<T: pyo3::PyClass<BaseType = Report>>(
    py: Python<'_>,
    lines: Vec<String>,
    input_warnings: Vec<String>,
    result: T,
) -> PyResult<Py<T>> {
    let init = pyo3::PyClassInitializer::from(Report {
        lines,
        input_warnings,
    })
    .add_subclass(result);
    Py::new(py, init)
}

/// The magnetometer calibration (see `orient.calibrate_mag`).
#[pyclass(module = "orient._orient", frozen, extends = Report, name = "MagCalibration")]
pub struct MagCalibration {
    inner: cal::MagCalibration,
}

#[pymethods]
impl MagCalibration {
    fn __repr__(&self) -> String {
        let h = self.inner.fit.hard_iron;
        format!(
            "MagCalibration(kind={:?}, hard_iron=[{:.4}, {:.4}, {:.4}], std_over_mean={:.4}, \
             coverage={:.3})",
            self.inner.fit.kind.to_string(),
            h.x,
            h.y,
            h.z,
            self.inner.fit.residual.std_over_mean,
            self.inner.fit.coverage.fraction
        )
    }
    /// The model fitted: 'offset-only', 'diagonal' or 'full symmetric'.
    #[getter]
    fn kind(&self) -> String {
        self.inner.fit.kind.to_string()
    }
    /// Hard-iron offset b_h (3,), in the input unit.
    #[getter]
    fn hard_iron<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(py, &self.inner.fit.hard_iron)
    }
    /// Symmetric soft-iron correction D_s (3, 3) of the ellipsoid fit.
    #[getter]
    fn soft_iron<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat3(py, &self.inner.fit.soft_iron)
    }
    /// The correction matrix D (3, 3) of the file: R D_s with the alignment, else D_s;
    /// b_c = D (b − b_h).
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat3(py, self.inner.model.soft_iron())
    }
    /// Field strength F the calibrated magnitude is scaled to (given, or estimated).
    #[getter]
    fn field_strength(&self) -> f64 {
        self.inner.fit.field_strength
    }
    /// Whether the field strength was given (field_ut, or 1 for raw counts).
    #[getter]
    fn field_strength_given(&self) -> bool {
        self.inner.fit.field_strength_given
    }
    /// The raw unit of the samples ('counts', 'ut', …).
    #[getter]
    fn unit(&self) -> String {
        self.inner.unit.to_string()
    }
    /// Magnetometer samples fitted.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    /// RMS of (|b_c| − F)/F on the samples kept (outliers excluded).
    #[getter]
    fn rms_relative(&self) -> f64 {
        self.inner.fit.residual.rms_relative
    }
    /// std(|b_c|) / mean(|b_c|) on the samples kept: the residual the report gives.
    #[getter]
    fn std_over_mean(&self) -> f64 {
        self.inner.fit.residual.std_over_mean
    }
    /// std/mean of |b_c| on all samples (outliers included).
    #[getter]
    fn std_over_mean_all(&self) -> f64 {
        self.inner.fit.residual_all.std_over_mean
    }
    /// std/mean of the uncorrected |b|, for comparison.
    #[getter]
    fn uncalibrated_std_over_mean(&self) -> f64 {
        self.inner.fit.uncalibrated.std_over_mean
    }
    /// Covered fraction (0–1) of the sphere of field directions.
    #[getter]
    fn coverage(&self) -> f64 {
        self.inner.fit.coverage.fraction
    }
    /// Coverage near each sensor axis ('+x', '−x', …): the covered fraction of its 45° cone.
    #[getter]
    fn coverage_axes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for a in &self.inner.fit.coverage.axes {
            d.set_item(a.axis.to_string(), a.fraction)?;
        }
        Ok(d)
    }
    /// One sentence per poorly covered axis: which orientation is missing.
    #[getter]
    fn coverage_missing(&self) -> Vec<String> {
        self.inner.fit.coverage.missing.clone()
    }
    /// Indices (among the magnetometer samples) rejected as outliers.
    #[getter]
    fn outliers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<usize>> {
        PyArray1::from_slice(py, &self.inner.fit.outliers)
    }
    /// Whether the geometric refinement ran.
    #[getter]
    fn refined(&self) -> bool {
        self.inner.fit.refined
    }
    /// Condition number of the scaled parameter normal matrix at the solution.
    #[getter]
    fn condition_number(&self) -> f64 {
        self.inner.fit.condition
    }
    /// The models compared by kind='auto': (kind, rms_relative, bic) each.
    #[getter]
    fn candidates(&self) -> Vec<(String, f64, f64)> {
        self.inner
            .fit
            .candidates
            .iter()
            .map(|c| (c.kind.to_string(), c.rms_relative, c.bic))
            .collect()
    }
    /// Notes of the fit (limited coverage, many outliers).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.inner.fit.notes.clone()
    }
    /// The alignment to the accelerometer (align=True), else None: rotation (3, 3), angle_deg,
    /// dip_deg, residual_before, residual_after, samples.
    #[getter]
    fn alignment<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(a) = &self.inner.alignment else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("rotation", mat3(py, a.rotation.matrix())?)?;
        d.set_item("angle_deg", a.angle_rad().to_degrees())?;
        d.set_item("dip_deg", a.dip_rad.to_degrees())?;
        d.set_item("residual_before", a.residual_before)?;
        d.set_item("residual_after", a.residual_after)?;
        d.set_item("samples", a.samples_used)?;
        Ok(Some(d))
    }
    /// The calibrated field b_c = D (b − b_h) of raw N×3 samples.
    fn correct<'py>(
        &self,
        py: Python<'py>,
        mag: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = rows3("mag", &mag, None)?;
        let out: Vec<f64> = m
            .chunks_exact(3)
            .flat_map(|c| {
                let v = self.inner.correct(&Vector3::new(c[0], c[1], c[2]));
                [v.x, v.y, v.z]
            })
            .collect();
        n3(py, out)
    }
    /// Writes the calibration file (atomically), keeping the other sections of `base`, by
    /// default of the file already at `path` (as `orient calibrate mag -o FILE`); returns it.
    #[pyo3(signature = (path, base = None))]
    fn save(
        &self,
        py: Python<'_>,
        path: PathBuf,
        base: Option<PyRef<'_, Calibration>>,
    ) -> PyResult<Calibration> {
        save_file(py, path, base, |b| self.inner.cal_file(b))
    }
    /// The calibration (its magnetometer section; the other sections from `base`).
    #[pyo3(signature = (base = None))]
    fn to_calibration(&self, base: Option<PyRef<'_, Calibration>>) -> PyResult<Calibration> {
        Calibration::from_file(self.inner.cal_file(base_file(base)))
            .map_err(|e| bad(orient::error_text(&e)))
    }
}

/// The accelerometer and gyro calibration (see `orient.calibrate_imu`).
#[pyclass(module = "orient._orient", frozen, extends = Report, name = "ImuCalibration")]
pub struct ImuCalibration {
    inner: cal::ImuCalibration,
}

#[pymethods]
impl ImuCalibration {
    fn __repr__(&self) -> String {
        format!(
            "ImuCalibration(poses={}, gyro={}, joint={}, accel_rms_residual={:.3e})",
            self.inner.poses,
            if self.inner.gyro { "True" } else { "False" },
            if self.joint() { "True" } else { "False" },
            self.inner.accel_report().rms_residual
        )
    }
    /// Accelerometer sensitivity (3,), raw units per m/s².
    #[getter]
    fn accel_sensitivity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(
            py,
            &self.inner.accel().model.intrinsic.sensitivity().eval(None),
        )
    }
    /// Accelerometer bias (3,), raw units.
    #[getter]
    fn accel_bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec3(py, &self.inner.accel().bias)
    }
    /// Accelerometer misalignments (α_yz, α_zy, α_zx), degrees.
    #[getter]
    fn accel_misalignment_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(
            py,
            &self.inner.accel().misalignment_rad.map(f64::to_degrees),
        )
    }
    /// T K (3, 3): maps raw − bias to m/s².
    #[getter]
    fn accel_correction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat3(py, &self.inner.accel().correction)
    }
    /// Gyro sensitivity (3,), raw units per rad/s (None with gyro=False).
    #[getter]
    fn gyro_sensitivity<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .gyro_calibration()
            .map(|g| vec3(py, &g.model.intrinsic.sensitivity().eval(None)))
    }
    /// Gyro bias (3,), raw units (the joint fit's, else the mean of the initial rest).
    #[getter]
    fn gyro_bias<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner.stages {
            cal::ImuStages::Session(s) => Some(vec3(
                py,
                &s.joint.as_ref().map_or(s.gyro_bias_rest, |j| j.gyro_bias),
            )),
            cal::ImuStages::AccelOnly(_) => None,
        }
    }
    /// Gyro misalignment M_g (3, 3) (None with gyro=False).
    #[getter]
    fn gyro_misalignment<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .gyro_calibration()
            .map(|g| mat3(py, g.model.intrinsic.misalignment()))
            .transpose()
    }
    /// C (3, 3): maps raw − bias to rad/s in the accelerometer axes (None with gyro=False).
    #[getter]
    fn gyro_correction<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .gyro_calibration()
            .map(|g| mat3(py, &g.correction))
            .transpose()
    }
    /// The gyro's g-sensitivity C_ag (3, 3), raw gyro units per m/s² (zero unless the joint
    /// fit estimated it; None with gyro=False).
    #[getter]
    fn g_sensitivity<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.inner
            .gyro_calibration()
            .map(|g| mat3(py, &g.model.g_sensitivity))
            .transpose()
    }
    /// Static poses used.
    #[getter]
    fn poses(&self) -> usize {
        self.inner.poses
    }
    /// The static poses (K, 2): first sample and one past the last.
    #[getter]
    fn intervals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<usize>>> {
        let iv = self.inner.intervals();
        let v: Vec<usize> = iv.iter().flat_map(|i| [i.start, i.end]).collect();
        PyArray1::from_vec(py, v).reshape([iv.len(), 2])
    }
    /// The static-detection threshold chosen, × the initial rest's variance.
    #[getter]
    fn threshold_multiple(&self) -> f64 {
        match &self.inner.stages {
            cal::ImuStages::AccelOnly(r) => r.threshold_multiple,
            cal::ImuStages::Session(s) => s.detection.threshold_multiple,
        }
    }
    /// Whether the joint maximum-likelihood refinement ran (its results are the final ones).
    #[getter]
    fn joint(&self) -> bool {
        matches!(&self.inner.stages, cal::ImuStages::Session(s) if s.joint.is_some())
    }
    /// χ²/dof of the joint fit (≈ 1 when the noise model fits), else None.
    #[getter]
    fn chi2_per_dof(&self) -> Option<f64> {
        match &self.inner.stages {
            cal::ImuStages::Session(s) => s.joint.as_ref().map(|j| j.chi2_per_dof),
            cal::ImuStages::AccelOnly(_) => None,
        }
    }
    /// Accelerometer residual per pose (|a| − g, or the 3-D residual of the joint fit), m/s².
    #[getter]
    fn accel_residuals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let r = self.inner.accel_report();
        PyArray1::from_iter(py, r.per_pose.iter().map(|p| p.residual))
    }
    /// RMS of the accelerometer residuals, m/s².
    #[getter]
    fn accel_rms_residual(&self) -> f64 {
        self.inner.accel_report().rms_residual
    }
    /// Condition number of the accelerometer fit.
    #[getter]
    fn accel_condition_number(&self) -> f64 {
        self.inner.accel_report().condition_number
    }
    /// Gyro residual per rotation, degrees (None with gyro=False).
    #[getter]
    fn gyro_residuals_deg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .gyro_calibration()
            .map(|g| PyArray1::from_iter(py, g.report.per_pose.iter().map(|p| p.residual)))
    }
    /// RMS of the gyro residuals, degrees (None with gyro=False).
    #[getter]
    fn gyro_rms_residual_deg(&self) -> Option<f64> {
        self.inner.gyro_calibration().map(|g| g.report.rms_residual)
    }
    /// The accelerometer parameters with their dilution of precision and identifiability.
    #[getter]
    fn accel_parameters<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        parameters(py, self.inner.accel_report())
    }
    /// The gyro parameters (empty with gyro=False).
    #[getter]
    fn gyro_parameters<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        match self.inner.gyro_calibration() {
            Some(g) => parameters(py, &g.report),
            None => Ok(Vec::new()),
        }
    }
    /// Warnings of the fits (poorly conditioned geometry, parameters held fixed, a failed
    /// joint refinement).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        let mut w = self.inner.accel_report().warnings.clone();
        if let Some(g) = self.inner.gyro_calibration() {
            w.extend(g.report.warnings.iter().cloned());
        }
        if let cal::ImuStages::Session(s) = &self.inner.stages
            && let Some(e) = &s.joint_error
        {
            w.push(format!(
                "joint refinement failed, Tedaldi's results are kept: {e}"
            ));
        }
        w
    }
    /// The raw units of the recording: {'acc': …, 'gyr': …}.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("acc", self.inner.units.acc.to_string())?;
        d.set_item("gyr", self.inner.units.gyr.to_string())?;
        Ok(d)
    }
    /// Writes the calibration file (atomically), keeping the other sections of `base`, by
    /// default of the file already at `path` (as `orient calibrate imu -o FILE`); returns it.
    #[pyo3(signature = (path, base = None))]
    fn save(
        &self,
        py: Python<'_>,
        path: PathBuf,
        base: Option<PyRef<'_, Calibration>>,
    ) -> PyResult<Calibration> {
        save_file(py, path, base, |b| self.inner.cal_file(b))
    }
    /// The calibration (its accelerometer and gyroscope sections; the other sections from
    /// `base`).
    #[pyo3(signature = (base = None))]
    fn to_calibration(&self, base: Option<PyRef<'_, Calibration>>) -> PyResult<Calibration> {
        Calibration::from_file(self.inner.cal_file(base_file(base)))
            .map_err(|e| bad(orient::error_text(&e)))
    }
}

/// One sensor's Allan deviation (see `orient.AllanResult`).
#[pyclass(module = "orient._orient", frozen, name = "AllanSensor")]
pub struct AllanSensor {
    inner: cal::AllanSensor,
    gyro: bool,
}

impl AllanSensor {
    fn per_axis<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&cal::AllanAxis) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.inner.axes.iter().map(f))
    }
}

#[pymethods]
impl AllanSensor {
    fn __repr__(&self) -> String {
        format!(
            "AllanSensor({:?}, unit={:?}, noise_density={})",
            self.sensor(),
            self.inner.unit,
            self.inner
                .mean_white_noise()
                .map_or("None".into(), |v| format!("{v:.4e}"))
        )
    }
    /// 'gyro' or 'accel'.
    #[getter]
    fn sensor(&self) -> &str {
        if self.gyro { "gyro" } else { "accel" }
    }
    /// The unit of the samples: 'rad/s', 'm/s²', or the raw unit ('counts').
    #[getter]
    fn unit(&self) -> String {
        self.inner.unit.clone()
    }
    /// Whether the unit is physical (the terms then convert to °/h, µg, …).
    #[getter]
    fn physical(&self) -> bool {
        self.inner.physical
    }
    /// The averaging times τ (T,), s.
    #[getter]
    fn tau_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.inner.axes[0].points.iter().map(|p| p.tau_s))
    }
    /// The overlapping Allan deviation (T, 3) of the axes x, y, z, in `unit`.
    #[getter]
    fn adev<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = self.inner.axes[0].points.len();
        let v: Vec<f64> = (0..t)
            .flat_map(|i| self.inner.axes.iter().map(move |a| a.points[i].adev))
            .collect();
        PyArray1::from_vec(py, v).reshape([t, 3])
    }
    /// Cluster differences averaged at each τ (T,).
    #[getter]
    fn clusters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<usize>> {
        PyArray1::from_iter(py, self.inner.axes[0].points.iter().map(|p| p.clusters))
    }
    /// White noise (angle / velocity random walk) per axis (3,), unit/√Hz; NaN where the
    /// curve shows no −1/2 slope.
    #[getter]
    fn white_noise<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_axis(py, |a| a.noise.white.map_or(f64::NAN, |f| f.coefficient))
    }
    /// Bias instability per axis (3,), unit (the curve minimum / 0.664).
    #[getter]
    fn bias_instability<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_axis(py, |a| a.noise.bias_instability.value)
    }
    /// τ of the bias-instability minimum per axis (3,), s.
    #[getter]
    fn bias_instability_tau_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_axis(py, |a| a.noise.bias_instability.tau_s)
    }
    /// Whether each axis' bias instability is only an upper bound (the curve still falls at
    /// the longest τ: the log is too short).
    #[getter]
    fn bias_instability_upper_bound(&self) -> Vec<bool> {
        self.inner
            .axes
            .iter()
            .map(|a| a.noise.bias_instability.upper_bound)
            .collect()
    }
    /// Rate (acceleration) random walk per axis (3,), unit/√s; NaN where the curve shows no
    /// +1/2 slope (a log of minutes rather than hours).
    #[getter]
    fn random_walk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_axis(py, |a| {
            a.noise.rate_random_walk.map_or(f64::NAN, |f| f.coefficient)
        })
    }
    /// The mean white noise of the axes, unit/√Hz (None when no axis has one).
    #[getter]
    fn noise_density(&self) -> Option<f64> {
        self.inner.mean_white_noise()
    }
    /// The terms in the units of data sheets (physical units only, else None): gyro
    /// arw_deg_sqrt_h, bias_instability_deg_h, rrw_deg_h_sqrt_h; accelerometer
    /// vrw_ug_sqrt_hz, vrw_m_s_sqrt_h, bias_instability_ug, random_walk_m_s3_sqrt_hz; (3,)
    /// each, NaN where not identified.
    #[getter]
    fn terms<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if !self.inner.physical {
            return Ok(None);
        }
        let d = PyDict::new(py);
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        if self.gyro {
            d.set_item(
                "arw_deg_sqrt_h",
                self.per_axis(py, |a| nan(a.noise.gyro().arw_deg_sqrt_h)),
            )?;
            d.set_item(
                "bias_instability_deg_h",
                self.per_axis(py, |a| a.noise.gyro().bias_instability_deg_h),
            )?;
            d.set_item(
                "rrw_deg_h_sqrt_h",
                self.per_axis(py, |a| nan(a.noise.gyro().rrw_deg_h_sqrt_h)),
            )?;
        } else {
            d.set_item(
                "vrw_ug_sqrt_hz",
                self.per_axis(py, |a| nan(a.noise.accel().vrw_ug_sqrt_hz)),
            )?;
            d.set_item(
                "vrw_m_s_sqrt_h",
                self.per_axis(py, |a| nan(a.noise.accel().vrw_m_s_sqrt_h)),
            )?;
            d.set_item(
                "bias_instability_ug",
                self.per_axis(py, |a| a.noise.accel().bias_instability_ug),
            )?;
            d.set_item(
                "random_walk_m_s3_sqrt_hz",
                self.per_axis(py, |a| nan(a.noise.accel().arw_m_s3_sqrt_hz)),
            )?;
        }
        Ok(Some(d))
    }
}

/// The Allan analysis (see `orient.allan`).
#[pyclass(module = "orient._orient", frozen, extends = Report, name = "AllanResult")]
pub struct AllanResult {
    inner: cal::AllanResult,
    gyro: Option<Py<AllanSensor>>,
    accel: Option<Py<AllanSensor>>,
}

#[pymethods]
impl AllanResult {
    fn __repr__(&self) -> String {
        format!(
            "AllanResult(samples={}, rate_hz={:.2}, gyro={}, accel={})",
            self.inner.samples,
            self.inner.rate_hz,
            if self.gyro.is_some() { "…" } else { "None" },
            if self.accel.is_some() { "…" } else { "None" }
        )
    }
    /// The gyro's curves and terms (None when not analysed).
    #[getter]
    fn gyro(&self, py: Python<'_>) -> Option<Py<AllanSensor>> {
        self.gyro.as_ref().map(|g| g.clone_ref(py))
    }
    /// The accelerometer's (None when not analysed).
    #[getter]
    fn accel(&self, py: Python<'_>) -> Option<Py<AllanSensor>> {
        self.accel.as_ref().map(|g| g.clone_ref(py))
    }
    /// Sampling rate, Hz.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.inner.rate_hz
    }
    /// Samples analysed.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples
    }
    /// Duration, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s
    }
    /// When the sensor moved or tilted (analysed anyway with allow_motion=True), s; else None.
    #[getter]
    fn moved_at_s(&self) -> Option<f64> {
        self.inner.moved_at_s
    }
    /// The gyro noise density for the EKF, °/s/√Hz (the setting gyro_noise_dps_rt_hz), when
    /// the gyro was analysed in physical units.
    #[getter]
    fn gyro_noise_dps_rt_hz(&self) -> Option<f64> {
        self.inner.gyro_noise_dps_rt_hz()
    }
    /// The noise densities and random walks as the file an estimator reads ('kalibr',
    /// 'openvins', 'vins', 'robot-localization'); needs both sensors in physical units.
    #[pyo3(signature = (format, topic = None))]
    fn export(&self, format: &str, topic: Option<&str>) -> PyResult<String> {
        self.inner
            .export(format, topic)
            .map_err(|e| CalibrationError::new_err(orient::error_text(&e)))
    }
}

fn mag_options(
    kind: &str,
    field_ut: Option<f64>,
    refine: bool,
    outliers: bool,
    align: bool,
) -> PyResult<MagOptions> {
    Ok(MagOptions {
        kind: cal::parse_fit_kind(kind)
            .map_err(|e| bad(e.to_string().replace("--kind", "kind")))?,
        field_ut,
        refine,
        outliers,
        align,
    })
}

/// `orient calibrate mag` on a log or on arrays (see `orient.calibrate_mag`).
#[pyfunction]
#[pyo3(signature = (path, mag, t_s, acc, gyr, units, columns, rate_hz, kind, field_ut, refine, outliers, align))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_mag<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    t_s: Option<PyReadonlyArray1<'py, f64>>,
    acc: Option<PyReadonlyArray2<'py, f64>>,
    gyr: Option<PyReadonlyArray2<'py, f64>>,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
    kind: &str,
    field_ut: Option<f64>,
    refine: bool,
    outliers: bool,
    align: bool,
) -> PyResult<Py<MagCalibration>> {
    let opts = mag_options(kind, field_ut, refine, outliers, align)?;
    let (inner, input_warnings) = match (path, mag) {
        (Some(p), _) => {
            let spec = spec(units, columns, rate_hz);
            calibrate(py, || {
                let rec = cal::MagRecording::read(&p, &spec, align, &mut || {})?;
                Ok((cal::calibrate_mag(&rec, &opts)?, rec.warnings))
            })?
        }
        (None, Some(mag)) => {
            let m = rows3("mag", &mag, None)?;
            let n = m.len() / 3;
            let t = t_s.as_ref().map(|t| vec1("t_s", t, n)).transpose()?;
            let a = acc.as_ref().map(|a| rows3("acc", a, Some(n))).transpose()?;
            let g = gyr.as_ref().map(|g| rows3("gyr", g, Some(n))).transpose()?;
            let u = units_of(units.as_deref())?;
            if align && a.is_none() {
                return Err(bad("align=True needs acc (the accelerometer rows)"));
            }
            calibrate(py, || {
                let acc = a.as_deref().map(vectors);
                let gyr = g.as_deref().map(vectors);
                let acc = acc.map(|a| a.iter().map(|v| v * u.acc.to_si()).collect::<Vec<_>>());
                let gyr = gyr.map(|g| g.iter().map(|v| v * u.gyr.to_si()).collect::<Vec<_>>());
                let rec = cal::MagRecording::from_arrays(
                    "the arrays",
                    &vectors(&m),
                    u.mag,
                    t.as_deref(),
                    acc.as_deref(),
                    gyr.as_deref(),
                )?;
                Ok((cal::calibrate_mag(&rec, &opts)?, rec.warnings))
            })?
        }
        (None, None) => return Err(bad("give a log path or the mag rows")),
    };
    let mut inner = inner;
    let lines = std::mem::take(&mut inner.report);
    with_report(py, lines, input_warnings, MagCalibration { inner })
}

/// The recording of a log or of arrays, for imu and allan.
#[allow(clippy::too_many_arguments)]
fn recording<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    acc: Option<PyReadonlyArray2<'py, f64>>,
    gyr: Option<PyReadonlyArray2<'py, f64>>,
    t_s: Option<PyReadonlyArray1<'py, f64>>,
    temp_c: Option<PyReadonlyArray1<'py, f64>>,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
    needs: cal::Needs,
    cal_model: Option<&Calibration>,
) -> PyResult<cal::Recording> {
    let file = cal_model.map(|c| c.file.clone());
    match path {
        Some(p) => {
            let spec = spec(units, columns, rate_hz);
            calibrate(py, || match &file {
                Some(f) => cal::Recording::read_calibrated(&p, &spec, needs, f, &mut || {}),
                None => cal::Recording::read(&p, &spec, needs, &mut || {}),
            })
        }
        None => {
            let first = acc.as_ref().or(gyr.as_ref());
            let Some(first) = first else {
                return Err(bad("give a log path or the acc / gyr rows"));
            };
            let n = rows3("acc or gyr", first, None)?.len() / 3;
            let a = acc.as_ref().map(|a| rows3("acc", a, Some(n))).transpose()?;
            let g = gyr.as_ref().map(|g| rows3("gyr", g, Some(n))).transpose()?;
            let t = t_s.as_ref().map(|t| vec1("t_s", t, n)).transpose()?;
            let tc = temp_c.as_ref().map(|t| vec1("temp_c", t, n)).transpose()?;
            let u = units_of(units.as_deref())?;
            calibrate(py, || {
                let mut rec = cal::Recording::from_arrays(
                    "the arrays",
                    t.as_deref(),
                    rate_hz,
                    a.as_deref().map(vectors).as_deref(),
                    g.as_deref().map(vectors).as_deref(),
                    tc.as_deref(),
                    u,
                    needs,
                )?;
                if let Some(m) = cal_model.map(|c| c.model) {
                    rec.apply(&m);
                }
                Ok(rec)
            })
        }
    }
}

/// `orient calibrate imu` on a log or on arrays (see `orient.calibrate_imu`).
#[pyfunction]
#[pyo3(signature = (path, acc, gyr, t_s, units, columns, rate_hz, init_rest, window, min_pose, gravity, gyro, joint, g_sensitivity, refine_edges, gyro_nominal))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate_imu<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    acc: Option<PyReadonlyArray2<'py, f64>>,
    gyr: Option<PyReadonlyArray2<'py, f64>>,
    t_s: Option<PyReadonlyArray1<'py, f64>>,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
    init_rest: f64,
    window: f64,
    min_pose: f64,
    gravity: f64,
    gyro: bool,
    joint: bool,
    g_sensitivity: bool,
    refine_edges: bool,
    gyro_nominal: Option<f64>,
) -> PyResult<Py<ImuCalibration>> {
    let needs = cal::Needs {
        acc: true,
        gyr: gyro,
        temp: false,
    };
    let rec = recording(
        py, path, acc, gyr, t_s, None, units, columns, rate_hz, needs, None,
    )?;
    let opts = ImuOptions {
        statics: StaticOptions {
            init_rest_s: init_rest,
            window_s: window,
            min_pose_s: min_pose,
        },
        gravity_m_s2: gravity,
        gyro,
        joint,
        g_sensitivity,
        refine_edges,
        gyro_nominal,
    };
    let mut inner = calibrate(py, || cal::calibrate_imu(&rec, &opts))?;
    let lines = std::mem::take(&mut inner.report);
    with_report(py, lines, rec.warnings, ImuCalibration { inner })
}

/// `orient calibrate allan` on a log or on arrays (see `orient.allan`).
#[pyfunction]
#[pyo3(signature = (path, acc, gyr, t_s, units, columns, rate_hz, cal, gyro, accel, points_per_decade, allow_motion))]
#[allow(clippy::too_many_arguments)]
pub fn allan<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    acc: Option<PyReadonlyArray2<'py, f64>>,
    gyr: Option<PyReadonlyArray2<'py, f64>>,
    t_s: Option<PyReadonlyArray1<'py, f64>>,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
    cal: Option<PyRef<'py, Calibration>>,
    gyro: bool,
    accel: bool,
    points_per_decade: usize,
    allow_motion: bool,
) -> PyResult<Py<AllanResult>> {
    let needs = cal::Needs {
        acc: accel,
        gyr: gyro,
        temp: false,
    };
    let rec = recording(
        py,
        path,
        acc,
        gyr,
        t_s,
        None,
        units,
        columns,
        rate_hz,
        needs,
        cal.as_deref(),
    )?;
    let opts = AllanOptions {
        gyro,
        accel,
        points_per_decade,
        allow_motion,
    };
    let mut inner = calibrate(py, || cal::allan(&rec, &opts))?;
    let lines = std::mem::take(&mut inner.report);
    let sensor = |s: &Option<cal::AllanSensor>, gyro: bool| {
        s.clone()
            .map(|inner| Py::new(py, AllanSensor { inner, gyro }))
            .transpose()
    };
    let result = AllanResult {
        gyro: sensor(&inner.gyro, true)?,
        accel: sensor(&inner.accel, false)?,
        inner,
    };
    with_report(py, lines, rec.warnings, result)
}

/// Adds the classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CalibrationError", m.py().get_type::<CalibrationError>())?;
    m.add_class::<Report>()?;
    m.add_class::<MagCalibration>()?;
    m.add_class::<ImuCalibration>()?;
    m.add_class::<AllanSensor>()?;
    m.add_class::<AllanResult>()?;
    m.add_function(wrap_pyfunction!(calibrate_mag, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate_imu, m)?)?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    Ok(())
}
