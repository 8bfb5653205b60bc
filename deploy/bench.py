#!/usr/bin/env python3
"""The benchmark suite: runs every reference benchmark of the project and writes BENCHMARKS.md.

    bash deploy/bench.sh [--runs N] [--only NAME,...] [--out FILE] [--no-peer]

Each benchmark is a whole command of the release binary (wall time, peak RSS from
/usr/bin/time), run N times (default 5, heavy ones fewer) in interleaved rounds with the Python
peer where one exists; the table gives the median, the spread (min-max), the load average
before the rounds, and the ratio to the peer. Every report a run writes is checked by
`smallgain verify` (a benchmark whose report does not verify is marked so). Targets are the
issues' acceptance figures; a missed target is written as missed.

History is in git: this file is regenerated, never appended to.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "smallgain"
PEER = Path(os.environ.get("SMALLGAIN_PEER", ROOT.parent / "shared" / "peers" / "python-clarabel"))
PEER_VENV = Path(os.environ.get("SMALLGAIN_PEER_VENV", Path.home() / ".cache" / "smallgain-peer-venv"))


@dataclass
class Bench:
    """One row of the table: a named command (with `{bin}`, `{tmp}` and case placeholders)."""

    name: str
    what: str
    command: str
    runs: int = 5
    target: str = "—"
    # A function of the median (s) and peak RSS (MB) saying met / missed, or None.
    judge: object = None
    peer: str | None = None  # name of the peer row this one is compared with
    # A report directory to verify (relative to the run's --out), or None.
    verify: bool = True
    times: list = field(default_factory=list)
    rss: list = field(default_factory=list)
    verified: bool | None = None
    note: str = ""


def derived_cases(tmp: Path) -> dict:
    """The derived case files the suite uses (written once per suite run)."""
    ex = ROOT / "examples"
    room = (ex / "room.toml").read_text()
    het = (ex / "room-heterogeneous.toml").read_text()
    cases = {
        "H": ex / "room-heterogeneous.toml",
        "het1000": re.sub(r"(?m)^count = 100$", "count = 1000", het),
        "het1e5": re.sub(r"(?m)^count = 100$", "count = 100000", het),
        "room1e6": re.sub(r"(?m)^count = 1000$", "count = 1000000", room),
        "room1e7": re.sub(r"(?m)^count = 1000$", "count = 10000000", room),
    }
    out = {}
    for key, val in cases.items():
        if isinstance(val, Path):
            out[key] = str(val)
            continue
        # Derived cases live next to the examples' own files they name (relative paths).
        path = ex / f".bench-{key}.toml"
        path.write_text(val)
        out[key] = str(path)
    return out


def suite() -> list[Bench]:
    """Every reference benchmark. `{H}` etc. are the derived cases; `{out}` a fresh directory."""
    lt = lambda limit: (lambda med, rss: "met" if med <= limit else "**missed**")  # noqa: E731
    return [
        Bench("embedded", "the embedded default case (1000 rooms), default forms", "{bin} run --out {out}",
              target="—"),
        Bench("room1000", "examples/room.toml (1000 identical rooms)", "{bin} run examples/room.toml --out {out}"),
        Bench("H-fixed", "100 heterogeneous rooms, fixed controller, SOS form, one class per room",
              "{bin} run {H} --method fixed --forms sos --workers 2 --out {out}", target="≥ 500 rooms/s (≤ 0.2 s)",
              judge=lt(0.2), peer="peer100"),
        Bench("het1000-fixed", "1000 heterogeneous rooms, fixed controller, SOS form",
              "{bin} run {het1000} --method fixed --forms sos --workers 2 --out {out}",
              target="≥ 500 rooms/s (≤ 2 s)", judge=lt(2.0)),
        Bench("H-default", "100 heterogeneous rooms, default search (robust classes)",
              "{bin} run {H} --workers 2 --out {out}", target="≥ 150 rooms/s (≤ 0.67 s)", judge=lt(0.67)),
        Bench("H-search", "100 heterogeneous rooms, per-room search, SOS form",
              "{bin} run {H} --forms sos --workers 2 --out {out}", runs=3),
        Bench("robust1000", "examples/room-heterogeneous-1000.toml (robust classes)",
              "{bin} run examples/room-heterogeneous-1000.toml --workers 2 --out {out}", target="≤ 5 s",
              judge=lt(5.0)),
        Bench("het1e5", "10⁵ heterogeneous rooms (robust classes)", "{bin} run {het1e5} --workers 2 --out {out}",
              runs=3, target="≤ 60 s", judge=lt(60.0)),
        Bench("room1e6", "10⁶ identical rooms", "{bin} run {room1e6} --workers 2 --out {out}", runs=3,
              target="≤ 2.5 s", judge=lt(2.5)),
        Bench("room1e7", "10⁷ identical rooms", "{bin} run {room1e7} --workers 2 --out {out}", runs=3,
              target="≤ 25 s, ≤ 1.5 GB", judge=lambda med, rss: "met" if med <= 25 and rss <= 1536 else "**missed**"),
        Bench("kuramoto", "examples/kuramoto.toml (100 oscillators, non-polynomial)",
              "{bin} run examples/kuramoto.toml --workers 2 --out {out}", runs=3),
        Bench("room-spec", "examples/room-spec.toml (LTLf specification, Theorem 5.6)",
              "{bin} run examples/room-spec.toml --workers 2 --out {out}", runs=3),
        Bench("kuramoto-spec", "examples/kuramoto-spec.toml (specification, degree-4 barriers)",
              "{bin} run examples/kuramoto-spec.toml --workers 2 --out {out}", runs=1),
        Bench("simulate", "Monte Carlo of the embedded case's report (default runs)",
              "{bin} run --out {out} >/dev/null && {bin} simulate {out}/report.json --out {out}/sim", runs=3,
              verify=False),
        Bench("check-room", "`check` of examples/room.toml", "{bin} check examples/room.toml", verify=False),
        Bench("peer100", "Python peer: 100 heterogeneous room SDPs, hand-built for Clarabel, 2 processes",
              "{peer_py} loop100.py --n 100 --procs 2 --no-check --loops 1", verify=False),
    ]


def load_average() -> str:
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "?"


def run_once(b: Bench, cases: dict, tmp: Path) -> None:
    out = Path(tempfile.mkdtemp(dir=tmp, prefix=b.name + "-"))
    cmd = b.command.format(bin=BIN, out=out, peer_py=PEER_VENV / "bin" / "python", **cases)
    cwd = PEER if b.name.startswith("peer") else ROOT
    timefile = out / ".time"
    stdout = out / ".stdout"
    full = ["/usr/bin/time", "-o", str(timefile), "-f", "%e %M", "bash", "-c", f"{cmd} >{stdout}"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.run(full, cwd=cwd, env=env, stderr=subprocess.PIPE, text=True)
    if p.returncode not in (0, 1):  # 1: a run whose bound is trivial still is a measurement
        b.note = f"exit {p.returncode}: {p.stderr.strip().splitlines()[-1][:120] if p.stderr.strip() else ''}"
    wall, rss_kb = timefile.read_text().split()[-2:]
    if b.name.startswith("peer"):
        # The peer's own timed region (its README: imports excluded, pool start-up included).
        m = re.search(r'"wall_s":\s*([0-9.eE+-]+)', stdout.read_text())
        if m:
            wall = m.group(1)
    b.times.append(float(wall))
    b.rss.append(int(rss_kb) / 1024)
    if b.verify and (out / "report.json").exists():
        v = subprocess.run([str(BIN), "verify", str(out / "report.json")], cwd=ROOT, capture_output=True)
        b.verified = (b.verified is not False) and v.returncode == 0
    shutil.rmtree(out, ignore_errors=True)


def machine() -> str:
    model = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = "?"
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f"{kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    return f"{os.cpu_count()} vCPUs ({model}), {mem}, {platform.system()} {platform.release()}, {rustc}"


def fmt_s(x: float) -> str:
    return f"{x:.3f} s" if x < 10 else f"{x:.1f} s"


def table(benches: list[Bench], commit: str, loads: dict) -> str:
    by_name = {b.name: b for b in benches}
    lines = [
        "# Benchmarks",
        "",
        "The current reference table, regenerated by `bash deploy/bench.sh` (deploy/bench.py); its",
        "history is in git. Each row is a whole command of the release binary: wall time and peak",
        "RSS by `/usr/bin/time`, the median and the spread (min–max) of the runs, run in interleaved",
        "rounds; the load average is the one-minute load before the first round (the suite's own",
        "runs included: 1–2 means nothing else ran). `verify` says whether `smallgain verify`",
        "passed on every report the rows wrote. Speed is measured here, never asserted in tests.",
        "",
        f"Machine: {machine()}. Commit: `{commit}`.",
        "",
        "| benchmark | what | command | runs | median | spread | peak RSS | load | verify | target | peer ratio |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for b in benches:
        if not b.times:
            continue
        med = statistics.median(b.times)
        rss = max(b.rss)
        judged = b.judge(med, rss) if b.judge else ""
        target = f"{b.target} {judged}".strip() if b.target != "—" else "—"
        ratio = "—"
        if b.peer and by_name.get(b.peer) and by_name[b.peer].times:
            ratio = f"peer / smallgain = {statistics.median(by_name[b.peer].times) / med:.2f}×"
        ver = "—" if b.verified is None else ("yes" if b.verified else "**no**")
        cmd = b.command.replace("{bin}", "smallgain").replace("{out}", "OUT").replace("{peer_py}", "python")
        cmd = re.sub(r"\{(\w+)\}", r"\1", cmd)
        note = f" ({b.note})" if b.note else ""
        lines.append(
            f"| {b.name} | {b.what}{note} | `{cmd}` | {len(b.times)} | {fmt_s(med)} | "
            f"{fmt_s(min(b.times))}–{fmt_s(max(b.times))} | {rss:.0f} MB | {loads.get(b.name, '?')} | {ver} | "
            f"{target} | {ratio} |"
        )
    lines += [
        "",
        "Derived cases: `H` = examples/room-heterogeneous.toml (100 rooms); `het1000`, `het1e5` = it",
        "with `count = 1000`, `100000`; `room1e6`, `room1e7` = examples/room.toml with `count =",
        "1000000`, `10000000`. The peer is ../shared/peers/python-clarabel (`loop100.py`, one SDP per",
        "room with a fixed κ; its README says what differs); its time is its",
        "own timed region (`wall_s`: the loop with its process pool, imports excluded), ours the",
        "whole command.",
        "",
    ]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=None, help="runs per benchmark (default: each row's own)")
    ap.add_argument("--only", default="", help="comma-separated benchmark names")
    ap.add_argument("--out", default=str(ROOT / "BENCHMARKS.md"))
    ap.add_argument("--no-peer", action="store_true")
    args = ap.parse_args()
    if not BIN.exists():
        print(f"bench: {BIN} not found (cargo build --release first)", file=sys.stderr)
        return 2
    benches = suite()
    if args.only:
        keep = set(args.only.split(","))
        benches = [b for b in benches if b.name in keep]
    if args.no_peer or not (PEER_VENV / "bin" / "python").exists() or not PEER.exists():
        benches = [b for b in benches if not b.name.startswith("peer")]
    if args.runs:
        for b in benches:
            b.runs = args.runs
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    loads: dict = {}
    with tempfile.TemporaryDirectory(prefix="smallgain-bench-") as t:
        tmp = Path(t)
        cases = derived_cases(tmp)
        try:
            rounds = max(b.runs for b in benches) if benches else 0
            for r in range(rounds):
                for b in benches:
                    if r < b.runs:
                        loads.setdefault(b.name, load_average())
                        print(f"bench: {b.name} round {r + 1}/{b.runs}", file=sys.stderr, flush=True)
                        run_once(b, cases, tmp)
        finally:
            for p in (ROOT / "examples").glob(".bench-*.toml"):
                p.unlink()
    Path(args.out).write_text(table(benches, commit, loads))
    print(f"bench: wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
