"""The fallback chain of one cycle: warm, then cold, then another back end, then a typed error.

proxsuite's dense solver has returned wrong answers flagged solved (warm) and
``PROXQP_PRIMAL_INFEASIBLE`` on feasible QPs (cold), so no status is taken on trust: every result
is checked independently, and a rejected one moves the cycle to the next link:

1. the solver warm-started (daqp: the previous cycle's active set; proxsuite, qpsolvers,
   daqp-direct: their own warm start), when there is something to start from;
2. the same solver cold;
3. another back end, cold (``QpParameters.fallback_solver``: proxsuite after daqp, daqp after
   any other);
4. :class:`~mpcwalk.errors.NoSolutionFound` carrying every attempt (``error.attempts``), its
   ``status`` being the configured solver's last one.

Every link is recorded in the solution's ``attempts`` (``"daqp warm: DAQP_CYCLING (...)"``,
``"daqp cold: DAQP_INFEASIBLE (...)"``, ``"proxsuite cold: PROXQP_SOLVED"``), and from there in
the trajectory's diagnostics.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ...errors import NoSolutionFound
from .active_set import Attempt
from .solution import QpSolution

#: The name of the default back end, solved on the controller's buffers.
DAQP = "daqp"


def fallback_route(solver: str, fallback: str) -> list[str]:
    """The back ends a cycle tries, in order (``fallback`` ``'auto'``, ``'none'`` or a name)."""
    if fallback == "none":
        return [solver]
    if fallback == "auto":
        fallback = "proxsuite" if solver == DAQP else DAQP
    return [solver] if fallback == solver else [solver, fallback]


def solve_daqp(fast, sample: int, normals, com_state, previous_jerk, warm_start: bool,
               attempts: list[str], start: float) -> QpSolution | None:
    """Links 1 and 2 with DAQP on the controller's buffers; None if both were rejected."""
    build_start = time.perf_counter()
    fast.fill_rows(sample, normals)
    build_time = time.perf_counter() - build_start
    starts = ("warm", "cold") if warm_start and len(fast.solver.active_keys) else ("cold",)
    for start_kind in starts:
        result = fast.solve_rows(sample, normals, start_kind == "warm")
        if result.ok:  # the string of Attempt(DAQP, start_kind, result.status, True)
            attempts.append(f"{DAQP} {start_kind}: {result.status}")
        else:
            attempts.append(str(Attempt(DAQP, start_kind, result.status, False, result.reason)))
        if result.ok:
            fast.solver.keep(result)
            fast.apply(result, com_state, previous_jerk)
            return fast.constrained_solution(result, tuple(attempts), start, build_time)
    fast.solver.reset()
    return None


def solve_backend(backend, cycle_data, cycle: int, is_fallback: bool,
                  attempts: list[str]) -> QpSolution | None:
    """One back end on the cycle's data (its own warm start, then cold); None if rejected."""
    if is_fallback:
        backend.reset()
    try:
        solution = backend.solve(cycle_data, cycle)
    except NoSolutionFound as error:
        attempts.append(str(Attempt(backend.name, "cold" if is_fallback else "warm, then cold",
                                    error.status, False, str(error))))
        return None
    if solution.fell_back:
        attempts.append(f"{backend.name} warm: {solution.rejected_status}")
    kind = "cold" if (is_fallback or solution.fell_back) else "warm"
    attempts.append(str(Attempt(backend.name, kind, solution.status, True)))
    return replace(solution, attempts=tuple(attempts), fell_back=len(attempts) > 1,
                   rejected_status="; ".join(attempts[:-1]))


def no_solution(attempts: list[str], status: str, cycle: int, problem) -> NoSolutionFound:
    """The error of a cycle whose every link failed."""
    error = NoSolutionFound(status, cycle, problem, "every back end failed: " + "; ".join(attempts))
    error.attempts = tuple(attempts)
    return error
