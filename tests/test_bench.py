"""``mpcwalk bench``, the placo peer, the problem export and the full run's helpers.

The benchmark is run once with ``--quick``; the tests check that it works and has its stable
keys, never how fast anything is.
"""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpcwalk.bench import native_stdout_to_stderr, summarize, unavailable
from mpcwalk.errors import ParameterError
from mpcwalk.params import WalkingParameters

ROOT = Path(__file__).resolve().parents[1]
CASES = ("preview cycle", "qp cycle warm (daqp)", "qp cycle cold (daqp)", "qp cycle warm (proxsuite)",
         "qp cycle cold (proxsuite)", "qp cycle warm (daqp, pushed)", "qp cycle warm (daqp, seed timing)",
         "ik cycle",
         "multibody zmp cycle", "pipeline (preview)", "pipeline (qp)")


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def quick_report():
    result = subprocess.run([sys.executable, "-m", "mpcwalk.cli", "bench", "--quick", "--json"],
                            capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout)  # stdout holds the JSON and nothing else


def test_quick_bench_has_the_stable_keys(quick_report):
    assert {"cases", "peer"} <= set(quick_report)
    names = [case["name"] for case in quick_report["cases"]]
    assert set(CASES) <= set(names)
    for case in quick_report["cases"]:
        assert {"name", "median_s", "p99_s", "samples"} <= set(case)
        if case.get("unavailable"):
            assert case["samples"] == 0 and isinstance(case["unavailable"], str)
        else:
            assert 0 < case["median_s"] <= case["p99_s"] and case["samples"] > 0
            assert case["real_time_factor"] > 0


def test_quick_bench_measures_preview_and_peer(quick_report):
    preview = next(c for c in quick_report["cases"] if c["name"] == "preview cycle")
    assert not preview.get("unavailable") and preview["samples"] >= 1000
    peer = quick_report["peer"]
    if "unavailable" in peer:
        pytest.skip(f"peer unavailable: {peer['unavailable']}")
    for key in ("placo_replan_over_qp_cycle", "placo_plan_over_walk_generation", "placo_plan",
                "placo_replan", "quality"):
        assert key in peer
    assert peer["placo_plan"]["median_s"] > 0 and peer["placo_replan_over_preview_cycle"] > 0
    assert "placo_plan" in peer["quality"]["zmp_margin_min_m"]


def test_summarize_pools_passes_and_keeps_each_samples_fastest():
    passes = [np.array([1.0, 2.0, 3.0]), np.array([3.0, 1.0, 1.0])]
    case = summarize("x", passes, sampling_period=10.0, walk_s=4.0)
    assert case["samples"] == 6 and case["median_s"] == 1.5
    assert case["p99_s"] == pytest.approx(np.percentile([1, 2, 3, 3, 1, 1], 99))
    assert case["p99_min_of_passes_s"] == pytest.approx(np.percentile([1.0, 1.0, 1.0], 99))
    assert case["real_time_factor"] == pytest.approx(10 / 1.5)
    single = summarize("y", np.array([0.5, 0.5]), sampling_period=1.0)
    assert single["p99_min_of_passes_s"] is None and single["samples"] == 2
    assert summarize("z", [np.array([])], 1.0)["unavailable"]


def test_unavailable_keeps_the_first_line_of_the_reason():
    case = unavailable("qp", ValueError("bad\nmore"))
    assert case == {"name": "qp", "median_s": None, "p99_s": None, "samples": 0,
                    "unavailable": "ValueError: bad"}


def test_native_output_goes_to_stderr(capfd):
    with native_stdout_to_stderr():
        os.write(1, b"from native code\n")
    captured = capfd.readouterr()
    assert "from native code" in captured.err and "from native code" not in captured.out


@pytest.fixture(scope="module")
def peer_setup():
    import placo  # noqa: F401

    from mpcwalk.bench import default_walk
    from mpcwalk.bench.peer import PlacoPeer, peer_walking_parameters

    plan, params, reference = default_walk(peer_walking_parameters(WalkingParameters()))
    peer = PlacoPeer(plan, params)
    return plan, params, reference, peer, peer.plan()


def test_placo_parameters_follow_mpcwalk_timing():
    import placo  # noqa: F401

    from mpcwalk.bench.peer import peer_walking_parameters, placo_parameters

    params = peer_walking_parameters(WalkingParameters())
    placo_params = placo_parameters(params, 0.02)
    assert placo_params.dt() == pytest.approx(0.02)
    assert placo_params.double_support_duration() == pytest.approx(0.02)
    assert placo_params.startend_double_support_duration() == pytest.approx(1.62)
    assert placo_params.walk_com_height == pytest.approx(0.814)
    with pytest.raises(ParameterError, match="placo dt"):
        placo_parameters(params, 0.03)
    with pytest.raises(ParameterError, match="final_phase_time"):
        placo_parameters(WalkingParameters(), 0.02)


def test_placo_plans_the_same_walk(peer_setup):
    from mpcwalk.bench.versus import zmp_margins
    from mpcwalk.com.preview import PreviewController, compute_gains

    plan, params, reference, peer, trajectory = peer_setup
    assert peer.duration == pytest.approx(reference.sample_count * params.sampling_period)
    assert len(trajectory.get_supports()) == 2 * plan.step_count + 1
    samples = peer.sample(trajectory, reference.time)
    preview = PreviewController(compute_gains()).run(reference)
    assert np.max(np.abs(samples.com_position[:, :2] - preview.com_position[:, :2])) < 0.02
    assert np.allclose(samples.com_position[-1, :2], reference.zmp[-1], atol=1e-3)
    assert zmp_margins(reference.zmp, reference).min() > -1e-9  # the reference is inside


def test_replanning_supports_and_receding_run(peer_setup):
    _, params, reference, peer, trajectory = peer_setup
    supports = peer.supports_from(2.5, horizon=1.6)
    assert supports[len(supports) - 1].is_both()  # placo needs a double support last
    assert 0 < supports[0].elapsed_ratio < 1
    replanned = peer.replan(trajectory, 2.5)
    assert np.allclose(replanned.get_p_world_CoM(3.0), trajectory.get_p_world_CoM(3.0), atol=1e-6)
    times = reference.time[: 400]
    samples, durations = peer.receding(times, 0.1, 1.6)
    assert len(durations) == 19 and samples.com_position.shape == (400, 3)
    again = peer.sample(peer.plan(), reference.time)  # replanning left the walk's supports intact
    np.testing.assert_allclose(again.com_position, peer.sample(trajectory, reference.time).com_position,
                               atol=1e-9)


def test_replanning_exactly_at_a_support_start():
    import placo  # noqa: F401

    from mpcwalk.bench import bench_parameters, default_walk
    from mpcwalk.bench.peer import PlacoPeer, peer_walking_parameters

    plan, params, _ = default_walk(peer_walking_parameters(bench_parameters()))
    assert (params.single_support_time, params.double_support_time) == (0.7, 0.1)
    peer = PlacoPeer(plan, params)
    trajectory = peer.plan()
    starts = [start for start, _, _ in peer._schedule[1:]]
    replanned = peer.replan(trajectory, starts[2], horizon=1.6)  # placo alone throws here
    assert replanned.replan_success


def test_export_problems_writes_qpsolvers_files(tmp_path):
    import qpsolvers
    export = _script("export_problems")
    paths = export.export(tmp_path, every=2, limit=2)
    assert [p.name for p in paths] == ["mpcwalk_default_cycle_000.npz", "mpcwalk_default_cycle_002.npz"]
    problem = qpsolvers.Problem.load(str(paths[1]))
    n = problem.P.shape[0]
    assert problem.P.shape == (n, n) and problem.q.shape == (n,)
    assert problem.G.shape[1] == n and problem.G.shape[0] == problem.h.shape[0]
    assert np.allclose(problem.P, problem.P.T)


def test_run_all_helpers():
    run_all = _script("run_all")
    x = np.array([8.0, 16.0, 32.0])
    assert run_all.slope(x, 3e-6 * x**2) == pytest.approx(2.0)
    assert run_all.slope([1.0], [1.0]) is None
    report = {"cases": [{"name": "preview cycle", "median_s": 1e-5, "p99_fraction_of_period": 0.01},
                        {"name": "qp cycle warm (daqp)", "median_s": 1.5e-5,
                         "p99_fraction_of_period": 0.01, "p99_min_of_passes_s": 2e-5},
                        {"name": "qp cycle warm (daqp, pushed)", "median_s": 6e-5,
                         "over_preview_cycle_median": 6.0, "p99_min_of_passes_s": 9e-5},
                        {"name": "pipeline (qp)", "p99_fraction_of_period": 0.3,
                         "p99_min_of_passes_s": 0.0005}],
              "peer": {"placo_replan_over_qp_cycle": 150.0}, "walk": {"sampling_period_s": 0.005}}
    report["cases"].insert(3, {"name": "velocity qp cycle (velocity walk)", "median_s": 3e-5,
                               "over_preview_cycle_median": 3.0, "p99_min_of_passes_s": 8e-5,
                               "constrained_fraction": 0.5})
    rows = {row["key"]: row for row in run_all.targets(report)}
    assert {key: row["met"] for key, row in rows.items()} == {
        "qp_over_preview_median": True, "constrained_over_preview_median": False,
        "qp_p99_fastest_of_passes_s": True, "placo_replan_over_qp_cycle": True,
        "placo_replan_over_qp_cycle_interleaved": None,
        "pipeline_qp_p99_fraction": False, "pipeline_preview_p99_fraction": None,
        "over_preview_median[pushed]": False, "p99_fastest_of_passes_s[pushed]": True,
        "constrained_fraction[pushed]": None, "over_preview_median[velocity]": True,
        "p99_fastest_of_passes_s[velocity]": True, "constrained_fraction[velocity]": True}
    assert "| velocity | n/a | 50% |" in run_all.constrained_table(report)
    assert rows["qp_p99_fastest_of_passes_s"]["value"] == pytest.approx(9e-5)
    assert rows["pipeline_qp_p99_fraction"]["quiet"] == pytest.approx(0.1)
