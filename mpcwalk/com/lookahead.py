"""Whether a footstep change leaves the generator a solution: the walk run ahead on a twin.

Every step limit can accept a change that still leaves a constrained QP without a solution some
cycles later: a wide sideways step announced with too little time to move the CoM, for example,
reaches a state from which the ZMP rows of the coming phases cannot all hold (the jerk is held
for an MPC period, the rows are checked at every sample). The online walker is deterministic
between changes: from its state, the generator's cycles on the changed reference are the walk it
would take. So the change is walked ahead, to the end of the plan, on a *twin* of the generator
(the same parameters, its own warm starts and caches, so the walker's own are not disturbed),
and refused if a cycle has no solution on every back end of the fallback chain
(:class:`~mpcwalk.errors.NoSolutionFound`).

A generator that cannot fail (preview control: no constraint) has no ``twin`` and is not run
ahead. The twin starts cold, where the walker's generator may be warm: both solve the same QPs
to the solver's tolerance, so the look-ahead answers for the walk the walker takes except on a QP
that is feasible only to within that tolerance.
"""

from __future__ import annotations

from typing import Any

from ..errors import FootstepError, NoSolutionFound
from ..steps.reference import ZmpReference


def refuse_unsolvable(twin: Any, state: Any, reference: ZmpReference, first_index: int) -> int:
    """Walk the changed ``reference`` ahead on ``twin`` from ``state``, to its last sample.

    Args:
        twin: A streaming generator (``cycle(state, reference)``), reset here if it has
            ``reset`` (its warm starts).
        state: The walker's generator state (not modified).
        reference: The changed reference window (``first_sample`` its first row in the walk).
        first_index: Walk index of the first support the change replaces (named in the error).

    Returns:
        The number of cycles walked ahead.

    Raises:
        FootstepError: Naming ``first_index``, the time of the first cycle without a solution and
            its status; the :class:`~mpcwalk.errors.NoSolutionFound` is its ``__cause__``.
    """
    if hasattr(twin, "reset"):
        twin.reset()
    start, cycles = state.sample, 0
    while state.sample < reference.end_sample:
        try:
            state = twin.cycle(state, reference).state
        except NoSolutionFound as error:
            period = reference.params.sampling_period
            raise FootstepError(
                first_index,
                f"the {getattr(twin, 'name', 'generator')} would have no solution at t = "
                f"{state.sample * period:.3f} s after this change (status {error.status}; every "
                f"back end failed), walked ahead from t = {start * period:.3f} s: announce the "
                "change earlier or make the step smaller",
            ) from error
        cycles += 1
    return cycles
