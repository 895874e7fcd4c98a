#!/bin/sh
# Cost per sample of orient's EKF and of its peers on one BROAD trial, like for like (issue 13
# item 4): instructions counted by callgrind, then CPU time as the fastest of RUNS interleaved
# runs (default 21; RUNS=0 skips it), one pass over the trial each.
# - VQF's C++: the sources the `vqf` wheel from PyPI bundles, installed into the venv of
#   compare_peers.sh; the driver vqf_cpp_driver.cpp compiled with the system g++ at -O2.
# - x-io Fusion's C: the sources of the `imufusion` sdist from PyPI (downloaded into the venv's
#   folder, pinned like compare_peers.sh's); the driver fusion_driver.c compiled with gcc -O2.
# - vqf-rs (the registry's Rust port of VQF): `update_cost`'s `vqfrs` variant, built with the
#   crate's `peers` feature.
# With ARCH=x86-64-v3 the C/C++ and orient are built for AVX2/FMA.
# Usage: vqf_cpp_cost.sh [TRIAL.csv]   (installs valgrind, g++ and gcc if missing; needs python3,
# cargo)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
trial=${1:-"$root/../shared/data/broad/06_undisturbed_fast_rotation_A.csv"}
# The two system tools it needs beyond the Rust toolchain (Debian), installed when missing.
for p in valgrind g++ gcc; do
    if ! command -v "$p" > /dev/null 2>&1; then
        apt-get update -qq && apt-get install -y -qq --no-install-recommends valgrind g++ gcc libc6-dev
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
# Fusion's C sources: the sdist of the imufusion version compare_peers.sh installs (the wheel
# has only the compiled module); `--no-binary imufusion` alone, so that its build
# dependencies still come as wheels.
fusion="$venv/imufusion-1.3.3/Fusion"
if [ ! -f "$fusion/FusionAhrs.c" ]; then
    "$venv/bin/pip" download --quiet --no-deps --no-binary imufusion -d "$venv" "imufusion==1.3.3"
    tar -xzf "$venv/imufusion-1.3.3.tar.gz" -C "$venv"
fi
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
gcc -O2 $march -I"$fusion" -o "$work/fusion" "$here/fusion_driver.c" "$fusion"/*.c -lm
count "Fusion FusionAhrsUpdate + its outputs (f32):" run_fusion "$work/fusion" "$trial"
RUSTFLAGS="$rustflags" CARGO_TARGET_DIR="$target_dir" cargo build --quiet --release \
    --manifest-path "$root/Cargo.toml" -p orient-bench --features peers --example update_cost
uc="$target_dir/release/examples/update_cost"
count "vqf-rs 0.3 update + the outputs of OUTPUTS=2 (f64):" '*update_cost::run*' "$uc" "$trial" 1 vqfrs
for mode in f64 f32 smooth; do
    count "orient ekf 9D $mode (f64/f32: update with its Estimate; smooth: smooth()):" '*update_cost::run*' \
        "$uc" "$trial" 1 "$mode"
done
runs=${RUNS:-21}
[ "$runs" -gt 0 ] || exit 0
# CPU time: the fastest of `runs` interleaved runs of each, one pass over the trial (as the C
# drivers time themselves), ratios to VQF's C++ with the outputs of OUTPUTS=2.
echo "ns per sample, fastest of $runs interleaved runs (one pass each)"
i=0
while [ "$i" -lt "$runs" ]; do
    "$work/vqf2" "$trial" 2>&1 >/dev/null | sed -n 's/.* \([0-9]*\) ns\/sample.*/vqf_cpp \1/p'
    "$work/fusion" "$trial" 2>&1 >/dev/null | sed -n 's/.* \([0-9]*\) ns\/sample.*/fusion \1/p'
    for mode in vqfrs f64 f32; do
        "$uc" "$trial" 1 "$mode" | sed -n "s/.*: \([0-9]*\) ns\/sample.*/$mode \1/p"
    done
    i=$((i + 1))
done | awk '{ if (!($1 in m) || $2 < m[$1]) m[$1] = $2 }
    END {
        split("vqf_cpp fusion vqfrs f64 f32", k, " ")
        split("VQF 2.1.2 C++ (every output)|Fusion 1.3.3 C (f32)|vqf-rs 0.3 (f64)|orient ekf 9D f64|orient ekf 9D f32", name, "|")
        for (i = 1; i <= 5; i++) printf "%-32s %5d ns  %.3fx VQF C++\n", name[i], m[k[i]], m[k[i]] / m["vqf_cpp"]
    }'
