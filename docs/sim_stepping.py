"""The README's step-adjustment table: python docs/sim_stepping.py (a few minutes).

Every acceptance case of the closed loop in four loops on the default ground (20 ms contact): the
default loop and the one that replans from the measured state
(:meth:`mpcwalk.sim.params.ControlParameters.measured`), each without and with step adjustment
(:mod:`mpcwalk.sim.stepping`). A cell is the final CoM error to the offline plan, or the fall time,
and the number of footstep moves when there were any.
"""

from __future__ import annotations

import sys

from sim_cases import acceptance_setting

from mpcwalk.sim import robot_walking_parameters, simulate, standing_plan
from mpcwalk.sim.params import ControlParameters, SimulationParameters


def cell(result) -> str:
    s = result.summary
    text = f"falls at {s['fall_time']:.2f} s" if not s["upright"] else f"{s['com_error_final'] * 1e3:.1f} mm"
    moves = len(s.get("step_adjustments") or ())
    return f"{text}, {moves} moves" if moves else text


def main() -> None:
    middle, push, straight, heavy = acceptance_setting()
    cases = {
        "default walk, QP": dict(generator="qp"),
        "default walk, preview": dict(generator="preview"),
        "straight walk, trunk +10 % and CoM +2 cm, QP": dict(plan=straight, disturbances=heavy),
        "lateral push 100 N 0.1 s mid single support, QP": dict(disturbances=push),
        "same push, preview": dict(generator="preview", disturbances=push),
        "Talos default walk, QP": dict(robot="talos"),
        "G1 default walk, QP": dict(robot="g1"),
    }
    for robot in ("hrp2like", "talos", "g1"):
        params = robot_walking_parameters(None, robot)
        cases[f"{robot} standing 5 s, QP"] = dict(plan=standing_plan(params), params=params, robot=robot,
                                                  sim=SimulationParameters(settle_time=1.5))
    wanted = sys.argv[1:]
    print("| case | default loop | default loop, step adjustment | replanning from the measured state "
          "| measured, step adjustment |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, kwargs in cases.items():
        if wanted and not any(w in name for w in wanted):
            continue
        cells = []
        for control in (ControlParameters(), ControlParameters(step_adjustment=True),
                        ControlParameters.measured(), ControlParameters.measured(step_adjustment=True)):
            cells.append(cell(simulate(control=control, **kwargs)))
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
