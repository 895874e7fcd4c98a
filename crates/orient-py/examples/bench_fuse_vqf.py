"""The cost per sample of ``orient.fuse`` (9D EKF, default outputs) against
``vqf.VQF(dt).updateBatch`` (9D, VQF's defaults) on the same arrays, in the same process.

    pip install crates/orient-py vqf
    python crates/orient-py/examples/bench_fuse_vqf.py ../shared/data/broad/06_undisturbed_fast_rotation_A.csv

Both run on the arrays of ``orient.read_log`` (float64, C-contiguous; VQF gets the
magnetometer with its NaN rows filled by the last sample, as it needs one on every row). The
runs alternate (orient, VQF, orient, …) so that both see the same machine load, and each
number is the best of the rounds: wall time (``time.perf_counter``) and the CPU time of this
thread (``time.thread_time``; both filters run on the calling thread). The ratio is orient
over VQF; below 1 orient is the cheaper. ``orient.fuse`` computes the Euler angles when
``euler_deg`` is first read (VQF gives none): the last line is the cost with them.
"""

import argparse
import time

import numpy as np

import orient


def best(f, rounds):
    wall, cpu = float("inf"), float("inf")
    for _ in range(rounds):
        w0, c0 = time.perf_counter(), time.thread_time()
        f()
        c1, w1 = time.thread_time(), time.perf_counter()
        wall, cpu = min(wall, w1 - w0), min(cpu, c1 - c0)
    return wall, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trial", help="a BROAD trial (or any log with gyr, acc, mag)")
    ap.add_argument("--rounds", type=int, default=15, help="interleaved rounds (default 15)")
    a = ap.parse_args()

    import vqf

    log = orient.read_log(a.trial)
    n = len(log)
    dt = float(np.median(np.diff(log.t_s)))
    mag = log.mag.copy()
    for i in range(1, n):
        if np.isnan(mag[i]).any():
            mag[i] = mag[i - 1]

    def ours():
        orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s)

    def theirs():
        vqf.VQF(dt).updateBatch(log.gyr, log.acc, mag)

    def with_euler():
        orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s).euler_deg

    ours(), theirs(), with_euler()  # warm up (page faults, first allocations)
    o = [float("inf")] * 2
    v = [float("inf")] * 2
    e = [float("inf")] * 2
    for _ in range(a.rounds):
        o = [min(x, y) for x, y in zip(o, best(ours, 1))]
        v = [min(x, y) for x, y in zip(v, best(theirs, 1))]
        e = [min(x, y) for x, y in zip(e, best(with_euler, 1))]
    ns = lambda s: 1e9 * s / n  # noqa: E731
    print(f"{a.trial}: {n} samples, best of {a.rounds} interleaved rounds, ns per sample")
    print(f"  orient.fuse (ekf 9D, default outputs)  wall {ns(o[0]):6.0f}  thread CPU {ns(o[1]):6.0f}")
    print(f"  vqf.VQF.updateBatch (9D)               wall {ns(v[0]):6.0f}  thread CPU {ns(v[1]):6.0f}")
    print(f"  ratio orient / VQF                     wall {o[0] / v[0]:6.2f}  thread CPU {o[1] / v[1]:6.2f}")
    print(f"  orient.fuse, then .euler_deg read      wall {ns(e[0]):6.0f}  thread CPU {ns(e[1]):6.0f}"
          f"  (ratio {e[1] / v[1]:.2f})")


if __name__ == "__main__":
    main()
