"""The persistent proxsuite workspace: warm starts, checks, cold fallback, typed failure."""

import numpy as np
import pytest

import mpcwalk.com.qp.workspace as workspace_module
from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_plan
from mpcwalk.com.qp.condensed import QpProblem
from mpcwalk.com.qp.workspace import ProxsuiteWorkspace
from mpcwalk.errors import NoSolutionFound
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
# proxsuite alone, solving every cycle (no shortcut, no other back end in the chain).
SETTINGS = {"cost": "herdt", "jerk_weight": 1e-3, "zmp_margin": 0.02, "solver": "proxsuite",
            "unconstrained_shortcut": False, "fallback_solver": "none"}


def _box_problem(bound):
    """min 1/2 |z|^2 - [1, 1] z  s.t.  z_0 <= bound: the solution is (min(1, bound), 1)."""
    return QpProblem(np.eye(2), np.array([-1.0, -1.0]), np.zeros((0, 2)), np.zeros(0),
                     np.array([[1.0, 0.0]]), np.array([-np.inf]), np.array([bound]))


def test_small_problem_cold_then_warm():
    workspace = ProxsuiteWorkspace(QpParameters())
    first = workspace.solve(_box_problem(0.5))
    np.testing.assert_allclose(first.x, [0.5, 1.0], atol=1e-9)
    second = workspace.solve(_box_problem(0.25), guess=(first.x, first.y, first.z))
    np.testing.assert_allclose(second.x, [0.25, 1.0], atol=1e-9)
    assert workspace.init_count == 1 and not second.fell_back
    assert second.status == "PROXQP_SOLVED" and second.primal_residual <= 1e-9


def test_infeasible_problem_raises_with_status_and_problem():
    workspace = ProxsuiteWorkspace(QpParameters())
    problem = QpProblem(np.eye(1), np.zeros(1), np.zeros((0, 1)), np.zeros(0),
                        np.array([[1.0], [-1.0]]), np.full(2, -np.inf), np.array([-1.0, -1.0]))
    with pytest.raises(NoSolutionFound) as caught:
        workspace.solve(problem, cycle=7)
    assert caught.value.status == "PROXQP_PRIMAL_INFEASIBLE"
    assert caught.value.cycle == 7 and caught.value.problem is problem


def test_one_workspace_per_controller():
    reference = zmp_reference(example_plan(2, 0.25, 0.1, params=ALIGNED), ALIGNED)
    controller = QpWalkingMpc(ALIGNED, QpParameters(**SETTINGS))
    trajectory = controller.run(reference)
    assert trajectory.diagnostics["fallbacks"]["count"] == 0
    assert controller.backend.workspace.init_count == 1


def test_rejected_warm_start_falls_back_to_a_cold_solve(monkeypatch):
    reference = zmp_reference(example_plan(2, 0.25, 0.1, params=ALIGNED), ALIGNED)
    expected = QpWalkingMpc(ALIGNED, QpParameters(**SETTINGS)).run(reference)
    real_check = workspace_module.check_solution
    calls = {"count": 0}

    def reject_third_call(*args, **kwargs):
        calls["count"] += 1
        ok, primal, dual, reason = real_check(*args, **kwargs)
        if calls["count"] == 3:  # cycle 0 cold, cycle 1 warm, cycle 2 warm -> rejected
            return False, primal, dual, "injected rejection"
        return ok, primal, dual, reason

    monkeypatch.setattr(workspace_module, "check_solution", reject_third_call)
    controller = QpWalkingMpc(ALIGNED, QpParameters(**SETTINGS))
    trajectory = controller.run(reference)
    fallbacks = trajectory.diagnostics["fallbacks"]
    assert fallbacks == {"count": 1, "cycles": [2]}
    assert controller.backend.workspace.init_count == 2
    np.testing.assert_allclose(trajectory.com_position, expected.com_position, atol=1e-6)


def test_failed_cold_solve_after_rejected_warm_start_says_both(monkeypatch):
    reference = zmp_reference(example_plan(2, 0.25, 0.1, params=ALIGNED), ALIGNED)
    real_check = workspace_module.check_solution
    calls = {"count": 0}

    def reject_from_second_call(*args, **kwargs):
        calls["count"] += 1
        ok, primal, dual, reason = real_check(*args, **kwargs)
        return (ok, primal, dual, reason) if calls["count"] < 2 else (False, primal, dual, "bad")

    monkeypatch.setattr(workspace_module, "check_solution", reject_from_second_call)
    with pytest.raises(NoSolutionFound) as caught:
        QpWalkingMpc(ALIGNED, QpParameters(**SETTINGS)).run(reference)
    assert caught.value.cycle == 1
    assert "warm-started solve was rejected first" in str(caught.value)
    assert isinstance(caught.value.problem, QpProblem)
