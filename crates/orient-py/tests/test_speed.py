"""The cost per sample of orient.fuse (9D EKF, default outputs) against vqf.VQF.updateBatch on
the same arrays, in the same process (the best of several interleaved runs of each; wall time
and the CPU time of the calling thread, which both run on). The measurement itself, with
more rounds: examples/bench_fuse_vqf.py."""

import time

import numpy as np
import pytest

import orient


def timed(f):
    w, c = time.perf_counter(), time.thread_time()
    f()
    return time.perf_counter() - w, time.thread_time() - c


def test_fuse_costs_no_more_than_vqf(trial06):
    vqf = pytest.importorskip("vqf")
    log = orient.read_log(trial06)
    n, dt = len(log), float(np.median(np.diff(log.t_s)))
    ours = [np.inf, np.inf]
    theirs = [np.inf, np.inf]
    for _ in range(6):  # interleaved: both see the same machine load
        ours = np.minimum(ours, timed(lambda: orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s)))
        theirs = np.minimum(theirs, timed(lambda: vqf.VQF(dt).updateBatch(log.gyr, log.acc, log.mag)))
    o, v = 1e9 * ours / n, 1e9 * theirs / n
    print(f"\nper sample on {trial06.name} ({n} rows): orient.fuse (ekf 9D) wall {o[0]:.0f} ns, "
          f"thread CPU {o[1]:.0f} ns; vqf.VQF.updateBatch (9D) wall {v[0]:.0f} ns, thread CPU "
          f"{v[1]:.0f} ns; ratio {o[1] / v[1]:.2f} (CPU)")
    # A guard against regressions only: on a loaded CI machine even CPU time is noisy
    # (measured on the 2-core development VM: 0.97-0.98).
    assert o[1] < 1.25 * v[1]
