#!/usr/bin/env bash
# Service-level benchmark: `horizon run` on the default experiment, with the
# other core (core 0, where the plant and planner live; the controller owns
# core 1) idle, saturated by a busy loop pinned to it, and saturated by the
# planner itself (ops/graph-planner-saturated.toml: replanning back to back).
# Prints hop latencies, controller lateness beside the floors measured in the
# same run (the controller's --floor-ticks sleep + spin loop before the run;
# its floor companion thread beside the loop for the whole run, which gives
# both the sleep + spin floor and the bare clock_nanosleep floor, i.e. how late
# its sleep alone returned), the two p99 ratios, and planner figures.
# Usage: [RUNS=k] bench/service_latency.sh [EXPERIMENT]   (after cargo build --release --workspace)
# RUNS=k repeats the three variants k times (interleaved) and ends with a
# table of medians (min–max) per variant.
set -euo pipefail
cd "$(dirname "$0")/.."
exp=${1:-data/experiments/default.toml}
bin=target/release/horizon
[ -x "$bin" ] || { echo "build first: cargo build --release --workspace" >&2; exit 1; }

summarise() {
  python3 -c '
import json, sys
r = json.loads(sys.stdin.read())
def p(v): return "p50 %8s  p99 %8s  p99.9 %8s  max %8s" % tuple(v.get(k) for k in ("p50", "p99", "p999", "max"))
print("  collisions %s, min clearance %s, goal reached %s at %s s" % (r["collisions"], r["min_clearance"], r["goal_reached"], r["time_to_goal"]))
for k, v in r["latency_us"].items(): print("  hop %-22s %s" % (k, p(v)))
c = r["controller"]
print("  controller lateness      %s" % p(c["lateness_us"]))
print("  floor at start (spin)   %s" % p(c["floor_lateness_us"]))
print("  floor beside (spin)      %s" % p(c.get("floor_concurrent_lateness_us") or {}))
print("  bare nanosleep beside    %s" % p(c.get("floor_concurrent_sleep_lateness_us") or {}))
rr = c.get("lateness_p99_ratio") or {}
print("  lateness p99 / floor p99: %s vs bare nanosleep, %s vs sleep+spin floor" % (rr.get("vs_bare_sleep"), rr.get("vs_sleep_spin")))
print("  controller compute       %s" % p(c["compute_us"]))
print("  deadline misses %s of %s ticks" % (c["deadline_misses"], c["ticks"]))
pl = r["planner"]
print("  planner solve            %s" % p(pl["solve_us"]))
print("  replans %s (%.1f Hz), preemptions %s, failed %s" % (pl["replans"], pl["replan_rate_hz"], pl["preemptions"], pl["failed"]))
'
}

runs=${RUNS:-1}
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "RUNS=$runs: expected a count >= 1" >&2; exit 2; }
keep=$(mktemp -d)
burner=
cleanup() { [ -n "$burner" ] && kill "$burner" 2>/dev/null || true; rm -rf "$keep"; }
trap cleanup EXIT

# run VARIANT [horizon run args...]: one run, summarised, its JSON kept for the medians.
run() {
  local variant=$1; shift
  local k=$(ls "$keep" | grep -c "^$variant\." || true)
  "$bin" run "$exp" --json --no-early-stop "$@" 2>/dev/null > "$keep/$variant.$k.json"
  summarise < "$keep/$variant.$k.json"
}

echo "== $(date -u)  $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) vCPUs, $runs run(s) per variant"
for i in $(seq 1 "$runs"); do
  echo "== [$i/$runs] other core idle"
  run idle
  echo "== [$i/$runs] core 0 saturated by a busy loop"
  taskset -c 0 sh -c 'while :; do :; done' &
  burner=$!
  run busy-loop
  kill "$burner" 2>/dev/null || true
  wait "$burner" 2>/dev/null || true
  burner=
  echo "== [$i/$runs] core 0 saturated by the planner (replanning back to back, ops/graph-planner-saturated.toml)"
  run planner-saturated --graph ops/graph-planner-saturated.toml
done

# Medians over the runs of each variant (the host's tails scatter run to run:
# read a ratio from the median of several runs, never from one).
python3 - "$keep" <<'PY'
import glob, json, os, statistics, sys
keep = sys.argv[1]
def get(r, *path):
    for k in path:
        r = (r or {}).get(k)
    return r
rows = [
    ("hop state→controller p50", ("latency_us", "state_to_controller", "p50")),
    ("hop torque→plant p50", ("latency_us", "torque_to_plant", "p50")),
    ("controller lateness p50", ("controller", "lateness_us", "p50")),
    ("controller lateness p99", ("controller", "lateness_us", "p99")),
    ("bare nanosleep beside p99", ("controller", "floor_concurrent_sleep_lateness_us", "p99")),
    ("sleep+spin floor beside p99", ("controller", "floor_concurrent_lateness_us", "p99")),
    ("lateness p99 / bare nanosleep p99", ("controller", "lateness_p99_ratio", "vs_bare_sleep")),
    ("lateness p99 / sleep+spin floor p99", ("controller", "lateness_p99_ratio", "vs_sleep_spin")),
    ("replan rate Hz", ("planner", "replan_rate_hz")),
    ("collisions", ("collisions",)),
]
variants = ["idle", "busy-loop", "planner-saturated"]
runs = {v: [json.load(open(f)) for f in sorted(glob.glob(os.path.join(keep, v + ".*.json")))] for v in variants}
n = min(len(r) for r in runs.values())
print()
print("== medians over %d run(s) per variant (µs unless stated)" % n)
print("| figure | " + " | ".join(variants) + " |")
print("|---|" + "---|" * len(variants))
for label, path in rows:
    cells = []
    for v in variants:
        xs = [get(r, *path) for r in runs[v]]
        xs = [x for x in xs if isinstance(x, (int, float))]
        if not xs:
            cells.append("-")
        elif len(xs) == 1:
            cells.append("%.3g" % xs[0])
        else:
            cells.append("%.3g (%.3g–%.3g)" % (statistics.median(xs), min(xs), max(xs)))
    print("| %s | %s |" % (label, " | ".join(cells)))
PY
