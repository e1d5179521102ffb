"""Command line: walk and gains, with their errors."""

import json

import numpy as np
import pytest

from mpcwalk.cli import main
from mpcwalk.com.gains_file import gains_from_ini
from mpcwalk.com.preview import compute_gains
from mpcwalk.trajectory import read_csv


def test_walk_defaults_write_csv_and_figure(tmp_path, capsys):
    out, plot = tmp_path / "walk.csv", tmp_path / "walk.png"
    assert main(["walk", "--out", str(out), "--plot", str(plot)]) == 0
    columns = read_csv(out)
    assert len(columns["t"]) > 1000
    assert plot.stat().st_size > 10_000
    assert "steps" in capsys.readouterr().out


def test_walk_flags_change_the_walk(tmp_path, capsys):
    assert main(["walk", "--steps", "0 0.095 0 0.25 -0.19 0 0 0.19 0", "--single-support", "0.7",
                 "--double-support", "0.1", "--com-height", "0.7", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["steps"] == 2
    assert summary["duration_s"] == pytest.approx(1.6 + 2 * 0.8 + 0.1 + 2.0)
    np.testing.assert_allclose(summary["final_com_m"], [0.25, 0.0], atol=3e-3)


def test_gains_command_matches_library(capsys):
    assert main(["gains", "--preview-time", "0.8"]) == 0
    gains = gains_from_ini(capsys.readouterr().out)
    expected = compute_gains(preview_time=0.8)
    np.testing.assert_allclose(gains.f, expected.f, rtol=1e-15)
    assert main(["gains", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"com_height", "sampling_period", "preview_time", "gravity", "kx", "ks", "f"}
    assert len(data["f"]) == 320 and data["f"][0] == pytest.approx(data["ks"])


@pytest.mark.parametrize(
    "argv,fragment",
    [
        (["walk", "--steps", "0 0.095"], "three"),
        (["walk", "--steps", "0 0.095 zero"], "numbers"),
        (["walk", "--single-support", "0.7777"], "single_support_time"),
        (["walk", "--steps", "0 0.095 0 0.2 0.19 0 0.2 -0.19 10 0.2 0.19 10"], "step 1"),
        (["gains", "--preview-time", "-1"], "preview_time"),
        (["gains", "--r", "0"], "input_increment_weight"),
    ],
)
def test_bad_input_is_one_line_and_nonzero(argv, fragment, capsys):
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and fragment in error, error


def test_compare_unconstrained_qp_equals_preview_control(capsys):
    """Acceptance: QP at the preview's period and horizon, no constraint: the same CoM."""
    argv = ["compare", "--steps", "0 0.095 0 0.2 -0.19 -10 0.2 0.19 10 0.2 -0.19 10",
            "--qp-period", "0.005", "--qp-horizon", "1.6", "--unconstrained", "--json"]
    assert main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["com_max_difference"] <= 1e-6
    for name in ("preview", "qp"):
        assert set(result[name]) == {"zmp_tracking_max", "zmp_margin_min", "cycle_time_median",
                                     "cycle_time_p99"}
    assert result["zmp_max_difference"] <= 1e-5


def test_walk_with_qp_generator_and_seed_timing(tmp_path, capsys):
    """The default walk with the QP: the period falls to the 0.02 s double support, and says so."""
    out = tmp_path / "qp.csv"
    assert main(["walk", "--generator", "qp", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert "QP period 0.02 s" in captured.err
    summary = json.loads(captured.out)
    assert summary["zmp_margin_min_m"] >= -1e-6
    columns = read_csv(out)
    ratio = 0.814 / 9.81
    np.testing.assert_allclose(columns["zmp_x"], columns["com_x"] - ratio * columns["com_ax"], atol=1e-12)
