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
    wheel = os.environ.get("SMALLGAIN_WHEEL")
    if not wheel:
        pytest.skip("SMALLGAIN_WHEEL not set (deploy/test.sh sets it to the wheel it built)")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check",
                        wheel], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    code = ("import smallgain, numpy; c = smallgain.load(%r); "
            "print(c.count, smallgain.__version__)") % str(
                __import__("conftest").EXAMPLES / "room.toml")
    r = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[0] == "1000"
