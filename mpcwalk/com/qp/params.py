"""Parameters of the constrained QP walking controller (:class:`~mpcwalk.com.mpc.QpWalkingMpc`).

The MPC period is a whole multiple ``m`` of the walking sampling period ``T`` (0.1 s = 20 x 5 ms
by default, with a 1.6 s horizon of 16 periods, as in Herdt et al. 2010). The jerk is constant
over each MPC period and integrated exactly at every sampling period.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from ...errors import ParameterError
from ...params import check_finite, samples_in


class CostKind(enum.StrEnum):
    """Which cost the QP minimises.

    ``PREVIEW`` is Kajita's preview-control cost (Kajita 2003, seed equation 2.16) on jerk
    increments with the Riccati solution as terminal cost; ``HERDT`` is the cost of Wieber 2006
    and Herdt 2010 on jerks, ZMP centring and CoM velocity.
    """

    PREVIEW = "preview"
    HERDT = "herdt"


class TerminalCondition(enum.StrEnum):
    """Optional condition on the last predicted state.

    ``NONE``: nothing. ``CAPTURE_POINT``: the capture point (divergent component of motion)
    ``c + c'/omega`` at the end of the horizon lies in the last predicted support polygon, shrunk
    by the margin. ``STOP``: the CoM velocity and acceleration are zero at the end of the horizon
    (the robot could stand still there, its ZMP being already constrained to the polygon).
    """

    NONE = "none"
    CAPTURE_POINT = "capture_point"
    STOP = "stop"


class ConstraintSampling(enum.StrEnum):
    """Where the ZMP constraints are imposed in the horizon (see :mod:`mpcwalk.com.qp.sampling`).

    ``KEY_SAMPLES`` (default): at the MPC samples, at ``points_per_period - 1`` samples inside
    each period and at the first and last sample of every phase, with the CoM acceleration
    bounded and the polygons shrunk by the resulting interpolation bound, so that the ZMP is
    inside its polygon at every sample. ``EVERY_SAMPLE``: at all ``N m`` samples (exact, but
    degenerate for ``m > 1``). ``MPC_SAMPLES``: at the ``N`` MPC samples only, no guarantee
    between them.
    """

    KEY_SAMPLES = "key_samples"
    EVERY_SAMPLE = "every_sample"
    MPC_SAMPLES = "mpc_samples"


def _enum(kind: type[enum.Enum], name: str, value: object) -> enum.Enum:
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(member.value) for member in kind)  # type: ignore[attr-defined]
        raise ParameterError(name, value, f"one of {allowed}") from None


@dataclass(frozen=True)
class QpParameters:
    """Settings of the receding-horizon QP.

    Attributes:
        period: MPC period [s]: the jerk is constant over it. A whole multiple of the walking
            sampling period (checked by :meth:`samples_per_period`).
        horizon_time: Prediction horizon [s], a whole number of periods.
        cost: ``'preview'`` (Kajita's cost, the default, see :class:`CostKind`) or ``'herdt'``.
        jerk_weight: Herdt cost: weight of the squared jerk [1/(m/s^3)^2 per MPC sample].
        zmp_centering_weight: Herdt cost: weight of the squared distance between the ZMP and its
            reference (the centre of the support foot) [1/m^2 per MPC sample].
        com_velocity_weight: Herdt cost: weight of the squared error of the CoM velocity to
            ``com_velocity_reference`` [1/(m/s)^2 per MPC sample]; 0 disables the term.
        com_velocity_reference: Herdt cost: ``(2,)`` CoM velocity reference [m/s], world frame.
        zmp_margin: Distance by which every support polygon is shrunk before it constrains the
            ZMP [m].
        constrained: If False, no ZMP constraint (nor terminal condition) is imposed.
        constraint_sampling: ``'key_samples'`` (default), ``'every_sample'`` or
            ``'mpc_samples'``, see :class:`ConstraintSampling`.
        points_per_period: Key samples per MPC period (``key_samples`` only).
        max_com_acceleration: Bound on each axis' CoM acceleration [m/s^2] (``key_samples``
            with ``m > 1`` only); it sets the polygon shrink between key samples.
        terminal: ``'none'``, ``'capture_point'`` or ``'stop'``, see :class:`TerminalCondition`.
        solver: ``'daqp'`` (default: a stateless ``daqp.solve`` of the deviation QP on
            preallocated buffers, :mod:`mpcwalk.com.qp.active_set`), ``'proxsuite'`` (persistent
            dense workspace), ``'casadi'`` (sparse multiple shooting through ``casadi.conic``),
            ``'daqp-direct'`` (a persistent ``daqp.Model``, :mod:`mpcwalk.com.qp.daqp_backend`)
            or any installed qpsolvers back end, by its name or as ``'qpsolvers:NAME'``
            (``'qpsolvers:daqp'`` is daqp through qpsolvers).
        fallback_solver: The back end the fallback chain tries after the solver's warm and cold
            solves failed: ``'auto'`` (proxsuite after daqp, daqp after any other), a solver
            name, or ``'none'``.
        unconstrained_shortcut: Skip the solver when the unconstrained optimum satisfies every
            row (then it is the solution; status ``'unconstrained'``).
        kernel: ``'numba'`` (compiled) or ``'numpy'`` (the reference) for the cycle's affine maps
            and rows (:mod:`mpcwalk.com.qp.affine`).
        casadi_plugin: casadi QP plugin used when ``solver == 'casadi'``: ``'qrqp'`` (default,
            casadi's own active-set solver), ``'qpoases'``, ``'osqp'``, ``'proxqp'``, ...
        warm_start: Warm-start each cycle from the shifted previous solution (primal and dual).
        eps_abs: Absolute tolerance of the solver on the primal and dual residuals.
        eps_rel: Relative tolerance of the solver.
        check_duality_gap: Make proxsuite also require a small duality gap.
        max_iter: Largest number of solver iterations per solve.
        infeasibility_tolerance: proxsuite's primal and dual infeasibility thresholds
            (``eps_primal_inf``, ``eps_dual_inf``). Its default 1e-4 declares feasible walking QPs
            infeasible; 1e-8 does not, and still detects truly infeasible ones.
        residual_tolerance: Tolerance of the independent check of every solution: largest
            constraint violation [m] and relative dual residual. A solution that fails it counts
            as not solved, whatever the solver's status.
    """

    period: float = 0.1
    horizon_time: float = 1.6
    cost: str = "preview"
    jerk_weight: float = 1e-6
    zmp_centering_weight: float = 1.0
    com_velocity_weight: float = 0.0
    com_velocity_reference: tuple[float, float] = (0.0, 0.0)
    zmp_margin: float = 0.0
    constrained: bool = True
    constraint_sampling: str = "key_samples"
    points_per_period: int = 2
    max_com_acceleration: float = 4.0
    terminal: str = "none"
    solver: str = "daqp"
    fallback_solver: str = "auto"
    unconstrained_shortcut: bool = True
    kernel: str = "numba"
    casadi_plugin: str = "qrqp"
    warm_start: bool = True
    eps_abs: float = 1e-9
    eps_rel: float = 0.0
    check_duality_gap: bool = True
    max_iter: int = 10_000
    infeasibility_tolerance: float = 1e-8
    residual_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        check_finite(self)
        for name in ("period", "horizon_time", "eps_abs", "residual_tolerance",
                     "infeasibility_tolerance"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        for name in ("jerk_weight", "zmp_centering_weight", "com_velocity_weight", "zmp_margin",
                     "eps_rel"):
            if getattr(self, name) < 0.0:
                raise ParameterError(name, getattr(self, name), "must be >= 0")
        if len(self.com_velocity_reference) != 2:
            raise ParameterError("com_velocity_reference", self.com_velocity_reference, "two values")
        if self.max_iter < 1:
            raise ParameterError("max_iter", self.max_iter, "must be >= 1")
        if self.points_per_period < 1:
            raise ParameterError("points_per_period", self.points_per_period, "must be >= 1")
        if self.max_com_acceleration <= 0.0:
            raise ParameterError("max_com_acceleration", self.max_com_acceleration, "must be > 0")
        samples_in("horizon_time", self.horizon_time, self.period, minimum=1, period_name="QP period")
        object.__setattr__(self, "cost", _enum(CostKind, "cost", self.cost).value)
        object.__setattr__(self, "terminal", _enum(TerminalCondition, "terminal", self.terminal).value)
        object.__setattr__(
            self, "constraint_sampling",
            _enum(ConstraintSampling, "constraint_sampling", self.constraint_sampling).value,
        )
        if self.cost == CostKind.HERDT.value and self.jerk_weight + self.zmp_centering_weight == 0:
            raise ParameterError("jerk_weight", self.jerk_weight, "jerk or ZMP weight must be > 0")
        for name in ("solver", "fallback_solver"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise ParameterError(name, getattr(self, name), "a solver name such as 'daqp'")
        if self.kernel not in ("numba", "numpy"):
            raise ParameterError("kernel", self.kernel, "'numba' or 'numpy'")

    @property
    def period_count(self) -> int:
        """Number ``N`` of MPC periods in the horizon."""
        return samples_in("horizon_time", self.horizon_time, self.period, period_name="QP period")

    def samples_per_period(self, sampling_period: float) -> int:
        """Number ``m`` of sampling periods in one MPC period.

        Raises:
            ParameterError: If the MPC period is not a whole multiple of ``sampling_period``.
        """
        if not math.isfinite(sampling_period) or sampling_period <= 0:
            raise ParameterError("sampling_period", sampling_period, "must be > 0")
        return samples_in("period", self.period, sampling_period, minimum=1)
