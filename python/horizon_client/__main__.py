"""``python -m horizon_client``: list a set's topics, print one, or measure its rate.

Exit status: 0 success; 1 the set or topic is not there, or nothing arrived;
2 a bad command line.
"""

import argparse
import sys
import time

from . import messages as m
from .client import HorizonClientError, Set
from .topics import SERVICES, TOPICS, topic


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m horizon_client",
        description="Watch a running horizon set (horizon up --set NAME) from Python.",
        epilog="Examples:\n"
        "  python -m horizon_client topics --set lab\n"
        "  python -m horizon_client echo arm/state --count 5\n"
        "  python -m horizon_client hz arm/state --seconds 3\n\n"
        "Topics: " + ", ".join(list(TOPICS) + [f"status/{s}" for s in SERVICES]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--set", default="default", metavar="NAME", help="the set name (default: default)")
    # --set also after the subcommand (`topics --set lab`).
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--set", default=argparse.SUPPRESS, metavar="NAME", help="the set name (default: default)")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("topics", parents=[common], help="list the set's services that exist now")
    e = sub.add_parser("echo", parents=[common], help="print a topic's samples")
    e.add_argument("topic")
    e.add_argument("--count", type=int, default=0, metavar="N", help="stop after N samples (0: until Ctrl-C)")
    h = sub.add_parser("hz", parents=[common], help="a topic's rate, sequence gaps and publish-to-receive age")
    h.add_argument("topic")
    h.add_argument("--seconds", type=float, default=0.0, metavar="S", help="stop after S s (0: until Ctrl-C)")
    return p


def _describe(r) -> str:
    msg = r.msg
    head = f"seq {msg.header.seq} age {r.age_ns() / 1e3:.1f} us"
    if isinstance(msg, m.JointState):
        return f"{head} t {msg.t:.3f} q {r.q.round(4).tolist()} qd {r.qd.round(4).tolist()}"
    if isinstance(msg, m.TorqueCommand):
        return f"{head} mode {msg.mode} tau {r.tau.round(3).tolist()}"
    if isinstance(msg, m.ObstacleSet):
        return f"{head} t {msg.t:.3f} obstacles {r.obstacles.round(3).tolist()}"
    if isinstance(msg, m.Horizon):
        return f"{head} status {msg.status} nodes {r.nodes} solve {msg.solve_ns / 1e6:.2f} ms"
    if isinstance(msg, m.ServiceStatus):
        c = msg.counters
        return f"{head} pid {msg.pid} ticks {c.ticks} published {c.published} received {c.received} lost {c.lost}"
    return head


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command != "topics":
            topic(args.topic)
        if args.command == "echo" and args.count < 0:
            raise ValueError(f"--count {args.count}: expected 0 or more")
        if args.command == "hz" and not args.seconds >= 0:
            raise ValueError(f"--seconds {args.seconds}: expected 0 or more")
    except ValueError as e:
        print(f"python -m horizon_client: {e}", file=sys.stderr)
        return 2
    try:
        s = Set(args.set)
        if args.command == "topics":
            names = s.topics()
            if not names:
                print(f"no services of set {args.set!r} (is it running? `horizon status --set {args.set}`)",
                      file=sys.stderr)
                return 1
            for name in names:
                print(name)
            return 0
        sub = s.subscribe(args.topic, create=False)
        if args.command == "echo":
            seen = 0
            for r in sub:
                print(_describe(r), flush=True)
                seen += 1
                if args.count and seen >= args.count:
                    break
            return 0
        return _hz(sub, args.seconds)
    except HorizonClientError as e:
        print(f"python -m horizon_client: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0


def _hz(sub, seconds: float) -> int:
    start = time.monotonic()
    window_start, count, gaps, first, last, ages = start, 0, 0, None, None, []
    total = 0
    try:
        for r in sub.samples(timeout=None if seconds == 0 else seconds):
            seq = r.seq
            if last is not None and seq != last + 1:
                gaps += 1
            first = seq if first is None else first
            last = seq
            count += 1
            total += 1
            ages.append(r.age_ns())
            now = time.monotonic()
            if now - window_start >= 1.0:
                ages.sort()
                print(f"{count / (now - window_start):8.1f} Hz  gaps {gaps}  age p50 {ages[len(ages) // 2] / 1e3:.1f} us"
                      f"  max {ages[-1] / 1e3:.1f} us", flush=True)
                window_start, count, ages = now, 0, []
            if seconds and now - start >= seconds:
                break
    except KeyboardInterrupt:
        pass
    if total == 0:
        print("nothing received", file=sys.stderr)
        return 1
    print(f"{total} samples, seq {first}..{last}, {total / max(1, last - first + 1) * 100:.2f} % seen")
    return 0


if __name__ == "__main__":
    sys.exit(main())
