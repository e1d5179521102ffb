"""Settings of a simulation and the disturbances the simulator applies (the planner never sees them).

Every value here is a frozen dataclass of numbers, tuples and strings: it pickles, so a sweep can
map simulations over Dask workers (:mod:`distributed`), each worker building its own MuJoCo model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from ..params import WalkingParameters, check_finite
from .command_follow import CommandFollow


def _positive(name: str, value: float, allow_zero: bool = False) -> None:
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        raise ParameterError(name, value, "a finite number >= 0" if allow_zero else "a finite number > 0")


@dataclass(frozen=True)
class Push:
    """A horizontal force on the trunk, applied at the trunk body's CoM, world axes.

    Attributes:
        time: Start of the push [s] (simulation time, 0 at the start of the walk).
        force_x: Force along the world x axis [N].
        force_y: Force along the world y axis [N].
        duration: How long the force lasts [s].
    """

    time: float
    force_x: float
    force_y: float
    duration: float

    def __post_init__(self) -> None:
        check_finite(self)
        _positive("push time", self.time, allow_zero=True)
        _positive("push duration", self.duration)

    @property
    def impulse(self) -> float:
        """Magnitude of the impulse ``|F| * duration`` [N s]."""
        return math.hypot(self.force_x, self.force_y) * self.duration

    def active(self, time: float) -> bool:
        """Whether the push acts at ``time`` [s] (start included, end excluded)."""
        return self.time <= time < self.time + self.duration

    @classmethod
    def parse(cls, text: str) -> Push:
        """A push from ``"T FX FY DURATION"`` [s N N s] (the ``--push`` flag).

        Raises:
            ParameterError: Unless the text holds four numbers with T >= 0 and DURATION > 0.
        """
        try:
            values = [float(token) for token in text.replace(",", " ").split()]
        except ValueError:
            values = []
        if len(values) != 4:
            raise ParameterError("push", text, '"T FX FY DURATION": four numbers [s N N s]')
        return cls(*values)


@dataclass(frozen=True)
class Disturbances:
    """What the simulator does that the planner does not know.

    Attributes:
        pushes: Forces on the trunk.
        trunk_mass_scale: Factor on the trunk body's mass and inertia (1: nominal).
        trunk_com_offset: Shift of the trunk body's CoM in the trunk frame [m].
    """

    pushes: tuple[Push, ...] = ()
    trunk_mass_scale: float = 1.0
    trunk_com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "pushes", tuple(self.pushes))
        object.__setattr__(self, "trunk_com_offset", tuple(float(v) for v in self.trunk_com_offset))
        if len(self.trunk_com_offset) != 3:
            raise ParameterError("trunk_com_offset", self.trunk_com_offset, "three numbers DX DY DZ [m]")
        if not all(math.isfinite(v) for v in self.trunk_com_offset):
            raise ParameterError("trunk_com_offset", self.trunk_com_offset, "finite numbers [m]")
        _positive("trunk_mass_scale", self.trunk_mass_scale)
        for push in self.pushes:
            if not isinstance(push, Push):
                raise ParameterError("pushes", push, "Push values")

    @property
    def impulse(self) -> float:
        """Sum of the pushes' impulses [N s]."""
        return float(sum(push.impulse for push in self.pushes))

    @property
    def changes_model(self) -> bool:
        """Whether the simulated trunk differs from the planner's."""
        return self.trunk_mass_scale != 1.0 or any(v != 0.0 for v in self.trunk_com_offset)


@dataclass(frozen=True)
class SimulationParameters:
    """Physics, measurement and termination settings.

    Attributes:
        timestep: Physics step [s].
        friction: Sliding friction coefficient between the soles and the ground.
        contact_time_constant: Time constant of MuJoCo's soft contact (``solref[0]``, damping
            ratio 1) [s]: the smaller, the stiffer the ground (at least two physics steps). The
            default 10 ms is a reading, not a measurement: the floor is rigid and the compliance
            of the soles is not known for any of the robots, so the contact stands for the sole.
            10 ms is stiffer than MuJoCo's generic 20 ms default (a sole carrying the robot in
            single support sinks 0.41-0.48 mm instead of 0.98-1.24 mm over hrp2like, Talos and
            G1; README, "Simulation") and still 20 physics steps of 0.5 ms, ten times the two
            steps MuJoCo asks for. On it hrp2like, Talos and G1 stand and walk the default walk
            in the default loop (G1 with preview control since the sole rule of
            :meth:`ControlParameters.step_margins`, at the edge: README); on 20 ms G1's
            5 cm soles roll and it falls (README, "Why G1 falls"). The 100 N acceptance push is
            survived on it with step adjustment (:attr:`ControlParameters.step_adjustment`), not
            without.
        settle_time: Time simulated after the walk's reference ends [s].
        measurement_noise_com: Standard deviation of the measured CoM position [m].
        measurement_noise_velocity: Standard deviation of the measured CoM velocity [m/s].
        measurement_noise_cop: Standard deviation of the measured centre of pressure [m].
        measurement_delay: Delay of the measurements, in control cycles.
        fall_tilt_deg: Tilt of the root body from vertical beyond which the robot has fallen [deg].
        stop_after_fall: Time simulated after a fall is detected [s].
        seed: Seed of the measurement noise.
    """

    timestep: float = 0.0005
    friction: float = 1.0
    contact_time_constant: float = 0.01
    settle_time: float = 1.0
    measurement_noise_com: float = 0.0
    measurement_noise_velocity: float = 0.0
    measurement_noise_cop: float = 0.0
    measurement_delay: int = 0
    fall_tilt_deg: float = 30.0
    stop_after_fall: float = 0.3
    seed: int = 0

    def __post_init__(self) -> None:
        check_finite(self)
        _positive("timestep", self.timestep)
        _positive("friction", self.friction)
        if not self.contact_time_constant >= 2.0 * self.timestep:
            raise ParameterError("contact_time_constant", self.contact_time_constant,
                                 f">= two physics steps ({2.0 * self.timestep:g} s)")
        for name in ("settle_time", "measurement_noise_com", "measurement_noise_velocity",
                     "measurement_noise_cop", "stop_after_fall"):
            _positive(name, getattr(self, name), allow_zero=True)
        if int(self.measurement_delay) != self.measurement_delay or self.measurement_delay < 0:
            raise ParameterError("measurement_delay", self.measurement_delay, "an integer >= 0 (cycles)")
        if not 0.0 < self.fall_tilt_deg < 90.0:
            raise ParameterError("fall_tilt_deg", self.fall_tilt_deg, "in (0, 90) deg")

    def substeps(self, control_period: float) -> int:
        """Physics steps per control cycle.

        Raises:
            ParameterError: Unless the control period is a whole number of physics steps.
        """
        count = round(control_period / self.timestep)
        if count < 1 or abs(count * self.timestep - control_period) > 1e-9:
            raise ParameterError("timestep", self.timestep,
                                 f"a divisor of the control period {control_period:g} s")
        return int(count)


@dataclass(frozen=True)
class ControlParameters:
    r"""How the measured CoM enters the closed loop (:mod:`mpcwalk.sim.loop`).

    Every cycle the generator's law (the QP solved from a state, preview control's
    :math:`u = -K_x x + K_s \sum e + \sum F p^{ref}`) is evaluated on the *observed* state

    .. math::

        \hat x_k = s_k + \mathrm{diag}(g_p, g_v, 0)\, \nu_k, \qquad
        \nu_k = y_k - \hat y_k,

    with :math:`s_k` the generator's own cart-table state (the commanded CoM), :math:`y_k` the
    measured CoM position and velocity, :math:`\hat y_k` the measurement the commands predict
    (:class:`~mpcwalk.sim.observer.TrackingLag`: the command itself when ``tracking_lag`` is 0)
    and :math:`g_p, g_v` the gains below; the jerk it returns advances :math:`s` (Smith's
    predictor, :mod:`mpcwalk.sim.observer`). At gains 1 and no lag model, :math:`\hat x` is the
    measured CoM position and velocity (with the planned acceleration): the generator *replans
    from the measured state*, and, since its model is advanced by its own jerk rather than reset to
    the measurement, a steady offset between command and measurement is not integrated cycle
    after cycle (which made the earlier gain-1 loop diverge within 2 s).

    With ``observer = "kalman"`` (:meth:`estimated`) the innovation is replaced by the offset
    :math:`\hat d` a steady-state Kalman filter estimates past the robot's identified sway mode
    (:class:`~mpcwalk.sim.observer.SwayKalman`, :mod:`mpcwalk.sim.sway`), added to its state.

    The defaults (gains 0; :meth:`measured` and :meth:`estimated` for gains 1) leave the generator
    on its plan and bring the measured CoM where the plan wants it through the model-error
    correction and the drift integral. Raw (:meth:`measured`), replanning from the measured state
    falls on the default 10 ms contact under the 100 N push, with the heavier trunk, on G1 and with
    preview control. From the Kalman estimate (:meth:`estimated`) the QP loop and preview control
    pass the default walk, the heavier trunk and Talos, and the QP loop passes the 100 N push (up
    to 140 N) and G1; preview control falls on G1 and after the 100 N push, the QP loop falls
    at 160 N, which the default loop survives, and in the push study both survive less than the
    default loops (README, "Replanning from the measured state"). So it is not the default.

    Attributes:
        position_feedback: Gain :math:`g_p` on the CoM position innovation, in ``[0, 1]``.
        velocity_feedback: Gain :math:`g_v` on the CoM velocity innovation, in ``[0, 1]``.
        acceleration_feedback: Gain on the CoM acceleration error (ω²(c - p), p the CoP), in ``[0, 1]``.
        com_integral_time: Time constant of the correction that makes the measured CoM reach the
            intended one despite model errors [s] (0: off); it is also removed from the innovation.
        feedforward_filter_time: Time constant of the low-pass filter on the commanded joint
            accelerations of the inverse-dynamics feedforward [s] (0: none).
        com_correction: What the CoM correction removes: ``"model"``, the difference between the
            measured CoM and the planner model's CoM of the measured configuration (the model
            error: a heavier trunk; a push does not change it), or ``"tracking"``, the whole
            difference between the measured and the commanded CoM (also contact compliance and
            the push's own displacement, which it then fights).
        com_drift_time: Time constant of a slow integral of the measured CoM's error to the
            intended one, on top of the correction [s] (0: off).
        com_drift_limit: Each cycle's error enters that integral clipped per axis to this [m]
            (anti-windup, :func:`mpcwalk.sim.observer.drift_step`; None: unclipped, as before).
        replan_every_cycle: Solve the QP every control cycle (else once per MPC period, as designed).
        tracking_lag: Time constant :math:`\tau` of the first-order lag from commanded to measured
            CoM in the Smith predictor [s] (0: the measurement is expected to equal the command).
        innovation_filter_time: Time constant of a low-pass filter on the innovation [s] (0: none).
        innovation_notch_frequency: Centre of a notch filter on the innovation [Hz] (0: none;
            :class:`~mpcwalk.sim.observer.InnovationNotch`). With ``ControlParameters.measured(
            innovation_notch_frequency=1.0, innovation_notch_quality=0.3)`` the QP loop that
            replans from the measured state survives the 100 N acceptance push, the heavier trunk
            and Talos, not G1 (README; preview control at the seed's R still falls).
        innovation_notch_quality: Its quality factor ``Q`` (> 0; the band is ``frequency / Q``).
        jerk_weight: Preview control's jerk weight :math:`R` in the closed loop, its offline
            plan included (None: the seed's 1e-6; the QP's weights are its ``QpParameters``). It
            sets the law's bandwidth: README, "closed loop".
        soft_fallback: When the QP has no solution from the observed state, apply the first jerk
            of the same QP with its inequality rows softened under an exact penalty on their
            largest violation (:func:`mpcwalk.com.qp.soft.soft_cycle_jerks`: the hard solution
            whenever one exists, otherwise the least violation the cost allows); False: hold
            the last jerk.
        step_adjustment: Move the coming landing (and the later supports with it) by the part
            of the capture point's predicted deviation at touchdown that the ankle cannot take
            (:mod:`mpcwalk.sim.stepping`). On by default: on the default 10 ms contact
            (:attr:`SimulationParameters.contact_time_constant`) the default loop falls after
            the 100 N acceptance push with fixed footsteps and survives it with the landings
            moved; hrp2like's nominal walks stay inside the ankle's reach and do not move, while
            G1's sway moves some landings (README, "Step adjustment"). False: the plan's footsteps.
        step_zmp_margin: The ankle's ZMP may move up to the stance sole's edges less this
            margin [m], on both axes, before the step moves (:meth:`step_reach`); None (the
            default): the margin of the sole rule, :meth:`step_margins`.
        step_zmp_margin_max: The sole rule's margin where the sole is large enough [m].
        step_zmp_margin_fraction: The sole rule's margin at most, as a fraction of the sole's
            half size on each axis, in ``[0, 1)``.
        step_lock_time: No move when the coming touchdown is nearer than this [s].
        observer: What the gains multiply: ``"lag"``, the innovation against
            :class:`~mpcwalk.sim.observer.TrackingLag`, or ``"kalman"``, the offset estimated
            by :class:`~mpcwalk.sim.observer.SwayKalman` (the notch and the low-pass above,
            when set, filter either; both are off in :meth:`estimated`) on
            the sway mode identified for the robot and ground (:func:`mpcwalk.sim.loop.identify_sway`,
            one standing simulation of 22 s, cached per process).
        kalman_sway_excitation: Its sway mode's excitation, standard deviation [m].
        kalman_offset_acceleration: Its offset's white acceleration, standard deviation [m/s²].
            It sets the filter's bandwidth (the offset's response to a sinusoidal offset falls
            to 0.89 at 0.2 Hz and 0.25 at 0.7 Hz with the default 3e-4; 0.65 at 0.5 Hz with
            1e-3): the default keeps it below the walk's lateral sway (about 0.65 Hz), where the
            sway in single support, unlike the standing one identified, is not in the model;
            0.5 m/s², tried first, falls on the 100 N push (README).
        kalman_position_noise: Its position measurement noise, standard deviation [m].
        kalman_velocity_noise: Its velocity measurement noise, standard deviation [m/s].
        command_follow: The QP loop's command follows the measured state beyond a band
            (:class:`~mpcwalk.sim.command_follow.CommandFollow`; None: never, the default).
    """

    position_feedback: float = 0.0
    velocity_feedback: float = 0.0
    acceleration_feedback: float = 0.0
    com_integral_time: float = 0.2
    feedforward_filter_time: float = 0.0
    replan_every_cycle: bool = False
    com_correction: str = "model"
    com_drift_time: float = 2.0
    com_drift_limit: float | None = 0.01
    tracking_lag: float = 0.0
    innovation_filter_time: float = 0.0
    innovation_notch_frequency: float = 0.0
    innovation_notch_quality: float = 0.3
    jerk_weight: float | None = None
    soft_fallback: bool = True
    step_adjustment: bool = True
    step_zmp_margin: float | None = None
    step_zmp_margin_max: float = 0.03
    step_zmp_margin_fraction: float = 0.5
    step_lock_time: float = 0.1
    observer: str = "lag"
    kalman_sway_excitation: float = 2e-4
    kalman_offset_acceleration: float = 3e-4
    kalman_position_noise: float = 5e-4
    kalman_velocity_noise: float = 5e-3
    command_follow: CommandFollow | None = None

    def __post_init__(self) -> None:
        check_finite(self)
        for name in ("position_feedback", "velocity_feedback", "acceleration_feedback"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ParameterError(name, getattr(self, name), "in [0, 1]")
        for name in ("com_integral_time", "feedforward_filter_time", "com_drift_time",
                     "tracking_lag", "innovation_filter_time", "step_zmp_margin_max", "step_lock_time",
                     "innovation_notch_frequency"):
            _positive(name, getattr(self, name), allow_zero=True)
        if self.step_zmp_margin is not None:
            _positive("step_zmp_margin", self.step_zmp_margin, allow_zero=True)
        if not 0.0 <= self.step_zmp_margin_fraction < 1.0:
            raise ParameterError("step_zmp_margin_fraction", self.step_zmp_margin_fraction,
                                 "in [0, 1) (of the sole's half size)")
        if self.jerk_weight is not None and not (math.isfinite(self.jerk_weight) and self.jerk_weight > 0.0):
            raise ParameterError("jerk_weight", self.jerk_weight, "a finite number > 0, or None")
        if self.com_drift_limit is not None and not self.com_drift_limit > 0.0:
            raise ParameterError("com_drift_limit", self.com_drift_limit, "a finite number > 0 [m], or None")
        if not self.innovation_notch_quality > 0.0:
            raise ParameterError("innovation_notch_quality", self.innovation_notch_quality,
                                 "a finite number > 0")
        if self.observer not in ("lag", "kalman"):
            raise ParameterError("observer", self.observer, "lag or kalman")
        for name in ("kalman_sway_excitation", "kalman_offset_acceleration"):
            _positive(name, getattr(self, name), allow_zero=True)
        for name in ("kalman_position_noise", "kalman_velocity_noise"):
            _positive(name, getattr(self, name))
        if self.com_correction not in ("model", "tracking"):
            raise ParameterError("com_correction", self.com_correction, "model or tracking")

    def step_margins(self, params: WalkingParameters) -> tuple[float, float]:
        r"""ZMP margins ``(along, across)`` the stance sole [m] kept from the ankle by step adjustment.

        The margin stands for the CoP tracking error of the servos and the contact (the measured
        CoP wanders 10-14 mm rms around the planned ZMP on hrp2like, README), the sole rolling at
        its edge: a length, 3 cm (:attr:`step_zmp_margin_max`) on hrp2like's and Talos's soles
        (half sizes 11.5 x 7 and 10.5 x 6.5 cm). On a sole not much wider than twice that, margin
        and reach share the half size: on G1's (half width 2.5 cm) 3 cm leaves no lateral reach,
        every lateral deviation of the capture point moves a landing and preview control falls;
        0 lets the QP loop fall (README, "Step adjustment"). The sole rule
        :math:`m_i = \min(m_{max}, f h_i)`, :math:`r_i = h_i - m_i` (:math:`h_i` the half size,
        :math:`f` :attr:`step_zmp_margin_fraction`, 0.5: the margin takes no more than the reach
        keeps) leaves hrp2like and Talos at 3 cm and gives G1 3 cm along, 1.25 cm across. An
        explicit :attr:`step_zmp_margin` overrides it on both axes.

        Raises:
            ParameterError: If an explicit margin is at least the sole's half size on an axis
                (no reach there: every deviation would move the landing).
        """
        halves = (params.foot_length / 2, params.foot_width / 2)
        if self.step_zmp_margin is None:
            return tuple(min(self.step_zmp_margin_max, self.step_zmp_margin_fraction * half)
                         for half in halves)
        smallest = min(halves)
        if not self.step_zmp_margin < smallest:
            raise ParameterError("step_zmp_margin", self.step_zmp_margin,
                                 f"< {smallest:g} m, the half size of the {params.foot_length:g} x "
                                 f"{params.foot_width:g} m sole (a margin of the half size or more "
                                 "leaves the ankle no reach: every deviation moves the landing)")
        return (self.step_zmp_margin, self.step_zmp_margin)

    def step_reach(self, params: WalkingParameters) -> tuple[float, float]:
        """Half sizes [m] of the ZMP offsets the ankle takes before a step moves: sole less margins."""
        along, across = self.step_margins(params)
        return (params.foot_length / 2 - along, params.foot_width / 2 - across)

    @classmethod
    def measured(cls, **changes: float) -> ControlParameters:
        """The loop that replans from the measured state: gains 1, no correction nor drift integral."""
        values = {"position_feedback": 1.0, "velocity_feedback": 1.0, "com_integral_time": 0.0,
                  "com_drift_time": 0.0}
        values.update(changes)
        return cls(**values)

    @classmethod
    def replanning_from(cls, source: str, **changes: float) -> ControlParameters:
        """The loop that replans from ``source``, with ``changes`` (``mpcwalk sim --replan-from``).

        ``"plan"``: the defaults; ``"measured"``: :meth:`measured`; ``"estimated"``: :meth:`estimated`.

        Raises:
            ParameterError: For another source.
        """
        makers = {"plan": cls, "measured": cls.measured, "estimated": cls.estimated}
        if source not in makers:
            raise ParameterError("replan_from", source, "plan, measured or estimated")
        return makers[source](**changes)

    @classmethod
    def estimated(cls, **changes: float) -> ControlParameters:
        """The loop that replans from the Kalman estimate (:class:`~mpcwalk.sim.observer.SwayKalman`).

        Gains 1 on the filter's offset, no correction nor drift integral (:meth:`measured`).
        """
        return cls.measured(**{"observer": "kalman", **changes})
