"""Property-based tests of the whole pipeline over random feasible step sequences."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.geometry import rotation_2d, signed_distance_inside
from mpcwalk.steps.reference import zmp_reference

from .cases import relative_plan

CONTROLLER = PreviewController(compute_gains())


@st.composite
def step_sequences(draw):
    count = draw(st.integers(min_value=1, max_value=5))
    triples = []
    for index in range(count):
        side = -1 if index % 2 == 0 else 1  # first landing is the right foot
        dx = draw(st.floats(-0.1, 0.25))
        width = draw(st.floats(0.17, 0.26))
        dtheta = draw(st.floats(-15.0, 15.0))
        triples.append((dx, side * width, dtheta))
    closing = -1 if count % 2 == 0 else 1
    triples.append((0.0, closing * 0.19, 0.0))
    return triples


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(step_sequences())
def test_random_walks_are_well_behaved(triples):
    plan = relative_plan(triples)
    reference = zmp_reference(plan)
    trajectory = CONTROLLER.run(reference)
    for array in (trajectory.com_position, trajectory.com_velocity, trajectory.com_acceleration,
                  trajectory.zmp, trajectory.left_foot, trajectory.right_foot):
        assert np.all(np.isfinite(array))
    # Continuous CoM: per-sample motion bounded by a walking speed of 1 m/s.
    step = np.linalg.norm(np.diff(trajectory.com_position, axis=0), axis=1)
    assert step.max() < 1.0 * reference.params.sampling_period
    # ZMP reference inside its support polygon at every sample.
    margins = [signed_distance_inside(reference.zmp[k], reference.polygon(k))
               for k in range(reference.sample_count)]
    assert min(margins) >= -1e-12
    # Feet never cross: the left foot stays on the left of the right foot's x axis.
    for k in range(0, reference.sample_count, 4):
        right = reference.right_foot[k]
        offset = rotation_2d(right[5]).T @ (reference.left_foot[k, :2] - right[:2])
        assert offset[1] > 0.1
    # The CoM ends still above the final ZMP.
    assert np.linalg.norm(trajectory.com_position[-1, :2] - reference.zmp[-1]) < 5e-3
    assert math.isfinite(float(trajectory.zmp_tracking_error.max()))
