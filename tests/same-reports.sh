#!/usr/bin/env bash
# Behaviour check for refactors: runs every case in examples/ with two smallgain binaries and
# compares their report.json files after dropping what legitimately differs between runs
# (timings: seconds, synthesis_seconds, verification_seconds; the execution summary; workers).
# A top-level case_source or status that only the new report has is accepted (older [spec]
# reports lacked them). Exit 0 iff every report is the same and every exit code too.
#
#   bash tests/same-reports.sh OLD_BINARY NEW_BINARY [OUT_DIR] [EXAMPLE.toml …]
#
# OLD_BINARY is a build of the revision before the change (e.g. `git worktree add /tmp/old
# REV && cargo build --release` there). Reports go to OUT_DIR/{old,new}/<example>/ (default
# /tmp/same-reports); an old report that already exists is reused, so the old binary runs once.
# Both binaries run with `--workers 2` (the result does not depend on the executor: that is
# tests/runtime.rs's check). Not part of the CI suite: the whole set takes ~15 min on 2 cores.
set -euo pipefail
old=${1:?old binary}
new=${2:?new binary}
out=${3:-/tmp/same-reports}
shift $(( $# < 3 ? $# : 3 ))
cd "$(dirname "$0")/.."
cases=("$@")
[ "${#cases[@]}" -gt 0 ] || cases=(examples/*.toml)
export OPENBLAS_NUM_THREADS=1
status=0
for case in "${cases[@]}"; do
  name=$(basename "$case" .toml)
  for side in old new; do
    bin=$old; [ "$side" = new ] && bin=$new
    dir="$out/$side/$name"
    if [ "$side" = old ] && [ -f "$dir/report.json" ]; then continue; fi
    mkdir -p "$dir"
    # Exit codes 0, 3 and 4 are answers (verified, no certificate, unverified), not failures.
    set +e
    "$bin" run "$case" --out "$dir" --workers 2 >"$dir/stdout" 2>"$dir/stderr"
    echo $? >"$dir/exit"
    set -e
  done
  if python3 - "$out/old/$name" "$out/new/$name" <<'PY'
import json, sys
DROP = {"seconds", "synthesis_seconds", "verification_seconds", "execution", "workers"}
# Top-level fields that older [spec] reports lacked and every report now has.
ADDED = {"case_source", "status"}
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in DROP}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
a, b = sys.argv[1], sys.argv[2]
ea, eb = open(a + "/exit").read().strip(), open(b + "/exit").read().strip()
try:
    ra = strip(json.load(open(a + "/report.json")))
    rb = strip(json.load(open(b + "/report.json")))
    for k in ADDED:
        if k in rb and k not in ra:
            del rb[k]
except FileNotFoundError as e:
    print(f"  missing report: {e.filename}")
    sys.exit(1)
if ea != eb:
    print(f"  exit codes differ: {ea} vs {eb}")
    sys.exit(1)
if ra != rb:
    def diff(x, y, path="$"):
        if type(x) != type(y):
            print(f"  {path}: {x!r:.80} vs {y!r:.80}"); return
        if isinstance(x, dict):
            for k in sorted(set(x) | set(y)):
                if k not in x or k not in y:
                    print(f"  {path}.{k}: only in {'new' if k in y else 'old'}")
                elif x[k] != y[k]:
                    diff(x[k], y[k], f"{path}.{k}")
        elif isinstance(x, list) and len(x) == len(y):
            for i, (p, q) in enumerate(zip(x, y)):
                if p != q:
                    diff(p, q, f"{path}[{i}]")
        else:
            print(f"  {path}: {x!r:.80} vs {y!r:.80}")
    diff(ra, rb)
    sys.exit(1)
PY
  then echo "same      $case"; else echo "DIFFERENT $case"; status=1; fi
done
exit $status
