"""Every QP back end agrees with the condensed proxsuite solution on the same problems."""

import numpy as np
import pytest
import qpsolvers

from mpcwalk.com.mpc import QpParameters, QpWalkingMpc, example_plan, example_violating_plan
from mpcwalk.errors import ParameterError
from mpcwalk.params import WalkingParameters
from mpcwalk.steps.reference import zmp_reference

ALIGNED = WalkingParameters(single_support_time=0.7, double_support_time=0.1, final_phase_time=1.0)
SETTINGS = {
    # The violating walk: constraints active, 0.02 s x 40 (key samples, acceleration rows).
    "violating": (QpParameters(period=0.02, horizon_time=0.8), None),
    # The default MPC (0.1 s x 16) on a turning walk with a margin, Herdt cost, capture point.
    "herdt": (QpParameters(cost="herdt", jerk_weight=1e-3, zmp_margin=0.04,
                           terminal="capture_point"), ALIGNED),
}


def _states_with_active_constraints(name, count=3):
    qp_params, params = SETTINGS[name]
    if params is None:
        plan, params = example_violating_plan()
    else:
        plan = example_plan(3, 0.25, 0.3, params=params)
    reference = zmp_reference(plan, params)
    controller = QpWalkingMpc(params, qp_params)
    state, picked = controller.initial_state(reference.zmp[0]), []
    while state.sample < reference.sample_count and len(picked) < count:
        solution = controller.solve(state, reference)
        problem = controller.condensed.build(controller.cycle_data(state, reference))
        active = np.sum(problem.C @ solution.x >= problem.u - 1e-7)
        if active >= 2 and state.cycle % 3 == 0:
            picked.append((state, solution))
        state = controller.cycle(state, reference).state
    assert len(picked) == count
    return reference, params, qp_params, picked


@pytest.fixture(scope="module", params=sorted(SETTINGS))
def cases(request):
    return _states_with_active_constraints(request.param)


SOLVERS = [*qpsolvers.available_solvers, "casadi"]


@pytest.mark.parametrize("solver", SOLVERS)
def test_backend_agrees_with_proxsuite(cases, solver):
    reference, params, qp_params, picked = cases
    other = QpWalkingMpc(params, QpParameters(**{**qp_params.__dict__, "solver": solver}))
    for state, expected in picked:
        other.reset()
        solution = other.solve(state, reference)
        scale = max(1.0, float(np.abs(expected.jerks).max()))
        assert np.abs(solution.jerks - expected.jerks).max() <= 1e-6 * scale, solver
        assert solution.primal_residual <= 1e-6


def test_casadi_qpoases_plugin_agrees():
    reference, params, qp_params, picked = _states_with_active_constraints("herdt", count=1)
    other = QpWalkingMpc(params, QpParameters(**{**qp_params.__dict__, "solver": "casadi",
                                                 "casadi_plugin": "qpoases"}))
    state, expected = picked[0]
    solution = other.solve(state, reference)
    assert np.abs(solution.jerks - expected.jerks).max() <= 1e-6 * max(1.0, np.abs(expected.jerks).max())


def test_unknown_solver_is_a_parameter_error():
    with pytest.raises(ParameterError, match="solver"):
        QpWalkingMpc(ALIGNED, QpParameters(solver="no-such-solver"))


def test_qpsolvers_problem_conversion_keeps_two_sided_rows():
    reference, params, qp_params, picked = _states_with_active_constraints("violating", count=1)
    controller = QpWalkingMpc(params, qp_params)
    state, expected = picked[0]
    problem = controller.condensed.build(controller.cycle_data(state, reference))
    converted = problem.to_qpsolvers()
    two_sided = np.isfinite(problem.l).sum()
    assert two_sided > 0
    assert converted.G.shape[0] == np.isfinite(problem.u).sum() + two_sided
    solution = qpsolvers.solve_problem(converted, solver="quadprog")
    np.testing.assert_allclose(solution.x, expected.x, atol=1e-6 * max(1, np.abs(expected.x).max()))
