"""The velocity-driven walk in ``mpcwalk bench``: its QP cycle, and placo's replan on its footsteps.

:func:`velocity_cases` runs :class:`~mpcwalk.com.velocity.VelocityWalker` (issue 12: footsteps
as QP variables) at :data:`VELOCITY_COMMAND` for :data:`VELOCITY_DURATION`, then a zero command
for :data:`STOP_DURATION` (it stops, feet side by side), cycle by cycle, and times:

- ``velocity qp cycle (velocity walk)``: one ``advance()`` (horizon, QP build, whitening, solve,
  check, rollout), with the iterations and active rows of its QPs and, beside it, preview
  control's cycle on the walk's own reference (``over_preview_cycle_median``);
- ``placo replan (velocity walk's footsteps)``: placo's ``WalkPatternGenerator.replan`` over the
  same 1.6 s horizon every 0.1 s, on the footsteps the QP chose (:class:`~mpcwalk.bench.peer.PlacoPeer`
  on :attr:`VelocityWalker.plan`, the walk's timing: placo's start double support is the walker's
  initial phase plus its first ZMP shift); in its own tight loop (``receding``) and alternated,
  cycle by cycle, with the velocity QP (``interleaved``). The ratios are placo's replan median
  over the velocity cycle's. ``com_max_difference_m`` is the largest horizontal distance between
  placo's receding CoM and the velocity walk's, a check that both walk the same footsteps.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from .timing import Progress, no_gc, preview_cycle_times, summarize, unavailable
from .walks import ROBOT, BenchSettings

#: Command and duration of the velocity-driven walk's case [m/s, m/s, rad/s], [s]; then a zero
#: command for STOP_DURATION [s] (the feet come side by side, the CoM to rest).
VELOCITY_COMMAND, VELOCITY_DURATION, STOP_DURATION = (0.25, 0.0, 0.0), 6.0, 3.0
#: Names of the two cases.
VELOCITY_CASE = "velocity qp cycle (velocity walk)"
PLACO_CASE = "placo replan (velocity walk's footsteps)"


def _walker():
    """A walker at the command, the sample at which it stops, and the last sample of the walk."""
    from ..com.velocity import VelocityWalker

    walker = VelocityWalker()
    walker.set_velocity(*VELOCITY_COMMAND)
    period = walker.params.sampling_period
    stop = round(VELOCITY_DURATION / period)
    return walker, stop, stop + round(STOP_DURATION / period)


def _command(walker, stop: int) -> None:
    if walker.sample >= stop and not walker.command.is_zero:
        walker.set_velocity(0.0, 0.0, 0.0)


def velocity_passes(passes: int) -> tuple[list[np.ndarray], Any]:
    """``passes`` timed runs of the walk (one ``advance()`` per entry [s]) and the last walker."""
    runs = []
    for _ in range(max(1, passes)):
        walker, stop, end = _walker()
        times = []
        with no_gc():
            while walker.sample < end:
                _command(walker, stop)
                start = time.perf_counter()
                walker.advance()
                times.append(time.perf_counter() - start)
        runs.append(np.array(times))
    return runs, walker


def placo_on_walk(walker, robot: str = ROBOT, dt: float = 0.02):
    """:class:`~mpcwalk.bench.peer.PlacoPeer` on the walker's chosen footsteps and timing."""
    from .peer import PlacoPeer, peer_walking_parameters

    period = walker.params.sampling_period
    params = peer_walking_parameters(replace(walker.params, initial_phase_time=walker.start * period))
    return PlacoPeer(walker.plan, params, robot, dt)


def interleaved(peer, horizon: float) -> dict[str, Any]:
    """Velocity cycles and placo replans alternated, cycle by cycle (same cache and load).

    A fresh walk of the same command; after each of its cycles, one placo replan from the same
    time over ``horizon`` [s].
    """
    walker, stop, end = _walker()
    trajectory = peer.generator.plan(peer.supports_from(0.0, horizon), peer.initial_com, 0.0)
    qp_times, placo_times = [], []
    with no_gc():
        while walker.sample < end:
            _command(walker, stop)
            t = walker.time
            start = time.perf_counter()
            walker.advance()
            qp_times.append(time.perf_counter() - start)
            if 0.0 < t < peer.duration - 1e-9:
                supports, t_replan = peer.replan_inputs(t, horizon)
                start = time.perf_counter()
                trajectory = peer.generator.replan(supports, trajectory, t_replan)
                placo_times.append(time.perf_counter() - start)
    qp, placo = np.median(qp_times), np.median(placo_times)
    return {"velocity_cycle_median_s": float(qp), "placo_replan_median_s": float(placo),
            "placo_replan_over_velocity_cycle": float(placo / qp), "samples": len(placo_times)}


def velocity_cases(settings: BenchSettings, progress: Progress) -> list[dict[str, Any]]:
    """The velocity QP's cycle and placo's replan on its footsteps (module docstring)."""
    try:
        import mpcwalk.com.velocity  # noqa: F401
    except ImportError as error:
        return [unavailable(VELOCITY_CASE, error), unavailable(PLACO_CASE, error)]
    progress(f"{VELOCITY_CASE}: {VELOCITY_COMMAND} for {VELOCITY_DURATION:g} s, then a stop")
    try:
        passes, walker = velocity_passes(max(1, settings.passes // 2))
        trajectory = walker.trajectory()
        diagnostics = trajectory.diagnostics
        preview, _ = preview_cycle_times(walker.reference(), max(1, settings.passes // 2))
    except Exception as error:  # noqa: BLE001 - reported in the case
        return [unavailable(VELOCITY_CASE, error), unavailable(PLACO_CASE, error)]
    period = walker.params.sampling_period
    active = np.asarray(diagnostics["active_rows"], dtype=float)
    iterations = np.asarray(diagnostics["iterations"], dtype=float)
    case = summarize(VELOCITY_CASE, passes, period, period * walker.m,
                     note=f"VelocityWalker.advance(), command {VELOCITY_COMMAND} for "
                          f"{VELOCITY_DURATION:g} s then 0 for {STOP_DURATION:g} s, daqp",
                     cycles=int(len(active)), steps=walker.plan.step_count,
                     constrained_fraction=float(np.mean(active > 0)),
                     active_rows_median=float(np.median(active)), active_rows_max=int(active.max()),
                     rows_max=int(np.max(diagnostics["rows"])),
                     iterations_median=float(np.median(iterations)),
                     iterations_max=int(iterations.max()),
                     preview_cycle_median_s=float(np.median(preview)))
    case["over_preview_cycle_median"] = case["median_s"] / case["preview_cycle_median_s"]
    progress(f"{PLACO_CASE}: every {walker.qp.period:g} s over {walker.qp.horizon_time:g} s")
    try:
        peer = placo_on_walk(walker)
        times = np.arange(trajectory.sample_count) * period
        replanned, durations = peer.receding(times, walker.qp.period, walker.qp.horizon_time)
        difference = np.abs(replanned.com_position[:, :2] - trajectory.com_position[:, :2]).max()
        placo = summarize(PLACO_CASE, durations, period, walker.qp.period,
                          note=f"placo on the {walker.plan.step_count} footsteps the velocity QP "
                               f"chose, dt {peer.dt:g} s, robot {ROBOT}", dt_s=peer.dt,
                          com_max_difference_m=float(difference))
        progress(f"{PLACO_CASE}: interleaved with the velocity QP")
        mixed = interleaved(peer, walker.qp.horizon_time)
    except Exception as error:  # noqa: BLE001 - reported; the velocity case stands
        return [case, unavailable(PLACO_CASE, error)]
    case["placo_replan_median_s"] = placo["median_s"]
    case["placo_replan_over_velocity_cycle"] = placo["median_s"] / case["median_s"]
    case["interleaved"] = mixed
    case["placo_replan_over_velocity_cycle_interleaved"] = mixed["placo_replan_over_velocity_cycle"]
    return [case, placo]
