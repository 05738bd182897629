"""The state's age at a Python subscriber (issue 17's target: hop p50 <= 100 us).

One `horizon run` of the default experiment under a fresh set name; the
subscriber alternates, second by second, between sleeping 0.5 ms between
empty polls (the client's default) and busy-polling (`poll=0`), and prints
each mode's age percentiles (receive time - publish stamp) and the share of
sequence numbers seen. Usage, after `cargo build --release --workspace`
and `cargo test -p horizon-tests --test python` (which makes the venv):
    target/python-venv/bin/python bench/python_hop.py
"""
import os, subprocess, sys, time
from horizon_client import Set

name = f"pyhop-{os.getpid()}"
proc = subprocess.Popen(["target/release/horizon", "run", "data/experiments/default.toml", "--set", name,
                         "--duration", "8", "--no-early-stop", "--json"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
ages = {"sleep 0.5 ms": [], "busy poll": []}
seqs = {k: [] for k in ages}
try:
    time.sleep(3.0)
    with Set(name) as s:
        sub = s.subscribe("arm/state")
        end = time.monotonic() + 4.0
        while time.monotonic() < end:
            mode = "busy poll" if int(time.monotonic()) % 2 else "sleep 0.5 ms"
            r = sub.receive()
            if r is None:
                if mode == "sleep 0.5 ms":
                    time.sleep(0.0005)
                continue
            if r.msg.t > 0:
                ages[mode].append(r.age_ns())
                seqs[mode].append(r.seq)
            del r
finally:
    proc.wait(timeout=60)
for mode, a in ages.items():
    a.sort()
    if not a:
        print(mode, "no samples")
        continue
    q = lambda p: a[min(len(a) - 1, int(p * len(a)))] / 1e3
    print(f"{mode}: {len(a)} samples, age p50 {q(0.5):.1f} us, p99 {q(0.99):.1f} us, max {a[-1] / 1e3:.1f} us")
