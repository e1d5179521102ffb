"""The direct DAQP back end (``solver='daqp-direct'``) agrees with proxsuite and fails typed."""

import numpy as np
import pytest

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_plan, example_violating_plan
from mpcwalk.com.qp.condensed import QpProblem
from mpcwalk.com.qp.daqp_backend import DaqpBackend, daqp_status
from mpcwalk.errors import NoSolutionFound
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

pytest.importorskip("daqp")

ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
# The walks of tests/test_qp_backends.py.
SETTINGS = {
    "violating": (QpParameters(period=0.02, horizon_time=0.8), None),
    "herdt": (QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.04,
                           terminal="capture_point"), ALIGNED),
}


def _walk(name):
    qp_params, params = SETTINGS[name]
    if params is None:
        plan, params = example_violating_plan()
    else:
        plan = example_plan(3, 0.25, 0.3, params=params)
    return params, qp_params, zmp_reference(plan, params)


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_daqp_direct_trajectory_equals_proxsuite(name):
    params, qp_params, reference = _walk(name)
    expected = QpWalkingMpc(params, qp_params).run(reference)
    controller = QpWalkingMpc(params, QpParameters(**{**qp_params.__dict__, "solver": "daqp-direct",
                                                      "unconstrained_shortcut": False}))
    assert isinstance(controller.backend, DaqpBackend)
    trajectory = controller.run(reference)
    assert np.abs(trajectory.com_position - expected.com_position).max() <= 1e-6
    assert np.abs(trajectory.zmp - expected.zmp).max() <= 1e-6
    assert set(trajectory.diagnostics["statuses"]) == {"DAQP_SOLVED"}
    assert trajectory.diagnostics["fallbacks"]["count"] == 0
    assert controller.backend.setup_count == 1  # one model, updated and warm-started


def test_daqp_direct_solution_is_checked_with_multipliers():
    params, qp_params, reference = _walk("violating")
    controller = QpWalkingMpc(params, QpParameters(**{**qp_params.__dict__,
                                                      "solver": "daqp-direct"}))
    state = controller.initial_state(reference.zmp[0])
    for _ in range(60):
        state = controller.cycle(state, reference).state
    solution = controller.solve(state, reference)
    assert solution.solver == "daqp-direct" and solution.status == "DAQP_SOLVED"
    assert solution.primal_residual <= 1e-6 and solution.dual_residual <= 1e-6
    assert np.count_nonzero(solution.z) >= 1  # constraints are active on this walk


def test_infeasible_walk_raises_with_daqp_status():
    reference = zmp_reference(example_plan(2, params=ALIGNED), ALIGNED)
    margin = ALIGNED.foot_width / 2 + 0.01  # the single-support polygons are empty
    controller = QpWalkingMpc(ALIGNED, QpParameters(zmp_margin=margin, solver="daqp-direct"))
    with pytest.raises(NoSolutionFound) as caught:
        controller.run(reference)
    assert caught.value.status == "DAQP_INFEASIBLE"
    assert isinstance(caught.value.cycle, int)
    assert isinstance(caught.value.problem, QpProblem)
    assert "DAQP_INFEASIBLE" in str(caught.value)


def test_exit_flag_names():
    assert daqp_status(1) == "DAQP_SOLVED"
    assert daqp_status(-1) == "DAQP_INFEASIBLE"
    assert daqp_status(-4) == "DAQP_ITERLIMIT"
    assert daqp_status(-99) == "DAQP_EXIT_-99"
