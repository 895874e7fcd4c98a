#!/usr/bin/env bash
# Installs the system packages orient needs on a fresh Debian machine (idempotent).
# Beyond the Rust toolchain (serialport is built without libudev, plots use a bundled font) only
# libsqlite3-dev is needed: orient-io reads ROS 2 .db3 bags through the system's sqlite library
# (linking it costs no C compile, unlike a bundled sqlite). Any future system dependency goes here,
# so that CI and a new user's machine get it from the project's own files.
set -euo pipefail
need=(libsqlite3-dev)
missing=()
for p in "${need[@]+"${need[@]}"}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  apt-get update -qq && apt-get install -y -qq "${missing[@]}"
fi
echo "system packages: ok"
