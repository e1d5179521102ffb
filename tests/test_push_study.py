"""Push-recovery study: capture-point limit, bisection, the LIPM stand-in, Dask against serial, the CLI.

The stand-in (:class:`mpcwalk.sim.lipm_push.FixedStanceLipm`) has a largest survivable push known
in closed form (hand-computed here from ``m omega d``), so recovering it by bisection tests the
bisection, the pendulum integration and the study's plumbing against an independent figure.
"""

import json
import math

import numpy as np
import pytest

from mpcwalk.cli import main
from mpcwalk.errors import ParameterError
from mpcwalk.geometry import sole_rectangle
from mpcwalk.sim.bisection import largest_survived, scan_grid, scan_survival
from mpcwalk.sim.capture import capture_point_limit, finite_push_factor, lipm_omega, ray_exit_distance
from mpcwalk.sim.lipm_push import FixedStanceLipm, project_onto_polygon
from mpcwalk.sim.study import StudyConfig, run_study, study_tasks
from mpcwalk.sim.sweep import study_client

MASS, HEIGHT, G = 58.4, 0.814, 9.81
OMEGA = math.sqrt(G / HEIGHT)
FOOT = sole_rectangle(0.0, 0.0, 0.0, 0.23, 0.14)  # x in [-0.115, 0.115], y in [-0.07, 0.07]


def test_edge_distance_by_hand():
    com = np.array([0.02, 0.01])
    assert ray_exit_distance(com, [1, 0], FOOT) == pytest.approx(0.095)
    assert ray_exit_distance(com, [0, 1], FOOT) == pytest.approx(0.06)
    assert ray_exit_distance(com, [0, -3], FOOT) == pytest.approx(0.08)
    # Diagonal: the side y = 0.07 is met first, after 0.06 * sqrt(2).
    assert ray_exit_distance(com, [1, 1], FOOT) == pytest.approx(0.06 * math.sqrt(2))
    assert ray_exit_distance([0.2, 0.0], [1, 0], FOOT) == 0.0  # outside: no fixed-stance balance
    limit, d = capture_point_limit(MASS, lipm_omega(HEIGHT, G), com, [1, 0], FOOT)
    assert d == pytest.approx(0.095) and limit == pytest.approx(MASS * OMEGA * 0.095)
    # From the capture point of a CoM moving forward at 0.1 m/s: 0.1 / omega closer to the toe.
    limit, d = capture_point_limit(MASS, OMEGA, com, [1, 0], FOOT, com_velocity=[0.1, 0.0])
    assert d == pytest.approx(0.095 - 0.1 / OMEGA)
    with pytest.raises(ParameterError):
        ray_exit_distance(com, [0, 0], FOOT)


def test_finite_push_factor_by_hand():
    assert finite_push_factor(OMEGA, 0.0) == 1.0
    x = OMEGA * 0.1
    assert finite_push_factor(OMEGA, 0.1) == pytest.approx(x / (1 - math.exp(-x)), rel=1e-14)


def test_projection_onto_polygon():
    np.testing.assert_allclose(project_onto_polygon([0.3, 0.0], FOOT), [0.115, 0.0])
    np.testing.assert_allclose(project_onto_polygon([0.3, 0.2], FOOT), [0.115, 0.07])
    np.testing.assert_allclose(project_onto_polygon([0.01, -0.02], FOOT), [0.01, -0.02])


@pytest.mark.parametrize("threshold", [0.0, 3.7, 12.0, 75.0])
def test_bisection_brackets_a_known_threshold(threshold):
    result = largest_survived(lambda value: value <= threshold, upper=10.0, tolerance=0.05, max_expansions=3)
    assert result.largest_survived <= threshold < result.smallest_failed
    assert result.smallest_failed - result.largest_survived <= 0.05 + 1e-12
    assert result.evaluations == len(result.probes)


def test_bisection_edges():
    always = largest_survived(lambda value: True, upper=1.0, tolerance=0.1, max_expansions=2)
    assert always.largest_survived == 4.0 and always.smallest_failed is None and always.evaluations == 3
    never = largest_survived(lambda value: False, upper=1.0, tolerance=0.1)
    assert never.largest_survived is None and never.probes[-1] == (0.0, False)
    with pytest.raises(ParameterError):
        largest_survived(lambda value: True, upper=0.0, tolerance=0.1)


def test_scan_reads_a_non_monotone_test_by_hand():
    """Survived up to 10 and again from 14 to 16: the grid 6, 8, ..., 20 gives 1 1 1 0 1 1 0 0."""
    calls = []

    def survives(value):
        calls.append(value)
        return value <= 10.0 or 14.0 <= value <= 16.0

    grid = scan_grid(5.0, 20.0, 2.0)
    assert grid == (6.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 20.0)
    scan = scan_survival(survives, grid)
    assert calls == list(grid)
    assert scan.outcomes == "11101100" and scan.flips == 3
    assert scan.every_survived == 10.0 and scan.last_survived == 16.0
    fallen = scan_survival(lambda value: value > 9.0, grid)  # the first one fails
    assert fallen.every_survived is None and fallen.last_survived == 20.0 and fallen.flips == 1
    assert scan_grid(4.0, 4.5, 2.0) == (4.0,) and scan_grid(4.5, 4.9, 2.0) == (6.0,)
    with pytest.raises(ParameterError, match="step"):
        scan_grid(0.0, 1.0, 0.0)
    with pytest.raises(ParameterError, match="range"):
        scan_grid(2.0, 1.0, 0.5)


def pendulum(com=(0.02, 0.01), velocity=(0.0, 0.0)):
    return FixedStanceLipm(MASS, OMEGA, FOOT, np.array(com), np.array(velocity))


@pytest.mark.parametrize("direction, distance", [((1.0, 0.0), 0.095), ((0.0, 1.0), 0.06),
                                                 ((-1.0, 0.0), 0.135)])
def test_bisection_on_the_pendulum_recovers_the_capture_point_limit(direction, distance):
    model, u = pendulum(), np.array(direction)
    analytic = MASS * OMEGA * distance  # [N s], instantaneous impulse, CoM at rest
    result = largest_survived(lambda impulse: model.simulate(impulse * u, 0.0).survived,
                              upper=10.0, tolerance=0.01)
    assert result.largest_survived <= analytic + 1e-9 < result.smallest_failed + 1e-9
    assert result.largest_survived == pytest.approx(analytic, abs=0.011)


def test_bisection_on_a_moving_pendulum_recovers_the_capture_point_limit():
    model = pendulum(com=(0.0, 0.0), velocity=(0.1, 0.0))
    analytic = MASS * OMEGA * (0.115 - 0.1 / OMEGA)
    result = largest_survived(lambda impulse: model.simulate(np.array([impulse, 0.0]), 0.0).survived,
                              upper=10.0, tolerance=0.01)
    assert result.largest_survived == pytest.approx(analytic, abs=0.011)


def test_bisection_on_a_held_push_recovers_the_closed_form():
    # The ZMP reaches the toe within milliseconds of the push start (gain 200), so the threshold
    # sits just below the closed form for a ZMP on the edge throughout.
    model, duration = pendulum(), 0.1
    x = OMEGA * duration
    analytic = MASS * OMEGA * 0.095 * x / (1.0 - math.exp(-x))
    result = largest_survived(lambda force: model.simulate(np.array([force, 0.0]), duration).survived,
                              upper=100.0, tolerance=0.5)
    assert result.largest_survived * duration == pytest.approx(analytic, rel=0.01)
    assert result.largest_survived * duration < analytic


def test_study_table_on_the_pendulum_matches_its_analytic_limits():
    table = run_study(StudyConfig(model="lipm", force_tolerance=2.0, mass=MASS), progress=False)
    assert len(table) == 6
    exact = table["capture_point_limit_dcm"] * table["finite_push_factor"]
    assert np.all(table["impulse_survived"] <= exact + 1e-9)
    np.testing.assert_allclose(table["impulse_survived"], exact, rtol=0.02)
    np.testing.assert_allclose(table["force_failed"] - table["force_survived"], 2.0, atol=2.0 + 1e-9)


def test_scan_of_the_monotone_pendulum_agrees_with_the_bisection():
    """On the pendulum survival is monotone in the force: the grid flips once, every push up to the
    last one survived was survived, and it is within one grid step of the bisection's bracket."""
    step = 1.0
    table = run_study(StudyConfig(model="lipm", phases=("single_middle", "double"), force_tolerance=2.0,
                                  mass=MASS, scan_step=step, scan_span=0.1), progress=False)
    assert (table["scan_flips"] == 1).all()
    np.testing.assert_array_equal(table["scan_impulse_every_survived"], table["scan_impulse_last_survived"])
    every = table["scan_impulse_every_survived"] / table["push_duration"]
    assert np.all(every >= table["force_survived"] - step - 1e-9)
    assert np.all(every < table["force_failed"])
    first = table["scan_force_low"]
    assert np.all(first >= 0.9 * table["force_survived"] - 1e-9)
    assert np.all(table["scan_trials"] == table["scan_outcomes"].str.len())
    with pytest.raises(ParameterError, match="scan_step"):
        StudyConfig(scan_step=-1.0)
    with pytest.raises(ParameterError, match="scan_step"):
        StudyConfig(scan_step=float("inf"))
    with pytest.raises(ParameterError, match="scan_span"):
        StudyConfig(scan_span=1.0)


def test_dask_cluster_gives_the_serial_table():
    config = StudyConfig(model="lipm", phases=("single_middle", "double"), force_tolerance=20.0)
    assert len(study_tasks(config)) == 4
    serial = run_study(config, progress=False).drop(columns="task_seconds")
    with study_client(workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        parallel = run_study(config, client, progress=False).drop(columns="task_seconds")
        # The same cluster reached by its address, as --scheduler does for a remote one.
        with study_client(client.scheduler.address) as remote:
            again = run_study(config, remote, progress=False).drop(columns="task_seconds")
    assert parallel.equals(serial)
    assert again.equals(serial)


def test_study_config_rejects_bad_values():
    with pytest.raises(ParameterError, match="model"):
        StudyConfig(model="nope")
    with pytest.raises(ParameterError, match="generators"):
        StudyConfig(model="lipm", generators=("qp",))
    with pytest.raises(ParameterError, match="push_duration"):
        StudyConfig(push_duration=0.0)
    with pytest.raises(ParameterError, match="generators"):
        StudyConfig(model="lipm", generators=("qp-measured",))


def test_measured_loops_only_when_named():
    assert "qp-measured" not in StudyConfig().compared_generators
    assert StudyConfig(generators=("qp", "qp-measured")).compared_generators == ("qp", "qp-measured")
    assert not {"qp-stepping", "preview-stepping"} & set(StudyConfig().compared_generators)
    named = ("qp-stepping", "preview-stepping", "qp-measured-stepping")
    assert StudyConfig(generators=named).compared_generators == named
    with pytest.raises(ParameterError, match="generators"):
        StudyConfig(generators=("qp-stepping-measured",))
    fixed = ("qp-fixed", "preview-fixed", "qp-measured-fixed", "preview-measured-fixed")
    assert StudyConfig(generators=fixed).compared_generators == fixed
    assert not set(fixed) & set(StudyConfig().compared_generators)


def test_generator_names_map_to_the_loops():
    """``qp`` is the default loop (step adjustment on), ``-fixed`` the plan's footsteps, ``-stepping``
    the default named, ``-measured`` the gains-1 loop."""
    from mpcwalk.sim.params import ControlParameters
    from mpcwalk.sim.study import generator_control

    default, measured = ControlParameters(), ControlParameters.measured()
    assert default.step_adjustment and measured.step_adjustment
    fixed = ControlParameters(step_adjustment=False)
    measured_fixed = ControlParameters.measured(step_adjustment=False)
    expected = {"open-loop": ("preview", default), "qp": ("qp", default), "preview": ("preview", default),
                "qp-stepping": ("qp", default), "preview-stepping": ("preview", default),
                "qp-fixed": ("qp", fixed), "preview-fixed": ("preview", fixed),
                "qp-measured": ("qp", measured), "qp-measured-stepping": ("qp", measured),
                "qp-measured-fixed": ("qp", measured_fixed),
                "preview-measured-fixed": ("preview", measured_fixed)}
    for name, loop in expected.items():
        assert generator_control(name) == loop, name


def test_cli_json_csv_and_figure(tmp_path, capsys):
    out, plot = tmp_path / "study.csv", tmp_path / "study.png"
    assert main(["push-study", "--serial", "--model", "lipm", "--directions", "lateral", "--phases",
                 "single_middle", "--force-tolerance", "20", "--json", "--out", str(out),
                 "--plot", str(plot), "--no-progress"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert len(records) == 1 and records[0]["direction"] == "lateral"
    assert out.read_text().splitlines()[0].startswith("robot,model,generator,direction,phase")
    assert plot.stat().st_size > 10_000
    assert main(["push-study", "--serial", "--model", "lipm", "--directions", "lateral", "--phases",
                 "double", "--force-tolerance", "20", "--scan-step", "10", "--no-progress"]) == 0
    assert "scan_flips" in capsys.readouterr().out


def test_cli_bad_input_exits_2(capsys):
    assert main(["push-study", "--serial", "--push-duration", "-1"]) == 2
    assert "push_duration" in capsys.readouterr().err
    assert main(["push-study", "--serial", "--out", "table.txt"]) == 2
    assert ".csv" in capsys.readouterr().err
    assert main(["push-study", "--serial", "--model", "lipm", "--support-index", "9"]) == 2
    assert "support_index" in capsys.readouterr().err
