"""The cost per sample of orient.fuse (9D EKF, every output) against vqf.VQF.updateBatch on the
same arrays, in the same process (the best of several interleaved runs of each)."""

import time

import numpy as np
import pytest

import orient


def best_ns(f, n, rounds):
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return 1e9 * best / n


def test_fuse_costs_about_what_vqf_costs(trial06):
    vqf = pytest.importorskip("vqf")
    log = orient.read_log(trial06)
    n, dt = len(log), float(np.median(np.diff(log.t_s)))
    ours, theirs = [], []
    for _ in range(3):  # interleaved: both see the same machine load
        ours.append(best_ns(lambda: orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s), n, 2))
        theirs.append(best_ns(lambda: vqf.VQF(dt).updateBatch(log.gyr, log.acc, log.mag), n, 2))
    o, v = min(ours), min(theirs)
    print(f"\nper sample on {trial06.name} ({n} rows): orient.fuse (ekf 9D, all outputs) "
          f"{o:.0f} ns, vqf.VQF.updateBatch (9D) {v:.0f} ns, ratio {o / v:.2f}")
    # A guard against gross regressions only: a shared CI machine's load makes timings noisy.
    assert o < 2.5 * v
