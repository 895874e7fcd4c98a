"""orient: MEMS IMU orientation estimation and calibration on numpy arrays.

The Python face of the orient toolkit (a Rust workspace); every function runs the same code
as the ``orient`` command line, so ``orient.fuse`` on the arrays of a log equals
``orient fuse`` on the log.

Conventions
-----------
- Units in: time s, gyro rad/s, accelerometer m/s² (specific force: about +9.81 up at rest),
  magnetometer µT (any consistent unit works for the filters; µT for the plausibility check).
- Quaternions (w, x, y, z), Hamilton, sensor-to-earth: ``q ⊗ v_sensor ⊗ q*`` is the vector in
  the earth frame.
- Earth frame NED (x north, y east, z down) unless ``frame="enu"`` or ``"nwu"``.
- Euler angles Z-Y-X in degrees, in the order (yaw, pitch, roll).
- Outputs in the units of ``orient fuse``'s columns: ``sigma_deg`` (roll, pitch, yaw) in °,
  ``gyro_bias`` in °/s, ``lin_acc`` in m/s².

Main entry points: :func:`fuse`, :func:`fuse_log`, the streaming filters :class:`Ekf`,
:class:`Madgwick`, :class:`Mahony`, :class:`Complementary`, :class:`ChrEuler`,
:class:`ChrQuaternion`, :func:`read_log`, :class:`Calibration`, the calibrations
:func:`calibrate_mag`, :func:`calibrate_imu`, :func:`allan` and :func:`mag_delay`,
:func:`errors_deg` (scoring against a reference), :mod:`orient.protocol`.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _orient
from ._orient import (
    AllanResult,
    AllanSensor,
    Calibration,
    CalibrationError,
    CalibrationReport,
    ImuCalibration,
    MagCalibration,
    OrientError,
)

__all__ = [
    "FILTERS",
    "AllanResult",
    "AllanSensor",
    "Calibration",
    "CalibrationError",
    "CalibrationReport",
    "ChrEuler",
    "ChrQuaternion",
    "Complementary",
    "Ekf",
    "Filter",
    "FuseResult",
    "ImuCalibration",
    "Log",
    "MagCalibration",
    "Madgwick",
    "Mahony",
    "MagDelay",
    "allan",
    "calibrate_imu",
    "calibrate_mag",
    "OrientError",
    "errors_deg",
    "euler_deg",
    "fuse",
    "fuse_log",
    "mag_delay",
    "protocol",
    "read_log",
]

__version__: str = _orient.__version__

#: The filter names, default first.
FILTERS: Tuple[str, ...] = tuple(_orient.filters())

_FRAMES = ("ned", "enu", "nwu")
PathLike = Union[str, "os.PathLike[str]"]


def _rows(name: str, x: Any, n: Optional[int] = None, width: int = 3) -> np.ndarray:
    """An N×width float64 C-contiguous array (no copy when it already is one)."""
    if x is None:
        raise TypeError(f"{name} is required (an N×{width} array)")
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise TypeError(
            f"{name} must hold real numbers (float or int), not dtype {a.dtype}"
        )
    if a.ndim != 2 or a.shape[1] != width:
        raise ValueError(
            f"{name} must be an N×{width} array, got shape {tuple(a.shape)}"
        )
    if n is not None and a.shape[0] != n:
        raise ValueError(
            f"{name} has {a.shape[0]} rows, gyr has {n}: every array needs one row per sample"
        )
    return np.ascontiguousarray(a, dtype=np.float64)


def _vec(name: str, x: Any, n: int) -> Optional[np.ndarray]:
    if x is None:
        return None
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real numbers, not dtype {a.dtype}")
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"{name} must be a vector of N = {n} values, got shape {tuple(a.shape)}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _frame(frame: str, what: str = "frame") -> str:
    if frame not in _FRAMES:
        raise ValueError(f"{what} must be one of {', '.join(_FRAMES)}, not {frame!r}")
    return frame


def _filter_name(name: str) -> str:
    if name not in FILTERS:
        raise ValueError(f"unknown filter {name!r} (known: {', '.join(FILTERS)})")
    return name


def _calibration(cal: Union[None, Calibration, PathLike]) -> Optional[Calibration]:
    if cal is None or isinstance(cal, Calibration):
        return cal
    return Calibration.load(os.fspath(cal))


def _warn(lines: Sequence[str]) -> None:
    for w in lines:
        warnings.warn(w.removeprefix("warning: ") if hasattr(w, "removeprefix") else w, stacklevel=3)


@dataclass
class FuseResult:
    """Estimates, one row per input sample.

    Attributes
    ----------
    t_s : (N,) time, s.
    quat : (N, 4) attitude quaternion (w, x, y, z), sensor-to-earth, Hamilton.
    euler_deg : (N, 3) Euler angles Z-Y-X of ``quat`` (yaw, pitch, roll), degrees.
    sigma_deg : (N, 3) 1-sigma uncertainty (roll, pitch, yaw), degrees; NaN for filters
        without a covariance.
    gyro_bias : (N, 3) gyro-bias estimate, °/s; NaN for filters that do not estimate one.
    lin_acc : (N, 3) gravity-free acceleration in the sensor frame, m/s².
    lin_acc_earth : (N, 3) the same in the earth frame, m/s².
    flags : dict of (N,) bool arrays: rest, acc_rejected, mag_disturbed, time_gap,
        gyro_saturated, sample_rejected.
    frame : the earth frame.
    rmse_deg : (total, heading, inclination) RMSE against the log's reference, degrees
        (``fuse_log`` on a log with reference quaternions), else None.
    mag_delay_s : the magnetometer delay the EKF estimated online, s (None when fixed by the
        ``mag_delay_s`` setting, or without magnetometer).
    gyro_scale : the gyro's scale-factor errors (x, y, z, fractions: the gyro reads
        ``(1 + s)·ω``) the causal EKF estimated online; for the smoother, those its first
        (causal) pass learnt and the smoothed pass applied (None for other filters, or
        ``gyro_scale_init`` 0).
    warnings : warnings about the input (implausible units, time gaps).
    """

    t_s: np.ndarray
    quat: np.ndarray
    sigma_deg: np.ndarray
    gyro_bias: np.ndarray
    lin_acc: np.ndarray
    lin_acc_earth: np.ndarray
    flags: Dict[str, np.ndarray]
    frame: str = "ned"
    rmse_deg: Optional[Tuple[float, float, float]] = None
    mag_delay_s: Optional[float] = None
    gyro_scale: Optional[Tuple[float, float, float]] = None
    warnings: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)
    _euler_deg: Optional[np.ndarray] = field(default=None, repr=False, compare=False)

    @property
    def euler_deg(self) -> np.ndarray:
        """(N, 3) Euler angles Z-Y-X of ``quat`` (yaw, pitch, roll), degrees: computed from
        the quaternions when first read (:func:`euler_deg`, the conversion of ``orient fuse``),
        then kept."""
        if self._euler_deg is None:
            self._euler_deg = euler_deg(self.quat)
        return self._euler_deg

    def __len__(self) -> int:
        return len(self.t_s)

    def to_pandas(self) -> Any:
        """A pandas DataFrame with the columns of ``orient fuse``'s output (needs pandas)."""
        import pandas as pd

        e = {"ned": "ned", "enu": "enu", "nwu": "nwu"}[self.frame]
        cols: Dict[str, Any] = {"t_s": self.t_s}
        for i, c in enumerate(("qw", "qx", "qy", "qz")):
            cols[c] = self.quat[:, i]
        for i, c in enumerate(("yaw_deg", "pitch_deg", "roll_deg")):
            cols[c] = self.euler_deg[:, i]
        for i, c in enumerate(("sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg")):
            cols[c] = self.sigma_deg[:, i]
        for i, a in enumerate("xyz"):
            cols[f"bias_{a}_dps"] = self.gyro_bias[:, i]
        for i, a in enumerate("xyz"):
            cols[f"lin_acc_{a}_m_s2"] = self.lin_acc[:, i]
        for i, a in enumerate(e):
            cols[f"lin_acc_{a}_m_s2"] = self.lin_acc_earth[:, i]
        for k, v in self.flags.items():
            cols[k] = v
        return pd.DataFrame(cols)


def _result(d: Dict[str, Any], frame: str) -> FuseResult:
    r = d.pop("report")
    res = FuseResult(
        frame=frame,
        rmse_deg=tuple(r["rmse_deg"]) if r["rmse_deg"] is not None else None,
        mag_delay_s=r["mag_delay_s"],
        gyro_scale=None if r["gyro_scale"] is None else tuple(r["gyro_scale"]),
        warnings=list(r["warnings"]),
        notes=list(r.get("notes", [])),
        **d,
    )
    _warn(res.warnings)
    return res


def fuse(
    gyr: Any,
    acc: Any,
    mag: Any = None,
    *,
    t_s: Any = None,
    rate_hz: Optional[float] = None,
    filter: str = "ekf",
    frame: str = "ned",
    smooth: bool = False,
    cal: Union[None, Calibration, PathLike] = None,
    settings: Optional[Mapping[str, Any]] = None,
    temp_c: Any = None,
) -> FuseResult:
    """Fuses gyro, accelerometer and (optionally) magnetometer rows into orientation.

    The same pipeline as ``orient fuse`` (identical results on the same samples).

    Parameters
    ----------
    gyr : (N, 3) angular rate in the sensor frame, rad/s.
    acc : (N, 3) specific force in the sensor frame, m/s² (at rest about 9.81 along "up").
    mag : (N, 3) magnetic field in the sensor frame, µT, or None for 6D (heading from the
        gyro only). A row with NaN is a row without a magnetometer sample (a slower
        magnetometer).
    t_s : (N,) time stamps, s, strictly increasing. Give either ``t_s`` or ``rate_hz``.
    rate_hz : the sampling rate, Hz, for rows without time stamps (t = i / rate_hz).
    filter : one of ``orient.FILTERS``: "ekf" (default: error-state quaternion EKF with
        gyro-bias states and magnetic-disturbance rejection), "madgwick", "mahony",
        "complementary", "chr-euler", "chr-quaternion".
    frame : earth frame of the output: "ned" (NED: x north, y east, z down; default), "enu"
        (ENU: x east, y north, z up), "nwu".
    smooth : offline smoothing (forward EKF + Rauch–Tung–Striebel backward pass; uses future
        samples; ekf only).
    cal : a :class:`Calibration` (or the path of a calibration file) applied to the rows first;
        the rows are then raw values as :func:`read_log` returns them for the raw log.
    settings : EKF settings by the names of ``orient fuse --set``, in physical units, e.g.
        ``{"gyro_noise_dps_rt_hz": 0.007, "mag_delay_s": 0.01}``.
    temp_c : (N,) sensor temperature, °C, for a calibration with thermal terms.

    Returns
    -------
    FuseResult
        ``quat`` (N×4, w x y z, sensor-to-earth), ``euler_deg`` (yaw, pitch, roll),
        ``sigma_deg`` (roll, pitch, yaw), ``gyro_bias`` (°/s), ``lin_acc``, ``lin_acc_earth``
        (m/s²) and ``flags``.

    Raises
    ------
    TypeError, ValueError
        arrays of the wrong shape or dtype, NaN in gyr or acc, time not increasing, an
        unknown filter, frame or setting.
    OrientError
        a calibration that cannot be applied (the row is named).

    The GIL is released while the filter runs; contiguous float64 input is not copied.
    """
    g = _rows("gyr", gyr)
    n = g.shape[0]
    a = _rows("acc", acc, n)
    m = None if mag is None else _rows("mag", mag, n)
    t = _vec("t_s", t_s, n)
    tc = _vec("temp_c", temp_c, n)
    _frame(frame)
    _filter_name(filter)
    if settings and filter != "ekf":
        raise ValueError("settings apply to the ekf filter only")
    if smooth and filter != "ekf":
        raise ValueError("smooth works with the ekf filter only")
    d = _orient.fuse(
        g, a, m, t, rate_hz, filter, frame, smooth, m is not None,
        _calibration(cal), dict(settings) if settings else None, tc,
    )
    return _result(d, frame)


def fuse_log(
    path: PathLike,
    *,
    filter: str = "ekf",
    frame: str = "ned",
    ref_frame: Optional[str] = None,
    smooth: bool = False,
    use_mag: bool = True,
    aid: bool = True,
    cal: Optional[PathLike] = None,
    settings: Optional[Mapping[str, Any]] = None,
    units: Optional[str] = None,
    columns: Optional[str] = None,
    rate_hz: Optional[float] = None,
) -> FuseResult:
    """``orient fuse`` on a log file: the same reading, calibration, velocity aid and scoring.

    ``units``, ``columns`` and ``rate_hz`` are the command's ``--units``, ``--columns`` and
    ``--rate`` (e.g. ``units="gyr=deg_s,acc=g"``); ``cal`` a calibration file for a raw log;
    ``ref_frame`` the earth frame of the log's reference quaternions (BROAD: "enu"), scored in
    ``rmse_deg``. Errors in the file raise :class:`OrientError` with ``file``, ``line`` and
    ``column``.
    """
    _frame(frame)
    if ref_frame is not None:
        _frame(ref_frame, "ref_frame")
    _filter_name(filter)
    d = _orient.fuse_log(
        os.fspath(path), filter, frame, ref_frame, smooth, use_mag, aid,
        None if cal is None else os.fspath(cal),
        dict(settings) if settings else None, units, columns, rate_hz,
    )
    return _result(d, frame)


@dataclass
class Log:
    """A log read into arrays (SI units: s, rad/s, m/s², µT, °C).

    ``mag`` has NaN rows where the magnetometer has no sample; ``gyr`` and ``acc`` (a
    magnetometer-only recording), ``mag``, ``temp_c``, ``ref_quat`` (sensor-to-earth, w x y
    z; NaN rows where the reference was lost) and ``movement`` (0/1, NaN where empty) are
    None when the log has no such columns.
    """

    t_s: np.ndarray
    gyr: Optional[np.ndarray]
    acc: Optional[np.ndarray]
    mag: Optional[np.ndarray]
    temp_c: Optional[np.ndarray]
    ref_quat: Optional[np.ndarray]
    movement: Optional[np.ndarray]
    header: List[str]
    units: Dict[str, str]
    rate_hz: Optional[float]
    warnings: List[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.t_s)

    def to_pandas(self) -> Any:
        """A pandas DataFrame in the canonical column names (needs pandas)."""
        import pandas as pd

        cols: Dict[str, Any] = {"t_s": self.t_s}
        for name in ("gyr", "acc", "mag"):
            v = getattr(self, name)
            if v is not None:
                for i, a in enumerate("xyz"):
                    cols[f"{name}_{a}"] = v[:, i]
        if self.temp_c is not None:
            cols["temp_c"] = self.temp_c
        if self.ref_quat is not None:
            for i, c in enumerate("wxyz"):
                cols[f"ref_q{c}"] = self.ref_quat[:, i]
        if self.movement is not None:
            cols["movement"] = self.movement
        return pd.DataFrame(cols)


def read_log(
    path: PathLike,
    units: Optional[str] = None,
    columns: Optional[str] = None,
    *,
    rate_hz: Optional[float] = None,
    cal: Optional[PathLike] = None,
) -> Log:
    """Reads a CSV log (the format of ``orient``) into numpy arrays.

    ``units`` overrides the header's unit suffixes (``"gyr=deg_s,acc=g,mag=gauss"``;
    gyr: rad_s|deg_s|counts; acc: m_s2|g|mg|counts; mag: ut|gauss|mgauss|nt|norm|counts;
    t: s|ms|us); ``columns`` maps canonical names to the file's headers
    (``"acc_x=AccX,gyr=gyro_"``); ``rate_hz`` gives the rate of a log without a time column;
    ``cal`` applies a calibration file. Values are converted to s, rad/s, m/s², µT.

    Errors raise :class:`OrientError` with ``file``, ``line`` and ``column``.
    """
    d = _orient.read_log(
        os.fspath(path), units, columns, rate_hz, None if cal is None else os.fspath(cal)
    )
    log = Log(**d)
    _warn(log.warnings)
    return log


class Filter(_orient.Filter):
    """A streaming orientation filter: one sample at a time, or batches.

    Methods
    -------
    update(gyr, acc, mag=None, dt=None, t_s=None)
        one sample: gyr rad/s, acc m/s², mag µT (three values each; None or NaN: no
        magnetometer sample); the time from ``t_s`` (s), else the last time + ``dt`` (s),
        else + 1/``rate_hz``.
    update_batch(gyr, acc, mag=None, dt=None, t_s=None)
        N samples (N×3 arrays), GIL released; returns a :class:`FuseResult`.
    reset()
        forget everything; the next sample initialises again.

    Properties after a sample: ``quat`` (w, x, y, z, sensor-to-earth), ``euler_deg`` (yaw,
    pitch, roll), ``sigma_deg`` (roll, pitch, yaw; None without covariance), ``bias`` (°/s;
    None without a bias estimate), ``lin_acc`` (m/s², sensor frame), ``flags``, ``t_s``.
    """

    def __new__(cls, name: str = "ekf", *, frame: str = "ned", use_mag: bool = True,
                rate_hz: Optional[float] = None, **settings: Any) -> "Filter":
        _filter_name(name)
        _frame(frame)
        if settings and name != "ekf":
            raise TypeError(
                f"{cls.__name__}() takes no settings {sorted(settings)}: settings apply to the ekf"
            )
        return super().__new__(cls, name, frame, use_mag, rate_hz, settings or None)

    def update_batch(self, gyr: Any, acc: Any, mag: Any = None, dt: Optional[float] = None,
                     t_s: Any = None) -> FuseResult:
        g = _rows("gyr", gyr)
        n = g.shape[0]
        d = super().update_batch(
            g, _rows("acc", acc, n), None if mag is None else _rows("mag", mag, n), dt,
            _vec("t_s", t_s, n),
        )
        return FuseResult(frame=self.frame, **d)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(frame={self.frame!r})"


class Ekf(Filter):
    """The error-state quaternion EKF (the default of ``orient fuse``), streaming.

    ``Ekf(frame="ned", use_mag=True, rate_hz=None, **settings)``: settings by the names of
    ``orient fuse --set`` in physical units, e.g. ``Ekf(gyro_noise_dps_rt_hz=0.007,
    mag_delay_s=0.01)``. See :class:`Filter` for the methods.
    """

    def __new__(cls, *, frame: str = "ned", use_mag: bool = True,
                rate_hz: Optional[float] = None, **settings: Any) -> "Ekf":
        return super().__new__(cls, "ekf", frame=frame, use_mag=use_mag, rate_hz=rate_hz, **settings)


def _simple(name: str, doc: str) -> type:
    def __new__(cls, *, frame: str = "ned", use_mag: bool = True,  # type: ignore[no-untyped-def]
                rate_hz: Optional[float] = None, **settings: Any):
        return Filter.__new__(cls, name, frame=frame, use_mag=use_mag, rate_hz=rate_hz, **settings)

    return type(doc.split()[0], (Filter,), {"__new__": __new__, "__doc__": doc, "__module__": __name__})


Madgwick = _simple("madgwick", "Madgwick gradient-descent filter (BROAD-tuned gain), streaming. See Filter.")
Mahony = _simple("mahony", "Mahony complementary filter with PI correction (BROAD-tuned), streaming. See Filter.")
Complementary = _simple("complementary", "Complementary filter, streaming. See Filter.")
ChrEuler = _simple("chr-euler", "ChrEuler: the CH Robotics UM6/UM7 Euler-angle EKF, streaming. See Filter.")
ChrQuaternion = _simple("chr-quaternion", "ChrQuaternion: the CH Robotics UM6/UM7 quaternion EKF, streaming. See Filter.")


@dataclass
class MagDelay:
    """The magnetometer's delay behind the gyro (``orient calibrate timing``).

    ``delay_s`` (positive: the magnetometer is late) with its 1-sigma ``sigma_s``; the
    field-constancy residual at that delay and at zero (relative to the field norm); the
    informative sample ``pairs``; the cost ``curve`` (delay s, residual); ``report``: the lines
    the command prints.
    """

    delay_s: float
    sigma_s: float
    residual_rel: float
    residual_rel_at_zero: float
    pairs: int
    curve: List[Tuple[float, float]]
    report: List[str] = field(default_factory=list)

    def __str__(self) -> str:
        return "\n".join(self.report)


def mag_delay(
    gyr: Any,
    mag: Any,
    *,
    t_s: Any = None,
    rate_hz: Optional[float] = None,
    max_delay_ms: float = 100.0,
    horizon_ms: float = 70.0,
) -> MagDelay:
    """The magnetometer's delay behind the gyro from motion data alone (no reference).

    Record a minute or more of turning the sensor by hand about all axes (≥ 30 °/s) in a clean
    field. ``gyr`` rad/s and ``mag`` (any unit; NaN rows: no sample) as N×3 arrays, ``t_s`` in s
    (or ``rate_hz``). Use the result with ``fuse(..., settings={"mag_delay_s": r.delay_s})``.
    """
    g = _rows("gyr", gyr)
    n = g.shape[0]
    m = _rows("mag", mag, n)
    for v, name in ((max_delay_ms, "max_delay_ms"), (horizon_ms, "horizon_ms")):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive number of milliseconds, not {v}")
    t = _vec("t_s", t_s, n)
    if t is None:
        if rate_hz is None or not rate_hz > 0:
            raise ValueError("give t_s (s) or rate_hz (Hz)")
        t = np.arange(n, dtype=np.float64) / rate_hz
    return MagDelay(**_orient.mag_delay(t, g, m, max_delay_ms, horizon_ms))


def euler_deg(quat: Any) -> np.ndarray:
    """Euler angles Z-Y-X (yaw, pitch, roll) in degrees of (N, 4) quaternions (w, x, y, z):
    the conversion ``orient fuse`` writes (AN-1005; at gimbal lock roll is 0 and yaw carries
    the combined angle). Rows that are not a rotation (NaN, zero) give NaN. The GIL is
    released."""
    return _orient.euler_deg(_rows("quat", quat, width=4))


def errors_deg(
    quat: Any,
    ref_quat: Any,
    *,
    frame: str = "ned",
    ref_frame: Optional[str] = None,
) -> np.ndarray:
    """The BROAD errors of each attitude against a reference, degrees: an N×3 array of
    (total, heading, inclination); NaN rows where the reference is NaN.

    ``quat`` (N×4, w x y z, sensor-to-earth in ``frame``) and ``ref_quat`` (the same in
    ``ref_frame``, default ``frame``; BROAD's reference is "enu"). The RMSE over rows with
    movement is ``np.sqrt(np.nanmean(e[movement == 1] ** 2, axis=0))``, as ``orient fuse``
    reports it.
    """
    q = _rows("quat", quat, width=4)
    r = _rows("ref_quat", ref_quat, q.shape[0], width=4)
    _frame(frame)
    return _orient.errors_deg(q, r, frame, _frame(ref_frame or frame, "ref_frame"))


def _source(source: Any, what: str) -> Tuple[Optional[str], Optional["Log"]]:
    """The first argument of a calibration: the path of a log, or a :class:`Log`."""
    if source is None:
        return None, None
    if isinstance(source, (str, os.PathLike)):
        return os.fspath(source), None
    if isinstance(source, Log):
        return None, source
    raise TypeError(
        f"{what}: the first argument is the path of a log or an orient.Log (from read_log), "
        f"not {type(source).__name__}; pass arrays by keyword ({what}(acc=..., gyr=...))"
    )


def _no_arrays(what: str, **arrays: Any) -> None:
    given = sorted(k for k, v in arrays.items() if v is not None)
    if given:
        raise TypeError(f"{what}: give a log or the arrays {', '.join(given)}, not both")


def _log_units(log: "Log") -> Optional[str]:
    """The --units spec of a Log's arrays: raw units as they are, physical ones are SI."""
    raw = [f"{k}={log.units[k]}" for k in ("gyr", "acc", "mag")
           if log.units.get(k) in ("counts", "norm")]
    return ",".join(raw) or None


def _finish(r: Any) -> Any:
    _warn(r.input_warnings)
    return r


def calibrate_mag(
    source: Union[None, PathLike, "Log"] = None,
    *,
    mag: Any = None,
    t_s: Any = None,
    acc: Any = None,
    gyr: Any = None,
    units: Optional[str] = None,
    columns: Optional[str] = None,
    rate_hz: Optional[float] = None,
    kind: str = "auto",
    field_ut: Optional[float] = None,
    refine: bool = True,
    outliers: bool = True,
    align: bool = False,
) -> MagCalibration:
    """Magnetometer hard and soft iron (AN-1008 eq. 11: ``b_c = D (b − b_h)``), as
    ``orient calibrate mag``: the same fit, report and calibration file.

    Record the sensor, mounted where it will be used, while turning it through as many
    orientations as possible (every axis pointing up and down). The fit is ellipsoid-specific
    least squares (Li & Griffiths 2004) with outlier rejection and, when the samples cover
    most of the sphere, a geometric refinement.

    Parameters
    ----------
    source : the path of a log (read as the command reads it; ``units``, ``columns`` and
        ``rate_hz`` are its ``--units``, ``--columns`` and ``--rate``), or a :class:`Log`;
        else the arrays:
    mag : (N, 3) magnetometer rows; rows of NaN have no sample. In µT, or in the unit
        ``units`` names (``"mag=counts"`` for raw counts; ``"mag=gauss"`` is converted).
    t_s, acc, gyr : time (N,) s, accelerometer (N, 3) m/s² and gyro (N, 3) rad/s, for
        ``align`` (to find the rows where the sensor is still).
    kind : "auto" (chosen by the data), "offset" (hard iron only), "diagonal", "full".
    field_ut : the local total field intensity, µT (a world magnetic model); estimated when
        None (raw counts are then normalised to 1).
    refine, outliers : the geometric refinement and the outlier rejection (on by default).
    align : also align the magnetometer axes to the accelerometer's (needs several still
        poses in the recording).

    Returns
    -------
    MagCalibration
        ``hard_iron``, ``soft_iron``, ``matrix`` (the D written to the file), ``field_strength``,
        the residuals (``std_over_mean``, …), ``coverage``, ``outliers``, ``report`` (the text
        the command prints), ``correct(mag)``, ``to_calibration()`` and ``save(path)``.

    Raises
    ------
    CalibrationError
        data that cannot determine the parameters (too few samples, a planar rotation, too
        little coverage, a disturbed field), with what to record instead.
    OrientError
        a log that cannot be read (with ``file``, ``line``, ``column``).
    TypeError, ValueError
        arrays of the wrong shape or type, an unknown kind.

    The GIL is released during the fit.
    """
    path, log = _source(source, "calibrate_mag")
    if path is not None:
        _no_arrays("calibrate_mag", mag=mag, t_s=t_s, acc=acc, gyr=gyr)
        r = _orient.calibrate_mag(path, None, None, None, None, units, columns, rate_hz,
                                  kind, field_ut, refine, outliers, align)
        return _finish(r)
    if log is not None:
        _no_arrays("calibrate_mag", mag=mag, t_s=t_s, acc=acc, gyr=gyr)
        if log.mag is None:
            raise ValueError("calibrate_mag: the log has no magnetometer columns")
        mag, t_s, acc, gyr, units = log.mag, log.t_s, log.acc, log.gyr, _log_units(log)
    m = _rows("mag", mag)
    n = m.shape[0]
    a = None if acc is None else _rows("acc", acc, n)
    g = None if gyr is None else _rows("gyr", gyr, n)
    t = _vec("t_s", t_s, n)
    if align and (a is None or t is None):
        raise ValueError("align=True needs acc and t_s (the accelerometer rows and their times)")
    return _finish(_orient.calibrate_mag(None, m, t, a, g, units, None, None, kind, field_ut,
                                         refine, outliers, align))


def calibrate_imu(
    source: Union[None, PathLike, "Log"] = None,
    *,
    acc: Any = None,
    gyr: Any = None,
    t_s: Any = None,
    rate_hz: Optional[float] = None,
    units: Optional[str] = None,
    columns: Optional[str] = None,
    init_rest: float = 30.0,
    window: float = 1.0,
    min_pose: float = 1.0,
    gravity: float = 9.80665,
    gyro: bool = True,
    joint: bool = True,
    g_sensitivity: bool = True,
    refine_edges: bool = True,
    gyro_nominal: Optional[float] = None,
) -> ImuCalibration:
    """Accelerometer and gyro bias, scale and misalignment from a multi-position session
    (Tedaldi, Pretto, Menegatti, ICRA 2014; AN-1008 eq. 2 and 5), refined jointly by
    maximum likelihood, as ``orient calibrate imu``: the same fit, report and file.

    Record the sensor at rest for ``init_rest`` seconds (30–50 s), then 12 or more static
    poses of 2–5 s each (every axis up, down and tilted), turning it by hand between them.

    Parameters
    ----------
    source : the path of a log (``units``, ``columns``, ``rate_hz`` as the command's
        ``--units``, ``--columns``, ``--rate``), or a :class:`Log`; else the arrays:
    acc, gyr : (N, 3) raw accelerometer and gyro rows: SI (m/s², rad/s), or the units
        ``units`` names (``"acc=counts,gyr=counts"`` for raw counts).
    t_s : (N,) time, s; or ``rate_hz``.
    init_rest, window, min_pose : the initial rest, the variance window and the shortest pose,
        s (``--init-rest``, ``--window``, ``--min-pose``).
    gravity : local gravity, m/s².
    gyro : calibrate the gyro too (False: the accelerometer alone; ``gyr`` not needed).
    joint, g_sensitivity, refine_edges : the joint refinement, its estimate of the gyro's
        g-sensitivity C_ag, the gyro's refinement of the pose edges (all on by default).
    gyro_nominal : the gyro's nominal scale, rad/s per raw unit (data sheet); searched when None.

    Returns
    -------
    ImuCalibration
        ``accel_sensitivity``, ``accel_bias``, ``accel_misalignment_deg``, ``gyro_sensitivity``,
        ``gyro_bias``, ``gyro_misalignment``, ``g_sensitivity``, ``poses``, ``intervals``, the
        residuals and parameters with their dilution of precision, ``report`` (the text the
        command prints), ``to_calibration()`` and ``save(path)``.

    Raises
    ------
    CalibrationError
        a session that cannot determine the parameters (too few distinct orientations, no
        initial rest, the sensor moving in it), with what to record instead.
    OrientError, TypeError, ValueError
        as :func:`calibrate_mag`.
    """
    path, log = _source(source, "calibrate_imu")
    if path is not None:
        _no_arrays("calibrate_imu", acc=acc, gyr=gyr, t_s=t_s)
        return _finish(_orient.calibrate_imu(
            path, None, None, None, units, columns, rate_hz, init_rest, window, min_pose,
            gravity, gyro, joint, g_sensitivity, refine_edges, gyro_nominal))
    if log is not None:
        _no_arrays("calibrate_imu", acc=acc, gyr=gyr, t_s=t_s)
        acc, gyr, t_s, units = log.acc, log.gyr, log.t_s, _log_units(log)
    a = _rows("acc", acc)
    n = a.shape[0]
    g = None if gyr is None else _rows("gyr", gyr, n)
    if gyro and g is None:
        raise TypeError("calibrate_imu: gyr is required (or gyro=False for the accelerometer alone)")
    return _finish(_orient.calibrate_imu(
        None, a, g if gyro else None, _vec("t_s", t_s, n), units, None, rate_hz, init_rest,
        window, min_pose, gravity, gyro, joint, g_sensitivity, refine_edges, gyro_nominal))


def allan(
    source: Union[None, PathLike, "Log"] = None,
    *,
    gyr: Any = None,
    acc: Any = None,
    t_s: Any = None,
    rate_hz: Optional[float] = None,
    units: Optional[str] = None,
    columns: Optional[str] = None,
    cal: Union[None, Calibration, PathLike] = None,
    sensor: Optional[str] = None,
    points_per_decade: int = 10,
    allow_motion: bool = False,
) -> AllanResult:
    """Noise characterisation by the overlapping Allan deviation (IEEE Std 952-1997, Annex C)
    of each axis of a static recording, as ``orient calibrate allan``: the same curves, terms
    and report.

    Record the sensor still (on a solid surface, temperature settled) for as long as you can:
    the bias instability shows at τ of 10–1000 s, so hours are needed to see it.

    Parameters
    ----------
    source : the path of a log (``units``, ``columns``, ``rate_hz`` as the command's flags),
        or a :class:`Log`; else the arrays:
    gyr, acc : (N, 3) rows, SI (rad/s, m/s²) or raw (``units="gyr=counts,acc=counts"``).
    t_s : (N,) time, s; or ``rate_hz``.
    cal : a :class:`Calibration` (or its path) applied first, so raw counts are analysed in
        physical units.
    sensor : "gyro", "accel" or "both"; default: the sensors given as arrays, or "gyro" for a
        log (as the command).
    points_per_decade : τ values per decade.
    allow_motion : analyse a log in which the sensor moved (else refused).

    Returns
    -------
    AllanResult
        ``gyro`` and ``accel`` (:class:`AllanSensor`: ``tau_s``, ``adev`` (T, 3),
        ``white_noise``, ``bias_instability``, ``random_walk`` per axis, ``terms`` in data-sheet
        units), ``gyro_noise_dps_rt_hz`` (the EKF setting), ``report``, ``export(format)``.

    Raises
    ------
    CalibrationError
        a log too short for an Allan deviation, or one in which the sensor moved.
    OrientError, TypeError, ValueError
        as :func:`calibrate_mag`.
    """
    path, log = _source(source, "allan")
    if log is not None:
        _no_arrays("allan", gyr=gyr, acc=acc, t_s=t_s)
        gyr, acc, t_s, units = log.gyr, log.acc, log.t_s, _log_units(log)
        if sensor is None:
            sensor = "gyro"
    if path is not None:
        _no_arrays("allan", gyr=gyr, acc=acc, t_s=t_s)
        sensor = sensor or "gyro"
    elif sensor is None:
        sensor = "both" if gyr is not None and acc is not None else ("gyro" if gyr is not None else "accel")
    if sensor not in ("gyro", "accel", "both"):
        raise ValueError(f"sensor must be 'gyro', 'accel' or 'both', not {sensor!r}")
    use_g, use_a = sensor in ("gyro", "both"), sensor in ("accel", "both")
    if not (isinstance(points_per_decade, int) and points_per_decade > 0):
        raise ValueError(f"points_per_decade must be a positive integer, not {points_per_decade!r}")
    c = _calibration(cal)
    if path is not None:
        return _finish(_orient.allan(path, None, None, None, units, columns, rate_hz, c, use_g,
                                     use_a, points_per_decade, allow_motion))
    if (gyr if use_g else acc) is None:
        raise TypeError(f"allan: sensor={sensor!r} needs the {'gyr' if use_g else 'acc'} rows")
    first = _rows("gyr" if use_g else "acc", gyr if use_g else acc)
    n = first.shape[0]
    g = _rows("gyr", gyr, n) if use_g else None
    a = _rows("acc", acc, n) if (use_a or acc is not None) else None
    return _finish(_orient.allan(None, a, g, _vec("t_s", t_s, n), units, None, rate_hz, c,
                                 use_g, use_a, points_per_decade, allow_motion))


from . import protocol  # noqa: E402  (after the names it uses)
