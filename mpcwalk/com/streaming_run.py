"""A streaming generator run over a whole, fixed reference (:func:`run_generator`).

:class:`CycleRecorder` accumulates the cycles' samples and diagnostics into one
:class:`~mpcwalk.trajectory.WalkTrajectory`; the streaming generators themselves are in
:mod:`mpcwalk.com.online`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..steps.reference import ZmpReference
from ..trajectory import WalkTrajectory


class CycleRecorder:
    """Accumulates cycles into arrays and diagnostics."""

    def __init__(self, generator: Any):
        self.generator = generator
        self.states: list[np.ndarray] = []
        self.jerks: list[np.ndarray] = []
        self.outputs: list[Any] = []
        self.cycle_starts: list[int] = []
        self.sample = 0

    def add(self, output: Any, limit: int) -> None:
        """Record one cycle's output, its samples kept up to walk sample ``limit``."""
        keep = max(0, min(len(output.jerks), limit - self.sample))
        self.states.append(output.com_states[:keep])
        self.jerks.append(output.jerks[:keep])
        self.outputs.append(output)
        self.cycle_starts.append(self.sample)
        self.sample += len(output.jerks)

    def trajectory(self, reference: ZmpReference) -> WalkTrajectory:
        """The samples recorded as a trajectory on ``reference`` (cut to them)."""
        count = sum(len(j) for j in self.jerks)
        if count < reference.sample_count:
            reference = truncate_reference(reference, count)
        states = np.concatenate(self.states) if self.states else np.zeros((0, 3, 2))
        jerks = np.concatenate(self.jerks) if self.jerks else np.zeros((0, 2))
        outputs = self.outputs
        fallbacks = [i for i, o in enumerate(outputs) if o.fell_back]
        diagnostics = {
            "cycle_times": np.array([o.cycle_time for o in outputs]),
            "build_times": np.array([o.build_time for o in outputs]),
            "solve_times": np.array([o.solve_time for o in outputs]),
            "iterations": np.array([o.iterations for o in outputs]),
            "statuses": [o.status for o in outputs],
            "attempts": [list(o.attempts) for o in outputs],
            "active_rows": np.array([o.active_rows for o in outputs]),
            "fallbacks": {"count": len(fallbacks), "cycles": fallbacks},
            "cycle_samples": np.array(self.cycle_starts),
            "samples_per_cycle": self.generator.cycle_samples,
        }
        describe = getattr(self.generator, "describe", None)
        diagnostics.update(describe() if describe else {})
        return WalkTrajectory.from_states(reference, states, jerks, self.generator.name, diagnostics)


def truncate_reference(reference: ZmpReference, count: int) -> ZmpReference:
    """The first ``count`` samples of a reference (same schedule)."""
    return replace(reference, time=reference.time[:count], zmp=reference.zmp[:count],
                   phase_index=reference.phase_index[:count],
                   left_foot=reference.left_foot[:count], right_foot=reference.right_foot[:count])


def run_generator(generator: Any, reference: ZmpReference,
                  initial: Any | None = None) -> WalkTrajectory:
    """Run a streaming generator over a whole reference, from rest above ``reference.zmp[0]``.

    Returns:
        The trajectory; ``diagnostics`` holds per-cycle ``cycle_times`` [s], ``statuses``,
        ``fallbacks`` (``count``, ``cycles``) and the generator's settings.
    """
    recorder = CycleRecorder(generator)
    state = initial if initial is not None else generator.initial_state(reference.zmp[0])
    while recorder.sample < reference.sample_count:
        output = generator.cycle(state, reference)
        recorder.add(output, reference.sample_count)
        state = output.state
    return recorder.trajectory(reference)
