"""The README's step-adjustment table: python docs/sim_stepping.py (a few minutes).

``python docs/sim_stepping.py figure`` writes docs/sim_stepping.png instead: the study walk pushed
forward by 130 N for 0.1 s in the middle of its second single support, which the default QP loop
falls on with fixed footsteps and survives with step adjustment (tests/test_stepping.py).

Every acceptance case of the closed loop in four loops on the default ground (10 ms contact): the
default loop and the one that replans from the measured state
(:meth:`mpcwalk.sim.params.ControlParameters.measured`), each with step adjustment (the default,
:mod:`mpcwalk.sim.stepping`) and with the plan's footsteps. A cell is the final CoM error to the
offline plan (and to the moved plan's end when footsteps moved), or the fall time, and the number
of footstep moves when there were any.
"""

from __future__ import annotations

import sys
from pathlib import Path

from sim_cases import acceptance_setting

from mpcwalk.sim import robot_walking_parameters, simulate, standing_plan
from mpcwalk.sim.params import ControlParameters, SimulationParameters


def cell(result) -> str:
    s = result.summary
    text = f"falls at {s['fall_time']:.2f} s" if not s["upright"] else f"{s['com_error_final'] * 1e3:.1f} mm"
    moves = len(s.get("step_adjustments") or ())
    if moves and s["upright"]:
        text += f" ({s['com_error_final_moved'] * 1e3:.1f} mm to the moved plan)"
    return f"{text}, {moves} move{'s' if moves > 1 else ''}" if moves else text


def figure() -> None:
    from mpcwalk.com.pipeline import plan_from_steps
    from mpcwalk.sim import Disturbances, Push
    from mpcwalk.sim.figure import plot_simulation
    from mpcwalk.sim.push_setting import study_steps
    from mpcwalk.steps.reference import zmp_reference

    params = robot_walking_parameters(None, "hrp2like")
    plan = plan_from_steps(study_steps(params.feet_spacing), params)
    single = [p for p in zmp_reference(plan, params).schedule.phases if p.kind.value == "single"][1]
    push = Push((single.start_sample + single.sample_count // 2) * params.sampling_period, 130.0, 0.0, 0.1)
    for control in (ControlParameters(step_adjustment=False), ControlParameters()):
        result = simulate(plan, params, control=control, disturbances=Disturbances(pushes=(push,)),
                          fit_to_robot=False)
        print(control.step_adjustment, cell(result), flush=True)
    plot_simulation(result, Path(__file__).resolve().parent / "sim_stepping.png")


def main() -> None:
    if sys.argv[1:] == ["figure"]:
        figure()
        return
    middle, push, straight, heavy = acceptance_setting()
    cases = {
        "default walk, QP": dict(generator="qp"),
        "default walk, preview": dict(generator="preview"),
        "straight walk, trunk +10 % and CoM +2 cm, QP": dict(plan=straight, disturbances=heavy),
        "lateral push 100 N 0.1 s mid single support, QP": dict(disturbances=push),
        "same push, preview": dict(generator="preview", disturbances=push),
        "Talos default walk, QP": dict(robot="talos"),
        "G1 default walk, QP": dict(robot="g1"),
        "G1 default walk, preview": dict(robot="g1", generator="preview"),
    }
    for robot in ("hrp2like", "talos", "g1"):
        params = robot_walking_parameters(None, robot)
        cases[f"{robot} standing 5 s, QP"] = dict(plan=standing_plan(params), params=params, robot=robot,
                                                  sim=SimulationParameters(settle_time=1.5))
    wanted = sys.argv[1:]
    print("| case | default loop (step adjustment) | default loop, fixed footsteps "
          "| replanning from the measured state (step adjustment) | measured, fixed footsteps |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, kwargs in cases.items():
        if wanted and not any(w in name for w in wanted):
            continue
        cells = []
        for control in (ControlParameters(), ControlParameters(step_adjustment=False),
                        ControlParameters.measured(), ControlParameters.measured(step_adjustment=False)):
            cells.append(cell(simulate(control=control, **kwargs)))
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
