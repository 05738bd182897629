"""Be the world of a running set: move one round obstacle into the arm's path.

The set must run without its scripted obstacle source (graph
``[obstacles] external = true``), e.g.::

    printf '[obstacles]\\nexternal = true\\n' > /tmp/external.toml
    horizon run data/experiments/default.toml --set lab --graph /tmp/external.toml &
    python python/examples/obstacle_into_path.py --set lab --until 5

The obstacle (radius 0.02 m) walks down the line x = 0.47 m from
(0.47, 0.35) to (0.47, -0.6) in 3 s and stays there: across the default
experiment's sweep, where a straight joint-space motion would hit it (the
same path as the default experiment's own scripted obstacle). It is published
at 100 Hz with its velocity, so the planner predicts it exactly as it does
the built-in source's, and the plant judges the executed motion against it.
"""

import argparse
import sys
import time

from horizon_client import Set

START = (0.47, 0.35)
END = (0.47, -0.6)
CROSSING_S = 3.0
RADIUS = 0.02


def obstacle_at(t: float):
    """(x, y, vx, vy, radius) at run time t."""
    s = min(max(t, 0.0), CROSSING_S) / CROSSING_S
    x = START[0] + (END[0] - START[0]) * s
    y = START[1] + (END[1] - START[1]) * s
    moving = 0.0 <= t < CROSSING_S
    vx = (END[0] - START[0]) / CROSSING_S if moving else 0.0
    vy = (END[1] - START[1]) / CROSSING_S if moving else 0.0
    return (x, y, vx, vy, RADIUS)


def run(set_name: str, until_s: float = 0.0, rate_hz: float = 100.0, epoch_timeout: float = 30.0) -> int:
    """Publishes the obstacle on set ``set_name`` from its run time 0 until
    run time ``until_s`` (0: until interrupted); returns the sets published.
    Closes everything before it returns."""
    with Set(set_name) as s:
        pub = s.obstacle_publisher()
        s.epoch_ns(timeout=epoch_timeout)
        period = 1.0 / rate_hz
        sent = 0
        next_at = time.monotonic()
        try:
            while True:
                t = s.run_time()
                if until_s and t >= until_s:
                    break
                pub.publish([obstacle_at(t)], t)
                sent += 1
                next_at += period
                time.sleep(max(0.0, next_at - time.monotonic()))
        except KeyboardInterrupt:
            pass
        return sent


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--set", default="default", metavar="NAME", help="the set name (default: default)")
    p.add_argument("--until", type=float, default=0.0, metavar="S", help="stop at run time S (0: at Ctrl-C)")
    args = p.parse_args(argv)
    if not args.until >= 0:
        print(f"--until {args.until}: expected 0 or more seconds", file=sys.stderr)
        return 2
    sent = run(args.set, args.until)
    print(f"published {sent} obstacle sets on horizon/{args.set}/world/obstacles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
