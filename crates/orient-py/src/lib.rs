//! The Python extension `orient._orient`: the [`orient`] facade on numpy arrays. The public
//! Python API (argument checks, result classes, docstrings) is `python/orient/__init__.py`;
//! this module does the work, with the GIL released, and turns every error into a Python
//! exception (a panic included: it never crosses into the interpreter).

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use orient::orient_core::attitude::quat_to_wxyz;
use orient::orient_io::log::LogError;
use orient::sink::{FLAG_NAMES, flag_values};
use orient::{
    CalFile, EarthFrame, Estimate, Euler, FuseOptions, Fuser, ImuModel, ImuSample, InputSpec,
    LogFuse, OrientationFilter, Vector3,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::borrow::Cow;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

mod calib;

pyo3::create_exception!(
    _orient,
    OrientError,
    PyValueError,
    "An error of orient: bad input data, a log or calibration file that cannot be read (with \
     `file`, `line` and `column` where they are known)."
);

/// Runs `f` without the GIL, a panic turned into an error.
fn work<T: Send>(py: Python<'_>, f: impl FnOnce() -> anyhow::Result<T> + Send) -> PyResult<T> {
    let r = py.detach(|| match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(anyhow::anyhow!("internal error (please report it): {what}"))
        }
    });
    r.map_err(|e| to_py(py, &e))
}

/// The file, line and column a log error names.
fn log_place(e: &LogError) -> (Option<PathBuf>, Option<u64>, Option<String>) {
    use LogError::*;
    let col = match e {
        NotUtf8 { column, .. }
        | MissingColumn { column, .. }
        | DuplicateColumn { column, .. }
        | EmptyField { column, .. }
        | NonNumeric { column, .. }
        | NotFinite { column, .. }
        | NonIncreasingTime { column, .. }
        | BadFlag { column, .. }
        | BadQuaternion { column, .. } => Some(column.clone()),
        _ => None,
    };
    let path = match e {
        Io { path, .. }
        | Csv { path, .. }
        | LineTooLong { path, .. }
        | NotUtf8 { path, .. }
        | Empty { path }
        | MissingColumn { path, .. }
        | DuplicateColumn { path, .. }
        | InconsistentUnits { path, .. }
        | NoTime { path, .. }
        | FieldCount { path, .. }
        | EmptyField { path, .. }
        | NonNumeric { path, .. }
        | NotFinite { path, .. }
        | NonIncreasingTime { path, .. }
        | BadFlag { path, .. }
        | BadQuaternion { path, .. }
        | BadOption { path, .. }
        | BadRow { path, .. } => Some(path.clone()),
        _ => None,
    };
    (path, e.line(), col)
}

/// An [`OrientError`] with `file`, `line`, `column` (None where unknown).
fn to_py(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    let err = OrientError::new_err(orient::error_text(e));
    let (file, line, column) = e
        .chain()
        .find_map(|c| c.downcast_ref::<LogError>())
        .map(log_place)
        .unwrap_or_default();
    let v = err.value(py);
    let file = file.map(|p| p.display().to_string());
    let _ = v.setattr("file", file);
    let _ = v.setattr("line", line);
    let _ = v.setattr("column", column);
    err
}

fn bad(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

fn parse_frame(s: &str) -> PyResult<EarthFrame> {
    EarthFrame::parse(s).ok_or_else(|| bad(format!("unknown frame `{s}` (ned, enu, nwu)")))
}

/// An N×3 float64 array as a row-major slice (borrowed when contiguous).
fn rows3<'a>(
    name: &str,
    a: &'a PyReadonlyArray2<'_, f64>,
    n: Option<usize>,
) -> PyResult<Cow<'a, [f64]>> {
    let shape = a.shape();
    if shape[1] != 3 || n.is_some_and(|n| shape[0] != n) {
        return Err(bad(format!(
            "{name} must be an N×3 array{}, got shape ({}, {})",
            n.map_or(String::new(), |n| format!(" with N = {n}")),
            shape[0],
            shape[1]
        )));
    }
    Ok(match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    })
}

fn vec1<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>, n: usize) -> PyResult<Cow<'a, [f64]>> {
    if a.len() != n {
        return Err(bad(format!(
            "{name} must have N = {n} values, got {}",
            a.len()
        )));
    }
    Ok(match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    })
}

fn v3(s: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(s[3 * i], s[3 * i + 1], s[3 * i + 2])
}

/// The time stamps: `t_s`, or `t0 + i / rate_hz`.
fn times(
    n: usize,
    t_s: Option<&[f64]>,
    rate_hz: Option<f64>,
    t0: f64,
) -> Result<Cow<'_, [f64]>, String> {
    match (t_s, rate_hz) {
        (Some(_), Some(_)) => {
            Err("give t_s or rate_hz, not both (the time stamps give the rate)".into())
        }
        (None, None) => Err("give t_s (time stamps, s) or rate_hz (the sampling rate)".into()),
        (None, Some(r)) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!("rate_hz must be a positive number of Hz, not {r}"));
            }
            Ok(Cow::Owned((0..n).map(|i| t0 + i as f64 / r).collect()))
        }
        (Some(t), None) => {
            for i in 0..n {
                if !t[i].is_finite() {
                    return Err(format!("t_s[{i}] is {}: time stamps must be finite", t[i]));
                }
                if i > 0 && t[i] <= t[i - 1] {
                    return Err(format!(
                        "t_s[{i}] = {} does not increase (t_s[{}] = {}): time stamps must increase strictly",
                        t[i],
                        i - 1,
                        t[i - 1]
                    ));
                }
            }
            Ok(Cow::Borrowed(t))
        }
    }
}

/// The rows of N×3 arrays (and their times and temperatures) as samples, their gyro and
/// accelerometer rows checked finite once for all ([`Rows::new`]).
#[derive(Clone, Copy)]
struct Rows<'a> {
    t: &'a [f64],
    gyr: &'a [f64],
    acc: &'a [f64],
    mag: Option<&'a [f64]>,
    temp: Option<&'a [f64]>,
}

/// Whether every value is finite: a branch-free pass of 64-bit integer and, add and or that
/// the compiler vectorises with SSE2 alone. A value is not finite when its exponent bits are
/// all ones (IEEE 754), that is when adding one to the exponent field carries into the sign.
fn all_finite(v: &[f64]) -> bool {
    const EXP: u64 = 0x7ff << 52;
    let carry = v
        .iter()
        .fold(0u64, |acc, x| acc | ((x.to_bits() & EXP) + (1 << 52)));
    carry >> 63 == 0
}

impl<'a> Rows<'a> {
    /// The rows, refused when a gyro or accelerometer value is not finite (naming it: only
    /// magnetometer rows may be NaN, rows without a magnetometer sample).
    fn new(
        t: &'a [f64],
        gyr: &'a [f64],
        acc: &'a [f64],
        mag: Option<&'a [f64]>,
        temp: Option<&'a [f64]>,
    ) -> Result<Self, String> {
        for (name, a) in [("gyr", gyr), ("acc", acc)] {
            if !all_finite(a) {
                let i = a.iter().position(|x| !x.is_finite()).unwrap_or(0);
                return Err(format!(
                    "{name}[{}] ({}) is {}: gyro and accelerometer rows must be finite (only mag \
                     rows may be NaN: no magnetometer sample on that row)",
                    i / 3,
                    ["x", "y", "z"][i % 3],
                    a[i]
                ));
            }
        }
        Ok(Self {
            t,
            gyr,
            acc,
            mag,
            temp,
        })
    }

    /// Sample `i`; a magnetometer row with a NaN (or any non-finite value) is a row without a
    /// magnetometer sample.
    #[inline]
    fn sample(&self, i: usize) -> ImuSample<f64> {
        let mut s = ImuSample::new(self.t[i], v3(self.gyr, i), v3(self.acc, i));
        if let Some(m) = self.mag {
            let m = v3(m, i);
            if m.iter().all(|x| x.is_finite()) {
                s.mag = Some(m);
            }
        }
        if let Some(tc) = self.temp {
            s.temp_c = tc[i].is_finite().then_some(tc[i]);
        }
        s
    }
}

/// The samples of the arrays, checked (see [`Rows::new`]).
fn samples(
    t: &[f64],
    gyr: &[f64],
    acc: &[f64],
    mag: Option<&[f64]>,
    temp: Option<&[f64]>,
) -> Result<Vec<ImuSample<f64>>, String> {
    let rows = Rows::new(t, gyr, acc, mag, temp)?;
    Ok((0..t.len()).map(|i| rows.sample(i)).collect())
}

/// The float columns of a run of estimates and their widths, in the order of their blocks
/// (the Euler angles are not among them: `FuseResult.euler_deg` computes them from the
/// quaternions with [`euler_deg`] when it is first read).
const FLOAT_COLUMNS: [(&str, usize); 6] = [
    ("t_s", 1),
    ("quat", 4),
    ("sigma_deg", 3),
    ("gyro_bias", 3),
    ("lin_acc", 3),
    ("lin_acc_earth", 3),
];
/// Floats per row over all float columns.
const FLOATS: usize = 17;
/// Where each float column's block starts, in rows of capacity.
const BLOCK: [usize; 6] = [0, 1, 5, 8, 11, 14];

/// The columns of a run of estimates, in the units of `orient fuse`'s output columns, in one
/// allocation: a block per column of `cap` rows (`FLOAT_COLUMNS`), and one per flag, each
/// element written once (no zeroing first). Measured on BROAD trial 06 (callgrind and perf
/// on the Python process): a dozen separate growing columns and a copy of the input samples
/// spent about a fifth of `orient.fuse` in the kernel's page faults; two buffers, with the
/// samples made row by row, spend under 2 %.
struct Columns {
    rows: usize,
    cap: usize,
    f: Vec<std::mem::MaybeUninit<f64>>,
    flags: Vec<std::mem::MaybeUninit<bool>>,
}

impl Default for Columns {
    fn default() -> Self {
        Self::with_capacity(1024)
    }
}

/// `n` uninitialised elements.
fn uninit<T>(n: usize) -> Vec<std::mem::MaybeUninit<T>> {
    let mut v = Vec::with_capacity(n);
    v.resize_with(n, std::mem::MaybeUninit::uninit);
    v
}

/// The vector of elements that are all initialised.
///
/// # Safety
/// Every element of `v` must have been written.
unsafe fn assume_init<T>(v: Vec<std::mem::MaybeUninit<T>>) -> Vec<T> {
    let mut v = std::mem::ManuallyDrop::new(v);
    // SAFETY: `MaybeUninit<T>` has the layout of `T`, the elements are initialised (the
    // caller's promise), and the allocation is handed over whole.
    unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast::<T>(), v.len(), v.capacity()) }
}

impl Columns {
    fn with_capacity(n: usize) -> Self {
        let cap = n.max(1);
        Self {
            rows: 0,
            cap,
            f: uninit(FLOATS * cap),
            flags: uninit(FLAG_NAMES.len() * cap),
        }
    }

    /// Twice the room, the blocks moved.
    #[cold]
    fn grow(&mut self) {
        let mut bigger = Self::with_capacity(2 * self.cap);
        for (k, (_, w)) in FLOAT_COLUMNS.iter().enumerate() {
            let (from, to) = (BLOCK[k] * self.cap, BLOCK[k] * bigger.cap);
            bigger.f[to..to + w * self.rows].copy_from_slice(&self.f[from..from + w * self.rows]);
        }
        for k in 0..FLAG_NAMES.len() {
            bigger.flags[k * bigger.cap..k * bigger.cap + self.rows]
                .copy_from_slice(&self.flags[k * self.cap..k * self.cap + self.rows]);
        }
        bigger.rows = self.rows;
        *self = bigger;
    }

    /// One estimate in the units of `orient fuse`'s output columns.
    #[inline]
    fn push(&mut self, t_s: f64, e: &Estimate<f64>) {
        if self.rows == self.cap {
            self.grow();
        }
        let (i, c) = (self.rows, self.cap);
        let deg = |v: Option<Vector3<f64>>| match v {
            Some(v) => [v.x.to_degrees(), v.y.to_degrees(), v.z.to_degrees()],
            None => [f64::NAN; 3],
        };
        let q = quat_to_wxyz(&e.q);
        let (s, b) = (deg(e.sigma_rpy), deg(e.gyro_bias));
        let (l, m) = (&e.lin_acc_body, &e.lin_acc_earth);
        let row: [(usize, [f64; 3]); 4] = [
            (BLOCK[2], s),
            (BLOCK[3], b),
            (BLOCK[4], [l.x, l.y, l.z]),
            (BLOCK[5], [m.x, m.y, m.z]),
        ];
        let flags = flag_values(e);
        let (f, fl) = (self.f.as_mut_ptr(), self.flags.as_mut_ptr());
        // SAFETY: `i < c` (the room was made above), and `f` holds `FLOATS` blocks of `c` rows:
        // the block of column k starts at `BLOCK[k] * c` and row i of a column of width w
        // ends at `BLOCK[k] * c + w * (i + 1) ≤ BLOCK[k] * c + w * c`, inside the block; `fl`
        // holds one block of `c` per flag. Every write stays inside the vectors.
        unsafe {
            (*f.add(i)).write(t_s);
            for (k, v) in q.into_iter().enumerate() {
                (*f.add(c + 4 * i + k)).write(v);
            }
            for (block, v) in row {
                for (k, x) in v.into_iter().enumerate() {
                    (*f.add(block * c + 3 * i + k)).write(x);
                }
            }
            for (k, v) in flags.into_iter().enumerate() {
                (*fl.add(k * c + i)).write(v);
            }
        }
        self.rows += 1;
    }

    /// The columns as numpy arrays: C-contiguous views of one buffer for the floats and one
    /// for the flags.
    fn into_dict(mut self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let (n, c) = (self.rows, self.cap);
        // The room no row used.
        for k in 0..FLOAT_COLUMNS.len() {
            let (start, w) = (BLOCK[k] * c, FLOAT_COLUMNS[k].1);
            let end = BLOCK.get(k + 1).map_or(FLOATS * c, |b| b * c);
            for x in &mut self.f[start + w * n..end] {
                x.write(0.0);
            }
        }
        for k in 0..FLAG_NAMES.len() {
            for x in &mut self.flags[k * c + n..(k + 1) * c] {
                x.write(false);
            }
        }
        // SAFETY: every element was written: the rows by `push`, the rest just above.
        let (f, flags) = unsafe { (assume_init(self.f), assume_init(self.flags)) };
        let d = PyDict::new(py);
        let all = PyArray1::from_vec(py, f);
        let slice = |start: usize, len: usize| {
            pyo3::types::PySlice::new(py, start as isize, (start + len) as isize, 1)
        };
        for (k, (name, w)) in FLOAT_COLUMNS.iter().enumerate() {
            let v = all.get_item(slice(BLOCK[k] * c, w * n))?;
            let v = if *w == 1 {
                v
            } else {
                v.call_method1("reshape", ((n, *w),))?
            };
            d.set_item(*name, v)?;
        }
        let all = PyArray1::from_vec(py, flags);
        let fl = PyDict::new(py);
        for (k, name) in FLAG_NAMES.iter().enumerate() {
            fl.set_item(name, all.get_item(slice(k * c, n))?)?;
        }
        d.set_item("flags", fl)?;
        Ok(d)
    }
}

/// Euler angles (yaw, pitch, roll) in degrees of N×4 quaternions (w, x, y, z), as `orient
/// fuse` writes them (see `orient.euler_deg`).
#[pyfunction]
fn euler_deg<'py>(
    py: Python<'py>,
    quat: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let q = rows4("quat", &quat)?;
    // Zeroed by the allocator (fresh pages), each row written once; unit rows (the fused
    // attitudes) taken as they are, so the angles are bit for bit those `orient fuse` writes,
    // other rows normalised first.
    let out = py.detach(|| {
        let mut out = vec![0.0; 3 * (q.len() / 4)];
        Euler::degrees_of_wxyz_rows(&q, &mut out);
        out
    });
    let n = out.len() / 3;
    PyArray1::from_vec(py, out).reshape([n, 3])
}

/// An N×4 float64 array as a row-major slice (borrowed when contiguous).
fn rows4<'a>(name: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<Cow<'a, [f64]>> {
    let shape = a.shape();
    if shape[1] != 4 {
        return Err(bad(format!(
            "{name} must be an N×4 array, got shape ({}, {})",
            shape[0], shape[1]
        )));
    }
    Ok(match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    })
}

impl orient::EstimateSink for Columns {
    fn write(
        &mut self,
        t_s: f64,
        e: &Estimate<f64>,
        _sample: &orient::orient_core::ImuSample<f64>,
    ) -> anyhow::Result<()> {
        self.push(t_s, e);
        Ok(())
    }

    fn finish(self: Box<Self>) -> anyhow::Result<()> {
        Ok(())
    }
}

/// `k=v` settings from a dict of physical values, with the names of `--set`.
fn settings_list(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<String>> {
    let mut out = Vec::new();
    if let Some(d) = settings {
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v = if let Ok(b) = v.extract::<bool>() {
                b.to_string()
            } else if let Ok(x) = v.extract::<f64>() {
                format!("{x:?}")
            } else {
                v.str()?.to_string()
            };
            out.push(format!("{k}={v}"));
        }
    }
    Ok(out)
}

fn report_dict<'py>(py: Python<'py>, r: &orient::FuseReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rows", r.score.rows)?;
    d.set_item("scored", r.score.scored)?;
    d.set_item("rmse_deg", r.score.rmse_deg().map(|v| v.to_vec()))?;
    d.set_item("mag_delay_s", r.mag_delay_s)?;
    d.set_item("gyro_scale", r.gyro_scale.map(|s| s.to_vec()))?;
    d.set_item("fixes", r.fixes)?;
    d.set_item("aid_frame", r.aid_frame.map(|f| f.to_string()))?;
    let w: Vec<&String> = r.gap_warnings.iter().chain(&r.unit_warnings).collect();
    d.set_item("warnings", PyList::new(py, w)?)?;
    Ok(d)
}

/// Fusion of arrays (see `orient.fuse`).
#[pyfunction]
#[pyo3(signature = (gyr, acc, mag, t_s, rate_hz, filter, frame, smooth, use_mag, cal, settings, temp_c))]
#[allow(clippy::too_many_arguments)]
fn fuse<'py>(
    py: Python<'py>,
    gyr: PyReadonlyArray2<'py, f64>,
    acc: PyReadonlyArray2<'py, f64>,
    mag: Option<PyReadonlyArray2<'py, f64>>,
    t_s: Option<PyReadonlyArray1<'py, f64>>,
    rate_hz: Option<f64>,
    filter: &str,
    frame: &str,
    smooth: bool,
    use_mag: bool,
    cal: Option<PyRef<'py, Calibration>>,
    settings: Option<&Bound<'py, PyDict>>,
    temp_c: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let g = rows3("gyr", &gyr, None)?;
    let n = g.len() / 3;
    let a = rows3("acc", &acc, Some(n))?;
    let m = mag.as_ref().map(|m| rows3("mag", m, Some(n))).transpose()?;
    let t = t_s.as_ref().map(|t| vec1("t_s", t, n)).transpose()?;
    let tc = temp_c.as_ref().map(|t| vec1("temp_c", t, n)).transpose()?;
    let opts = FuseOptions {
        filter: filter.into(),
        frame: parse_frame(frame)?,
        ref_frame: None,
        use_mag,
        aid: false,
        smooth,
        settings: settings_list(settings)?,
    };
    let model = cal.as_ref().map(|c| c.model);
    let cal_path = cal.as_ref().map(|c| c.file.path().to_path_buf());
    let (cols, report) = work(py, || {
        let t = times(n, t.as_deref(), rate_hz, 0.0).map_err(anyhow::Error::msg)?;
        let rows =
            Rows::new(&t, &g, &a, m.as_deref(), tc.as_deref()).map_err(anyhow::Error::msg)?;
        let mut fuser = Fuser::new(&opts)?;
        let mut out = Columns::with_capacity(n);
        for i in 0..n {
            let s = rows.sample(i);
            match (&model, &cal_path) {
                (Some(md), Some(p)) => {
                    let c = orient::input::correct_sample_checked(md, &s, &format!("row {i}"), p)?;
                    fuser.push(&c, None, None, None, &mut out)?
                }
                _ => fuser.push(&s, None, None, None, &mut out)?,
            }
        }
        let report = fuser.finish(&mut out, "the arrays")?;
        Ok((out, report))
    })?;
    let d = cols.into_dict(py)?;
    d.set_item("report", report_dict(py, &report)?)?;
    Ok(d)
}

/// `orient fuse` on a log file (see `orient.fuse_log`).
#[pyfunction]
#[pyo3(signature = (path, filter, frame, ref_frame, smooth, use_mag, aid, cal, settings, units, columns, rate_hz))]
#[allow(clippy::too_many_arguments)]
fn fuse_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    filter: &str,
    frame: &str,
    ref_frame: Option<&str>,
    smooth: bool,
    use_mag: bool,
    aid: bool,
    cal: Option<PathBuf>,
    settings: Option<&Bound<'py, PyDict>>,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = FuseOptions {
        filter: filter.into(),
        frame: parse_frame(frame)?,
        ref_frame: ref_frame.map(parse_frame).transpose()?,
        use_mag,
        aid,
        smooth,
        settings: settings_list(settings)?,
    };
    let spec = InputSpec {
        units,
        columns,
        rate: rate_hz,
        ..Default::default()
    };
    let (cols, report, notes) = work(py, || {
        let job = LogFuse::open(&path, &spec, cal.as_deref(), Fuser::new(&opts)?)?;
        let notes = job.notes().to_vec();
        let mut out = Columns::default();
        let report = job.run(&mut out, &mut || {})?;
        Ok((out, report, notes))
    })?;
    let d = cols.into_dict(py)?;
    let r = report_dict(py, &report)?;
    r.set_item("notes", notes)?;
    d.set_item("report", r)?;
    Ok(d)
}

/// A log read into arrays (see `orient.read_log`).
#[pyfunction]
#[pyo3(signature = (path, units, columns, rate_hz, cal))]
fn read_log<'py>(
    py: Python<'py>,
    path: PathBuf,
    units: Option<String>,
    columns: Option<String>,
    rate_hz: Option<f64>,
    cal: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = InputSpec {
        units,
        columns,
        rate: rate_hz,
        ..Default::default()
    };
    struct Read {
        header: Vec<String>,
        units: [String; 4],
        rate_hz: Option<f64>,
        t: Vec<f64>,
        gyr: Option<Vec<f64>>,
        acc: Option<Vec<f64>>,
        mag: Option<Vec<f64>>,
        temp: Option<Vec<f64>>,
        ref_q: Option<Vec<f64>>,
        movement: Option<Vec<f64>>,
        warnings: Vec<String>,
    }
    let r = work(py, || {
        // A magnetometer-only log (a calibration recording) is read too: its gyro and
        // accelerometer arrays are None.
        let (mut reader, model) = spec.open_sensors_optional(&path, cal.as_deref())?;
        let cols = reader.columns().clone();
        let u = reader.units();
        let cal_path = cal.clone().unwrap_or_default();
        let mut r = Read {
            header: reader.header().to_vec(),
            units: [
                u.time.to_string(),
                u.gyr.to_string(),
                u.acc.to_string(),
                u.mag.to_string(),
            ],
            rate_hz: None,
            t: Vec::new(),
            gyr: cols.gyr.as_ref().map(|_| Vec::new()),
            acc: cols.acc.as_ref().map(|_| Vec::new()),
            mag: cols.mag.as_ref().map(|_| Vec::new()),
            temp: cols.temp.as_ref().map(|_| Vec::new()),
            ref_q: cols.ref_q.as_ref().map(|_| Vec::new()),
            movement: cols.movement.as_ref().map(|_| Vec::new()),
            warnings: Vec::new(),
        };
        for rec in reader.by_ref() {
            let rec = rec?;
            let s = match &model {
                Some(m) => orient::input::correct_checked(m, &rec, &path, &cal_path)?,
                None => rec.sample,
            };
            r.t.push(s.t_s);
            if let Some(v) = r.gyr.as_mut() {
                v.extend(s.gyr.iter());
            }
            if let Some(v) = r.acc.as_mut() {
                v.extend(s.acc.iter());
            }
            if let Some(v) = r.mag.as_mut() {
                v.extend(s.mag.map_or([f64::NAN; 3], |m| [m.x, m.y, m.z]));
            }
            if let Some(v) = r.temp.as_mut() {
                v.push(s.temp_c.unwrap_or(f64::NAN));
            }
            if let Some(v) = r.ref_q.as_mut() {
                v.extend(rec.ref_q.map_or([f64::NAN; 4], |q| {
                    let q = q.quaternion();
                    [q.w, q.i, q.j, q.k]
                }));
            }
            if let Some(v) = r.movement.as_mut() {
                v.push(rec.movement.map_or(f64::NAN, |b| b as u8 as f64));
            }
        }
        r.rate_hz = reader.rate_hz();
        r.warnings = orient::input::gap_warnings(&reader);
        Ok(r)
    })?;
    let n = r.t.len();
    let d = PyDict::new(py);
    let arr = |v: Vec<f64>, w: usize| PyArray1::from_vec(py, v).reshape([n, w]);
    d.set_item("t_s", PyArray1::from_vec(py, r.t))?;
    d.set_item("gyr", r.gyr.map(|v| arr(v, 3)).transpose()?)?;
    d.set_item("acc", r.acc.map(|v| arr(v, 3)).transpose()?)?;
    d.set_item("mag", r.mag.map(|v| arr(v, 3)).transpose()?)?;
    d.set_item("temp_c", r.temp.map(|v| PyArray1::from_vec(py, v)))?;
    d.set_item("ref_quat", r.ref_q.map(|v| arr(v, 4)).transpose()?)?;
    d.set_item("movement", r.movement.map(|v| PyArray1::from_vec(py, v)))?;
    d.set_item("header", r.header)?;
    let units = PyDict::new(py);
    for (k, v) in ["t", "gyr", "acc", "mag"].iter().zip(r.units) {
        units.set_item(k, v)?;
    }
    d.set_item("units", units)?;
    d.set_item("rate_hz", r.rate_hz)?;
    d.set_item("warnings", r.warnings)?;
    Ok(d)
}

/// A calibration file (see `orient.Calibration`).
#[pyclass(module = "orient._orient", frozen)]
struct Calibration {
    file: CalFile,
    model: ImuModel<f64>,
}

impl Calibration {
    fn from_file(file: CalFile) -> anyhow::Result<Self> {
        let model = file.to_model()?;
        Ok(Self { file, model })
    }
}

#[pymethods]
impl Calibration {
    /// Reads a calibration file (TOML).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        work(py, || Self::from_file(CalFile::load(&path)?))
    }

    /// Parses the text of a calibration file.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(py: Python<'_>, text: String, name: &str) -> PyResult<Self> {
        work(py, || Self::from_file(CalFile::from_toml_str(&text, name)?))
    }

    /// The text of the calibration file.
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        work(py, || Ok(self.file.to_toml_string()?))
    }

    /// Writes the calibration file (atomically).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        work(py, || Ok(self.file.save(&path)?))
    }

    /// The file it was read from ('' for one parsed from text).
    #[getter]
    fn path(&self) -> String {
        self.file.path().display().to_string()
    }

    /// The raw units the calibration expects of each sensor (None where it does not say).
    #[getter]
    fn raw_units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let u = self.file.raw_units();
        let d = PyDict::new(py);
        d.set_item("gyr", u.gyr.map(|x| x.to_string()))?;
        d.set_item("acc", u.acc.map(|x| x.to_string()))?;
        d.set_item("mag", u.mag.map(|x| x.to_string()))?;
        Ok(d)
    }

    /// Corrects raw rows (see `orient.Calibration.apply`).
    #[pyo3(signature = (gyr, acc, mag = None, temp_c = None))]
    #[allow(clippy::type_complexity)]
    fn apply<'py>(
        &self,
        py: Python<'py>,
        gyr: PyReadonlyArray2<'py, f64>,
        acc: PyReadonlyArray2<'py, f64>,
        mag: Option<PyReadonlyArray2<'py, f64>>,
        temp_c: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Option<Bound<'py, PyArray2<f64>>>,
    )> {
        let g = rows3("gyr", &gyr, None)?;
        let n = g.len() / 3;
        let a = rows3("acc", &acc, Some(n))?;
        let m = mag.as_ref().map(|m| rows3("mag", m, Some(n))).transpose()?;
        let tc = temp_c.as_ref().map(|t| vec1("temp_c", t, n)).transpose()?;
        let path = self.file.path().to_path_buf();
        let has_mag = m.is_some();
        let (go, ao, mo) = work(py, || {
            let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
            let raw =
                samples(&t, &g, &a, m.as_deref(), tc.as_deref()).map_err(anyhow::Error::msg)?;
            let (mut go, mut ao, mut mo) = (
                Vec::with_capacity(3 * n),
                Vec::with_capacity(3 * n),
                Vec::with_capacity(3 * n),
            );
            for (i, s) in raw.iter().enumerate() {
                let c = orient::input::correct_sample_checked(
                    &self.model,
                    s,
                    &format!("row {i}"),
                    &path,
                )?;
                go.extend(c.gyr.iter());
                ao.extend(c.acc.iter());
                mo.extend(c.mag.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]));
            }
            Ok((go, ao, mo))
        })?;
        let arr = |v: Vec<f64>| PyArray1::from_vec(py, v).reshape([n, 3]);
        Ok((
            arr(go)?,
            arr(ao)?,
            if has_mag { Some(arr(mo)?) } else { None },
        ))
    }

    fn __repr__(&self) -> String {
        format!("Calibration({:?})", self.file.path().display().to_string())
    }
}

/// A streaming orientation filter (see `orient.Ekf` and the other filter classes).
#[pyclass(module = "orient._orient", subclass)]
struct Filter {
    inner: Box<dyn OrientationFilter<f64> + Send + Sync>,
    name: String,
    frame: EarthFrame,
    rate_hz: Option<f64>,
    t_s: Option<f64>,
    last: Option<Estimate<f64>>,
}

fn build_filter(
    name: &str,
    frame: EarthFrame,
    use_mag: bool,
    settings: Vec<String>,
) -> anyhow::Result<Box<dyn OrientationFilter<f64> + Send + Sync>> {
    let choice = orient::FilterChoice {
        name: name.into(),
        frame,
        use_mag,
        ekf_overrides: settings,
    };
    // The same checks and settings as `FilterChoice::build`, as a `Send` filter.
    choice.build()?;
    use orient::orient_filters as f;
    Ok(match name {
        "ekf" => Box::new(orient::Ekf::new(choice.ekf_settings()?)),
        "madgwick" => Box::new(f::madgwick::Madgwick::new(f::madgwick::MadgwickSettings {
            use_mag,
            ..f::madgwick::MadgwickSettings::broad_tuned(frame)
        })),
        "mahony" => Box::new(f::mahony::Mahony::new(f::mahony::MahonySettings {
            use_mag,
            ..f::mahony::MahonySettings::broad_tuned(frame)
        })),
        "complementary" => Box::new(f::complementary::Complementary::new(
            f::complementary::ComplementarySettings {
                frame,
                use_mag,
                ..Default::default()
            },
        )),
        "chr-euler" => Box::new(f::chr_euler::ChrEuler::new(f::chr_euler::ChrSettings {
            frame,
            mag_updates: use_mag,
            ..Default::default()
        })),
        _ => Box::new(f::chr_quaternion::ChrQuaternion::new(
            f::chr_euler::ChrSettings {
                frame,
                mag_updates: use_mag,
                ..Default::default()
            },
        )),
    })
}

impl Filter {
    /// The time step: `dt`, else 1 / the rate the filter was made with.
    fn step(&self, dt: Option<f64>) -> PyResult<f64> {
        let dt = match (dt, self.rate_hz) {
            (Some(d), _) => d,
            (None, Some(r)) => 1.0 / r,
            (None, None) => {
                return Err(bad("give dt (s) or t_s, or make the filter with rate_hz"));
            }
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad(format!(
                "dt must be a positive number of seconds, not {dt}"
            )));
        }
        Ok(dt)
    }

    /// The time of the next sample: `t_s`, else the last time plus the step.
    fn next_t(&self, dt: Option<f64>, t_s: Option<f64>) -> PyResult<f64> {
        if let Some(t) = t_s {
            return Ok(t);
        }
        let d = self.step(dt)?;
        Ok(self.t_s.map_or(0.0, |t| t + d))
    }

    fn last(&self) -> PyResult<&Estimate<f64>> {
        self.last
            .as_ref()
            .ok_or_else(|| bad("no sample yet: call update() first"))
    }
}

#[pymethods]
impl Filter {
    #[new]
    #[pyo3(signature = (name, frame = "ned", use_mag = true, rate_hz = None, settings = None))]
    fn new(
        name: &str,
        frame: &str,
        use_mag: bool,
        rate_hz: Option<f64>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let frame = parse_frame(frame)?;
        if let Some(r) = rate_hz
            && !(r.is_finite() && r > 0.0)
        {
            return Err(bad(format!(
                "rate_hz must be a positive number of Hz, not {r}"
            )));
        }
        let inner = build_filter(name, frame, use_mag, settings_list(settings)?)
            .map_err(|e| bad(orient::error_text(&e)))?;
        Ok(Self {
            inner,
            name: name.into(),
            frame,
            rate_hz,
            t_s: None,
            last: None,
        })
    }

    /// One sample (see the class documentation).
    #[pyo3(signature = (gyr, acc, mag = None, dt = None, t_s = None))]
    fn update(
        &mut self,
        gyr: [f64; 3],
        acc: [f64; 3],
        mag: Option<[f64; 3]>,
        dt: Option<f64>,
        t_s: Option<f64>,
    ) -> PyResult<()> {
        let t = self.next_t(dt, t_s)?;
        if let Some(prev) = self.t_s
            && t <= prev
        {
            return Err(bad(format!(
                "t_s = {t} does not increase (previous sample: {prev})"
            )));
        }
        let row = samples(&[t], &gyr, &acc, mag.as_ref().map(|m| &m[..]), None).map_err(bad)?;
        let f = &mut self.inner;
        let e = catch_unwind(AssertUnwindSafe(|| f.update(&row[0])))
            .map_err(|_| OrientError::new_err("internal error in the filter (please report it)"))?;
        self.t_s = Some(t);
        self.last = Some(e);
        Ok(())
    }

    /// Many samples (see the class documentation).
    #[pyo3(signature = (gyr, acc, mag = None, dt = None, t_s = None))]
    fn update_batch<'py>(
        &mut self,
        py: Python<'py>,
        gyr: PyReadonlyArray2<'py, f64>,
        acc: PyReadonlyArray2<'py, f64>,
        mag: Option<PyReadonlyArray2<'py, f64>>,
        dt: Option<f64>,
        t_s: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let g = rows3("gyr", &gyr, None)?;
        let n = g.len() / 3;
        let a = rows3("acc", &acc, Some(n))?;
        let m = mag.as_ref().map(|m| rows3("mag", m, Some(n))).transpose()?;
        let t = t_s.as_ref().map(|t| vec1("t_s", t, n)).transpose()?;
        let (rate, t0) = if t.is_some() {
            (None, 0.0)
        } else {
            let d = self.step(dt)?;
            (Some(1.0 / d), self.t_s.map_or(0.0, |t| t + d))
        };
        let prev = self.t_s;
        let f = &mut self.inner;
        let cols = work(py, || {
            let t = times(n, t.as_deref(), rate, t0).map_err(anyhow::Error::msg)?;
            if let (Some(p), Some(t0)) = (prev, t.first())
                && *t0 <= p
            {
                anyhow::bail!("t_s[0] = {t0} does not increase (previous sample: {p})");
            }
            let rows = Rows::new(&t, &g, &a, m.as_deref(), None).map_err(anyhow::Error::msg)?;
            let mut c = Columns::with_capacity(n);
            let mut last = None;
            for i in 0..n {
                let s = rows.sample(i);
                let e = f.update(&s);
                c.push(s.t_s, &e);
                last = Some((s.t_s, e));
            }
            Ok((c, last))
        })?;
        let (cols, last) = cols;
        if let Some((t, e)) = last {
            self.t_s = Some(t);
            self.last = Some(e);
        }
        cols.into_dict(py)
    }

    /// Forgets every sample: the next one initialises the filter again.
    fn reset(&mut self) {
        self.inner.reset();
        self.t_s = None;
        self.last = None;
    }

    /// The filter's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The earth frame of the attitude.
    #[getter]
    fn frame(&self) -> String {
        self.frame.to_string()
    }

    /// Time of the last sample, s (None before the first).
    #[getter]
    fn t_s(&self) -> Option<f64> {
        self.t_s
    }

    /// Attitude quaternion (w, x, y, z), sensor-to-earth, after the last sample.
    #[getter]
    fn quat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &quat_to_wxyz(&self.last()?.q)))
    }

    /// Euler angles (yaw, pitch, roll), degrees.
    #[getter]
    fn euler_deg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            &Euler::from_quaternion(&self.last()?.q).to_degrees(),
        ))
    }

    /// 1-sigma uncertainty (roll, pitch, yaw), degrees; None for filters without a covariance.
    #[getter]
    fn sigma_deg<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        Ok(self.last()?.sigma_rpy.map(|s| {
            PyArray1::from_slice(py, &[s.x.to_degrees(), s.y.to_degrees(), s.z.to_degrees()])
        }))
    }

    /// Gyro-bias estimate (x, y, z), deg/s; None for filters that do not estimate one.
    #[getter]
    fn bias<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        Ok(self.last()?.gyro_bias.map(|s| {
            PyArray1::from_slice(py, &[s.x.to_degrees(), s.y.to_degrees(), s.z.to_degrees()])
        }))
    }

    /// Gravity-free acceleration in the sensor frame, m/s².
    #[getter]
    fn lin_acc<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(
            py,
            self.last()?.lin_acc_body.as_slice(),
        ))
    }

    /// The flags of the last sample.
    #[getter]
    fn flags<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.last()?;
        let d = PyDict::new(py);
        d.set_item("initialised", e.flags.initialised)?;
        for (n, b) in FLAG_NAMES.iter().zip(flag_values(e)) {
            d.set_item(n, b)?;
        }
        Ok(d)
    }
}

/// The packets in a capture of UM6/UM7/GP9 bytes (see `orient.protocol.decode`).
#[pyfunction]
fn decode_packets<'py>(
    py: Python<'py>,
    data: &[u8],
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyDict>)> {
    let (packets, stats) = {
        let mut dec = orient::protocol::Decoder::new();
        let packets: Vec<_> = dec.packets(data).collect();
        (packets, dec.stats())
    };
    let list = PyList::empty(py);
    for p in &packets {
        let d = PyDict::new(py);
        let pt = p.packet_type();
        d.set_item("address", p.address())?;
        d.set_item("packet_type", pt.0)?;
        d.set_item("has_data", pt.has_data())?;
        d.set_item("is_batch", pt.is_batch())?;
        d.set_item("hidden", pt.is_hidden())?;
        d.set_item("command_failed", pt.command_failed())?;
        d.set_item("data", PyBytes::new(py, p.data()))?;
        let regs: Vec<(u8, u32)> = p.registers().collect();
        d.set_item("registers", regs)?;
        list.append(d)?;
    }
    let s = PyDict::new(py);
    s.set_item("bytes_in", stats.bytes_in)?;
    s.set_item("packets", stats.packets)?;
    s.set_item("bytes_skipped", stats.bytes_skipped)?;
    s.set_item("checksum_failures", stats.checksum_failures)?;
    s.set_item("malformed_headers", stats.malformed_headers)?;
    Ok((list, s))
}

/// The magnetometer's delay behind the gyro (see `orient.mag_delay`).
#[pyfunction]
#[pyo3(signature = (t_s, gyr, mag, max_delay_ms, horizon_ms))]
fn mag_delay<'py>(
    py: Python<'py>,
    t_s: PyReadonlyArray1<'py, f64>,
    gyr: PyReadonlyArray2<'py, f64>,
    mag: PyReadonlyArray2<'py, f64>,
    max_delay_ms: f64,
    horizon_ms: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let g = rows3("gyr", &gyr, None)?;
    let n = g.len() / 3;
    let m = rows3("mag", &mag, Some(n))?;
    let t = vec1("t_s", &t_s, n)?;
    let (e, report) = work(py, || {
        let gv: Vec<_> = (0..n).map(|i| v3(&g, i)).collect();
        let mv: Vec<_> = (0..n)
            .map(|i| Some(v3(&m, i)).filter(|v| v.iter().all(|x| x.is_finite())))
            .collect();
        let cfg = orient::calib::timing::DelayConfig {
            max_delay_s: max_delay_ms * 1e-3,
            horizon_s: horizon_ms * 1e-3,
            ..Default::default()
        };
        Ok(orient::calibrate::mag_delay(&t, &gv, &mv, &cfg, "LOG.csv")?)
    })?;
    let d = PyDict::new(py);
    d.set_item("delay_s", e.delay_s)?;
    d.set_item("sigma_s", e.sigma_s)?;
    d.set_item("residual_rel", e.residual_rel)?;
    d.set_item("residual_rel_at_zero", e.residual_rel_at_zero)?;
    d.set_item("pairs", e.pairs)?;
    d.set_item("curve", e.curve)?;
    d.set_item("report", report)?;
    Ok(d)
}

/// The BROAD errors of attitudes against a reference (see `orient.errors_deg`).
#[pyfunction]
#[pyo3(signature = (quat, ref_quat, frame, ref_frame))]
fn errors_deg<'py>(
    py: Python<'py>,
    quat: PyReadonlyArray2<'py, f64>,
    ref_quat: PyReadonlyArray2<'py, f64>,
    frame: &str,
    ref_frame: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (frame, ref_frame) = (parse_frame(frame)?, parse_frame(ref_frame)?);
    let q = quat.as_array();
    let r = ref_quat.as_array();
    if q.shape()[1] != 4 || r.shape() != q.shape() {
        return Err(bad(format!(
            "quat and ref_quat must be N×4 arrays of the same N, got {:?} and {:?}",
            q.shape(),
            r.shape()
        )));
    }
    let unit = |a: numpy::ndarray::ArrayView1<'_, f64>| {
        let v = orient::orient_core::nalgebra::Quaternion::new(a[0], a[1], a[2], a[3]);
        (v.norm() > 1e-9 && v.coords.iter().all(|x| x.is_finite()))
            .then(|| orient::UnitQuaternion::from_quaternion(v))
    };
    let mut out = Vec::with_capacity(3 * q.shape()[0]);
    for (a, b) in q.rows().into_iter().zip(r.rows()) {
        match (unit(a), unit(b)) {
            (Some(a), Some(b)) => {
                out.extend(orient::score::errors_rad(&a, frame, &b, ref_frame).map(f64::to_degrees))
            }
            _ => out.extend([f64::NAN; 3]),
        }
    }
    PyArray1::from_vec(py, out).reshape([q.shape()[0], 3])
}

/// The filter names, default first.
#[pyfunction]
fn filters() -> Vec<&'static str> {
    orient::FILTERS.to_vec()
}

#[pymodule]
fn _orient(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The pipeline's messages name options as this package's keywords (`rate_hz=100`), not
    // as the CLI's flags.
    orient::options::set_option_style(orient::options::OptionStyle::Python);
    m.add("OrientError", m.py().get_type::<OrientError>())?;
    m.add_class::<Calibration>()?;
    m.add_class::<Filter>()?;
    m.add_function(wrap_pyfunction!(fuse, m)?)?;
    m.add_function(wrap_pyfunction!(fuse_log, m)?)?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(decode_packets, m)?)?;
    m.add_function(wrap_pyfunction!(mag_delay, m)?)?;
    m.add_function(wrap_pyfunction!(filters, m)?)?;
    m.add_function(wrap_pyfunction!(errors_deg, m)?)?;
    m.add_function(wrap_pyfunction!(euler_deg, m)?)?;
    calib::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
