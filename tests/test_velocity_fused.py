"""The fused velocity cycle (mpcwalk.com.velocity.fused) against the per-stage path it replaces.

The per-stage path (``walker.describe()``, ``walker.builder.build``, the working set's ``start``)
is itself tested against the numpy reference (test_velocity_kernels); the fused call must give
its QP and first working subset bit for bit on every cycle, the numpy QP to 1e-12, and whole
walks (stops with a probe, a deferred stop, finer key samples) the same jerks and footsteps.
"""

import numpy as np
import pytest

from mpcwalk.com.velocity import VelocityWalker
from mpcwalk.com.velocity.fused import FusedCycle
from mpcwalk.com.velocity.working_set import Buffers, start

from .test_velocity_kernels import COMMANDS, relative_gap, walk


def per_stage(walker):
    """The per-stage QP of the walker's current cycle and its first working subset."""
    plan, cycle = walker.describe()
    problem = walker.builder.build(cycle)
    walker.builder.compiled = False
    reference = walker.builder.build(cycle)
    walker.builder.compiled = True
    rows = problem.C
    buffers = Buffers(rows.shape[1], rows.shape[0])
    size = start(problem.H, problem.g, rows, problem.l, problem.u, walker.working.tolerance,
                 walker.working.active_keys, walker.working.active_signs, buffers.keys,
                 buffers.factor, buffers.z0, buffers.values, buffers.member, buffers.working,
                 buffers.sense, buffers.sub_rows, buffers.sub_lower, buffers.sub_upper,
                 cycle.sample, cycle.zmp_steps, cycle.zmp_normals, walker.m, walker.n)
    return plan, cycle, problem, reference, buffers, size


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_fused_call_gives_the_per_stage_qp_bit_for_bit_every_cycle(name):
    counts = {"cycles": 0, "stopping": 0, "footsteps": set(), "subset": 0}
    fused = {}

    def compare(walker):
        if "cycle" not in fused:
            fused["cycle"] = FusedCycle(walker)  # arrays of its own (it sets the walker's reference)
        plan, cycle, problem, reference, buffers, size = per_stage(walker)
        current = walker._current_reference.copy()
        got_plan, (_, arrays, working), (zmp, captured, limit, total, got_size) = fused["cycle"].run(walker)
        assert np.array_equal(walker._current_reference, current)  # by value: the same reference
        assert zmp == len(cycle.zmp_steps) and captured == len(cycle.capture_offsets)
        assert limit == cycle.acceleration_limit and total == len(problem.u)
        assert np.array_equal(arrays["hessian"], problem.H) and np.array_equal(arrays["gradient"], problem.g)
        for field, value in (("rows", problem.C), ("lower", problem.l), ("upper", problem.u)):
            assert np.array_equal(arrays[field][:total], value)
        # The numpy reference of the assembly, to 1e-12 as the per-stage path.
        assert relative_gap(arrays["hessian"], reference.H) < 1e-12
        assert relative_gap(arrays["rows"][:total], reference.C) < 1e-12
        assert relative_gap(arrays["upper"][:total], reference.u) < 1e-12
        assert relative_gap(arrays["gradient"], reference.g) < 1e-12
        assert relative_gap(arrays["lower"][:total], reference.l) < 1e-12
        assert got_size == size
        for field in ("sub_rows", "sub_lower", "sub_upper", "sense", "working"):
            assert np.array_equal(getattr(working, field)[:size], getattr(buffers, field)[:size])
        assert np.array_equal(working.z0, buffers.z0)
        for a, b in zip(got_plan.cycle_centres(walker.sample, walker.m, walker.n),
                        plan.cycle_centres(walker.sample, walker.m, walker.n)):
            assert np.array_equal(a, b)
        counts["cycles"] += 1
        counts["stopping"] += cycle.stopping
        counts["footsteps"].add(cycle.footstep_count)
        counts["subset"] += size > 0

    walk(COMMANDS[name], compiled=True, on_cycle=compare)
    assert counts["stopping"] > 10 and counts["footsteps"] >= {0, 1, 2} and counts["subset"] > 10


@pytest.mark.parametrize(("command", "stop_time", "case"), [
    ((0.2, 0.0, 0.0), 6.0, "probe"),  # a stop whose commit is probed
    ((0.0, 0.1, 0.0), 6.4, "stop_deferred"),  # a deferred stop
    ((0.1, -0.08, 0.25), 6.5, "fine_sampling"),  # finer key samples once
])
def test_fused_walks_equal_per_stage_walks(command, stop_time, case, monkeypatch):
    walks, probes = [], []
    for fused in (True, False):
        walker = VelocityWalker()
        walker.fused = fused
        if fused:  # count the stop probe's fused solves
            solve = walker.fused_cycle.probe.solve
            monkeypatch.setattr(walker.fused_cycle.probe, "solve",
                                lambda w, solve=solve: probes.append(1) or solve(w))
        walker.set_velocity(*command)
        walker.advance_to(stop_time)
        walker.set_velocity(0.0, 0.0, 0.0)
        walker.advance_to(stop_time + 3.5)
        walks.append(walker)
    a, b = walks
    assert np.array_equal(np.concatenate(a._jerks), np.concatenate(b._jerks))
    assert np.array_equal(np.concatenate(a._states), np.concatenate(b._states))
    assert np.array_equal(np.array(a._centres), np.array(b._centres))
    assert [(s.x, s.y, s.yaw, s.side) for s in a.supports] == [(s.x, s.y, s.yaw, s.side) for s in b.supports]
    for key in ("status", "iterations", "active_rows", "rows", "footstep_variables",
                "stop_deferred", "fine_sampling"):
        assert [c[key] for c in a._cycles] == [c[key] for c in b._cycles], key
    assert a.final is not None
    if case == "probe":
        assert probes
    else:  # the case named happened
        assert any(c[case] for c in a._cycles)


def test_fused_subset_failure_falls_back_to_all_rows(monkeypatch):
    """A subset solve that fails (injected): DAQP on all the rows, the walk unchanged."""
    import daqp

    def run(inject):
        walker = VelocityWalker()
        walker.set_velocity(0.25, 0.0, 0.0)
        walker.advance_to(2.0)
        calls, original = [], daqp.solve

        def failing(*args, **kwargs):
            calls.append(args[0] is None)  # no Hessian: a working subset
            x, fval, flag, info = original(*args, **kwargs)
            return x, fval, (-3 if inject and len(calls) == 1 else flag), info

        monkeypatch.setattr(daqp, "solve", failing)
        walker.advance()
        monkeypatch.undo()
        return walker, calls

    failed, calls = run(True)
    assert calls[0] and not calls[-1]  # the subset, then all the rows
    normal, _ = run(False)
    assert failed._cycles[-1]["status"] == normal._cycles[-1]["status"] == "DAQP_SOLVED"
    jerks, expected = failed._jerks[-1], normal._jerks[-1]
    assert np.abs(jerks - expected).max() < 1e-9 * max(1.0, np.abs(expected).max())


def test_a_cycle_without_solution_reports_every_attempt(monkeypatch):
    """Every DAQP call fails (injected): the error names the fused attempt and the finer one."""
    import daqp

    from mpcwalk.errors import NoSolutionFound

    walker = VelocityWalker()
    walker.set_velocity(0.25, 0.0, 0.0)
    walker.advance_to(2.0)
    original = daqp.solve

    def failing(*args, **kwargs):
        x, fval, _, info = original(*args, **kwargs)
        return x, fval, -1, info  # DAQP_INFEASIBLE

    monkeypatch.setattr(daqp, "solve", failing)
    with pytest.raises(NoSolutionFound) as caught:
        walker.advance()
    error = caught.value
    assert len(error.attempts) == 2 and error.__cause__ is not None
    assert all("INFEASIBLE" in attempt for attempt in error.attempts)
    assert str(error.__cause__) == error.attempts[0] and str(error) == error.attempts[1]
