"""Stop commands swept over time: does every stop of the velocity walk end at rest?

Usage: python benchmarks/velocity_stops.py [--first 0.5] [--last 8.0] [--step 0.1] [--no-capture]

For six walks (forward 0.25 m/s, lateral 0.1 m/s both ways, two turns, a mixed 0.1 / -0.08 m/s
0.25 rad/s command) and a zero command at every ``--step`` from ``--first`` to ``--last`` [s],
walks 4.5 s more and reports the stops that end in a QP failure, and those whose CoM speed is
still 1 mm/s or more 1.5 s after the last landing. ``--no-capture`` drops the terminal
capture-point rows of the stopping QPs (to measure what they do).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

import mpcwalk.com.velocity.walker as walker_module
from mpcwalk.com.velocity import VelocityWalker
from mpcwalk.errors import NoSolutionFound

COMMANDS = ((0.25, 0.0, 0.0), (0.0, 0.1, 0.0), (-0.05, -0.1, 0.0), (0.25, 0.05, -0.2),
            (0.2, 0.0, 0.2), (0.1, -0.08, 0.25))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", type=float, default=0.5)
    parser.add_argument("--last", type=float, default=8.0)
    parser.add_argument("--step", type=float, default=0.1)
    parser.add_argument("--no-capture", action="store_true")
    args = parser.parse_args()
    if args.no_capture:
        original = walker_module.describe_cycle

        def without_capture(*positional, **keywords):
            cycle = original(*positional, **keywords)
            return replace(cycle, capture_normals=np.zeros((0, 2)), capture_offsets=np.zeros(0))

        walker_module.describe_cycle = without_capture
    failures, slow, count = [], [], 0
    for stop in np.arange(args.first, args.last + 1e-9, args.step):
        for command in COMMANDS:
            count += 1
            walker = VelocityWalker()
            walker.set_velocity(*command)
            walker.advance_to(stop)
            walker.set_velocity(0.0, 0.0, 0.0)
            try:
                walker.advance_to(stop + 4.5)
            except NoSolutionFound as error:
                failures.append((round(stop, 2), command, error.status))
                continue
            landed = walker.landed_at()
            if landed is None:
                continue
            speed = np.linalg.norm(walker.trajectory().com_velocity[landed + 300:, :2], axis=1).max()
            if speed >= 1e-3:
                slow.append((round(stop, 2), command, float(speed)))
    print(f"{count} stops: {len(failures)} QP failures, {len(slow)} not below 1 mm/s 1.5 s after "
          "the last landing")
    for stop, command, status in failures:
        print(f"  failed: stop at {stop:g} s of {command}: {status}")
    for stop, command, speed in slow:
        print(f"  slow:   stop at {stop:g} s of {command}: {speed:.3g} m/s")


if __name__ == "__main__":
    main()
