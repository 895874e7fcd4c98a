#!/usr/bin/env python3
"""Leave-one-folder-out and leave-one-group-out checks of the EKF's tuned defaults.

For each setting and a grid of values around its default, runs the `sweep` example once over
the data folders (per-trial BROAD-metric RMSE), then asks, for every held-out part of the data,
which value the *rest* of the data would have chosen and what that choice scores on the held-out
part, next to the default's score there. A default is sound when the held-out choices stay in
the middle of the good range and the held-out score of the choice is no better than the
default's by more than noise.

Groups: each folder is one group for leave-one-folder-out. For leave-one-group-out, BROAD trials
are grouped by kind (undisturbed rotation, undisturbed translation, disturbed) and smartphone
trials by phone model (the sensor, which is what a user changes) and, separately, by motion.

Usage (standard library only):
    python3 logo.py [--sweep PATH] [--out FILE.md] [--smooth] DIR... [--param NAME=v1,v2,...]...
        [--default NAME=VALUE]...
Without --param, the settings listed in DEFAULT_GRID are checked.
"""
import argparse
import collections
import os
import re
import subprocess
import sys

DEFAULT_GRID = {
    "acc_consistency_gain": "0.25,0.5,1,2,4",
    "mag_consistency_gain": "0.025,0.05,0.1,0.2,0.4",
    "gyro_scale_noise_rt_s": "0.00075,0.0015,0.003,0.006,0.012",
    "mag_heading_noise_deg_rt_hz": "0.0375,0.075,0.15,0.3,0.6",
    "acc_noise_deg_rt_hz": "0.00625,0.0125,0.025,0.05,0.1",
    "acc_lpf_tau_s": "0.5,1,2,4,8",
    "gyro_bias_init_dps": "0.125,0.25,0.5,1,2",
    "mag_delay_window_s": "5,10,15,30,60",
    "mag_innovation_gate_sigma": "3,4,5,7,10",
    "init_heading_sigma_deg": "10,20,30,60,90",
    "mag_start_window_s": "3,6,12,24,48",
}

DEFAULTS = {
    "acc_consistency_gain": "1",
    "mag_consistency_gain": "0.1",
    "gyro_scale_noise_rt_s": "0.003",
    "mag_heading_noise_deg_rt_hz": "0.15",
    "acc_noise_deg_rt_hz": "0.025",
    "acc_lpf_tau_s": "2",
    "gyro_bias_init_dps": "0.5",
    "mag_delay_window_s": "15",
    "mag_innovation_gate_sigma": "5",
    "init_heading_sigma_deg": "30",
    "mag_start_window_s": "12",
}

ROW = re.compile(r"^\s{4}(\S+)\s+([-\d.NaN]+)\s+([-\d.NaN]+)\s+([-\d.NaN]+)")
HEAD = re.compile(r"^(\S+)=(\S+)\s+(\S+)\s+")


def kind_groups(folder, trial):
    """The leave-one-group-out groups of a trial: (scheme, group) pairs."""
    if "broad" in folder:
        if "_disturbed_" in f"_{trial}":
            k = "broad:disturbed"
        elif "translation" in trial:
            k = "broad:undisturbed-translation"
        else:
            k = "broad:undisturbed-rotation"
        return [("sensor", "broad"), ("motion", k)]
    parts = trial.split("_")
    phone = parts[1] if len(parts) > 1 else "?"
    motion = parts[-1] if parts else "?"
    return [("sensor", f"phone:{phone}"), ("motion", f"phone:{motion}")]


def run_sweep(sweep, dirs, name, values, smooth=False):
    cmd = [sweep, *dirs, "--trials", "--grid", f"{name}={values}"] + (["--smooth"] if smooth else [])
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    res = collections.defaultdict(dict)  # value -> (folder, trial) -> total
    value = folder = None
    for line in out.splitlines():
        m = HEAD.match(line)
        if m and m.group(1) == name:
            value, folder = m.group(2), m.group(3)
            continue
        m = ROW.match(line)
        if m and value is not None:
            res[value][(folder, m.group(1))] = float(m.group(2))
    return res


def mean(xs):
    xs = [x for x in xs if x == x]
    return sum(xs) / len(xs) if xs else float("nan")


def score(res_v, keys):
    """Mean over folders of the folder mean total RMSE (each folder weighs the same)."""
    by_folder = collections.defaultdict(list)
    for k in keys:
        if k in res_v:
            by_folder[k[0]].append(res_v[k])
    return mean([mean(v) for v in by_folder.values()])


def analyse(name, res, default):
    values = list(res.keys())
    keys = sorted({k for v in res.values() for k in v})
    lines = [f"### `{name}` (default {default})", ""]
    folders = sorted({k[0] for k in keys})
    hdr = "| value | " + " | ".join(folders) + " | both |"
    lines += [hdr, "|" + "---|" * (len(folders) + 2)]
    for v in values:
        cells = [f"{score(res[v], [k for k in keys if k[0] == f]):.3f}" for f in folders]
        mark = " (default)" if v == default else ""
        lines.append(f"| {v}{mark} | " + " | ".join(cells) + f" | {score(res[v], keys):.3f} |")
    lines.append("")
    # Held-out parts: each folder, then each group of each scheme.
    parts = [("folder", f, [k for k in keys if k[0] == f]) for f in folders]
    groups = collections.defaultdict(list)
    for k in keys:
        for scheme, g in kind_groups(*k):
            groups[(scheme, g)].append(k)
    parts += [(s, g, ks) for (s, g), ks in sorted(groups.items())]
    lines += [
        "| held out | trials | chosen on the rest | held-out score of the choice | of the default |",
        "|---|---|---|---|---|",
    ]
    worse = 0
    for scheme, g, held in parts:
        rest = [k for k in keys if k not in set(held)]
        if not rest:
            continue
        chosen = min(values, key=lambda v: score(res[v], rest))
        sc, sd = score(res[chosen], held), score(res[default], held) if default in res else float("nan")
        worse += sc > sd + 1e-9
        lines.append(f"| {scheme} {g} | {len(held)} | {chosen} | {sc:.3f} | {sd:.3f} |")
    lines.append("")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--sweep", default=os.path.join(here, "../../../target/release/examples/sweep"))
    ap.add_argument("--out")
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--smooth", action="store_true", help="check the offline smoother's settings")
    ap.add_argument("--default", action="append", default=[], help="NAME=VALUE: the default to compare with")
    ap.add_argument("dirs", nargs="+")
    a = ap.parse_args()
    if not os.path.exists(a.sweep):
        sys.exit(f"{a.sweep} not found: build it with `cargo build --release -p orient-bench --example sweep`")
    grid = dict(p.split("=", 1) for p in a.param) if a.param else DEFAULT_GRID
    out = ["# Leave-one-folder-out and leave-one-group-out checks of the EKF defaults", "",
           "Score: mean over folders of the mean total RMSE (°, BROAD metric) of the trials in the part.",
           ""]
    for name, values in grid.items():
        print(f"sweeping {name} = {values}", file=sys.stderr)
        res = run_sweep(a.sweep, a.dirs, name, values, a.smooth)
        defaults = dict(DEFAULTS, **dict(d.split("=", 1) for d in a.default))
        out += analyse(name, res, defaults.get(name, ""))
    text = "\n".join(out) + "\n"
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    main()
