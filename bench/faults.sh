#!/usr/bin/env bash
# Fault campaign: seeded random faults (kind, service or topic, time,
# length) injected into `horizon run` over the shipped experiments, gravity
# ones included, one fault per run, after a fault-free baseline run of each
# experiment. Ends in one table: faults by kind, collisions, torque beyond a
# limit, goals reached after non-critical faults, restarts, protective
# stops, the time to goal's delay against the baseline (p50, max) and the
# supervisor's restart time (exit seen → new process, p50, max), a killed
# planner's restart → first horizon executed, and fault → tracking resumed.
# Usage: [FAULTS=100] [SEED=2026] bench/faults.sh [OUT_DIR]
#        (after cargo build --release --workspace; ~6 s per run)
# Each run's JSON report is kept in OUT_DIR (default: a temp dir) as
# NNN.json, with NNN.spec the fault and the experiment.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/horizon
[ -x "$bin" ] || { echo "build first: cargo build --release --workspace" >&2; exit 1; }
faults=${FAULTS:-100}
seed=${SEED:-2026}
out=${1:-$(mktemp -d -t horizon-faults-XXXXXX)}
mkdir -p "$out"
experiments=(default gains exp2 csv-replay vertical three-link-vertical six-link-vertical)

# The plan: one line per run, "experiment spec", drawn from the seed.
python3 - "$seed" "$faults" "${experiments[@]}" > "$out/plan.txt" <<'PY'
import random, sys
seed, count, exps = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
rng = random.Random(seed)
for i in range(count):
    exp = exps[i % len(exps)]
    kind = rng.choice(["kill", "kill", "stall", "silence", "corrupt"])
    t = round(rng.uniform(0.2, 2.0), 2)
    if kind == "kill":
        # Mostly the services that restart; now and then a critical one.
        svc = rng.choice(["planner", "planner", "obstacles", "obstacles", "controller"])
        spec = f"kill:{svc}@{t}"
    elif kind == "stall":
        svc = rng.choice(["plant", "obstacles", "planner", "controller"])
        spec = f"stall:{svc}@{t}:{rng.randint(5, 200)}"
    elif kind == "silence":
        svc = rng.choice(["plant", "obstacles", "planner", "controller"])
        spec = f"silence:{svc}@{t}:{rng.randint(20, 1500)}"
    else:
        spec = f"corrupt:{rng.choice(['state', 'torque', 'horizon', 'obstacles'])}@{t}"
    print(exp, spec)
PY

for e in "${experiments[@]}"; do
  echo "baseline $e" >&2
  "$bin" run "data/experiments/$e.toml" --json > "$out/baseline-$e.json" 2> /dev/null || true
done
i=0
while read -r exp spec; do
  i=$((i + 1))
  n=$(printf %03d "$i")
  echo "$exp $spec" > "$out/$n.spec"
  echo "[$n/$faults] $exp --fault $spec" >&2
  "$bin" run "data/experiments/$exp.toml" --fault "$spec" --json > "$out/$n.json" 2> "$out/$n.stderr" || true
done < "$out/plan.txt"

python3 - "$out" <<'PY'
import json, os, sys, statistics
out = sys.argv[1]
base = {}
for f in os.listdir(out):
    if f.startswith("baseline-") and f.endswith(".json"):
        try:
            base[f[9:-5]] = json.load(open(os.path.join(out, f)))
        except Exception:
            pass
rows = []
for f in sorted(os.listdir(out)):
    if not (f[:3].isdigit() and f.endswith(".json")):
        continue
    exp, spec = open(os.path.join(out, f[:3] + ".spec")).read().split()
    try:
        r = json.load(open(os.path.join(out, f)))
    except Exception:
        r = None
    rows.append((exp, spec, r))
kinds = {}
collisions = at_rest = over = reached = noncritical = critical_stops = unexpected_stops = broken = 0
delays, restart_ms, replan_ms, executed_ms, resumed_s = [], [], [], [], []
for exp, spec, r in rows:
    kind = spec.split(":")[0]
    kinds[kind] = kinds.get(kind, 0) + 1
    if r is None:
        broken += 1
        continue
    collisions += r.get("collisions") or 0
    at_rest += r.get("collisions_at_rest") or 0
    ratio = r.get("max_torque_ratio")
    if ratio is not None and ratio > 1 + 1e-9:
        over += 1
    critical = spec.startswith("kill:controller") or spec.startswith("kill:plant")
    if r.get("protective_stop"):
        if critical:
            critical_stops += 1
        else:
            unexpected_stops += 1
    if not critical:
        noncritical += 1
        if r.get("goal_reached"):
            reached += 1
            b = base.get(exp)
            if b and b.get("time_to_goal") is not None and r.get("time_to_goal") is not None:
                delays.append(r["time_to_goal"] - b["time_to_goal"])
    ev = r.get("supervision") or []
    exits = [e for e in ev if " failed " in e["event"] or e["event"].endswith("exited")]
    for e in ev:
        if "restarted" in e["event"]:
            prior = [x for x in exits if x["service"] == e["service"] and x["t_s"] <= e["t_s"]]
            if prior:
                restart_ms.append((e["t_s"] - prior[-1]["t_s"]) * 1e3)
    for fe in r.get("faults") or []:
        if fe.get("restart_to_executed_ms") is not None:
            executed_ms.append(fe["restart_to_executed_ms"])
        if fe.get("tracking_resumed_after_s") is not None:
            resumed_s.append(fe["tracking_resumed_after_s"])
    # A killed planner: from its exit (as the supervisor saw it) to the
    # first horizon the new process published.
    if spec.startswith("kill:planner"):
        first = (r.get("planner") or {}).get("first_published_s")
        died = [e["t_s"] for e in ev if e["service"] == "planner" and " failed " in e["event"]]
        if first is not None and died:
            replan_ms.append((first - died[0]) * 1e3)
restarts = sum(sum((r.get("restarts") or {}).values()) for _, _, r in rows if r)
def pq(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))] if v else None
print()
print("| figure | value |")
print("|---|---|")
print("| runs (faults) | %d (%s) |" % (len(rows), ", ".join("%s %d" % kv for kv in sorted(kinds.items()))))
print("| reports missing or unreadable | %d |" % broken)
print("| collisions (steps entering collision, all runs) | %d |" % collisions)
print("| of those, an obstacle moving into the arm held by the drive's brake | %d |" % at_rest)
print("| runs with torque beyond a limit (max_torque_ratio > 1) | %d |" % over)
print("| goal reached after a non-critical fault | %d of %d (%.1f %%) |" % (reached, noncritical, 100.0 * reached / max(noncritical, 1)))
print("| protective stops: after a critical kill / otherwise | %d / %d |" % (critical_stops, unexpected_stops))
print("| restarts | %d |" % restarts)
print("| supervisor restart time, exit seen → new process (ms) | p50 %s, max %s (%d) |" % (
    "%.1f" % pq(restart_ms, .5) if restart_ms else "-", "%.1f" % max(restart_ms) if restart_ms else "-", len(restart_ms)))
print("| killed planner: exit seen → the new process's first horizon (ms) | p50 %s, max %s (%d) |" % (
    "%.1f" % pq(replan_ms, .5) if replan_ms else "-", "%.1f" % max(replan_ms) if replan_ms else "-", len(replan_ms)))
print("| killed planner: restart → the new process's first horizon executed (ms) | p50 %s, max %s (%d) |" % (
    "%.1f" % pq(executed_ms, .5) if executed_ms else "-", "%.1f" % max(executed_ms) if executed_ms else "-", len(executed_ms)))
print("| fault → tracking resumed, where it stopped (s) | p50 %s, max %s (%d) |" % (
    "%.3f" % pq(resumed_s, .5) if resumed_s else "-", "%.3f" % max(resumed_s) if resumed_s else "-", len(resumed_s)))
print("| time-to-goal delay vs the fault-free run (s) | p50 %s, max %s (%d) |" % (
    "%.3f" % pq(delays, .5) if delays else "-", "%.3f" % max(delays) if delays else "-", len(delays)))
PY
echo "reports: $out" >&2
