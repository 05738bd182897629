"""The Python client against a live set of real processes (`horizon run`),
one run at a time. Judged by counts, never by timing thresholds: every
sample's sequence number, the plant's own run-time stamps, the run's
report (collisions, goal reached, what the plant took from the topic).

Run by `cargo test -p horizon-tests --test python` (part of `cargo test
--workspace`), which builds the binaries and installs this package in a
virtual environment; by hand: `pytest python/tests` after `cargo build`.
"""

import json
import os
import pathlib
import subprocess
import sys
import time

from horizon_client import HorizonClientError, Set

from conftest import ROOT

sys.path.insert(0, str(ROOT / "python" / "examples"))
import obstacle_into_path  # noqa: E402


def set_name(tag: str) -> str:
    return f"py-{tag}-{os.getpid()}-{time.monotonic_ns() % 1_000_000_000}"


def start_run(horizon, name, *extra):
    args = [horizon, "run", "data/experiments/default.toml", "--set", name, "--json", "--no-early-stop", *extra]
    return subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc):
    out, err = proc.communicate(timeout=180)
    lines = [line for line in out.splitlines() if line.strip()]
    assert len(lines) == 1, f"--json prints one line; stdout: {out}\nstderr: {err}"
    report = json.loads(lines[0])
    assert proc.returncode == 0, f"horizon run exit {proc.returncode}\nstderr: {err}\nreport: {report}"
    assert report["leftover_iceoryx2"] == [], report
    return report


def test_state_is_seen_whole_at_1khz(horizon):
    """Every state of 3 s of run time, in order: the subscriber's queue (the
    topic's observer buffer, 256 samples) rides out a Python loop that is
    descheduled for up to a quarter second, so on a loaded 2-core machine it
    still sees every sample. Counted, not timed: the samples' sequence
    numbers against the plant's own run-time stamps."""
    name = set_name("state")
    proc = start_run(horizon, name, "--duration", "4")
    seqs, ts, ages = [], [], []
    with Set(name) as s:
        sub = s.subscribe("arm/state")
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            r = sub.receive()
            if r is None:
                time.sleep(0.0005)
                continue
            if r.msg.t <= 0:
                continue  # the plant's set-up state, published before the run's clock starts
            seqs.append(r.seq)
            ts.append(r.msg.t)
            ages.append(r.age_ns())
            del r
            if ts[-1] >= 3.0:
                break
    report = finish(proc)
    assert ts and ts[-1] >= 3.0, f"the state stopped at run time {ts[-1] if ts else None}"
    span = seqs[-1] - seqs[0] + 1
    out_of_order = sum(1 for a, b in zip(seqs, seqs[1:]) if b <= a)
    seen = len(seqs) / span
    rate = (span - 1) / (ts[-1] - ts[0])
    ages.sort()
    print(
        f"state: {len(seqs)} samples, seq {seqs[0]}..{seqs[-1]}, {seen * 100:.3f} % seen, "
        f"{rate:.1f} Hz by the plant's run time, age p50 {ages[len(ages) // 2] / 1e3:.1f} us "
        f"p99 {ages[len(ages) * 99 // 100] / 1e3:.1f} us"
    )
    assert out_of_order == 0, "sequence numbers go backwards or repeat"
    assert seen >= 0.999, f"only {len(seqs)} of {span} states seen"
    assert rate >= 900, f"{rate:.1f} states per second of run time"
    assert report["collisions"] == 0, report


def external_graph(tmp_path: pathlib.Path) -> pathlib.Path:
    text = (ROOT / "ops" / "graph.toml").read_text()
    assert "\n[obstacles]\n" in text
    g = tmp_path / "graph-external.toml"
    g.write_text(text.replace("\n[obstacles]\n", "\n[obstacles]\nexternal = true\n"))
    return g


def test_an_obstacle_published_from_python_is_avoided(horizon, tmp_path):
    """The set runs without its scripted obstacle source; Python is the
    world and moves an obstacle across the arm's sweep. The plant judges the
    executed motion against what Python published: no collision, the goal
    reached and held, and the obstacle came close (without it the clearance
    would be the empty world's)."""
    name = set_name("world")
    proc = start_run(horizon, name, "--duration", "5", "--graph", str(external_graph(tmp_path)))
    # Python stops (and closes its node) at run time 4.7 s, before the run
    # ends at 5 s and checks that nothing of its set is left.
    sent = obstacle_into_path.run(name, until_s=4.7)
    report = finish(proc)
    print(f"world: {sent} sets sent; plant {report['observed_world']}; min clearance {report['min_clearance']}")
    assert report["obstacles_external"] is True, report
    assert sent >= 100, sent
    world = report["observed_world"]
    assert world["refused"] == 0 and world["taken"] >= 100, report
    assert report["planner"]["published"] > 0, report
    assert report["collisions"] == 0, report
    assert report["goal_reached"] is True, report
    assert 0.0 <= report["min_clearance"] < 1.0, report


def test_a_goal_sent_from_python_is_reached(horizon):
    """A second goal sent from Python once the planner has accepted the
    file's (goal 1), so that ours is the newer: accepted, then reached; the
    run's report counts both and has no collision."""
    name = set_name("goal")
    proc = start_run(horizon, name, "--duration", "12")
    with Set(name) as s:
        # The run opens plan/goal_status at its start; never create it here.
        deadline = time.monotonic() + 60
        status = None
        while status is None:
            try:
                status = s.subscribe("plan/goal_status", create=False)
            except HorizonClientError:
                assert time.monotonic() < deadline, "the set did not start within 60 s"
                time.sleep(0.1)
        accepted_1 = False
        while not accepted_1:
            r = status.receive()
            if r is None:
                assert time.monotonic() < deadline, "the planner did not accept the file's goal within 60 s"
                time.sleep(0.02)
                continue
            accepted_1 = r.msg.goal_id == 1 and r.msg.state == 1
            del r
        goal = s.send_goal([0.8, 0.4])
        # Close before the run ends at 12 s (it checks that nothing of its set is left).
        outcome = goal.wait(timeout=max(0.0, 11.0 - s.run_time()))
    report = finish(proc)
    print(f"goal: {outcome}; report goals {report['goals']['received']} received, {report['goals']['reached']} reached")
    assert outcome.reached and outcome.accepted, outcome
    assert outcome.elapsed_s > 0, outcome
    assert report["collisions"] == 0, report
    statuses = report["goals"]["statuses"]
    assert any(st["goal_id"] == goal.goal_id and st["state"] == "reached" for st in statuses), report["goals"]
