"""The attempts of one velocity cycle: default key samples, finer key samples, a deferred stop.

The ZMP constraints hold at key samples (:class:`~mpcwalk.com.qp.sampling.KeySampler`), two per
MPC period and at the phase boundaries, on polygons shrunk by the interpolation bound
``a_max dt^2 / 8`` of the gap ``dt`` between key samples (1.25 mm for the default 0.05 s and
4 m/s^2), so that the ZMP is inside at every 5 ms sample. That is sufficient, not necessary: the
next cycle samples the same phases at other instants, and a plan that used its polygons to the
edge (a stop brakes the CoM hard) can leave it infeasible by a millimetre. The chain:

1. the QP at the default key samples;
2. if it has no solution, the same QP at :data:`FINE_POINTS` key samples per period (a gap of
   two samples, a shrink 25 times smaller; the guarantee at every sample still holds), about
   five times the rows;
3. if that fails too while a stop is planned but not yet committed (its last swing has not
   begun), the cycle is planned as one more step with a zero velocity reference whose footstep
   the QP chooses, and the stop lands the step after (``stop_deferred``).

A stop is also deferred when the cycle that commits it (its last swing begins within it, or its
final double support starts) would leave the next cycle without a solution: that is checked on
a copy of the walker before the stop is taken.
"""

from __future__ import annotations

import copy
import time
from typing import Any

import numpy as np

from ...errors import NoSolutionFound
from ...steps.footsteps import Footstep, Side
from .cycle_kernels import compiles
from .horizon import HorizonPlan

#: Key samples per MPC period of the second attempt.
FINE_POINTS = 10


def commits_stop(walker: Any, plan: HorizonPlan) -> bool:
    """Whether applying this cycle of ``walker`` fixes the last step of a stop.

    The same rule as the walker's: the last footstep is fixed when its swing begins within the
    cycle, or, if it is already down, when the final double support starts within it.
    """
    timing, end = plan.timing, walker.sample + walker.m
    if timing.final is None or walker.final is not None:
        return False
    known = len(walker.supports) - plan.first  # the plan counts supports from plan.first
    if timing.final == known:
        return timing.swing_start(timing.final) < end
    return timing.final == known - 1 and timing.double_start(timing.final) < end


def _attempt(walker: Any, fine: bool, probe: bool):
    """``(plan, footstep variables, solution, jerk, footsteps)`` of one attempt; raises NoSolutionFound."""
    plan, count, solution = _solve(walker, fine)
    jerks, footsteps = walker.builder.split(solution.x, count)
    if probe and commits_stop(walker, plan) and not next_cycle_feasible(walker, plan, jerks[0],
                                                                        footsteps):
        raise NoSolutionFound("STOP_NOT_SUSTAINABLE", None, None,
                              "the cycle after the stop would have no solution")
    return plan, count, solution, jerks[0], footsteps


def _solve(walker: Any, fine: bool) -> tuple:
    """``(plan, footstep variables, solution)``: the fused call (:mod:`.fused`) where it applies."""
    if not fine and walker.fused and walker.builder.compiled and walker.qp.solver == "daqp" \
            and compiles(walker.sampler):
        return walker.fused_cycle.solve(walker)
    start = time.perf_counter()
    plan, cycle = walker.describe(fine)
    solution = walker.solve(cycle, described=time.perf_counter() - start)
    return plan, cycle.footstep_count, solution


def solve_cycle(walker: Any) -> tuple[Any, ...]:
    """Run the chain (module docstring) for the walker's current cycle.

    Returns:
        ``(plan, footstep variables, solution, jerk, footsteps, fine, deferred)``.

    Raises:
        NoSolutionFound: If every attempt fails: the last attempt's, its ``attempts`` the
            messages of every attempt in order, the first attempt's error its ``__cause__``.
    """
    failures = []
    for fine in (False, True):
        try:
            return (*_attempt(walker, fine, probe=True), fine, False)
        except NoSolutionFound as error:
            failures.append(error)
    stopping = walker.start is not None and walker.final is None and walker.command.is_zero
    if stopping:
        walker.defer_stop = True
        try:
            for fine in (False, True):
                try:
                    return (*_attempt(walker, fine, probe=False), fine, True)
                except NoSolutionFound as error:
                    failures.append(error)
        finally:
            walker.defer_stop = False
    failure = failures[-1]
    failure.attempts = tuple(str(error) for error in failures)
    raise failure from failures[0] if len(failures) > 1 else None


def next_cycle_feasible(walker: Any, plan: HorizonPlan, jerk: np.ndarray,
                        footsteps: np.ndarray) -> bool:
    """Whether the cycle after applying ``jerk`` and ``footsteps`` has a solution (either attempt).

    Runs on a copy of the walker (its lists and history copied, its polygon cache shared: the
    probe's entries are the walker's own, recomputed equal); the walker's state is unchanged.
    """
    probe = copy.copy(walker)
    probe.supports = list(walker.supports)
    probe._known_steps, probe._known_refs = list(walker._known_steps), list(walker._known_refs)
    probe.history = walker.history.copy()
    probe.working = walker.working.copy()
    probe.reset_records()
    probe.fused_cycle = walker.fused_cycle.probe  # arrays of its own: the walker's are still read
    probe.apply_cycle(plan, jerk, footsteps)
    for fine in (False, True):
        try:
            _solve(probe, fine)
            return True
        except NoSolutionFound:
            pass
    return False


def side_by_side(step: Footstep, other: Footstep, spacing: float) -> bool:
    """Whether ``step`` stands beside ``other`` at ``spacing`` [m], on its own side, same yaw."""
    dx, dy, dyaw = step.in_frame_of(other)
    return abs(dx) < 1e-9 and abs(abs(dy) - spacing) < 1e-9 and abs(dyaw) < 1e-9 and (
        (dy > 0) == (step.side is Side.LEFT))
