"""Every function on the bundled BROAD excerpt (always available)."""

import struct

import numpy as np
import pytest

import orient

from conftest import CAL_EXAMPLE, EXCERPT


def test_read_log(excerpt):
    n = len(excerpt)
    assert n == 17143
    assert excerpt.gyr.shape == excerpt.acc.shape == excerpt.mag.shape == (n, 3)
    assert excerpt.gyr.dtype == np.float64 and excerpt.gyr.flags.c_contiguous
    assert excerpt.ref_quat.shape == (n, 4) and excerpt.movement.shape == (n,)
    assert excerpt.temp_c is None
    assert excerpt.units == {"t": "s", "gyr": "rad_s", "acc": "m_s2", "mag": "ut"}
    assert 9.0 < np.median(np.linalg.norm(excerpt.acc, axis=1)) < 10.5


def test_read_log_units_and_pandas(excerpt):
    deg = orient.read_log(EXCERPT, units="gyr=deg_s")
    np.testing.assert_allclose(deg.gyr, np.radians(excerpt.gyr), rtol=1e-12)
    pd = pytest.importorskip("pandas")
    df = excerpt.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(excerpt)
    assert list(df.columns[:4]) == ["t_s", "gyr_x", "gyr_y", "gyr_z"]


def test_read_log_of_a_magnetometer_only_recording(tmp_path):
    # A calibration recording without gyro and accelerometer columns: a 45 µT field turned
    # through every direction (a Fibonacci sphere), with a hard-iron offset.
    n = 400
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (3 - np.sqrt(5)) * k
    r = np.sqrt(1 - z * z)
    offset = np.array([12.0, -7.0, 3.0])
    mag = 45 * np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1) + offset
    rows = ["t_s,mag_x_ut,mag_y_ut,mag_z_ut"]
    rows += [f"{i * 0.02:.2f}," + ",".join(repr(float(x)) for x in m) for i, m in enumerate(mag)]
    path = tmp_path / "mag_only.csv"
    path.write_text("\n".join(rows) + "\n")
    log = orient.read_log(path)
    assert len(log) == n and log.gyr is None and log.acc is None
    np.testing.assert_array_equal(log.mag, mag)
    assert list(log.to_pandas().columns) == ["t_s", "mag_x", "mag_y", "mag_z"]
    cal = orient.calibrate_mag(log, kind="offset")
    np.testing.assert_allclose(cal.hard_iron, offset, atol=1e-6)
    with pytest.raises((orient.OrientError, ValueError, TypeError)):
        orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s)


def test_fuse_outputs(excerpt):
    r = orient.fuse(excerpt.gyr, excerpt.acc, excerpt.mag, t_s=excerpt.t_s, frame="enu")
    n = len(excerpt)
    assert r.quat.shape == (n, 4) and r.euler_deg.shape == (n, 3)
    assert r.sigma_deg.shape == r.gyro_bias.shape == r.lin_acc.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(r.quat, axis=1), 1.0, atol=1e-12)
    assert (r.quat[:, 0] >= 0).all()
    assert set(r.flags) == {"rest", "acc_rejected", "mag_disturbed", "time_gap",
                            "gyro_saturated", "sample_rejected"}
    assert r.flags["rest"].dtype == bool
    assert np.isfinite(r.sigma_deg).all() and np.isfinite(r.gyro_bias).all()
    assert r.mag_delay_s is not None
    # The gyro's scale factors, estimated online (a few tenths of a percent at most here).
    assert r.gyro_scale is not None and len(r.gyro_scale) == 3
    assert all(abs(s) < 0.02 for s in r.gyro_scale)
    # Scored against the reference (ENU) like `orient fuse --ref-frame enu`.
    err = orient.fuse_log(EXCERPT, frame="enu").rmse_deg
    assert err[0] < 5.0
    if pytest.importorskip("pandas"):
        assert "lin_acc_u_m_s2" in r.to_pandas().columns


def test_euler_angles_are_those_of_the_quaternions(excerpt):
    r = orient.fuse(excerpt.gyr, excerpt.acc, excerpt.mag, t_s=excerpt.t_s)
    e = r.euler_deg  # computed when first read, then kept
    assert e is r.euler_deg and e.shape == (len(r), 3)
    np.testing.assert_array_equal(e, orient.euler_deg(r.quat))
    # yaw 30°, pitch 0, roll 0: q = (cos 15°, 0, 0, sin 15°); a NaN row stays NaN.
    h = np.radians(15.0)
    q = np.array([[1.0, 0, 0, 0], [np.cos(h), 0, 0, np.sin(h)], [np.nan, 0, 0, 0]])
    np.testing.assert_allclose(orient.euler_deg(q)[:2], [[0, 0, 0], [30, 0, 0]], atol=1e-12)
    assert np.isnan(orient.euler_deg(q)[2]).all()
    with pytest.raises(ValueError, match="quat must be an N×4 array"):
        orient.euler_deg(q[:, :3])


def test_fuse_variants(excerpt):
    g, a, m, t = excerpt.gyr[:3000], excerpt.acc[:3000], excerpt.mag[:3000], excerpt.t_s[:3000]
    six = orient.fuse(g, a, t_s=t)
    assert six.mag_delay_s is None
    smooth = orient.fuse(g, a, m, t_s=t, smooth=True)
    assert smooth.quat.shape == (3000, 4)
    # The smoother reports the scale its first (causal) pass learnt and applied.
    assert smooth.gyro_scale is not None and all(abs(s) < 0.02 for s in smooth.gyro_scale)
    assert orient.fuse(g, a, m, t_s=t, smooth=True, settings={"gyro_scale_init": 0.0}).gyro_scale is None
    assert orient.fuse(g, a, m, t_s=t, settings={"gyro_scale_init": 0.0}).gyro_scale is None
    rate = orient.fuse(g, a, m, rate_hz=285.7)
    np.testing.assert_allclose(rate.t_s[1], 1 / 285.7)
    for f in orient.FILTERS:
        r = orient.fuse(g, a, m, t_s=t, filter=f)
        assert np.isfinite(r.quat).all(), f
    mad = orient.fuse(g, a, m, t_s=t, filter="madgwick")
    assert np.isnan(mad.sigma_deg).all()
    tuned = orient.fuse(g, a, m, t_s=t, settings={"gyro_noise_dps_rt_hz": 0.02, "use_mag": True})
    assert not np.array_equal(tuned.quat, orient.fuse(g, a, m, t_s=t).quat)


def test_nan_magnetometer_rows_are_missing_samples(excerpt):
    g, a, m, t = excerpt.gyr[:2000], excerpt.acc[:2000], excerpt.mag[:2000].copy(), excerpt.t_s[:2000]
    m[1::2] = np.nan
    r = orient.fuse(g, a, m, t_s=t)
    assert np.isfinite(r.quat).all()


def test_input_arrays_are_not_copied_or_changed(excerpt):
    g = excerpt.gyr[:500].copy()
    before = g.copy()
    orient.fuse(g, excerpt.acc[:500], excerpt.mag[:500], t_s=excerpt.t_s[:500])
    np.testing.assert_array_equal(g, before)
    # Non-contiguous and integer input is accepted (converted).
    r = orient.fuse(np.asfortranarray(excerpt.gyr[:500]), excerpt.acc[:500].astype(np.float32),
                    t_s=excerpt.t_s[:500])
    assert r.quat.shape == (500, 4)


def test_streaming_ekf_equals_fuse(excerpt):
    n = 1500
    g, a, m, t = excerpt.gyr[:n], excerpt.acc[:n], excerpt.mag[:n], excerpt.t_s[:n]
    ref = orient.fuse(g, a, m, t_s=t)
    ekf = orient.Ekf()
    for i in range(n):
        ekf.update(g[i], a[i], m[i], t_s=t[i])
    np.testing.assert_array_equal(ekf.quat, ref.quat[-1])
    np.testing.assert_array_equal(ekf.sigma_deg, ref.sigma_deg[-1])
    np.testing.assert_array_equal(ekf.bias, ref.gyro_bias[-1])
    ekf.reset()
    half = ekf.update_batch(g[:700], a[:700], m[:700], t_s=t[:700])
    rest = ekf.update_batch(g[700:], a[700:], m[700:], t_s=t[700:])
    np.testing.assert_array_equal(np.vstack([half.quat, rest.quat]), ref.quat)
    assert isinstance(ekf, orient.Filter) and ekf.name == "ekf" and ekf.frame == "ned"
    assert ekf.flags["initialised"]
    assert ekf.t_s == t[-1]


def test_streaming_filters_with_dt(excerpt):
    for cls in (orient.Ekf, orient.Madgwick, orient.Mahony, orient.Complementary,
                orient.ChrEuler, orient.ChrQuaternion):
        f = cls(frame="enu", rate_hz=285.7)
        f.update(excerpt.gyr[0], excerpt.acc[0], excerpt.mag[0])
        f.update(excerpt.gyr[1], excerpt.acc[1], None, dt=0.0035)
        b = f.update_batch(excerpt.gyr[2:100], excerpt.acc[2:100], excerpt.mag[2:100])
        assert b.quat.shape == (98, 4) and np.isfinite(f.quat).all()
        assert f.euler_deg.shape == (3,) and f.lin_acc.shape == (3,)
        assert cls.__name__ in repr(f)
    m = orient.Madgwick()
    assert m.update([0, 0, 0], [0, 0, -9.8], dt=0.01) is None
    assert m.sigma_deg is None and m.bias is None
    e = orient.Ekf(gyro_noise_dps_rt_hz=0.007, mag_delay_s=0.0, rate_hz=100)
    e.update([0, 0, 0], [0, 0, -9.81], [20, 0, 40])
    assert e.bias is not None and e.sigma_deg is not None


def test_calibration_load_save_apply(tmp_path):
    cal = orient.Calibration.load(CAL_EXAMPLE)
    assert cal.raw_units["acc"] == "counts"
    out = tmp_path / "cal.toml"
    cal.save(out)
    again = orient.Calibration.load(out)
    assert again.to_toml() == cal.to_toml()
    raw_acc = np.array([[-310.0 + 1671.1 * 9.8, 25.5, 402.0]] * 4)
    gyr = np.zeros((4, 3))
    g, a, m = cal.apply(gyr, raw_acc, temp_c=np.full(4, 25.0))
    assert m is None and g.shape == a.shape == (4, 3)
    assert abs(a[0, 0] - 9.8) < 0.05
    text = orient.Calibration.from_toml(cal.to_toml())
    assert text.to_toml() == cal.to_toml()


def test_fuse_with_calibration(excerpt, tmp_path):
    # The identity calibration (every section ideal) changes nothing.
    p = tmp_path / "ideal.toml"
    p.write_text("schema_version = 1\n")
    g, a, m, t = excerpt.gyr[:500], excerpt.acc[:500], excerpt.mag[:500], excerpt.t_s[:500]
    r = orient.fuse(g, a, m, t_s=t, cal=p)
    np.testing.assert_array_equal(r.quat, orient.fuse(g, a, m, t_s=t).quat)


def test_mag_delay(excerpt):
    r = orient.mag_delay(excerpt.gyr, excerpt.mag, t_s=excerpt.t_s)
    assert abs(r.delay_s) < 0.1 and r.sigma_s >= 0 and r.pairs >= 500
    assert str(r).startswith("magnetometer delay behind the gyro")
    assert len(r.report) == 3


def packet(address, words, batch=True):
    data = b"".join(struct.pack(">I", w) for w in words)
    pt = 0x80 | ((0x40 | (len(words) << 2)) if batch else 0)
    body = b"snp" + bytes([pt, address]) + data
    return body + struct.pack(">H", sum(body) & 0xFFFF)


def test_protocol_decode():
    one = struct.unpack(">I", struct.pack(">f", 1.5))[0]
    capture = b"\x00garbage" + packet(0x61, [one, 2, 3]) + packet(0x70, [7], batch=False) + b"snp"
    c = orient.protocol.decode(capture)
    assert len(c) == 2
    p = c[0]
    assert p.address == 0x61 and p.has_data and p.is_batch and not p.command_failed
    assert p.registers == [(0x61, one), (0x62, 2), (0x63, 3)]
    assert p.floats()[0] == 1.5
    assert c[1].registers == [(0x70, 7)]
    assert c.stats["packets"] == 2 and c.stats["bytes_skipped"] >= 8
    bad = bytearray(packet(0x61, [1]))
    bad[-1] ^= 0xFF
    assert len(orient.protocol.decode(bytes(bad))) == 0


def test_help_explains_units_and_frames():
    doc = orient.fuse.__doc__
    for word in ("rad/s", "m/s²", "µT", "NED", "sensor-to-earth", "w x y z"):
        assert word in doc, word


def test_errors_deg_reproduces_the_score(excerpt):
    r = orient.fuse(excerpt.gyr, excerpt.acc, excerpt.mag, t_s=excerpt.t_s)
    e = orient.errors_deg(r.quat, excerpt.ref_quat, frame="ned", ref_frame="enu")
    # The score counts rows with movement = 1 and a reference (NaN rows: reference lost).
    moving = (excerpt.movement == 1) & np.isfinite(excerpt.ref_quat).all(axis=1)
    rmse = np.sqrt(np.mean(e[moving] ** 2, axis=0))
    np.testing.assert_allclose(rmse, orient.fuse_log(EXCERPT, ref_frame="enu").rmse_deg, rtol=1e-9)
    same = orient.errors_deg(excerpt.ref_quat, excerpt.ref_quat, frame="enu")
    assert np.nanmax(same) < 1e-5  # degrees: the rounding of an angle near zero
