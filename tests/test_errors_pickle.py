"""mpcwalk's errors cross process boundaries (Dask workers, process pools) with their attributes."""

import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from mpcwalk.body.leg_ik import LegPoseUnreachable
from mpcwalk.body.reach import LegReachError
from mpcwalk.errors import (
    CommandError,
    FootstepError,
    FrameNotFound,
    GainsFileError,
    MissingDependency,
    MpcwalkError,
    NoSolutionFound,
    ParameterError,
    ReferenceMismatch,
    RobotNotFound,
    VelocityCommandError,
)
from mpcwalk.output import OutputError

ERRORS = [
    ParameterError("single_support_time", -0.7, "a finite number > 0"),
    FootstepError(3, "step too long"),
    ReferenceMismatch("sample_count", 10, 12),
    CommandError(":stepseq", "needs triples"),
    FrameNotFound("left_sole", ["a", "b"]),
    MissingDependency("mujoco", "sim"),
    NoSolutionFound("DAQP_INFEASIBLE", cycle=4, problem={"P": np.eye(2)}, detail="warm then cold"),
    VelocityCommandError("vx", 0.9, -0.1, 0.4),
    OutputError("walk.xyz", "unknown extension"),
    LegPoseUnreachable(0.9, 0.8, "too far", side="left"),
    LegReachError("g1", "left", 120, 0.6, "knee beyond its limit", "shorten the step"),
    GainsFileError("gains.npz: period 0.01 s, 0.005 s needed"),
    RobotNotFound("nao: unknown robot"),
]


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def test_every_error_class_is_in_the_list():
    import mpcwalk.sim  # noqa: F401  (every module that defines an error is imported)

    assert set(_subclasses(MpcwalkError)) <= {type(error) for error in ERRORS}


def _attributes(error):
    return {k: (v if not isinstance(v, dict) else {kk: np.asarray(vv).tolist() for kk, vv in v.items()})
            for k, v in vars(error).items()}


@pytest.mark.parametrize("error", ERRORS, ids=lambda e: type(e).__name__)
def test_error_pickles_with_its_message_and_attributes(error):
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error) and str(copy) == str(error) and copy.args == error.args
    assert _attributes(copy) == _attributes(error)


def _raise_parameter_error(value):
    raise ParameterError("step_height", value, "a number in [0, 0.3] m")


def test_error_raised_in_a_worker_process_reaches_the_caller():
    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(_raise_parameter_error, 0.5)
        with pytest.raises(ParameterError) as caught:
            future.result()
    assert caught.value.name == "step_height" and caught.value.value == 0.5
    assert isinstance(caught.value, ValueError) and "step_height=0.5" in str(caught.value)
