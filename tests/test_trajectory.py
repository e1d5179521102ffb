"""Trajectory files."""

import numpy as np

from mpcwalk.com.preview import PreviewController, compute_gains
from mpcwalk.steps.reference import zmp_reference
from mpcwalk.trajectory import CSV_COLUMNS, read_csv

from .cases import turning_plan


def _trajectory():
    return PreviewController(compute_gains()).run(zmp_reference(turning_plan()))


def test_csv_columns_and_cart_table_zmp(tmp_path):
    trajectory = _trajectory()
    path = tmp_path / "walk.csv"
    trajectory.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS
    columns = read_csv(path)
    ratio = 0.814 / 9.81
    for axis in "xy":
        expected = columns[f"com_{axis}"] - ratio * columns[f"com_a{axis}"]
        np.testing.assert_allclose(columns[f"zmp_{axis}"], expected, atol=1e-12)
    assert set(columns["support"]) == {"double", "left", "right"}
    np.testing.assert_allclose(columns["com_z"], 0.814)
    np.testing.assert_allclose(columns["t"], np.arange(len(columns["t"])) * 0.005, atol=1e-12)
    np.testing.assert_array_equal(columns["left_yaw"], trajectory.left_foot[:, 5])


def test_npz_round_trip(tmp_path):
    trajectory = _trajectory()
    path = tmp_path / "walk.npz"
    trajectory.save(path)
    data = np.load(path)
    np.testing.assert_array_equal(data["com"], trajectory.com_position)
    np.testing.assert_array_equal(data["zmp_ref"], trajectory.zmp_reference)
    assert list(data["support"]) == list(trajectory.support)
