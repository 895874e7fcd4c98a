"""Fuse every log of a folder in parallel with Dask's local scheduler and tabulate the scores.

    pip install crates/orient-py "dask[dataframe]" pandas
    python crates/orient-py/examples/dask_folder.py ../shared/data/broad --ref-frame enu

Each log is one task; orient releases the GIL while it fuses, so the threaded scheduler keeps
every core busy (--scheduler processes uses processes instead). Prints one row per log: rows,
RMSE total/heading/inclination (logs with a reference) and the estimated magnetometer delay.
"""

import argparse
from pathlib import Path

import orient


def score(path: str, ref_frame: str) -> dict:
    r = orient.fuse_log(path, frame=ref_frame, ref_frame=ref_frame)
    total, heading, incl = r.rmse_deg if r.rmse_deg else (float("nan"),) * 3
    return {
        "log": Path(path).name,
        "rows": len(r),
        "total_deg": total,
        "heading_deg": heading,
        "inclination_deg": incl,
        "mag_delay_ms": 1e3 * r.mag_delay_s if r.mag_delay_s is not None else float("nan"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--ref-frame", default="enu")
    ap.add_argument("--scheduler", default="threads", choices=["threads", "processes", "sync"])
    a = ap.parse_args()

    import dask
    import pandas as pd

    logs = sorted(str(p) for p in Path(a.folder).glob("*.csv"))
    if not logs:
        raise SystemExit(f"no *.csv in {a.folder}")
    tasks = [dask.delayed(score)(p, a.ref_frame) for p in logs]
    rows = dask.compute(*tasks, scheduler=a.scheduler)
    table = pd.DataFrame(rows).set_index("log")
    print(table.to_string(float_format=lambda x: f"{x:.2f}"))
    print(f"\nmean total RMSE over {len(table)} logs: {table['total_deg'].mean():.2f}°")


if __name__ == "__main__":
    main()
