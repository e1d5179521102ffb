"""The README's replanning table: python docs/sim_replanning.py (a few minutes).

Every case twice: the default loop (the generator on its own plan, the measured CoM entering through
the model-error correction and the drift integral) and the loop that replans from the measured state
(:meth:`mpcwalk.sim.params.ControlParameters.measured`: gains 1 on the innovation), both with step
adjustment (the default), on the default ground (contact time constant 10 ms), on MuJoCo's default
20 ms (softer) and on 5 ms (stiffer).
"""

from __future__ import annotations

from sim_cases import acceptance_setting, summary_cell

from mpcwalk.sim import SimulationParameters, simulate
from mpcwalk.sim.params import ControlParameters


def main() -> None:
    middle, push, straight, heavy = acceptance_setting()
    cases = {
        "default walk, QP": dict(generator="qp"),
        "default walk, preview": dict(generator="preview"),
        "default walk, preview, R = 1e-4": dict(generator="preview", jerk_weight=1e-4),
        "straight walk, trunk +10 % and CoM +2 cm, QP": dict(plan=straight, disturbances=heavy),
        "lateral push 100 N 0.1 s mid single support, QP": dict(disturbances=push),
        "same push, preview": dict(generator="preview", disturbances=push),
        "same push, open loop": dict(disturbances=push, open_loop=True),
        "Talos default walk, QP": dict(robot="talos"),
        "G1 default walk, QP": dict(robot="g1"),
    }
    print("| case | default loop, 10 ms | replanning from the measured state, 10 ms "
          "| default loop, 20 ms | measured, 20 ms | default loop, 5 ms | measured, 5 ms |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, kwargs in cases.items():
        kwargs = dict(kwargs)
        jerk_weight = kwargs.pop("jerk_weight", None)
        cells = []
        for contact in (0.01, 0.02, 0.005):
            for control in (ControlParameters(jerk_weight=jerk_weight),
                            ControlParameters.measured(jerk_weight=jerk_weight)):
                if kwargs.get("open_loop") and control.position_feedback:
                    cells.append("-")
                    continue
                result = simulate(control=control, sim=SimulationParameters(contact_time_constant=contact),
                                  **kwargs)
                cells.append(summary_cell(result))
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
