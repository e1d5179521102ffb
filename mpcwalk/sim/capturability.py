r"""N-step capturability of a push on the walk's timing: the largest impulse any LIPM controller survives.

The fixed-stance limit :math:`m \omega d` (:mod:`mpcwalk.sim.capture`) lets the robot use only
the support under it. A walking robot also steps; how much that can add is bounded by the
N-step capturability of Koolen et al. (2012, "Capturability-based analysis and control of legged
locomotion, Part 1", IJRR 31(9)): on the LIPM, the capture point :math:`\xi` with the ZMP held at
:math:`p_i` for a stage of :math:`T_i` seconds ends at

.. math::

    \xi_{i+1} = p_i + (\xi_i - p_i)\, e^{\omega T_i},

linear in :math:`\xi_i` and :math:`p_i`. With the step times of the plan fixed (the stages: the
rest of the support under way, then one single plus double support on each new foot), the ZMP
of each stage in its support (the fixed support first, then the sole of each new foot), each
new foot :math:`f_k` in the robot's kinematic step region around the previous one
(:class:`~mpcwalk.com.velocity.params.KinematicRegion`, in the new foot's frame at its planned
heading) and the capture point at the last touchdown inside the last foot's sole (from where it
stops, 0-step capturable), every constraint is linear in the impulse :math:`J`, the ZMPs and the
footholds: the largest :math:`J` along the push direction :math:`u` with
:math:`\xi_0 = \xi^{plan} + J u / (m \omega)` (an instantaneous push) is one linear programme
(:func:`capturability_limit`, scipy's HiGHS). With no step it is the fixed-stance
:math:`m \omega d` from the capture point; each allowed step can only raise it. It is an upper
bound for the simulated robot on the same timing (its ZMP is not free, its feet have a swing to
make, its model is not the LIPM), and a push held for :math:`\tau` may exceed it by up to the
factor of :func:`~mpcwalk.sim.capture.finite_push_factor`. A loop that changes the step times
(step timing adaptation, which mpcwalk does not have: README, "Push-recovery study") is outside
this bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..com.velocity.params import KinematicRegion
from ..errors import ParameterError
from ..geometry import halfplanes, rotation_2d, sole_rectangle
from ..steps.reference import ZmpReference
from ..steps.schedule import PhaseKind
from .capture import unit_direction


@dataclass(frozen=True)
class CaptureStage:
    """One stage of constant ZMP: a fixed support polygon, or the sole of new foot ``foot``.

    Attributes:
        duration: How long it lasts [s].
        polygon: ``(M, 2)`` fixed support polygon, counter-clockwise [m]; None for a new foot's sole.
        foot: Index (1-based) of the new foot whose sole holds the ZMP, when ``polygon`` is None.
    """

    duration: float
    polygon: np.ndarray | None = None
    foot: int = 0


@dataclass(frozen=True)
class NewFoot:
    """A foothold the LP chooses: its side, its heading and the foot it steps from.

    Attributes:
        side: ``"left"`` or ``"right"`` (the region's mirror side).
        yaw: Its planned heading [rad] (the region is in its frame).
        previous: ``(x, y, yaw)`` of the fixed foot it steps from [m, rad]; None: the previous new foot.
    """

    side: str
    yaw: float
    previous: tuple[float, float, float] | None = None


def capturability_limit(mass: float, omega: float, dcm: np.ndarray, direction: np.ndarray,
                        stages: list[CaptureStage], feet: list[NewFoot], final: np.ndarray | None,
                        region: KinematicRegion, sole: tuple[float, float]) -> float:
    """The largest instantaneous impulse [N s] along ``direction`` from which the capture point is caught.

    Args:
        mass: Robot mass [kg].
        omega: LIPM natural frequency [1/s].
        dcm: ``(2,)`` planned capture point at the push [m].
        direction: ``(2,)`` push direction.
        stages: The ZMP stages in time order (fixed polygons, then the new feet's soles).
        feet: The new feet in order; the last one's sole must hold the final capture point.
        final: With no new foot, the polygon that must hold the final capture point.
        region: Kinematic step region.
        sole: ``(length, width)`` of a sole [m].

    Returns:
        The limit (0 when not even the unpushed capture point is caught).
    """
    u = unit_direction(direction)
    n_p, n_f = len(stages), len(feet)
    size = 1 + 2 * n_p + 2 * n_f  # J, the stages' ZMPs, the new footholds

    def zmp(i: int) -> slice:
        return slice(1 + 2 * i, 3 + 2 * i)

    def foot(k: int) -> slice:  # k is 1-based
        return slice(1 + 2 * n_p + 2 * (k - 1), 3 + 2 * n_p + 2 * (k - 1))

    # xi_n = affine map of the variables: gain[:, v] x + offset.
    gain, offset = np.zeros((2, size)), np.asarray(dcm, dtype=float).copy()
    gain[:, 0] = u / (mass * omega)
    for i, stage in enumerate(stages):
        growth = math.exp(omega * stage.duration)
        gain *= growth
        offset = offset * growth
        gain[:, zmp(i)] += (1.0 - growth) * np.eye(2)
    rows, bounds = [], []

    def inside(polygon: np.ndarray, point: np.ndarray, constant: np.ndarray,
               relative_to: slice | None) -> None:
        """``point @ x + constant`` (minus foot ``relative_to``) inside ``polygon``."""
        normals, offsets = halfplanes(polygon)
        for normal, bound in zip(normals, offsets, strict=True):
            row = normal @ point
            if relative_to is not None:
                row = row.copy()
                row[relative_to] -= normal
            rows.append(row)
            bounds.append(bound - normal @ constant)

    def sole_of(k: int) -> np.ndarray:
        return sole_rectangle(0.0, 0.0, feet[k - 1].yaw, *sole)

    for i, stage in enumerate(stages):
        point = np.zeros((2, size))
        point[:, zmp(i)] = np.eye(2)
        if stage.polygon is not None:
            inside(np.asarray(stage.polygon, dtype=float), point, np.zeros(2), None)
        else:
            inside(sole_of(stage.foot), point, np.zeros(2), foot(stage.foot))
    for k, new in enumerate(feet, start=1):
        polygon = np.asarray(region.vertices(new.side)) @ rotation_2d(new.yaw).T
        point = np.zeros((2, size))
        point[:, foot(k)] = np.eye(2)
        if new.previous is not None:
            inside(polygon, point, -np.asarray(new.previous[:2], dtype=float), None)
        else:
            inside(polygon, point, np.zeros(2), foot(k - 1))
    if feet:
        inside(sole_of(n_f), gain, offset, foot(n_f))
    elif final is not None:
        inside(np.asarray(final, dtype=float), gain, offset, None)
    else:
        raise ParameterError("final", None, "a polygon when no new foot is allowed")
    from scipy.optimize import linprog  # noqa: PLC0415

    cost = np.zeros(size)
    cost[0] = -1.0
    limits = [(0.0, None)] + [(None, None)] * (size - 1)
    result = linprog(cost, A_ub=np.array(rows), b_ub=np.array(bounds), bounds=limits, method="highs")
    if result.status == 2:  # infeasible: not even J = 0 is caught
        return 0.0
    if result.status != 0:
        raise ParameterError("capturability LP", result.status, f"a solved LP ({result.message})")
    return float(result.x[0])


def walk_stages(reference: ZmpReference, sample: int, steps: int) -> tuple[list[CaptureStage], list[NewFoot],
                                                                            np.ndarray]:
    """The stages and new feet of a push at ``sample`` on the walk's timing, with ``steps`` new feet.

    The support under way keeps its polygon for its remaining samples; a double support is
    followed by the single support on the foot it shifts to (also fixed). The swing foot of
    that single support is the first new foot, landing at its planned time; each further new
    foot lands one single plus double support later. Returns the stages, the feet and the
    polygon that holds the final capture point when ``steps`` is 0 (the last fixed support).
    """
    params = reference.params
    dt = params.sampling_period
    phases = reference.schedule.phases
    index = int(reference.phase_index[sample])
    stages, polygon = [], None
    single = None
    for phase in phases[index:]:
        start = max(sample, phase.start_sample)
        stages.append(CaptureStage((phase.end_sample - start) * dt, np.array(phase.polygon)))
        polygon = np.array(phase.polygon)
        if phase.kind is PhaseKind.SINGLE:
            single = phase
            break
        if phase.kind is PhaseKind.FINAL:
            break
    if single is None or steps == 0:
        return stages, [], polygon
    stance = single.left_foot if single.support_side.value == "left" else single.right_foot
    landings = [single.swing_target]
    following = [p for p in phases if p.kind is PhaseKind.SINGLE and p.start_sample > single.start_sample]
    landings += [p.swing_target for p in following[:steps - 1]]
    step_time = params.single_support_time + params.double_support_time
    feet = [NewFoot(landings[0].side.value, landings[0].yaw, (stance.x, stance.y, stance.yaw))]
    for k, landing in enumerate(landings[1:], start=2):
        stages.append(CaptureStage(step_time, None, k - 1))
        feet.append(NewFoot(landing.side.value, landing.yaw))
    return stages, feet, polygon


def walk_capturability_limit(reference: ZmpReference, sample: int, mass: float, omega: float,
                             dcm: np.ndarray, direction: np.ndarray, region: KinematicRegion,
                             steps: int, stop_early: bool = True) -> float:
    """The largest impulse [N s] caught in at most ``steps`` steps on the walk's timing (push at ``sample``).

    It is the largest :func:`capturability_limit` over ``0 .. steps`` new feet (N-step
    capturability is capture in N steps or fewer, Koolen et al. 2012): with 0 the robot stops
    on the support under way (the fixed-stance :math:`m \\omega d` from the capture point), with
    ``n`` it lands its next ``n`` feet at their planned times and stops on the last.
    ``stop_early=False`` takes exactly ``steps`` (a robot that keeps the plan's step times lands
    its next foot whatever the push: with ``steps = 1``, the bound of such a loop).
    """
    if steps < 0:
        raise ParameterError("steps", steps, "an integer >= 0")
    params = reference.params
    best = 0.0
    for count in range(0 if stop_early else steps, steps + 1):
        stages, feet, final = walk_stages(reference, sample, count)
        best = max(best, capturability_limit(mass, omega, dcm, direction, stages, feet, final, region,
                                             (params.foot_length, params.foot_width)))
    return best

