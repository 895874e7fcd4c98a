#!/bin/sh
# Instructions per sample of VQF's C++ and of orient's EKF on one BROAD trial, counted by
# callgrind, like for like (issue 13 item 4). VQF's sources come from the `vqf` package on PyPI
# (its wheel bundles them), installed into the venv of compare_peers.sh; the driver
# vqf_cpp_driver.cpp is compiled with the system g++ at -O2 (and, with ARCH=x86-64-v3, for
# AVX2/FMA, orient's example too).
# Usage: vqf_cpp_cost.sh [TRIAL.csv]   (installs valgrind and g++ if missing; needs python3, cargo)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
trial=${1:-"$root/../shared/data/broad/06_undisturbed_fast_rotation_A.csv"}
# The two system tools it needs beyond the Rust toolchain (Debian), installed when missing.
for p in valgrind g++; do
    if ! command -v "$p" > /dev/null 2>&1; then
        apt-get update -qq && apt-get install -y -qq --no-install-recommends valgrind g++
        break
    fi
done
venv=${VENV:-"$here/.venv"}
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet numpy "vqf==2.1.2" "imufusion==1.3.3"
fi
src=$("$venv/bin/python" -c 'import os, vqf; print(os.path.join(os.path.dirname(vqf.__file__), "cpp"))')
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rows=$(($(wc -l < "$trial") - 1))
march=""
rustflags=""
target_dir="$root/target"
if [ -n "${ARCH:-}" ]; then
    march="-march=$ARCH"
    rustflags="-C target-cpu=$ARCH"
    target_dir="$root/target/arch-$ARCH"
fi
count() { # name, command...: instructions per sample inside the toggled function
    name=$1; toggle=$2; shift 2
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" --toggle-collect="$toggle" "$@" \
        > /dev/null 2> "$work/cg.log"
    ir=$(sed -n 's/.*Collected : \([0-9]*\).*/\1/p' "$work/cg.log")
    echo "$name $(awk -v i="$ir" -v n="$rows" 'BEGIN { printf "%.0f", i / n }')"
}
echo "instructions per sample, $(basename "$trial") ($rows rows), ${ARCH:-baseline x86-64}"
for o in 0 1 2 3; do
    g++ -O2 $march -DOUTPUTS=$o -I"$src" -o "$work/vqf$o" "$here/vqf_cpp_driver.cpp" "$src/vqf.cpp" \
        "$src/offline_vqf.cpp" "$src/basicvqf.cpp"
    case $o in
        0) what="VQF::update" ;;
        1) what="VQF::update + getQuat9D" ;;
        2) what="VQF::update + every output (updateBatch's)" ;;
        3) what="offlineVQF (every output)" ;;
    esac
    count "$what:" run_vqf "$work/vqf$o" "$trial"
done
RUSTFLAGS="$rustflags" CARGO_TARGET_DIR="$target_dir" cargo build --quiet --release \
    --manifest-path "$root/Cargo.toml" -p orient-bench --example update_cost
for mode in f64 f32 smooth; do
    count "orient ekf 9D $mode (f64/f32: update with its Estimate; smooth: smooth()):" '*update_cost::run*' \
        "$target_dir/release/examples/update_cost" "$trial" 1 "$mode"
done
