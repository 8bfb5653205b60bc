"""Shared fixtures: the repository's examples, the CLI binary for comparisons, and one room
run (count 50) shared by the tests that read its report."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def cli_binary():
    """The `smallgain` binary built by cargo (SMALLGAIN_BIN, else CARGO_TARGET_DIR or target/)."""
    env = os.environ.get("SMALLGAIN_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "smallgain"


@pytest.fixture(scope="session")
def smallgain_bin():
    b = cli_binary()
    if not b.exists():
        if os.environ.get("SMALLGAIN_BIN"):
            pytest.fail(f"SMALLGAIN_BIN={b} does not exist")
        pytest.skip(f"no CLI binary at {b} (cargo build --release -p smallgain)")
    return b


def room_tables(count):
    """examples/room.toml as the builder's keyword tables, with `count` rooms."""
    with open(EXAMPLES / "room.toml", "rb") as f:
        doc = tomllib.load(f)
    doc["network"]["count"] = count
    return doc


@pytest.fixture(scope="session")
def room_run(tmp_path_factory):
    """The room network with 50 rooms, built in Python and run on worker processes, with the
    paper's SOS form alone (so the certificate has a polynomial barrier to evaluate)."""
    import smallgain

    tables = room_tables(50)
    name = tables.pop("name")
    case = smallgain.Case(name, **tables)
    out = tmp_path_factory.mktemp("room50")
    report = case.run(workers=2, out=out, progress=True, forms="sos")
    return case, report


def run_cli(binary, *args, cwd=None):
    return subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})

