"""orient.fuse equals `orient fuse` on the same data, row by row."""

import subprocess

import numpy as np
import pytest

import orient

from conftest import EXCERPT


def run_cli(cli, path, tmp_path, *args):
    out = tmp_path / "fused.csv"
    subprocess.run([cli, "fuse", str(path), "-o", str(out), *args], check=True,
                   capture_output=True)
    with open(out) as f:
        header = f.readline().strip().split(",")
    data = np.genfromtxt(out, delimiter=",", skip_header=1)
    return {h: data[:, i] for i, h in enumerate(header)}


def max_diffs(c, r):
    """Largest absolute difference per output group (NaN where both are empty)."""
    def d(a, b):
        both_nan = np.isnan(a) & np.isnan(b)
        return float(np.max(np.where(both_nan, 0.0, np.abs(a - b))))
    q = np.column_stack([c[k] for k in ("qw", "qx", "qy", "qz")])
    e = np.column_stack([c[k] for k in ("yaw_deg", "pitch_deg", "roll_deg")])
    s = np.column_stack([c[k] for k in ("sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg")])
    b = np.column_stack([c[f"bias_{a}_dps"] for a in "xyz"])
    la = np.column_stack([c[f"lin_acc_{a}_m_s2"] for a in "xyz"])
    out = {
        "t_s": d(c["t_s"], r.t_s),
        "quat": d(q, r.quat),
        "euler_deg": d(e, r.euler_deg),
        "sigma_deg": d(s, r.sigma_deg),
        "gyro_bias": d(b, r.gyro_bias),
        "lin_acc": d(la, r.lin_acc),
    }
    for k, v in r.flags.items():
        out[k] = float(np.max(np.abs(c[k] - v.astype(float))))
    return out


def test_fuse_equals_cli_on_broad_trial_06(cli, trial06, tmp_path):
    c = run_cli(cli, trial06, tmp_path)
    log = orient.read_log(trial06)
    r = orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s)
    assert len(r) == len(c["t_s"]) == len(log)
    d = max_diffs(c, r)
    print("max abs diff vs orient fuse (trial 06):", d)
    # The angles in degrees to 1e-6° in every row (the CSV holds every digit: in fact 0).
    assert d["euler_deg"] <= 1e-6 and d["sigma_deg"] <= 1e-6
    assert all(v <= 1e-9 for k, v in d.items() if k not in ("euler_deg", "sigma_deg")), d


@pytest.mark.parametrize("args,kw", [
    ([], {}),
    (["--smooth", "--frame", "enu"], {"smooth": True, "frame": "enu"}),
    (["--filter", "mahony"], {"filter": "mahony"}),
    (["--set", "mag_delay_s=0.01"], {"settings": {"mag_delay_s": 0.01}}),
])
def test_fuse_equals_cli_on_the_bundled_excerpt(cli, tmp_path, excerpt, args, kw):
    c = run_cli(cli, EXCERPT, tmp_path, *args)
    r = orient.fuse(excerpt.gyr, excerpt.acc, excerpt.mag, t_s=excerpt.t_s, **kw)
    d = max_diffs(c, r)
    assert max(d.values()) <= 1e-9, d


def test_fuse_log_equals_fuse_and_scores(excerpt):
    a = orient.fuse(excerpt.gyr, excerpt.acc, excerpt.mag, t_s=excerpt.t_s, frame="enu")
    b = orient.fuse_log(EXCERPT, frame="enu")
    np.testing.assert_array_equal(a.quat, b.quat)
    np.testing.assert_array_equal(a.sigma_deg, b.sigma_deg)
    total, heading, incl = b.rmse_deg
    assert 0 < total < 10 and 0 < incl < total + 1e-9
    assert a.rmse_deg is None
