#!/usr/bin/env bash
# Installs what building and testing smallgain need on a fresh Debian machine (idempotent, quiet
# when done). `setup.sh` installs everything; `setup.sh build` only what compiling and linking
# need; `setup.sh tools` only what the tests need beside the build (deploy/test.sh runs it in
# the background while cargo compiles).
# Clarabel's SDP cones need LAPACK: we link Debian's OpenBLAS (worker/sos/build.rs; see
# ../shared/notes/rust-stack.md), and the binary prefers its serial build at run time
# (libopenblas0-serial; coordinator/cli/build.rs).
# mona is used only by the LTLf cross-check test (worker/spec/tests/mona_crosscheck.rs);
# nats-server (JetStream) only by the many-hosts test (tests/nats.rs).
set -euo pipefail
part="${1:-all}"
case "$part" in all|build|tools) ;; *) echo "setup: unknown part '$part' (all, build or tools)" >&2; exit 2;; esac
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"

apt_install() { # packages not yet installed, then installs them
  local need=() pkg
  for pkg in "$@"; do dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg"); done
  [ "${#need[@]}" -gt 0 ] || return 0
  echo "setup: installing ${need[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
}

if [ "$part" != tools ]; then
  command -v cargo >/dev/null || { echo "setup: cargo not found (install Rust with rustup)" >&2; exit 1; }
  apt_install libopenblas-dev libopenblas0-serial libgfortran-12-dev pkg-config
fi
[ "$part" != build ] || exit 0

# Octave runs the MATLAB export in tests/plots_export.rs (octave-cli; without its recommends:
# 131 packages, ~300 MB installed, about a minute).
apt_install mona nats-server octave
# The Python front (python/, `import smallgain`): a venv with maturin, pytest and numpy, plus
# tqdm, sympy, pandas (Report.to_pandas), the notebook test's nbclient/nbformat/ipykernel, and
# auditwheel with patchelf (deploy/python-wheel.sh makes the wheel manylinux). Kept between
# runs outside the tree ($SMALLGAIN_VENV); rebuilt only when this list changes. deploy/run.sh
# installs the smallgain wheel into it (`$SMALLGAIN_VENV/bin/python -c "import smallgain"`).
venv="${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv}"
py_reqs="maturin>=1.5,<2 pytest numpy tqdm sympy pandas nbclient nbformat ipykernel auditwheel patchelf"
if [ "$(cat "$venv/.smallgain-reqs" 2>/dev/null)" != "$py_reqs" ]; then
  command -v python3 >/dev/null || { echo "setup: python3 not found (needed for python/)" >&2; exit 1; }
  echo "setup: creating the Python venv $venv" >&2
  python3 -m venv "$venv"
  # shellcheck disable=SC2086 # the list is split on purpose
  "$venv/bin/pip" install -q --disable-pip-version-check $py_reqs
  echo "$py_reqs" > "$venv/.smallgain-reqs"
fi
