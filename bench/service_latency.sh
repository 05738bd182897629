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
# Usage: bench/service_latency.sh [EXPERIMENT]   (after cargo build --release --workspace)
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

echo "== $(date -u)  $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) vCPUs"
echo "== other core idle"
"$bin" run "$exp" --json --no-early-stop 2>/dev/null | summarise
echo "== core 0 saturated by a busy loop"
taskset -c 0 sh -c 'while :; do :; done' &
burner=$!
trap 'kill $burner 2>/dev/null || true' EXIT
"$bin" run "$exp" --json --no-early-stop 2>/dev/null | summarise
kill $burner 2>/dev/null || true
wait $burner 2>/dev/null || true
echo "== core 0 saturated by the planner (replanning back to back, ops/graph-planner-saturated.toml)"
"$bin" run "$exp" --json --no-early-stop --graph ops/graph-planner-saturated.toml 2>/dev/null | summarise
