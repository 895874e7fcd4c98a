"""orient.calibrate_mag, calibrate_imu and allan: synthetic data with a known answer, the
shared calibration recordings (the same report as `orient calibrate …`), and refusals of data
that cannot determine the parameters."""

import subprocess

import numpy as np
import pytest

import orient

from conftest import SHARED

G = 9.80665


def shared(*parts):
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"skipping: {p} not found (the shared calibration data)")
    return p


def cli_stdout(cli, *args):
    r = subprocess.run([cli, *map(str, args)], check=True, capture_output=True, text=True)
    return r.stdout.splitlines()


def sphere(n):
    """n unit vectors spread over the sphere (a Fibonacci spiral)."""
    z = 1 - 2 * (np.arange(n) + 0.5) / n
    r = np.sqrt(1 - z * z)
    phi = 2.399963229728653 * np.arange(n)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


# A hard iron in µT and a symmetric soft-iron distortion (the inverse of the correction).
HARD = np.array([12.0, -7.5, 30.0])
SOFT = np.array([[1.10, 0.05, -0.02], [0.05, 0.92, 0.03], [-0.02, 0.03, 1.01]])


def mag_rows(n=3000, field=48.0, noise=0.05, seed=1):
    rng = np.random.default_rng(seed)
    return (field * sphere(n)) @ SOFT.T + HARD + noise * rng.standard_normal((n, 3))


def test_mag_recovers_hard_and_soft_iron():
    raw = mag_rows()
    r = orient.calibrate_mag(mag=raw)
    assert isinstance(r, orient.MagCalibration)
    np.testing.assert_allclose(r.hard_iron, HARD, atol=0.05)
    # D (b − b_h) undoes the distortion up to the scale det D = 1 fixes (field estimated).
    d = r.matrix @ SOFT
    np.testing.assert_allclose(d / d[0, 0], np.eye(3), atol=2e-3)
    assert r.kind == "full symmetric" and r.unit == "ut" and not r.field_strength_given
    assert r.std_over_mean < 0.005 < r.uncalibrated_std_over_mean
    assert r.coverage > 0.95 and r.coverage_missing == [] and r.samples == len(raw)
    norms = np.linalg.norm(r.correct(raw), axis=1)
    assert np.std(norms) / np.mean(norms) < 0.005
    assert r.report_lines[0].startswith("magnetometer calibration (full symmetric fit")
    assert str(r) == r.report == "\n".join(r.report_lines)
    assert "coverage: " in r.report and "hard_iron=" in repr(r)
    # A given field strength scales the output to µT; the calibration applies the same model.
    r = orient.calibrate_mag(mag=raw, field_ut=48.0)
    assert r.field_strength == 48.0 and r.field_strength_given
    cal = r.to_calibration()
    zeros = np.zeros_like(raw)
    _, _, m = cal.apply(zeros, zeros + [0, 0, G], raw)
    np.testing.assert_allclose(m, r.correct(raw), rtol=1e-12, atol=1e-9)
    assert abs(np.mean(np.linalg.norm(m, axis=1)) - 48.0) < 0.05
    # The same rows in gauss: converted to µT as a log in gauss would be.
    g = orient.calibrate_mag(mag=raw / 100, units="mag=gauss")
    np.testing.assert_allclose(g.hard_iron, orient.calibrate_mag(mag=raw).hard_iron, rtol=1e-9)


def test_mag_options_and_rows_without_samples():
    raw = mag_rows()
    off = orient.calibrate_mag(mag=raw, kind="offset")
    assert off.kind == "offset-only"
    assert off.std_over_mean > orient.calibrate_mag(mag=raw).std_over_mean
    # Rows of NaN have no sample (a slower magnetometer); the fit uses the others.
    holes = raw.copy()
    holes[::3] = np.nan
    r = orient.calibrate_mag(mag=holes)
    assert r.samples == len(raw) - len(raw[::3])
    np.testing.assert_allclose(r.hard_iron, HARD, atol=0.1)
    # Counts: normalised to 1.
    c = orient.calibrate_mag(mag=raw * 20, units="mag=counts")
    assert c.unit == "counts" and c.field_strength == 1.0
    assert 'unit = "norm"' in c.to_calibration().to_toml()


def test_mag_refusals_say_what_to_record():
    raw = mag_rows()
    flat = raw.copy()
    flat[:, 2] = HARD[2]  # turned about one axis only
    with pytest.raises(orient.CalibrationError, match="rotated about one axis only") as e:
        orient.calibrate_mag(mag=flat)
    assert e.value.kind == "insufficient_coverage"
    assert "upside down" in str(e.value) and isinstance(e.value, orient.OrientError)
    with pytest.raises(orient.CalibrationError, match="usable samples, 18 needed") as e:
        orient.calibrate_mag(mag=raw[:5])
    assert e.value.kind == "insufficient_coverage"
    part = raw.copy()
    part[10, 1] = np.nan
    with pytest.raises(orient.CalibrationError, match=r"mag\[10\] is .*NaN in all three"):
        orient.calibrate_mag(mag=part)
    with pytest.raises(ValueError, match=r"mag must be an N×3 array, got shape \(3000, 2\)"):
        orient.calibrate_mag(mag=raw[:, :2])
    with pytest.raises(TypeError, match="mag is required"):
        orient.calibrate_mag()
    with pytest.raises(ValueError, match="kind must be auto, offset, diagonal or full"):
        orient.calibrate_mag(mag=raw, kind="sphere")
    with pytest.raises(ValueError, match="align=True needs acc and t_s"):
        orient.calibrate_mag(mag=raw, align=True)
    with pytest.raises(TypeError, match="not both"):
        orient.calibrate_mag("x.csv", mag=raw)
    with pytest.raises(TypeError, match="path of a log or an orient.Log"):
        orient.calibrate_mag(raw)
    with pytest.raises(orient.OrientError, match="no_such.csv") as e:
        orient.calibrate_mag("no_such.csv")
    assert not isinstance(e.value, orient.CalibrationError)


def test_mag_save_keeps_the_other_sections(tmp_path):
    from conftest import CAL_EXAMPLE

    base = orient.Calibration.load(CAL_EXAMPLE)
    out = tmp_path / "cal.toml"
    base.save(str(out))
    r = orient.calibrate_mag(mag=mag_rows())
    saved = r.save(str(out))  # the file already there is the base, as `-o FILE`
    text = out.read_text()
    assert "[accelerometer]" in text and "[gyroscope]" in text and "orient calibrate mag" in text
    assert saved.to_toml() == orient.Calibration.load(str(out)).to_toml()
    assert base.to_toml().split("[accelerometer]")[1].split("[magnetometer]")[0] in text


def test_mag_on_the_qmc5883l_log_is_the_command(cli, tmp_path):
    log = shared("qmc5883l_mag", "noisy_raw_data.csv")
    r = orient.calibrate_mag(log, columns="mag=m", units="mag=counts")
    # The residual of the independent reference fits: 6.16 % (nonlinear), raw 9.05 %.
    assert r.std_over_mean < 0.063 and abs(r.uncalibrated_std_over_mean - 0.0905) < 0.001
    assert np.abs(r.hard_iron - [6160, 250, 3447]).max() < 30
    out = cli_stdout(cli, "calibrate", "mag", log, "--columns", "mag=m", "--units",
                     "mag=counts", "-o", tmp_path / "mag.toml")
    assert r.report_lines == out
    # The same rows as arrays (two preamble lines and the header, then counts).
    b = orient.calibrate_mag(mag=np.loadtxt(log, delimiter=",", skiprows=3), units="mag=counts")
    np.testing.assert_array_equal(b.hard_iron, r.hard_iron)


# --- calibrate_imu ---------------------------------------------------------------------------

def rotation(axis, angle):
    """Rodrigues: the rotation matrix of `angle` rad about the unit vector `axis`."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def axis_angle(r):
    angle = np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return v / (2 * np.sin(angle)), angle


# The true sensor: raw = scale · physical + bias (no misalignment), in counts.
ACC_SCALE, ACC_BIAS = np.array([410.0, 415.0, 405.0]), np.array([300.0, -200.0, 150.0])
GYR_SCALE, GYR_BIAS = np.array([4700.0, 4800.0, 4750.0]), np.array([20.0, -35.0, 12.0])


def session(poses, rest_s=10.0, hold_s=3.0, move_s=1.5, rate=100.0, seed=2):
    """A multi-position session: rest, then a hold at each orientation (body-to-earth
    matrices), joined by turns at a constant body rate; raw counts with a little noise, the
    times and the orientation of every row."""
    rng = np.random.default_rng(seed)
    up = np.array([0.0, 0.0, G])  # specific force at rest in the earth frame
    r = poses[0]
    hold = lambda r, s: [(r, np.zeros(3))] * int(s * rate)  # noqa: E731
    rows = hold(r, rest_s)
    for nxt in poses[1:]:
        axis, angle = axis_angle(r.T @ nxt)
        m = int(move_s * rate)
        w = axis * angle / (m / rate)
        for k in range(1, m + 1):
            rows.append((r @ rotation(axis, angle * k / m), w))
        r = nxt
        rows += hold(r, hold_s)
    rots = np.array([a for a, _ in rows])
    f = rots.transpose(0, 2, 1) @ up
    w = np.array([b for _, b in rows])
    acc = f * ACC_SCALE + ACC_BIAS + 0.5 * rng.standard_normal(f.shape)
    gyr = w * GYR_SCALE + GYR_BIAS + 0.5 * rng.standard_normal(w.shape)
    return acc, gyr, np.arange(len(rows)) / rate, rots


def physical(acc, gyr):
    """The raw counts of `session` back in m/s² and rad/s."""
    return (acc - ACC_BIAS) / ACC_SCALE, (gyr - GYR_BIAS) / GYR_SCALE


def spread_poses(n=16, seed=4):
    rng = np.random.default_rng(seed)
    out = [np.eye(3)]
    for _ in range(n - 1):
        a = rng.standard_normal(3)
        out.append(out[-1] @ rotation(a / np.linalg.norm(a), rng.uniform(1.2, 2.4)))
    return out


def test_imu_recovers_scale_and_bias():
    acc, gyr, t, _ = session(spread_poses())
    r = orient.calibrate_imu(acc=acc, gyr=gyr, t_s=t, units="acc=counts,gyr=counts", init_rest=8)
    assert isinstance(r, orient.ImuCalibration) and r.poses >= 14 and r.joint
    np.testing.assert_allclose(r.accel_sensitivity, ACC_SCALE, rtol=1e-3)
    np.testing.assert_allclose(r.accel_bias, ACC_BIAS, atol=1.0)
    np.testing.assert_allclose(r.gyro_sensitivity, GYR_SCALE, rtol=3e-3)
    np.testing.assert_allclose(r.gyro_bias, GYR_BIAS, atol=0.5)
    assert np.abs(r.accel_misalignment_deg).max() < 0.05
    assert r.intervals.shape == (r.poses, 2) and r.intervals[0, 0] == 0
    assert r.units == {"acc": "counts", "gyr": "counts"}
    assert len(r.accel_residuals) == r.poses and r.accel_rms_residual < 0.01
    assert r.gyro_residuals_deg is not None and r.gyro_rms_residual_deg < 0.5
    assert {p["name"] for p in r.accel_parameters} >= {"bias x", "scale z"}
    assert "joint maximum likelihood" in r.report and r.report_lines[0].startswith("threshold")
    # The calibration turns the raw counts of a static pose into |a| = g.
    cal = r.to_calibration()
    a, w, _ = cal.apply(gyr[:500], acc[:500])
    assert np.abs(np.linalg.norm(w, axis=1) - G).max() < 0.02
    assert np.abs(a).mean() < 2e-3  # rad/s at rest
    # The accelerometer alone: no gyro terms.
    r = orient.calibrate_imu(acc=acc, t_s=t, units="acc=counts", init_rest=8, gyro=False)
    assert r.gyro_sensitivity is None and not r.joint and r.gyro_parameters == []
    np.testing.assert_allclose(r.accel_sensitivity, ACC_SCALE, rtol=1e-3)
    assert "[gyroscope]" not in r.to_calibration().to_toml()


def test_mag_align_finds_the_rotation_to_the_accelerometer():
    # Still poses with a magnetometer turned 2° about z against the accelerometer, in a
    # field of 50 µT dipping 60°, distorted by hard and soft iron.
    acc, gyr, t, rots = session(spread_poses(), hold_s=4.0)
    f, w = physical(acc, gyr)
    dip = np.radians(60.0)
    field = 50.0 * np.array([np.cos(dip), 0.0, -np.sin(dip)])  # earth frame, z up
    body = np.einsum("kji,j->ki", rots, field)  # Rᵀ field, as gravity
    mis = rotation(np.array([0.0, 0.0, 1.0]), np.radians(2.0))
    mag = (body @ mis.T) @ SOFT.T + HARD
    r = orient.calibrate_mag(mag=mag, acc=f, gyr=w, t_s=t, align=True)
    a = r.alignment
    assert a is not None and a["samples"] >= 200
    assert abs(a["angle_deg"] - 2.0) < 0.2 and abs(a["dip_deg"] - 60.0) < 0.2, a
    assert a["residual_after"] < a["residual_before"]
    assert r.report_lines[-1].startswith("alignment to the accelerometer: rotation ")
    assert orient.calibrate_mag(mag=mag).alignment is None
    # An accelerometer that never holds still: refused, saying what to record.
    shaking = [0.0, 0.0, G] + np.random.default_rng(0).normal(0, 3, f.shape)
    with pytest.raises(orient.CalibrationError, match="needs the sensor held still"):
        orient.calibrate_mag(mag=mag, acc=shaking, t_s=t, align=True)


def test_imu_refusals_say_what_to_record():
    # Poses about one axis only: their gravity directions lie on a circle.
    about_x = [rotation(np.array([1.0, 0, 0]), a) for a in np.linspace(0, 2.5, 6)]
    acc, gyr, t, _ = session(about_x)
    kw = dict(t_s=t, units="acc=counts,gyr=counts", init_rest=8)
    with pytest.raises(orient.CalibrationError, match="only 6 distinct orientations") as e:
        orient.calibrate_imu(acc=acc, gyr=gyr, **kw)
    assert e.value.kind == "insufficient_data"
    assert "collect at least 9 well-spread poses: every axis up and down" in str(e.value)
    acc, gyr, t, _ = session(spread_poses())
    with pytest.raises(orient.CalibrationError, match="moves at t = 10.0 s, within the initial rest"):
        orient.calibrate_imu(acc=acc, gyr=gyr, t_s=t, units="acc=counts,gyr=counts", init_rest=15)
    with pytest.raises(orient.CalibrationError, match="longer than the recording"):
        orient.calibrate_imu(acc=acc, gyr=gyr, t_s=t, init_rest=1e4)
    bad = acc.copy()
    bad[123, 1] = np.nan
    with pytest.raises(orient.CalibrationError, match=r"acc\[123\] is .*must be finite"):
        orient.calibrate_imu(acc=bad, gyr=gyr, t_s=t, init_rest=8)
    with pytest.raises(TypeError, match="gyr is required"):
        orient.calibrate_imu(acc=acc, t_s=t)
    with pytest.raises(ValueError, match="gyr has 10 rows"):
        orient.calibrate_imu(acc=acc, gyr=gyr[:10], t_s=t)
    with pytest.raises(orient.CalibrationError, match="give t_s"):
        orient.calibrate_imu(acc=acc, gyr=gyr)
    with pytest.raises(orient.CalibrationError, match="^gravity must be positive"):
        orient.calibrate_imu(acc=acc, gyr=gyr, t_s=t, init_rest=8, gravity=0)


def test_imu_on_the_imutk_xsens_session_is_the_command(cli, tmp_path):
    log = shared("imutk_xsens", "xsens_imu.csv")
    r = orient.calibrate_imu(log, init_rest=40, gravity=9.81744)
    # The inverse scales of the independent reference implementation.
    np.testing.assert_allclose(r.accel_sensitivity, [414.4, 412.0, 414.6], rtol=5e-3)
    np.testing.assert_allclose(r.gyro_sensitivity, [4778, 4765, 4775], rtol=1e-2)
    out = cli_stdout(cli, "calibrate", "imu", log, "--init-rest", 40, "--gravity", 9.81744,
                     "-o", tmp_path / "x.toml")
    assert r.report_lines == out
    cli_cal = orient.Calibration.load(str(tmp_path / "x.toml")).to_toml()
    ours = r.to_calibration().to_toml()
    strip = lambda s: "\n".join(l for l in s.splitlines() if not l.startswith("created"))  # noqa: E731
    assert strip(ours) == strip(cli_cal)


# --- allan -----------------------------------------------------------------------------------

def still(n=120_000, rate=100.0, density_dps=0.01, acc_density=0.002, seed=3):
    rng = np.random.default_rng(seed)
    g = np.radians(density_dps) * np.sqrt(rate) * rng.standard_normal((n, 3)) + [1e-3, 0, 0]
    a = acc_density * np.sqrt(rate) * rng.standard_normal((n, 3)) + [0, 0, G]
    return g, a, rate


def test_allan_finds_the_white_noise_of_a_still_sensor():
    g, a, rate = still()
    r = orient.allan(gyr=g, acc=a, rate_hz=rate)
    assert isinstance(r, orient.AllanResult) and r.samples == len(g) and r.rate_hz == rate
    assert abs(r.gyro_noise_dps_rt_hz - 0.01) < 5e-4
    gy = r.gyro
    assert isinstance(gy, orient.AllanSensor) and gy.sensor == "gyro" and gy.unit == "rad/s"
    assert gy.adev.shape == (len(gy.tau_s), 3) and (np.diff(gy.tau_s) > 0).all()
    np.testing.assert_allclose(np.degrees(gy.white_noise), 0.01, rtol=0.06)
    # White noise: the deviation falls as 1/√τ, σ(τ) = N/√τ.
    i = np.searchsorted(gy.tau_s, 1.0)
    np.testing.assert_allclose(gy.adev[i] * np.sqrt(gy.tau_s[i]), gy.white_noise, rtol=0.1)
    np.testing.assert_allclose(gy.terms["arw_deg_sqrt_h"], 0.01 * 60, rtol=0.06)
    np.testing.assert_allclose(r.accel.noise_density, 0.002, rtol=0.06)
    assert r.accel.terms["vrw_ug_sqrt_hz"].shape == (3,)
    assert "--set gyro_noise_dps_rt_hz=" in r.report and r.moved_at_s is None
    yaml = r.export("kalibr")
    assert "gyroscope_noise_density" in yaml and "accelerometer_noise_density" in yaml
    # Only the gyro: no export (it needs both), said so.
    only = orient.allan(gyr=g, rate_hz=rate)
    assert only.accel is None
    with pytest.raises(orient.CalibrationError, match="accelerometer"):
        only.export("kalibr")
    # Raw counts are reported in counts, with no physical terms.
    c = orient.allan(gyr=g * 1000, rate_hz=rate, units="gyr=counts")
    assert c.gyro.unit == "counts" and not c.gyro.physical and c.gyro.terms is None
    assert c.gyro_noise_dps_rt_hz is None


def test_allan_refuses_motion_and_short_logs():
    g, a, rate = still(n=60_000)
    a[30_000:] = [0, G * np.sin(0.2), G * np.cos(0.2)]  # tilted half-way
    with pytest.raises(orient.CalibrationError, match="moved or tilted near t = 300.0 s"):
        orient.allan(gyr=g, acc=a, rate_hz=rate, sensor="gyro")
    r = orient.allan(gyr=g, acc=a, rate_hz=rate, sensor="gyro", allow_motion=True)
    assert r.moved_at_s == 300.0 and r.accel is None
    with pytest.raises(orient.CalibrationError, match="too few for an Allan deviation") as e:
        orient.allan(gyr=g[:20], rate_hz=rate)
    assert "several minutes" in str(e.value)
    bad = g.copy()
    bad[7] = np.inf
    with pytest.raises(orient.CalibrationError, match=r"gyr\[7\]"):
        orient.allan(gyr=bad, rate_hz=rate)
    with pytest.raises(ValueError, match="sensor must be"):
        orient.allan(gyr=g, rate_hz=rate, sensor="mag")
    with pytest.raises(TypeError, match="needs the acc rows"):
        orient.allan(gyr=g, rate_hz=rate, sensor="accel")
    with pytest.raises(ValueError, match="points_per_decade"):
        orient.allan(gyr=g, rate_hz=rate, points_per_decade=0)


def test_allan_on_the_mpu6050_log_is_the_command(cli, tmp_path):
    poses = shared("mpu6050_multipose", "multipose_calibration.csv")
    static = shared("mpu6050_multipose", "static_449s.csv")
    flags = dict(columns="acc=a,gyr=g", units="acc=counts,gyr=counts")
    cal = orient.calibrate_imu(poses, init_rest=36, **flags).save(str(tmp_path / "mpu.toml"))
    r = orient.allan(static, sensor="both", cal=cal, **flags)
    # Its noise densities (449 s: the white noise only; the bias instability an upper bound).
    assert 0.007 < r.gyro_noise_dps_rt_hz < 0.012
    assert any(r.gyro.bias_instability_upper_bound)
    out = cli_stdout(cli, "calibrate", "allan", static, "--columns", "acc=a,gyr=g", "--units",
                     "acc=counts,gyr=counts", "--cal", tmp_path / "mpu.toml", "--sensor", "both")
    assert r.report_lines == out
    # The calibration given as a path is the same.
    again = orient.allan(static, sensor="both", cal=str(tmp_path / "mpu.toml"), **flags)
    assert again.report_lines == r.report_lines
