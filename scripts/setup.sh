#!/usr/bin/env bash
# Installs the system packages orient needs on a fresh Debian machine (idempotent).
# Beyond the Rust toolchain (serialport is built without libudev, plots use a bundled font) only
# QEMU is needed: orient-ffi's test runs the f32 EKF on an emulated Cortex-M4F
# (qemu-system-arm, machine mps2-an386). This script is where every system dependency goes, so
# that CI and a new user's machine get it from the project's own files.
set -euo pipefail
need=(qemu-system-arm)
missing=()
for p in "${need[@]+"${need[@]}"}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "system packages: ok"
