#!/usr/bin/env bash
# One-shot S1–S6 against CasADi + IPOPT in one session, interleaved so that
# both programs see the same host: horizon's criterion bench (solve_oneshot:
# groups solve_scenario = the default adaptive clearance, plan = the same
# solves without the report's analysis (IPOPT's timing covers its solver
# call only), nodes_only = the thesis's nodes-only problem), then IPOPT with 3 check points per interval
# (its default) and at the nodes only (--checks 0: the same NLP as
# nodes_only), then horizon's bench again. Prints the ratio table
# (horizon criterion median, mean of the two horizon runs ÷ IPOPT median).
#
# Usage: bench/oneshot_vs_ipopt.sh [RUNS]   (RUNS: IPOPT timed runs per case, default 7)
# Needs: python3 with casadi (pip install casadi), cargo. Takes ~10 minutes.
# Honours CARGO_TARGET_DIR (criterion writes its estimates below it).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-7}
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "RUNS=$runs: expected a count >= 1" >&2; exit 2; }
python3 -c 'import casadi' 2>/dev/null || { echo "casadi missing: pip install casadi" >&2; exit 1; }
target=${CARGO_TARGET_DIR:-target}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
scen=(data/scenarios/s{1,2,3,4,5,6}.toml)
filter='(solve_scenario|plan|nodes_only)/s[1-6]/(trapezoidal|hermite-simpson)$'

horizon_bench() {
  nice cargo bench -q -p horizon-bench --bench solve_oneshot -- "$filter" > "$out/criterion.$1.txt" 2>&1
  python3 - "$target/criterion" "$out/horizon.$1.json" <<'PY'
import json, os, sys
root, dst = sys.argv[1], sys.argv[2]
res = {}
for group in ("solve_scenario", "plan", "nodes_only"):
    for s in range(1, 7):
        for m in ("trapezoidal", "hermite-simpson"):
            p = os.path.join(root, group, "s%d" % s, m, "new", "estimates.json")
            if os.path.exists(p):
                res["%s/s%d/%s" % (group, s, m)] = json.load(open(p))["median"]["point_estimate"] / 1e6
json.dump(res, open(dst, "w"))
PY
}

echo "== $(date -u)  $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) vCPUs, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== horizon run 1"; horizon_bench 1
echo "== IPOPT, 3 check points per interval"
nice python3 bench/baseline/casadi_ocp.py "${scen[@]}" --method both --dynamics implicit --runs "$runs" --no-rhc \
  --out "$out/ipopt3.json" > "$out/ipopt3.txt" 2>&1
echo "== IPOPT, nodes only"
nice python3 bench/baseline/casadi_ocp.py "${scen[@]}" --method both --dynamics implicit --runs "$runs" --no-rhc \
  --checks 0 --out "$out/ipopt0.json" > "$out/ipopt0.txt" 2>&1
echo "== horizon run 2"; horizon_bench 2
echo "== $(date -u)  load $(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
h1 = json.load(open(os.path.join(out, "horizon.1.json")))
h2 = json.load(open(os.path.join(out, "horizon.2.json")))
def ipopt(name):
    d = json.load(open(os.path.join(out, name)))
    return {(c["scenario"].lower(), c["method"]): c for c in d["cases"]}
i3, i0 = ipopt("ipopt3.json"), ipopt("ipopt0.json")
# horizon's J per (group, case) from its own table (criterion run 2).
import re
hj = {}
for line in open(os.path.join(out, "criterion.2.txt")):
    mm = re.match(r"\s+(solve_scenario|nodes_only)\s+(s\d)\s+(\S+)\s.*\sJ=(\S+)", line)
    if mm:
        hj[(mm.group(1), mm.group(2), mm.group(3))] = mm.group(4)
print()
print("Ratio = mean of horizon's two criterion medians / IPOPT's median solve time; J = objective (horizon / IPOPT):")
print("a different J means a different local optimum, and the ratio is then not like for like.")
print()
print("plan = the same default solves without the report's analysis (like for like with IPOPT's solver-call timing).")
print()
print("| case | horizon default (ms, run 1 / 2) | IPOPT 3 checks (ms, iters, dense h) | J | ratio | horizon plan (ms) | ratio | horizon nodes-only (ms) | IPOPT nodes-only (ms, iters) | J | ratio |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for s in range(1, 7):
    for m in ("trapezoidal", "hermite-simpson"):
        k = "s%d" % s
        d1, d2 = h1.get("solve_scenario/%s/%s" % (k, m)), h2.get("solve_scenario/%s/%s" % (k, m))
        p1, p2 = h1.get("plan/%s/%s" % (k, m)), h2.get("plan/%s/%s" % (k, m))
        n1, n2 = h1.get("nodes_only/%s/%s" % (k, m)), h2.get("nodes_only/%s/%s" % (k, m))
        a, b = i3.get((k, m)), i0.get((k, m))
        def cell(x1, x2, ip):
            if x1 is None or x2 is None or ip is None:
                return "-", "-"
            r = (x1 + x2) / 2 / ip["solve_ms"]["median"]
            return "%.2f / %.2f" % (x1, x2), "**%.3f**" % r
        dc, dr = cell(d1, d2, a)
        pc, pr = cell(p1, p2, a)
        nc, nr = cell(n1, n2, b)
        ac = "%.1f, %d, %.3g" % (a["solve_ms"]["median"], a["iterations"], a["min_clearance_dense"]) if a else "-"
        bc = "%.1f, %d" % (b["solve_ms"]["median"], b["iterations"]) if b else "-"
        ja = "%s / %.5g" % (hj.get(("solve_scenario", k, m), "?"), a["objective"]) if a else "-"
        jb = "%s / %.5g" % (hj.get(("nodes_only", k, m), "?"), b["objective"]) if b else "-"
        print("| %s %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (k.upper(), m, dc, ac, ja, dr, pc, pr, nc, bc, jb, nr))
PY
echo
echo "horizon's own table (rounds, iterations, J, pipeline time), run 2:"
grep -E "^  (solve_scenario|nodes_only) " "$out/criterion.2.txt" | grep -E "trapezoidal|hermite-simpson" || true
