"""Export the QPs of the default MPC's cycles as .npz files in qpsolvers' Problem layout.

Usage: python benchmarks/export_problems.py [--out DIR] [--every K] [--limit N]

Each file is ``qpsolvers.Problem(P, q, G, h, A, b, lb, ub).save(path)`` of one cycle of
:class:`mpcwalk.com.mpc.QpWalkingMpc` on the default walk (``min 1/2 x^T P x + q^T x`` s.t.
``G x <= h``, ``A x = b``; ``x`` stacks the jerks of both axes over the horizon [m/s^3]; the
padding rows of unused polygon edges are dropped), so other solver benchmarks (qpbenchmark,
``Problem.load``) can read them. The cycles follow the MPC's own walk; if a cycle has no
solution, the walk goes on from the preview controller's states (and says so).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def cycle_problems(every: int = 1, limit: int | None = None):
    """Yield ``(cycle index, sample, qpsolvers.Problem)`` along the default walk.

    Args:
        every: Keep one cycle in ``every``.
        limit: Stop after this many problems (None: the whole walk).
    """
    from mpcwalk.bench import default_walk
    from mpcwalk.com.mpc import QpState, QpWalkingMpc
    from mpcwalk.com.preview import PreviewController, compute_gains

    _, params, reference = default_walk()
    mpc = QpWalkingMpc(params)
    preview = PreviewController(compute_gains()).run(reference)
    state, count, cycle = mpc.initial_state(reference.zmp[0]), 0, 0
    while state.sample < reference.sample_count and (limit is None or count < limit):
        problem = mpc.condensed.build(mpc.cycle_data(state, reference))  # the QP helper's builder
        if cycle % every == 0:
            count += 1
            yield cycle, state.sample, problem.to_qpsolvers()
        try:
            state = mpc.cycle(state, reference).state
        except Exception as error:  # noqa: BLE001 - keep exporting from the preview walk
            k = min(state.sample + mpc.cycle_samples, reference.sample_count - 1)
            print(f"cycle {cycle}: {type(error).__name__}; going on from the preview walk",
                  file=sys.stderr)
            com = np.stack([preview.com_position[k, :2], preview.com_velocity[k, :2],
                            preview.com_acceleration[k, :2]])
            state = QpState(com, preview.jerk[k - 1].copy(), state.sample + mpc.cycle_samples,
                            state.cycle + 1)
            mpc.reset()
        cycle += 1


def export(out: Path, every: int = 1, limit: int | None = None) -> list[Path]:
    """Write the problems to ``out/mpcwalk_default_cycle_CCC.npz``; return the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for cycle, _, problem in cycle_problems(every, limit):
        path = out / f"mpcwalk_default_cycle_{cycle:03d}.npz"
        problem.save(str(path))
        paths.append(path)
    return paths


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE / "results" / "problems")
    parser.add_argument("--every", type=int, default=1, help="keep one cycle in EVERY")
    parser.add_argument("--limit", type=int, help="at most this many problems")
    args = parser.parse_args()
    paths = export(args.out, args.every, args.limit)
    print(f"wrote {len(paths)} problems to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
