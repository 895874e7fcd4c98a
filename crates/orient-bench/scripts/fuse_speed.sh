#!/usr/bin/env bash
# Rows per second of `orient fuse` end to end, for several builds of the binary, their runs
# interleaved (A B C A B C ...) so that a change of the machine's load hits all alike.
#
#   scripts/fuse_speed.sh LOG.csv RUNS BINARY... [-- FUSE_ARGS...]
#
# Each run is `BINARY fuse LOG.csv -o OUT --frame enu FUSE_ARGS`, timed by GNU time (wall, user
# and system seconds), with the output removed before the run (so no run pays for replacing an
# older file). Prints one line per run and, per binary, the median and the best wall time and
# the rows per second they give. The outputs of the last round stay in $OUT_DIR (default
# /tmp/fuse_speed) as BINARY_NAME.csv, for `cmp`. A long LOG.csv is made by concat_trials.py.
set -euo pipefail
log=$1 runs=$2
shift 2
bins=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do bins+=("$1"); shift; done
[ "${1:-}" = "--" ] && shift
out_dir=${OUT_DIR:-/tmp/fuse_speed}
mkdir -p "$out_dir"
rows=$(( $(wc -l < "$log") - 1 ))
declare -A walls
for ((r = 1; r <= runs; r++)); do
  for b in "${bins[@]}"; do
    out="$out_dir/$(basename "$b").csv"
    rm -f "$out"
    /usr/bin/time -o "$out_dir/time.txt" -f "%e %U %S" "$b" fuse "$log" -o "$out" --frame enu "$@" >/dev/null 2>&1
    read -r wall user sys < "$out_dir/time.txt"
    printf '%-28s run %d: wall %6.2f s  user %6.2f s  sys %5.2f s\n' "$(basename "$b")" "$r" "$wall" "$user" "$sys"
    walls[$b]+="$wall "
  done
done
echo "$rows rows:"
for b in "${bins[@]}"; do
  python3 - "$(basename "$b")" "$rows" ${walls[$b]} <<'PY'
import statistics, sys
name, rows, w = sys.argv[1], int(sys.argv[2]), [float(x) for x in sys.argv[3:]]
m, lo = statistics.median(w), min(w)
print(f"  {name:<28} median {m:6.2f} s ({rows / m:9.0f} rows/s), best {lo:6.2f} s ({rows / lo:9.0f} rows/s)")
PY
done
