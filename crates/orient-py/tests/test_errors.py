"""Bad input gives clear exceptions, never a crash or silent garbage."""

import numpy as np
import pytest

import orient


@pytest.fixture
def rows():
    n = 50
    g = np.zeros((n, 3))
    a = np.tile([0.0, 0.0, -9.81], (n, 1))
    m = np.tile([20.0, 0.0, 40.0], (n, 1))
    t = np.arange(n) / 100.0
    return g, a, m, t


def test_wrong_shapes(rows):
    g, a, m, t = rows
    with pytest.raises(ValueError, match=r"gyr must be an N×3 array, got shape \(50, 2\)"):
        orient.fuse(g[:, :2], a, t_s=t)
    with pytest.raises(ValueError, match="acc has 49 rows, gyr has 50"):
        orient.fuse(g, a[:49], t_s=t)
    with pytest.raises(ValueError, match="mag must be an N×3 array"):
        orient.fuse(g, a, m.ravel(), t_s=t)
    with pytest.raises(ValueError, match="t_s must be a vector of N = 50"):
        orient.fuse(g, a, t_s=t[:10])


def test_wrong_dtypes(rows):
    g, a, m, t = rows
    with pytest.raises(TypeError, match="gyr must hold real numbers.*not dtype <U"):
        orient.fuse(g.astype(str), a, t_s=t)
    with pytest.raises(TypeError, match="complex"):
        orient.fuse(g, a.astype(complex), t_s=t)
    with pytest.raises(TypeError, match="gyr is required"):
        orient.fuse(None, a, t_s=t)


def test_nan_and_time(rows):
    g, a, m, t = rows
    bad = g.copy()
    bad[7, 2] = np.nan
    with pytest.raises(ValueError, match=r"gyr\[7\] \(z\) is NaN"):
        orient.fuse(bad, a, t_s=t)
    bad = a.copy()
    bad[3, 0] = np.inf
    with pytest.raises(orient.OrientError, match=r"acc\[3\] \(x\) is inf"):
        orient.fuse(g, bad, t_s=t)
    tt = t.copy()
    tt[10] = tt[9]
    with pytest.raises(ValueError, match=r"t_s\[10\] = .* does not increase"):
        orient.fuse(g, a, t_s=tt)
    with pytest.raises(ValueError, match="give t_s .* or rate_hz"):
        orient.fuse(g, a)
    with pytest.raises(ValueError, match="not both"):
        orient.fuse(g, a, t_s=t, rate_hz=100.0)
    with pytest.raises(ValueError, match="rate_hz must be a positive"):
        orient.fuse(g, a, rate_hz=-5.0)


def test_bad_choices(rows):
    g, a, m, t = rows
    with pytest.raises(ValueError, match="unknown filter 'kalman'"):
        orient.fuse(g, a, t_s=t, filter="kalman")
    with pytest.raises(ValueError, match="frame must be one of ned, enu, nwu"):
        orient.fuse(g, a, t_s=t, frame="ecef")
    with pytest.raises(ValueError, match="smooth works with the ekf filter only"):
        orient.fuse(g, a, t_s=t, filter="madgwick", smooth=True)
    with pytest.raises(ValueError, match="bogus"):
        orient.fuse(g, a, t_s=t, settings={"bogus": 1.0})
    with pytest.raises(ValueError, match="mag_delay_s"):
        orient.fuse(g, a, t_s=t, settings={"mag_delay_s": 5.0})
    with pytest.raises(TypeError, match="settings apply to the ekf"):
        orient.Madgwick(beta=0.1)
    with pytest.raises(ValueError, match="bogus"):
        orient.Ekf(bogus=3)


def test_streaming_errors():
    f = orient.Ekf()
    with pytest.raises(ValueError, match="no sample yet"):
        f.quat
    with pytest.raises(ValueError, match="give dt"):
        f.update([0, 0, 0], [0, 0, -9.81])
    f.update([0, 0, 0], [0, 0, -9.81], t_s=1.0)
    with pytest.raises(ValueError, match="does not increase"):
        f.update([0, 0, 0], [0, 0, -9.81], t_s=1.0)
    with pytest.raises(ValueError, match="is NaN"):
        f.update([0, np.nan, 0], [0, 0, -9.81], dt=0.01)
    with pytest.raises((TypeError, ValueError)):
        f.update([0, 0], [0, 0, -9.81], dt=0.01)


def test_file_errors_carry_file_line_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                 "0.00,0,0,0,0,0,-9.81\n"
                 "0.01,0,abc,0,0,0,-9.81\n")
    with pytest.raises(orient.OrientError) as e:
        orient.read_log(p)
    assert e.value.file == str(p) and e.value.line == 3 and e.value.column == "gyr_y"
    assert "line 3" in str(e.value) and "abc" in str(e.value)
    with pytest.raises(orient.OrientError) as e:
        orient.fuse_log(p)
    assert e.value.line == 3
    with pytest.raises(orient.OrientError) as e:
        orient.read_log(tmp_path / "missing.csv")
    assert e.value.file.endswith("missing.csv") and e.value.line is None
    q = tmp_path / "nogyr.csv"
    q.write_text("t_s,acc_x,acc_y,acc_z\n0,0,0,9.8\n")
    # read_log reads what the log has (a calibration recording may lack the gyro), fusion
    # needs it.
    assert orient.read_log(q).gyr is None
    with pytest.raises(orient.OrientError, match="missing required column `gyr_x`") as e:
        orient.fuse_log(q)
    assert e.value.line == 1 and e.value.column == "gyr_x"
    c = tmp_path / "bad.toml"
    c.write_text("schema_version = 1\n[accelerometer]\nsensitivity = [0, 1]\n")
    with pytest.raises(orient.OrientError, match="bad.toml"):
        orient.Calibration.load(c)


def test_protocol_decode_type():
    with pytest.raises(TypeError, match="decode takes bytes"):
        orient.protocol.decode("snp")


def test_messages_name_the_keywords_not_the_cli_flags(tmp_path):
    p = tmp_path / "ms.csv"
    p.write_text("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                 + "".join(f"{i * 0.01:.2f},0,0,0,0,0,9.8\n" for i in range(50)))
    with pytest.raises(orient.OrientError) as e:
        orient.fuse_log(p, rate_hz=100)
    assert "rate_hz=100" in str(e.value) and "drop rate_hz" in str(e.value)
    with pytest.raises(orient.OrientError) as e:
        orient.read_log(p, units="acc=furlongs")
    assert str(e.value).startswith("units: ")
    with pytest.raises(orient.OrientError) as e:
        orient.fuse_log(p, filter="madgwick", smooth=True)
    assert str(e.value).startswith("smooth=True works with the ekf filter only")
    with pytest.raises(orient.OrientError) as e:
        orient.fuse_log(p, filter="madgwick", settings={"mag_delay_s": 0.01})
    assert str(e.value).startswith("settings applies to the ekf filter only")
    # No message of these names a CLI flag.
    for f in (lambda: orient.fuse_log(p, rate_hz=100),
              lambda: orient.read_log(p, units="acc=furlongs"),
              lambda: orient.fuse_log(p, filter="madgwick", smooth=True)):
        with pytest.raises(orient.OrientError) as e:
            f()
        assert " --" not in " " + str(e.value), str(e.value)
