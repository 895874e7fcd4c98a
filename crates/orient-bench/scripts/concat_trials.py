#!/usr/bin/env python3
"""Concatenates the rows of several BROAD-format trials into one long log, for timing
`orient fuse` end to end (see results/README.md, "End-to-end fuse speed").

    python3 concat_trials.py --rows 1000000 -o /tmp/fuse_big.csv ../shared/data/broad/*.csv

The inputs are taken in the order given, cycling through them again until `--rows` data rows
are written (the last trial is cut there). They must share one header whose first column is
the time `t_s`. Each trial's time stamps are shifted so that it starts one sampling step (its
own first step) after the previous trial ended: the time increases strictly over the whole
file. The time is written with six decimals, as BROAD and the smartphone data write it; every
other field is copied as it is. The output is data made from the inputs: keep it out of the
repository (write it under /tmp).
"""

import argparse
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", help="BROAD-format CSV trials")
    ap.add_argument("-o", "--output", required=True, help="the concatenated CSV")
    ap.add_argument("--rows", type=int, default=1_000_000, help="data rows to write")
    a = ap.parse_args()
    if a.rows <= 0:
        ap.error("--rows must be positive")

    header = None
    written = 0
    end_t = None  # time of the last row written, s
    with open(a.output, "w", newline="\n") as out:
        while written < a.rows:
            before = written
            for path in a.inputs:
                if written >= a.rows:
                    break
                with open(path, newline="") as f:
                    head = f.readline().strip()
                    if header is None:
                        header = head
                        if not header.split(",")[0].strip() == "t_s":
                            sys.exit(f"{path}: the first column is not t_s: {header}")
                        out.write(header + "\n")
                    elif head != header:
                        sys.exit(f"{path}: another header than the first input's:\n{head}\n{header}")
                    rows = [l.rstrip("\r\n") for l in f if l.strip()]
                if len(rows) < 2:
                    sys.exit(f"{path}: fewer than two data rows")
                t0 = float(rows[0].split(",", 1)[0])
                step = float(rows[1].split(",", 1)[0]) - t0
                if not step > 0:
                    sys.exit(f"{path}: the time does not increase on its first rows")
                shift = 0.0 if end_t is None else end_t + step - t0
                for line in rows[: a.rows - written]:
                    t, rest = line.split(",", 1)
                    end_t = float(t) + shift
                    out.write(f"{end_t:.6f},{rest}\n")
                    written += 1
            if written == before:
                sys.exit("no rows in the inputs")
    print(f"{a.output}: {written} rows, {end_t:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
