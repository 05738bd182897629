#!/usr/bin/env bash
# Recording on vs off (issue 17): PAIRS runs of the default experiment
# without and with `--record`, interleaved (off, on, off, on, ...), and the
# median of each figure per side with the on ÷ off ratio: the controller's
# lateness p99 and p99.9, and the state→controller and torque→plant hops'
# p50 and p99, beside the bare-sleep floor measured in the same runs.
# Usage: [PAIRS=5] bench/record_overhead.sh   (after cargo build --release --workspace)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/horizon
[ -x "$bin" ] || { echo "build first: cargo build --release --workspace" >&2; exit 1; }
pairs=${PAIRS:-5}
out=$(mktemp -d -t horizon-record-overhead-XXXXXX)
for i in $(seq 1 "$pairs"); do
  "$bin" run data/experiments/default.toml --no-early-stop --json > "$out/off-$i.json" 2> /dev/null
  "$bin" run data/experiments/default.toml --no-early-stop --json --record "$out/on-$i.mcap" > "$out/on-$i.json" 2> /dev/null
  echo "pair $i of $pairs" >&2
done
python3 - "$out" "$pairs" <<'PY'
import json, statistics, sys
out, pairs = sys.argv[1], int(sys.argv[2])
def get(r, path):
    for k in path:
        r = r.get(k) if isinstance(r, dict) else None
    return r
figs = [
    ("controller lateness p99 (µs)", ["controller", "lateness_us", "p99"]),
    ("controller lateness p99.9 (µs)", ["controller", "lateness_us", "p999"]),
    ("state→controller p50 (µs)", ["latency_us", "state_to_controller", "p50"]),
    ("state→controller p99 (µs)", ["latency_us", "state_to_controller", "p99"]),
    ("torque→plant p50 (µs)", ["latency_us", "torque_to_plant", "p50"]),
    ("torque→plant p99 (µs)", ["latency_us", "torque_to_plant", "p99"]),
    ("floor beside the loop, bare sleep p99 (µs)", ["controller", "floor_concurrent_sleep_lateness_us", "p99"]),
]
side = {s: [json.load(open(f"{out}/{s}-{i}.json")) for i in range(1, pairs + 1)] for s in ("off", "on")}
print("| figure | off (median) | on (median) | on ÷ off |")
print("|---|---|---|---|")
for name, path in figs:
    v = {s: [x for x in (get(r, path) for r in side[s]) if isinstance(x, (int, float))] for s in side}
    if not v["off"] or not v["on"]:
        print(f"| {name} | - | - | - |")
        continue
    a, b = statistics.median(v["off"]), statistics.median(v["on"])
    print(f"| {name} | {a:.1f} | {b:.1f} | {b / a:.2f} |" if a else f"| {name} | {a:.1f} | {b:.1f} | - |")
rec = [r.get("recorded") for r in side["on"]]
drop = [r.get("recording_dropped") for r in side["on"]]
print(f"\nrecorded per run: {rec}\ndropped per run: {drop}\noutputs: {out}")
PY
