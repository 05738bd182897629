#!/usr/bin/env bash
# Like-for-like one-shot ratio, interleaved case by case: for every case
# (S1–S6 × trapezoidal, Hermite-Simpson) horizon's criterion `plan` group
# (the default solve pipeline without the report's analysis), then CasADi +
# IPOPT on the same case (3 check points per interval, its `solver(...)`
# call timed), then horizon again; ratio = mean of the two horizon medians ÷
# IPOPT's median. Each case's three measurements lie within ~10 s of each
# other, so a change of the host's speed between cases (these VMs have slow
# and fast spells minutes long: the same binary 6.3 ms and 10.4 ms) moves
# both sides of a ratio instead of one. `bench/oneshot_vs_ipopt.sh` runs the
# groups in blocks (all horizon, all IPOPT, all horizon) and has the other
# columns (default with report, nodes-only).
#
# Usage: bench/plan_vs_ipopt.sh [PASSES] [RUNS]
#   PASSES: times the whole interleaved loop runs (default 2); the table has
#           every pass's ratio and their median.
#   RUNS:   IPOPT timed runs per case (default 5).
# Needs: python3 with casadi (pip install casadi), cargo. ~2.5 minutes a pass.
# Honours CARGO_TARGET_DIR (criterion writes its estimates below it).
set -euo pipefail
cd "$(dirname "$0")/.."
passes=${1:-2}
runs=${2:-5}
[[ "$passes" =~ ^[1-9][0-9]*$ ]] || { echo "PASSES=$passes: expected a count >= 1" >&2; exit 2; }
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "RUNS=$runs: expected a count >= 1" >&2; exit 2; }
python3 -c 'import casadi' 2>/dev/null || { echo "casadi missing: pip install casadi" >&2; exit 1; }
target=${CARGO_TARGET_DIR:-target}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

cargo bench -q -p horizon-bench --bench solve_oneshot --no-run 2>/dev/null
horizon_case() { # scenario method tag -> "median min" ms into $out/h.<tag>
  nice cargo bench -q -p horizon-bench --bench solve_oneshot -- "^plan/$1/$2\$" > "$out/crit.txt" 2>&1
  python3 - "$target/criterion/plan/$1/$2/new" > "$out/h.$3" <<'PY'
import json, os, sys
d = sys.argv[1]
med = json.load(open(os.path.join(d, "estimates.json")))["median"]["point_estimate"] / 1e6
s = json.load(open(os.path.join(d, "sample.json")))
print(med, min(t / i for t, i in zip(s["times"], s["iters"])) / 1e6)
PY
}
ipopt_case() { # scenario method tag
  nice python3 bench/baseline/casadi_ocp.py "data/scenarios/$1.toml" --method "$2" --dynamics implicit \
    --runs "$runs" --no-rhc --out "$out/i.$3.json" > "$out/i.$3.txt" 2>&1
}

echo "== $(date -u)  $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) vCPUs, load $(cut -d' ' -f1-3 /proc/loadavg)"
for p in $(seq 1 "$passes"); do
  for s in s1 s2 s3 s4 s5 s6; do
    for m in trapezoidal hermite-simpson; do
      tag="$p.$s.$m"
      horizon_case "$s" "$m" "$tag.a"
      ipopt_case "$s" "$m" "$tag"
      horizon_case "$s" "$m" "$tag.b"
      date -u +%T > "$out/t.$tag"
    done
  done
  echo "== pass $p done $(date -u +%T)  load $(cut -d' ' -f1-3 /proc/loadavg)"
done

python3 - "$out" "$passes" <<'PY'
import json, os, statistics, sys
out, passes = sys.argv[1], int(sys.argv[2])
def num(path):
    return [float(v) for v in open(path).read().split()]
print()
print("plan ratio = mean of horizon's two criterion medians around the IPOPT run / IPOPT's median")
print("(horizon ms a / b, IPOPT ms, ratio), per pass; then the median of the passes' ratios, and the")
print("ratio of minima over all passes (horizon's fastest criterion sample / IPOPT's fastest run: the")
print("statistic least moved by the host's slow spells).")
print()
head = "| case | " + " | ".join("pass %d (time)" % p for p in range(1, passes + 1)) + " | median | min / min |"
print(head)
print("|" + "---|" * (passes + 3))
for s in range(1, 7):
    for m in ("trapezoidal", "hermite-simpson"):
        cells, ratios, hmin, imin = [], [], [], []
        for p in range(1, passes + 1):
            tag = "%d.s%d.%s" % (p, s, m)
            try:
                (a, amin), (b, bmin) = num(os.path.join(out, "h.%s.a" % tag)), num(os.path.join(out, "h.%s.b" % tag))
                d = json.load(open(os.path.join(out, "i.%s.json" % tag)))
                i = d["cases"][0]["solve_ms"]["median"]
                imin.append(d["cases"][0]["solve_ms"]["min"])
                hmin += [amin, bmin]
            except (OSError, ValueError, KeyError, IndexError):
                cells.append("-")
                continue
            r = (a + b) / 2 / i
            ratios.append(r)
            t = open(os.path.join(out, "t.%s" % tag)).read().strip()
            cells.append("%.2f / %.2f, %.1f: **%.3f** (%s)" % (a, b, i, r, t))
        med = "**%.3f**" % statistics.median(ratios) if ratios else "-"
        mm = "%.2f / %.1f = **%.3f**" % (min(hmin), min(imin), min(hmin) / min(imin)) if hmin else "-"
        print("| S%d %s | %s | %s | %s |" % (s, m, " | ".join(cells), med, mm))
PY
