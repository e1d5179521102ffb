"""Fixtures shared by the robot-model tests."""

import pytest

from mpcwalk.body import robots


@pytest.fixture(scope="module")
def hrp2like():
    """``(description, model, data)`` of hrp2like, loaded once per module."""
    description = robots.robot_description("hrp2like")
    model = robots.load_model(description)
    return description, model, model.createData()
