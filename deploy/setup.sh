#!/usr/bin/env bash
# Installs what building smallgain needs on a fresh Debian machine (idempotent, quiet when done).
# Clarabel's SDP cones need LAPACK: we link Debian's OpenBLAS (see ../shared/notes/rust-stack.md).
# mona is used only by the LTLf cross-check test (worker/spec/tests/mona_crosscheck.rs).
set -euo pipefail
need=()
for pkg in libopenblas-dev libgfortran-12-dev pkg-config mona; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ "${#need[@]}" -gt 0 ]; then
  echo "setup: installing ${need[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found (install Rust with rustup)" >&2; exit 1; }
