"""orient against VQF on a BROAD trial: the orientation error over time, plotted.

    pip install crates/orient-py vqf matplotlib
    python crates/orient-py/examples/compare_vqf.py ../shared/data/broad/06_undisturbed_fast_rotation_A.csv

Both filters run 9D with their default settings on the same arrays; the error is the BROAD
total error (the angle between estimate and optical reference, both sensor-to-ENU). VQF's
earth frame is ENU as well. Writes compare_vqf.png (or the path given with --out).
"""

import argparse
import time

import numpy as np

import orient


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trial", help="a BROAD trial (CSV with ref_q* and movement)")
    ap.add_argument("--out", default="compare_vqf.png")
    a = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import vqf

    log = orient.read_log(a.trial)
    dt = float(np.median(np.diff(log.t_s)))
    moving = log.movement == 1

    # VQF needs a magnetometer sample on every row: rows without one repeat the last.
    mag = log.mag.copy()
    for i in range(1, len(mag)):
        if np.isnan(mag[i]).any():
            mag[i] = mag[i - 1]
    start = time.perf_counter()
    ours = orient.fuse(log.gyr, log.acc, log.mag, t_s=log.t_s, frame="enu")
    t_orient = time.perf_counter() - start
    start = time.perf_counter()
    theirs = vqf.VQF(dt).updateBatch(log.gyr, log.acc, mag)["quat9D"]
    t_vqf = time.perf_counter() - start

    fig, ax = plt.subplots(figsize=(11, 4))
    for name, q, secs in (("orient ekf", ours.quat, t_orient), ("VQF", theirs, t_vqf)):
        e = orient.errors_deg(q, log.ref_quat, frame="enu")
        rmse = np.sqrt(np.nanmean(e[moving, 0] ** 2))
        print(f"{name:<11} total RMSE {rmse:5.2f}°  ({1e9 * secs / len(log):.0f} ns per sample)")
        ax.plot(log.t_s, e[:, 0], lw=0.8, label=f"{name} (RMSE {rmse:.2f}°)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("total orientation error (°)")
    ax.set_title(a.trial.rsplit("/", 1)[-1])
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"plot: {a.out}")


if __name__ == "__main__":
    main()
