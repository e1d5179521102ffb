"""placo's ``WalkPatternGenerator`` against mpcwalk, measured side by side in one process.

:func:`measure_peer` times placo's plan and replans and mpcwalk's generators on the same footsteps
and timing (:class:`~mpcwalk.bench.peer.PlacoPeer`), and reports the ratios and the ZMP margins.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..geometry import signed_distance_inside
from .peer import PlacoPeer, peer_walking_parameters

# Measurements for ``mpcwalk bench`` (see :func:`measure_peer`).


def zmp_margins(zmp: np.ndarray, reference, boundary_to_previous: bool = False) -> np.ndarray:
    """``(K,)`` signed distance [m] of ``zmp`` to mpcwalk's support polygons, positive inside.

    Args:
        zmp: ``(K, 2)`` ZMP at the reference's sample times [m].
        reference: The :class:`~mpcwalk.steps.reference.ZmpReference` (its polygons).
        boundary_to_previous: Judge the first sample of every phase with the polygon of the phase
            that ends there (placo's convention: a planning instant belongs to the part it ends).
    """
    phases = np.asarray(reference.phase_index[: len(zmp)]).copy()
    if boundary_to_previous:
        starts = np.flatnonzero(np.diff(phases)) + 1
        phases[starts] = phases[starts - 1]
    margins = np.empty(len(zmp))
    for index, phase in enumerate(reference.schedule.phases):
        rows = np.flatnonzero(phases == index)
        if len(rows):
            margins[rows] = signed_distance_inside(zmp[rows], phase.polygon)
    return margins


def _stats(times) -> dict[str, Any]:
    times = np.asarray(times, dtype=float)
    return {"median_s": float(np.median(times)), "p99_s": float(np.percentile(times, 99)),
            "samples": int(times.size)}


def _ratio(numerator: float | None, denominator: float | None) -> float | None:
    return numerator / denominator if numerator and denominator else None


def _com_difference(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a[:, :2] - b[:, :2])))


def _timed(function, repeats: int = 1) -> tuple[list[float], Any]:

    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return times, result


def _placo_at(dt: float, walk, robot: str, qp_params, repeats: int, replan_times=None):
    """Placo at planning step ``dt``: plan and replan times, planned and replanned samples.

    The replans are a receding run over the MPC's horizon if ``replan_times`` is None.
    """
    plan, params, reference = walk
    peer = PlacoPeer(plan, params, robot, dt)
    plans, trajectory = _timed(peer.plan, repeats)
    replanned = None
    if replan_times is None:
        replanned, durations = peer.receding(reference.time, qp_params.period, qp_params.horizon_time)
    else:
        durations = []
        for t in replan_times:
            supports, t_replan = peer.replan_inputs(float(t), qp_params.horizon_time)
            start = time.perf_counter()
            peer.generator.replan(supports, trajectory, t_replan)
            durations.append(time.perf_counter() - start)
    figures = {"dt_s": dt, "plan": _stats(plans), "replan": _stats(durations)}
    return peer, trajectory, figures, peer.sample(trajectory, reference.time), replanned


def interleaved(peer, mpc, reference, qp_params) -> dict[str, Any]:
    """Placo's replan and mpcwalk's QP cycle timed alternately, cycle by cycle, on one core.

    At every MPC period of the walk: one :meth:`~mpcwalk.com.mpc.QpWalkingMpc.cycle`, then one
    placo replan over the same horizon from the same time, so that both see the same cache and
    load; the figure beside the tight-loop ratio.
    """
    trajectory = peer.generator.plan(peer.supports_from(0.0, qp_params.horizon_time), peer.initial_com,
                                     0.0)
    state, qp_times, placo_times = mpc.initial_state(reference.zmp[0]), [], []
    mpc.reset()
    while state.sample < reference.sample_count:
        t = state.sample * reference.params.sampling_period
        start = time.perf_counter()
        state = mpc.cycle(state, reference).state
        qp_times.append(time.perf_counter() - start)
        if 0.0 < t < peer.duration - 1e-9:
            supports, t_replan = peer.replan_inputs(t, qp_params.horizon_time)
            start = time.perf_counter()
            trajectory = peer.generator.replan(supports, trajectory, t_replan)
            placo_times.append(time.perf_counter() - start)
    qp, placo = _stats(qp_times), _stats(placo_times)
    return {"qp_cycle": qp, "placo_replan": placo,
            "placo_replan_over_qp_cycle": _ratio(placo["median_s"], qp["median_s"])}


def measure_peer(settings, progress=lambda message: None, robot: str = "hrp2like",
                 dt: float = 0.02) -> dict[str, Any]:
    """Placo and mpcwalk on the same footsteps, timing and model, in this process.

    Args:
        settings: A :class:`mpcwalk.bench.suite.BenchSettings`.
        progress: Called with a line of progress.
        robot: Robot placo loads.
        dt: placo's planning step [s].

    Returns:
        Timings (``placo_plan``; ``placo_replan``: every MPC period over the MPC's horizon;
        ``placo_replan_rest``: the rest of the walk; mpcwalk's cycles and walks), their ratios
        (``placo_replan_over_qp_cycle``: each generator in its own tight loop;
        ``placo_replan_over_qp_cycle_interleaved``: the two alternating cycle by cycle, see
        :func:`interleaved`; ``placo_plan_over_walk_generation``, ...),
        ``quality`` (CoM differences, ZMP margins in mpcwalk's polygons) and the same figures
        with placo's step at the MPC period (``placo_dt_mpc_period``) and, in a full run, at
        mpcwalk's 5 ms (``placo_fine``).
    """
    from ..com.mpc import QpParameters, QpWalkingMpc
    from ..steps.reference import zmp_reference
    from .timing import preview_cycle_times, qp_cycle_times, timed_walks
    from .walks import bench_parameters, default_walk

    walk = plan, params, reference = default_walk(peer_walking_parameters(bench_parameters()))
    out: dict[str, Any] = {"robot": robot, "dt_s": dt, "zmp_margin_m": 0.0,
                           "timing": "mpcwalk's walk with final_phase_time = initial_time"}
    times, controller = preview_cycle_times(reference, 1)
    mpcwalk = {"preview": controller.run(reference)}
    out["mpcwalk_preview_cycle"] = _stats(times[0])
    out["mpcwalk_preview_walk_s"] = timed_walks(lambda: controller.run(zmp_reference(plan, params)),
                                                settings.walk_repeats)
    qp_params = QpParameters()
    try:
        mpc = QpWalkingMpc(params, qp_params)
        out["mpcwalk_qp_cycle"] = _stats(qp_cycle_times(mpc, reference, 1, False, 30.0)[0])
        mpcwalk["qp"] = mpc.run(reference)
        out["mpcwalk_qp_walk_s"] = timed_walks(lambda: mpc.run(zmp_reference(plan, params)),
                                               settings.walk_repeats)
    except Exception as error:  # noqa: BLE001 - reported; the placo side still runs
        out["mpcwalk_qp_unavailable"] = f"{type(error).__name__}: {error}".splitlines()[0]
    qp_cycle = out.get("mpcwalk_qp_cycle", {}).get("median_s")
    progress(f"placo plan, and replans every {qp_params.period:g} s over {qp_params.horizon_time:g} s "
             f"(dt {dt:g} s)")
    peer, trajectory, figures, planned, replanned = _placo_at(dt, walk, robot, qp_params,
                                                              settings.placo_plan_repeats)
    out["placo_plan"], out["placo_replan"] = figures["plan"], figures["replan"]
    progress("placo replan (rest of the walk)")
    rest = []
    for t in np.arange(settings.replan_stride_s, peer.duration - 1e-9, settings.replan_stride_s):
        supports, t_replan = peer.replan_inputs(float(t))
        rest += _timed(lambda: peer.generator.replan(supports, trajectory, t_replan))[0]  # noqa: B023
    out["placo_replan_rest"] = _stats(rest)
    placo_plan = out["placo_plan"]["median_s"]
    out.update({
        "placo_replan_horizon_s": qp_params.horizon_time,
        "placo_replan_over_qp_cycle": _ratio(out["placo_replan"]["median_s"], qp_cycle),
        "placo_replan_rest_over_qp_cycle": _ratio(out["placo_replan_rest"]["median_s"], qp_cycle),
        "placo_replan_over_preview_cycle": _ratio(out["placo_replan"]["median_s"],
                                                  out["mpcwalk_preview_cycle"]["median_s"]),
        "placo_plan_over_walk_generation": _ratio(placo_plan, out.get("mpcwalk_qp_walk_s")),
        "placo_plan_over_preview_walk_generation": _ratio(placo_plan, out["mpcwalk_preview_walk_s"]),
    })
    if "mpcwalk_qp_cycle" in out:
        progress("placo replan and QP cycle, interleaved")
        out["interleaved"] = interleaved(peer, mpc, reference, qp_params)
        out["placo_replan_over_qp_cycle_interleaved"] = out["interleaved"]["placo_replan_over_qp_cycle"]
    margins = {"placo_plan": zmp_margins(planned.zmp, reference),
               "placo_plan_boundary_to_previous": zmp_margins(planned.zmp, reference, True),
               "placo_replanned": zmp_margins(replanned.zmp, reference)}
    margins.update({f"mpcwalk_{k}": zmp_margins(v.zmp, reference) for k, v in mpcwalk.items()})
    best = mpcwalk.get("qp", mpcwalk["preview"]).com_position
    quality = {"com_max_difference_preview_m": _com_difference(planned.com_position,
                                                               mpcwalk["preview"].com_position)}
    if "qp" in mpcwalk:
        quality["com_max_difference_m"] = _com_difference(planned.com_position, best)
        quality["com_max_difference_replanned_m"] = _com_difference(replanned.com_position, best)
    quality["zmp_margin_min_m"] = {key: float(value.min()) for key, value in margins.items()}
    out["quality"] = quality
    variants = [("placo_dt_mpc_period", qp_params.period, None)]
    if settings.placo_fine:  # three replans only: each lasts about a second
        variants.append(("placo_fine", params.sampling_period, np.linspace(1.0, peer.duration - 2, 3)))
    for key, step, replan_times in variants:
        progress(f"placo at dt {step:g} s")
        _, _, figures, samples, _ = _placo_at(step, walk, robot, qp_params, 1, replan_times)
        out[key] = {**figures, "plan_s": figures["plan"]["median_s"],
                    "zmp_margin_min_m": float(zmp_margins(samples.zmp, reference).min()),
                    "zmp_margin_min_boundary_to_previous_m": float(
                        zmp_margins(samples.zmp, reference, True).min()),
                    "com_max_difference_m": _com_difference(samples.com_position, best),
                    "replan_over_qp_cycle": _ratio(figures["replan"]["median_s"], qp_cycle)}
    return out
