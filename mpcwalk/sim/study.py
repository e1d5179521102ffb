"""The push-recovery study: the largest push survived, beside the capture-point limit.

For every generator, push direction and push time (:mod:`mpcwalk.sim.push_setting`) the study
finds, by bisection (:mod:`mpcwalk.sim.bisection`), the largest push force held for a fixed
duration (0.1 s by default, the issue's test push) that the robot survives; the impulse is that
force times the duration. Fixing the duration and bisecting the force keeps every trial's push
equally long, so the trials differ in one number only.

Each case is one task, a :class:`PushTask` of plain values that a Dask worker can run alone
(:func:`run_push_task`): it re-plans the walk, computes the capture-point limits of
:class:`~mpcwalk.sim.push_setting.PushSetting` and bisects. :func:`run_study` maps the tasks
serially or on a cluster (:mod:`mpcwalk.sim.sweep`) and returns one table row per task.

Models, that is, what a trial runs:

- ``mujoco``: the robot walking in MuJoCo (:func:`mpcwalk.sim.loop.simulate`), pushed at the
  trunk, with the generators ``open-loop`` (the whole-body plan of preview control replayed),
  ``preview`` and ``qp`` (the default closed loop, which moves its footsteps by the measured
  capture point, :mod:`mpcwalk.sim.stepping`), and, when named, ``qp-fixed`` and
  ``preview-fixed`` (the same loop on the plan's footsteps, the default before step adjustment
  was), ``qp-measured`` and ``preview-measured`` (the closed loop replanning from the measured
  state, with step adjustment), ``qp-measured-fixed`` and ``preview-measured-fixed``, and
  ``qp-estimated`` and ``preview-estimated`` (replanning from the Kalman estimate past the sway
  mode, :class:`~mpcwalk.sim.observer.SwayKalman`). A ``-stepping`` suffix
  (``qp-stepping``, ``preview-stepping``, ``qp-measured-stepping``) names step adjustment
  explicitly: the same loops as without it, kept so that earlier commands still run. A trial
  is survived when the run ends upright; a closed-loop QP that has no solution after the push
  (:class:`~mpcwalk.errors.NoSolutionFound`) counts as a fall, and the table says how many
  trials ended that way.
- ``lipm``: the fixed-stance linear inverted pendulum of :mod:`mpcwalk.sim.lipm_push`, started
  from the planned CoM state, with its one controller ``fixed-stance``. Its threshold is known in
  closed form, which tests the study itself.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from ..errors import ParameterError
from ..params import WalkingParameters
from .bisection import largest_survived, scan_grid, scan_survival
from .capture import finite_push_factor
from .lipm_push import FixedStanceLipm
from .push_setting import DIRECTIONS, PHASES, PushSetting, planned_walk, push_setting, study_steps
from .sweep import run_sweep

#: The controllers each model can run.
MODEL_GENERATORS = {"mujoco": ("open-loop", "preview", "qp"), "lipm": ("fixed-stance",)}

#: Controllers a study runs when named (``--generators``) but not by default: the closed loops that
#: replan from the measured state (``-measured``, :meth:`~mpcwalk.sim.params.ControlParameters.measured`)
#: or from its Kalman estimate (``-estimated``, :meth:`~mpcwalk.sim.params.ControlParameters.estimated`),
#: those that keep the plan's footsteps (``-fixed``, step adjustment off), and the explicit names of
#: the loops that move them by the measured capture point (``-stepping``, :mod:`mpcwalk.sim.stepping`;
#: the default, so ``qp-stepping`` is ``qp``), and ``qp-follow``, whose command follows the measured
#: state beyond a band (:class:`~mpcwalk.sim.command_follow.CommandFollow`).
EXTRA_GENERATORS = {"mujoco": ("qp-fixed", "preview-fixed", "qp-measured", "preview-measured",
                               "qp-measured-fixed", "preview-measured-fixed", "qp-stepping",
                               "preview-stepping", "qp-measured-stepping", "qp-estimated",
                               "preview-estimated", "qp-follow"), "lipm": ()}


def generator_control(name: str) -> tuple[str, Any]:
    """The CoM generator and the closed loop's settings of a ``mujoco`` study controller.

    ``name`` is ``open-loop``, ``qp``, ``qp-fixed``, ``qp-measured-stepping``, ...; the second value
    is a :class:`~mpcwalk.sim.params.ControlParameters`.

    The suffixes: ``measured`` replans from the measured state, ``estimated`` from its Kalman
    estimate past the sway mode (:class:`~mpcwalk.sim.observer.SwayKalman`); ``fixed`` turns step adjustment
    off, ``stepping`` names it on (the default); ``follow`` makes the QP's command follow the
    measured state beyond a band (:class:`~mpcwalk.sim.command_follow.CommandFollow`).
    """
    from .params import ControlParameters

    if name == "open-loop":
        return "preview", ControlParameters()
    generator, *options = name.split("-")
    stepping = {"step_adjustment": False} if "fixed" in options else \
        {"step_adjustment": True} if "stepping" in options else {}
    source = "measured" if "measured" in options else "estimated" if "estimated" in options else "plan"
    if "follow" in options:  # the QP's command follows the measured state (command_follow.py)
        from .command_follow import CommandFollow

        stepping["command_follow"] = CommandFollow()
    control = ControlParameters.replanning_from(source, **stepping)
    return generator, control


@dataclass(frozen=True)
class StudyConfig:
    """What the push study sweeps and how finely.

    Attributes:
        model: What a trial runs, a key of :data:`MODEL_GENERATORS`.
        robot: Robot name (its mass, unless ``mass`` is given).
        generators: Controllers compared; empty means all of the model's.
        directions: Push directions (:data:`~mpcwalk.sim.push_setting.DIRECTIONS`).
        phases: Push times (:data:`~mpcwalk.sim.push_setting.PHASES`).
        steps: The walk, stepseq triples ``"dx dy dtheta_deg ..."``; None: the straight walk of
            :func:`~mpcwalk.sim.push_setting.study_steps` for the robot's feet spacing.
        support_index: The pushed single support (0-based).
        push_duration: How long each push is held [s]; the force is bisected.
        force_tolerance: Width of the final force bracket [N].
        first_force_factor: The first force probed is this times the capture-point limit (the
            larger of its two readings) divided by the duration.
        max_expansions: Doublings of the first force while it is survived.
        mass: Mass [kg] of the pushed robot; None reads it from the robot model.
        scan_step: After the bisection, also test every multiple of this force [N] from
            ``(1 - scan_span)`` times the largest force survived to ``(1 + scan_span)`` times the
            smallest that failed (:func:`~mpcwalk.sim.bisection.scan_survival`: survival need not
            be monotone); 0: no scan.
        scan_span: The scan's range around the bracket, as a fraction of it.
    """

    model: str = "mujoco"
    robot: str = "hrp2like"
    generators: tuple[str, ...] = ()
    directions: tuple[str, ...] = DIRECTIONS
    phases: tuple[str, ...] = PHASES
    steps: str | None = None
    support_index: int = 2
    push_duration: float = 0.1
    force_tolerance: float = 10.0
    first_force_factor: float = 1.5
    max_expansions: int = 2
    mass: float | None = None
    scan_step: float = 0.0
    scan_span: float = 0.3

    def __post_init__(self) -> None:
        if self.model not in MODEL_GENERATORS:
            raise ParameterError("model", self.model, f"one of {', '.join(MODEL_GENERATORS)}")
        allowed = MODEL_GENERATORS[self.model] + EXTRA_GENERATORS[self.model]
        for name, values, choices in (("generators", self.generators, allowed),
                                      ("directions", self.directions, DIRECTIONS),
                                      ("phases", self.phases, PHASES)):
            if name != "generators" and not values:
                raise ParameterError(name, values, f"at least one of {', '.join(choices)}")
            wrong = [value for value in values if value not in choices]
            if wrong:
                raise ParameterError(name, wrong, f"values among {', '.join(choices)}")
        for name in ("push_duration", "force_tolerance", "first_force_factor"):
            if not getattr(self, name) > 0.0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        if not (math.isfinite(self.scan_step) and self.scan_step >= 0.0):
            raise ParameterError("scan_step", self.scan_step, "must be finite and >= 0 [N] (0: no scan)")
        if not 0.0 <= self.scan_span < 1.0:
            raise ParameterError("scan_span", self.scan_span, "in [0, 1)")
        if self.mass is not None and not self.mass > 0.0:
            raise ParameterError("mass", self.mass, "must be > 0 (or None: the robot's mass)")

    @property
    def compared_generators(self) -> tuple[str, ...]:
        """The generators swept (all of the model's when none are named)."""
        return self.generators or MODEL_GENERATORS[self.model]


@dataclass(frozen=True)
class PushTask:
    """One cell of the study: a generator, a direction and a push time, with the study's settings.

    Attributes:
        index: Position of the task in the study (the row order of the table).
        config: The study settings.
        generator: The controller under test.
        direction: The push direction name.
        phase: The push time name.
    """

    index: int
    config: StudyConfig
    generator: str
    direction: str
    phase: str


def study_tasks(config: StudyConfig) -> list[PushTask]:
    """Every ``generator x direction x phase`` task of a study, in table order."""
    cells = [(g, d, p) for g in config.compared_generators for d in config.directions for p in config.phases]
    return [PushTask(index, config, *cell) for index, cell in enumerate(cells)]


def study_walk(config: StudyConfig) -> tuple[WalkingParameters, str]:
    """The walking parameters and the footsteps (``dx dy dtheta_deg`` text) a study walks."""
    params = walking_parameters(config.robot)
    return params, config.steps if config.steps is not None else study_steps(params.feet_spacing)


def walking_parameters(robot: str) -> WalkingParameters:
    """The walking parameters of the study walk: the seed's timing, the robot's CoM height and feet.

    They are those the simulator walks (:func:`mpcwalk.sim.setup.robot_walking_parameters`).
    """
    from .setup import robot_walking_parameters

    return robot_walking_parameters(WalkingParameters(), robot)


@lru_cache(maxsize=8)
def robot_mass(robot: str) -> float:
    """Total mass of a robot's model [kg] (pinocchio)."""
    from ..body.robots import load_model, robot_description
    from ..optional import pinocchio

    return float(pinocchio().computeTotalMass(load_model(robot_description(robot))))


def lipm_survives(setting: PushSetting, mass: float, force: float, duration: float) -> bool:
    """One trial of the ``lipm`` model: the fixed-stance pendulum from the planned CoM state."""
    model = FixedStanceLipm(mass, setting.omega, setting.polygon, setting.com_position, setting.com_velocity)
    return model.simulate(force * setting.direction, duration).survived


def mujoco_survives(task: PushTask, params: WalkingParameters, steps: str, setting: PushSetting,
                    force: float, duration: float) -> tuple[bool, bool]:
    """One trial of the ``mujoco`` model: the pushed walk in the simulator.

    Returns:
        ``(survived, qp_failed)``: whether the run ended upright, and whether it ended because the
        closed-loop QP had no solution (counted as a fall).
    """
    from ..com.pipeline import plan_from_steps
    from ..errors import NoSolutionFound
    from .loop import simulate
    from .params import Disturbances, Push

    pushes = (Push(setting.time, force * setting.direction[0], force * setting.direction[1], duration),) \
        if force > 0.0 else ()
    open_loop = task.generator == "open-loop"
    generator, control = generator_control(task.generator)
    try:
        result = simulate(plan_from_steps(steps, params), params, robot=task.config.robot,
                          generator=generator, open_loop=open_loop,
                          disturbances=Disturbances(pushes), control=control)
    except NoSolutionFound:
        return False, True
    return bool(result.summary["upright"]), False


def stepping_limits(robot: str, reference: Any, setting: PushSetting, mass: float) -> dict[str, float]:
    """The N-step capturability limits of the case [N s], 1 and 2 steps on the walk's timing.

    ``capturability_limit_next_step`` lands exactly the next foot at its planned time (the bound
    of a loop that keeps the plan's step times), ``capturability_limit_1`` and ``_2`` at most
    one and two (stopping on the support under way allowed).

    :func:`~mpcwalk.sim.capturability.walk_capturability_limit` with the robot's kinematic step
    region, from the planned capture point: the largest instantaneous push any LIPM controller
    catches with the ZMP in the supports and at most that many steps landed at the planned
    times (stopping earlier allowed).
    """
    from ..body.kinematic_region import robot_kinematic_region
    from .capturability import walk_capturability_limit

    region = robot_kinematic_region(robot)
    dcm = setting.com_position + setting.com_velocity / setting.omega

    def limit(steps: int, stop_early: bool = True) -> float:
        return walk_capturability_limit(reference, setting.sample, mass, setting.omega, dcm,
                                        setting.direction, region, steps, stop_early)

    return {"capturability_limit_next_step": limit(1, False), "capturability_limit_1": limit(1),
            "capturability_limit_2": limit(2)}


def run_push_task(task: PushTask) -> dict[str, Any]:
    """Bisect the largest force survived in one case; one row of the study table.

    The row holds the case, the planned CoM state, the capture-point limits (from the CoM, the
    issue's figure, and from the capture point), the factor by which a push held for the study's
    duration may exceed them (:func:`~mpcwalk.sim.capture.finite_push_factor`), the force
    bracket, the impulse survived and its fractions of both limits and of the 2-step
    capturability limit (:func:`stepping_limits`), the number of the bisection's trials, the
    number of simulations (the bisection's and the scan's) that ended with a QP without solution,
    and the task's wall time.
    """
    started = time.perf_counter()
    config = task.config
    params, steps = study_walk(config)
    reference, planned = planned_walk(steps, params)
    setting = push_setting(reference, planned, task.phase, task.direction, config.support_index)
    mass = config.mass if config.mass is not None else robot_mass(config.robot)
    limits = setting.limits(mass)
    limits.update(stepping_limits(config.robot, reference, setting, mass))
    duration = config.push_duration
    scale = max(limits["capture_point_limit"], limits["capture_point_limit_dcm"], 1.0)
    first = config.first_force_factor * scale / duration
    qp_failures = 0

    def survives(force: float) -> bool:
        nonlocal qp_failures
        if config.model == "lipm":
            return lipm_survives(setting, mass, force, duration)
        survived, qp_failed = mujoco_survives(task, params, steps, setting, force, duration)
        qp_failures += qp_failed
        return survived
    result = largest_survived(survives, first, config.force_tolerance, config.max_expansions)
    impulse = None if result.largest_survived is None else result.largest_survived * duration
    scan = scan_columns(survives, result, config) if config.scan_step > 0.0 else {}

    def fraction(limit: float) -> float:
        return float("nan") if impulse is None or limit <= 0.0 else impulse / limit

    return {
        "robot": config.robot, "model": config.model, "generator": task.generator,
        "direction": task.direction, "phase": task.phase, "stance": setting.stance,
        "push_time": setting.time, "push_duration": duration, "mass": mass, "omega": setting.omega,
        "com_x": float(setting.com_position[0]), "com_y": float(setting.com_position[1]),
        "com_vx": float(setting.com_velocity[0]), "com_vy": float(setting.com_velocity[1]),
        **limits, "finite_push_factor": finite_push_factor(setting.omega, duration),
        "force_survived": result.largest_survived, "force_failed": result.smallest_failed,
        "impulse_survived": impulse,
        "fraction_of_limit": fraction(limits["capture_point_limit"]),
        "fraction_of_limit_dcm": fraction(limits["capture_point_limit_dcm"]),
        "fraction_of_capturability_2": fraction(limits["capturability_limit_2"]),
        "trials": result.evaluations, "qp_failures": qp_failures, **scan,
        "task_seconds": time.perf_counter() - started,
    }


def scan_columns(survives: Any, bracket: Any, config: StudyConfig) -> dict[str, Any]:
    """The scan's columns of a row: survival on a force grid around the bisection's bracket.

    ``scan_impulse_every_survived``: the impulse up to which every push of the grid was survived
    (None when its first one fell); ``scan_impulse_last_survived``: the largest survived;
    ``scan_flips``: how often the outcome changes along the grid (1: monotone there);
    ``scan_outcomes``: the outcomes (``1`` survived, ``0`` fell) from ``scan_force_low`` up by
    ``scan_step``; ``scan_trials``: the simulations run.
    """
    low = (bracket.largest_survived or 0.0) * (1.0 - config.scan_span)
    high = (bracket.smallest_failed or bracket.largest_survived or 0.0) * (1.0 + config.scan_span)
    scan = scan_survival(survives, scan_grid(low, high, config.scan_step))
    duration = config.push_duration

    def impulse(force: float | None) -> float | None:
        return None if force is None else force * duration

    return {"scan_step": config.scan_step, "scan_force_low": scan.magnitudes[0],
            "scan_impulse_every_survived": impulse(scan.every_survived),
            "scan_impulse_last_survived": impulse(scan.last_survived), "scan_flips": scan.flips,
            "scan_outcomes": scan.outcomes, "scan_trials": len(scan.magnitudes)}


def run_study(config: StudyConfig, client: Any | None = None, progress: bool = True):
    """Run every task of a study and return the table (a :class:`pandas.DataFrame`, one row a task).

    Args:
        config: The study.
        client: A :class:`distributed.Client` (:func:`mpcwalk.sim.sweep.study_client`), or None to
            run the tasks one after the other in this process.
        progress: Show a progress bar advanced as tasks finish.
    """
    from ..optional import import_optional

    pandas = import_optional("pandas", "pandas", "study")
    # Fail here, before any task is sent, on a walk without the pushed support.
    params, steps = study_walk(config)
    reference, planned = planned_walk(steps, params)
    push_setting(reference, planned, config.phases[0], config.directions[0], config.support_index)
    rows = run_sweep(run_push_task, study_tasks(config), client, progress, description="push study")
    return pandas.DataFrame.from_records(rows)

