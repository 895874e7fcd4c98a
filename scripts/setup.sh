#!/usr/bin/env bash
# Installs the system packages orient needs on a fresh Debian machine (idempotent).
# Beyond the Rust toolchain (serialport is built without libudev, plots use a bundled font) two are
# needed. libsqlite3-dev: orient-io reads ROS 2 .db3 bags through the system's sqlite library (linking it
# costs no C compile, unlike a bundled sqlite). qemu-system-arm: orient-ffi's test runs the f32
# EKF on an emulated Cortex-M4F (machine mps2-an386). Every system dependency goes here, so that
# CI and a new user's machine get it from the project's own files.
set -euo pipefail
need=(libsqlite3-dev qemu-system-arm)
missing=()
for p in "${need[@]+"${need[@]}"}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "system packages: ok"
