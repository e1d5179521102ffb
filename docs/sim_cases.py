"""The closed-loop acceptance disturbances and a table cell of a run, shared by the docs/sim_*.py scripts."""

from __future__ import annotations

from mpcwalk.com.pipeline import plan_from_steps, straight_steps
from mpcwalk.sim import Disturbances, Push, robot_walking_parameters, simulation_reference


def acceptance_setting():
    """``(middle, push, straight, heavy)`` on hrp2like.

    ``middle``: the middle of the default walk's second single support [s]; ``push``: 100 N
    towards +y for 0.1 s from then; ``straight``: the seed's straight walk; ``heavy``: the trunk
    10 % heavier with its CoM 2 cm forward (the planner does not know).
    """
    params = robot_walking_parameters(None, "hrp2like")
    reference = simulation_reference(None, None)
    single = [p for p in reference.schedule.phases if p.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * params.sampling_period
    push = Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),))
    straight = plan_from_steps(straight_steps(feet_spacing=params.feet_spacing), params)
    heavy = Disturbances(trunk_mass_scale=1.1, trunk_com_offset=(0.02, 0.0, 0.0))
    return middle, push, straight, heavy


def summary_cell(result) -> str:
    """A README table cell of a simulation: where it fell, or its final CoM error (and to the moved plan)."""
    s = result.summary
    if not s["upright"]:
        return f"falls at {s['fall_time']:.2f} s"
    moves = len(s.get("step_adjustments") or ())
    moved = f" ({s['com_error_final_moved'] * 1e3:.1f} mm to the moved plan, {moves} moves)" if moves else ""
    return f"{s['com_error_final'] * 1e3:.1f} mm{moved}"
