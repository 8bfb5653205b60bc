#!/usr/bin/env bash
# Behaviour check for refactors: runs every case in examples/ with two smallgain binaries and
# compares their report.json files after dropping what legitimately differs between runs
# (timings: seconds, synthesis_seconds, verification_seconds, box_seconds; the execution
# summary; workers).
# A top-level case_source or status that only the new report has is accepted (older [spec]
# reports lacked them). Exit 0 iff every report is the same and every exit code too.
# An old report of schema smallgain-report/0 is mapped to smallgain-report/1 first (one type
# per certificate form: see the mapping below); a dropped old field that was not its form's
# placeholder is a difference.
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
DROP = {"seconds", "synthesis_seconds", "verification_seconds", "box_seconds", "execution",
        "workers"}
# Top-level fields that older [spec] reports lacked and every report now has.
ADDED = {"case_source", "status"}
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in DROP}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
# The schema mapping smallgain-report/0 → /1 (one type per certificate form): an old
# certificate (every form's fields, placeholders included, `method` naming the form) becomes
# the shared part beside `proof`, the form's own fields tagged by `form`. The old fields the
# new form drops must be the form's placeholders (a tube's `barrier_text = "0"`, `eta = 0`, …);
# any other value is reported as a difference of substance.
COMMON = ["subsystem", "controller_text", "bound", "verification", "certified_event"]
OWN = {
    "sos": ["barrier_text", "centring", "barrier_centred_text", "eta", "beta", "alpha",
            "sum_form", "max_form", "gain", "solver", "sdp"],
    "cegis": ["barrier_text", "eta", "beta", "alpha", "sum_form", "max_form", "gain", "solver",
              "cegis"],
}
ZERO_SUM = {"kappa_bar": 0.0, "rho_bar": 0.0, "c_bar": 0.0}
PLACEHOLDERS = {
    "tube": {"barrier_text": "0", "centring": [], "barrier_centred_text": "", "eta": 0.0,
             "beta": 1.0, "alpha": 0.0, "sum_form": ZERO_SUM, "gain": 0.0, "sdp": None,
             "cegis": None},
    "exp": {"beta": 1.0, "alpha": 0.0, "centring": [], "barrier_centred_text": "",
            "sdp": None, "cegis": None, "tube": None},
    "sos": {"cegis": None, "tube": None},
    "cegis": {"sdp": None, "tube": None, "centring": [], "barrier_centred_text": ""},
}
dropped = []
def new_certificate(c, path):
    m = c["method"]
    out = {k: c[k] for k in COMMON}
    if m in OWN:
        proof = {"form": m, **{k: c[k] for k in OWN[m]}}
    elif m == "tube":
        t = c["tube"]
        proof = {"form": "tube", "tube": t["tube"], "radius": t["radius"], "draws": t["draws"],
                 "tail": t["tail"]}
        for k, v in [("bound", c["bound"]["value"]), ("controller_text", c["controller_text"]),
                     ("verification", strip(c["verification"]))]:
            if strip(t[k]) != v:
                dropped.append(f"{path}.tube.{k}: {t[k]!r:.60} is not the certificate's")
    else:
        proof = {"form": "exp", "exponent": c["barrier_text"], "eta": c["eta"],
                 "kappa_bar": c["sum_form"]["kappa_bar"], "c_bar": c["sum_form"]["c_bar"],
                 "max_form": c["max_form"], "gain": c["gain"]}
        if c["sum_form"]["rho_bar"] != 0.0:
            dropped.append(f"{path}.sum_form.rho_bar: {c['sum_form']['rho_bar']} is not 0")
    for k, v in PLACEHOLDERS.get(m, {}).items():
        if k in c and c[k] != v:
            dropped.append(f"{path}.{k}: {c[k]!r:.60} is not the {m} form's {v!r}")
    out["proof"] = proof
    return out
def to_schema_1(v, path="$"):
    if isinstance(v, dict):
        return {k: (new_certificate(x, f"{path}.{k}") if k == "certificate" and
                    isinstance(x, dict) and "method" in x else to_schema_1(x, f"{path}.{k}"))
                for k, x in v.items()}
    if isinstance(v, list):
        return [to_schema_1(x, f"{path}[{i}]") for i, x in enumerate(v)]
    return v
a, b = sys.argv[1], sys.argv[2]
ea, eb = open(a + "/exit").read().strip(), open(b + "/exit").read().strip()
try:
    ra = strip(json.load(open(a + "/report.json")))
    rb = strip(json.load(open(b + "/report.json")))
    for k in ADDED:
        if k in rb and k not in ra:
            del rb[k]
    if ra.get("schema") == "smallgain-report/0" and rb.get("schema") == "smallgain-report/1":
        ra = to_schema_1(ra)
        ra["schema"] = rb["schema"]
        if dropped:
            print("  old fields dropped that were not the form's placeholders:")
            for d in dropped:
                print(f"    {d}")
            sys.exit(1)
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
