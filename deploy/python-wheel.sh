#!/usr/bin/env bash
# Builds the Python package (python/, `import smallgain`) as a manylinux wheel and installs it
# into the venv of deploy/setup.sh; prints the wheel's path. deploy/run.sh (the main job) and
# deploy/test.sh call it. maturin builds the abi3 extension in the cargo target dir with
# whatever RUSTC_WORKSPACE_WRAPPER / CLIPPY_ARGS the caller exported (test.sh's, so the
# workspace crates compiled for the tests are reused; python/Cargo.toml pins the features that
# would differ), writes a `linux` wheel, and `auditwheel repair` grafts the shared libraries it
# links outside the manylinux policy (OpenBLAS, libgfortran, libquadmath) into
# `smallgain.libs/` and tags the wheel manylinux: it installs with `pip install` on any x86-64
# Linux with glibc at least the tag's (and AVX2+FMA: the build targets haswell).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv}"
target="${CARGO_TARGET_DIR:-$PWD/target}"
out="$target/wheels"
raw="$out/linux"
rm -rf "$out"
mkdir -p "$raw"
[ -x "$venv/bin/maturin" ] || { echo "python-wheel: no maturin in $venv (run deploy/setup.sh tools)" >&2; exit 1; }
# With SMALLGAIN_WHEEL_REUSE=check (deploy/test.sh), a workspace crate compiled a second time
# (another feature set: a new hash in its file name) is an error: the feature pins of
# python/Cargo.toml are out of step with the workspace.
crates() { ls "$target"/release/deps/libsmallgain*.rlib 2>/dev/null | sort; }
before="$(crates)"
"$venv/bin/maturin" build --release -q -m python/Cargo.toml -i "$venv/bin/python" -o "$raw" >&2
if [ "${SMALLGAIN_WHEEL_REUSE:-}" = check ]; then
  extra="$(comm -13 <(echo "$before") <(crates))"
  if [ -n "$extra" ]; then
    echo "python-wheel: maturin compiled workspace crates a second time (features differ from" >&2
    echo "  the workspace build; update the feature pins in python/Cargo.toml):" >&2
    echo "$extra" | sed 's/^/  /' >&2
    exit 1
  fi
fi
# auditwheel finds patchelf (the PyPI wheel, in the venv) on PATH.
PATH="$venv/bin:$PATH" "$venv/bin/auditwheel" repair -w "$out" "$raw"/smallgain-*.whl >"$out/auditwheel.log" 2>&1 \
  || { cat "$out/auditwheel.log" >&2; exit 1; }
wheel="$(ls "$out"/smallgain-*manylinux*.whl)"
"$venv/bin/pip" install -q --disable-pip-version-check --force-reinstall --no-deps "$wheel" >&2
echo "$wheel"
