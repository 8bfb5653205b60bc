"""The wheel deploy/test.sh built installs and imports in a fresh venv (SMALLGAIN_WHEEL), and a
panic inside the extension is an exception, not a crash."""

import os
import subprocess
import sys

import pytest

import smallgain
from smallgain import _native


def test_a_panic_is_an_exception_and_the_interpreter_goes_on():
    with pytest.raises(smallgain.InternalError, match="deliberate panic"):
        _native._panic_for_tests()
    assert smallgain.load(__import__("conftest").EXAMPLES / "room.toml").count == 1000


def test_the_wheel_installs_and_imports_in_a_fresh_venv(tmp_path):
    """The manylinux wheel deploy/python-wheel.sh repaired (SMALLGAIN_WHEEL) carries OpenBLAS,
    installs with pip into a fresh venv, imports there and certifies the room case."""
    import zipfile

    wheel = os.environ.get("SMALLGAIN_WHEEL")
    if not wheel:
        pytest.skip("SMALLGAIN_WHEEL not set (deploy/test.sh sets it to the wheel it built)")
    assert "manylinux" in os.path.basename(wheel), wheel
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.startswith("smallgain.libs/libopenblas") for n in names), names
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                        wheel], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    room = __import__("conftest").EXAMPLES / "room.toml"
    # The last line: the count, the outcome, the bound, and whether the OpenBLAS mapped into
    # the process is the wheel's own copy (auditwheel's RPATH), not the system's.
    code = ("import smallgain; c = smallgain.load(%r); r = c.run(workers=1); "
            "own = any('smallgain.libs/libopenblas' in ln for ln in open('/proc/self/maps')); "
            "import sys; sys.stderr.write('%%d %%s %%r %%s\\n' %% (c.count, r.outcome, "
            "r.lower_bound, own))") % str(room)
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    r = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       env={**env, "OPENBLAS_NUM_THREADS": "1"}, timeout=900)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "", r.stdout  # the library prints nothing
    count, outcome, lower, own = r.stderr.split()[-4:]
    assert count == "1000" and outcome == "verified", r.stderr
    assert 0.0 < float(lower) <= 1.0
    assert own == "True", r.stderr
