#!/usr/bin/env python3
"""Per-trial result tables (markdown) for crates/orient-bench/results/README.md.

Inputs: the output of the `sweep` example with `--trials` for the default EKF (forward), the
same with `--smooth`, optionally an older forward run to compare with, and the JSON that
`compare_peers.sh DIR --json OUT` writes (VQF online and offline).

    python3 results_tables.py --ekf EKF.txt --smooth SMOOTH.txt [--before OLD.txt] \
        --peers broad.json tyrex.json > tables.md
"""
import argparse
import json
import re

HEAD = re.compile(r"^\s+(\S+)\s+([\d.]+)/\s*([\d.]+)/\s*([\d.]+)\s+([\d.]+)\s+([\d.]+)")
ROW = re.compile(r"^\s{4}(\S+)" + r"\s+([-\d.]+|NaN)" * 6)


def parse_sweep(path):
    """folder -> trial -> (total, heading, incl, cH, cT, delay_ms)"""
    out, folder = {}, None
    for line in open(path):
        m = ROW.match(line)
        if m and folder:
            out[folder][m.group(1)] = tuple(float(x) for x in m.groups()[1:])
            continue
        m = HEAD.match(line)
        if m:
            folder = m.group(1)
            out.setdefault(folder, {})
    return out


def fmt3(v):
    return f"{v[0]:.2f} / {v[1]:.2f} / {v[2]:.2f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ekf", required=True)
    ap.add_argument("--smooth", required=True)
    ap.add_argument("--before")
    ap.add_argument("--peers", nargs="+", default=[])
    a = ap.parse_args()
    ekf, sm = parse_sweep(a.ekf), parse_sweep(a.smooth)
    before = parse_sweep(a.before) if a.before else {}
    peers = {}
    for p in a.peers:
        d = json.load(open(p))
        for k in ("VQF 9D", "offline VQF 9D"):
            peers.setdefault(k, {}).update(d.get(k, {}))
    for folder, trials in ekf.items():
        print(f"### {folder} ({len(trials)} trials)\n")
        cols = ["trial", "ekf (default) total / heading / incl", "3σ heading / tilt %", "mag delay ms"]
        if before:
            cols.append("ekf before")
        cols += ["VQF 2.1.2", "ekf ÷ VQF", "smoothed", "offline VQF"]
        print("| " + " | ".join(cols) + " |")
        print("|" + "---|" * len(cols))
        acc = {k: [] for k in ("e", "b", "v", "s", "o", "ch", "ct", "r")}
        for t, v in trials.items():
            cells = [t, fmt3(v), f"{v[3]:.0f} / {v[4]:.0f}", f"{v[5]:.1f}"]
            acc["e"].append(v[:3]); acc["ch"].append(v[3]); acc["ct"].append(v[4])
            if before:
                b = before.get(folder, {}).get(t)
                cells.append(fmt3(b) if b else "")
                if b:
                    acc["b"].append(b[:3])
            q = peers.get("VQF 9D", {}).get(t)
            cells.append(fmt3(q) if q else "")
            if q:
                acc["v"].append(q)
                acc["r"].append(v[0] / q[0])
            cells.append(f"{v[0] / q[0]:.2f}" if q else "")
            s = sm.get(folder, {}).get(t)
            cells.append(fmt3(s) if s else "")
            if s:
                acc["s"].append(s[:3])
            o = peers.get("offline VQF 9D", {}).get(t)
            cells.append(f"{o[0]:.2f}" if o else "")
            if o:
                acc["o"].append(o[0])
            print("| " + " | ".join(cells) + " |")

        def m3(xs):
            return fmt3([sum(x[i] for x in xs) / len(xs) for i in range(3)]) if xs else ""

        def m(xs):
            return sum(xs) / len(xs) if xs else float("nan")

        cells = ["**mean**", f"**{m3(acc['e'])}**", f"{m(acc['ch']):.1f} / {m(acc['ct']):.1f}", ""]
        if before:
            cells.append(m3(acc["b"]))
        cells += [m3(acc["v"]), f"{max(acc['r']):.2f} (worst)" if acc["r"] else "", m3(acc["s"]),
                  f"{m(acc['o']):.2f}"]
        print("| " + " | ".join(cells) + " |\n")


if __name__ == "__main__":
    main()
