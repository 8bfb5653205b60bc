#!/usr/bin/env bash
# Installs what building smallgain needs on a fresh Debian machine (idempotent, quiet when done).
# Clarabel's SDP cones need LAPACK: we link Debian's OpenBLAS (see ../shared/notes/rust-stack.md),
# and the binary prefers its serial build at run time (libopenblas0-serial; coordinator/cli/build.rs).
# mona is used only by the LTLf cross-check test (worker/spec/tests/mona_crosscheck.rs);
# nats-server (JetStream) only by the many-hosts test (tests/nats.rs).
set -euo pipefail
need=()
for pkg in libopenblas-dev libopenblas0-serial libgfortran-12-dev pkg-config mona nats-server; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ "${#need[@]}" -gt 0 ]; then
  echo "setup: installing ${need[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
# Octave runs the MATLAB export in tests/plots_export.rs (octave-cli; without its recommends:
# 131 packages, ~300 MB installed, about a minute).
if ! command -v octave-cli >/dev/null; then
  echo "setup: installing octave (for the MATLAB export's test)" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends octave >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found (install Rust with rustup)" >&2; exit 1; }
# The Python front (python/, `import smallgain`): a venv with maturin, pytest and numpy, plus
# tqdm, sympy and the notebook test's nbclient/nbformat/ipykernel. Kept between runs outside
# the tree ($SMALLGAIN_VENV); rebuilt only when this list changes.
venv="${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv}"
py_reqs="maturin>=1.5,<2 pytest numpy tqdm sympy nbclient nbformat ipykernel"
if [ "$(cat "$venv/.smallgain-reqs" 2>/dev/null)" != "$py_reqs" ]; then
  command -v python3 >/dev/null || { echo "setup: python3 not found (needed for python/)" >&2; exit 1; }
  echo "setup: creating the Python venv $venv" >&2
  python3 -m venv "$venv"
  # shellcheck disable=SC2086 # the list is split on purpose
  "$venv/bin/pip" install -q --disable-pip-version-check $py_reqs
  echo "$py_reqs" > "$venv/.smallgain-reqs"
fi
