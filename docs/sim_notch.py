"""The README's table of replanning from the measured state with the innovation notch:
python docs/sim_notch.py (about a minute).

The loop replans from the measured state (``ControlParameters.measured()``, gains 1) with and
without a notch filter on the innovation (1 Hz, Q 0.3: :class:`mpcwalk.sim.observer.InnovationNotch`),
on the default 10 ms contact with step adjustment (the default); hrp2like unless said.
"""

from __future__ import annotations

from sim_cases import acceptance_setting, summary_cell

from mpcwalk.sim import Disturbances, Push, simulate
from mpcwalk.sim.params import ControlParameters

NOTCH = {"innovation_notch_frequency": 1.0, "innovation_notch_quality": 0.3}


def main() -> None:
    middle, push, straight, heavy = acceptance_setting()
    cases = [
        ("default walk, QP", {}),
        ("default walk, preview", {"generator": "preview"}),
        ("default walk, preview, R = 1e-4", {"generator": "preview", "jerk_weight": 1e-4}),
        ("straight walk, trunk +10 % and CoM +2 cm, QP", {"plan": straight, "disturbances": heavy}),
        ("lateral push 100 N 0.1 s mid single support, QP", {"disturbances": push}),
        ("same push, 120 N", {"disturbances": Disturbances(pushes=(Push(middle, 0.0, 120.0, 0.1),))}),
        ("same push, 140 N", {"disturbances": Disturbances(pushes=(Push(middle, 0.0, 140.0, 0.1),))}),
        ("Talos default walk, QP", {"robot": "talos"}),
        ("G1 default walk, QP", {"robot": "g1"}),
    ]
    print("| case | measured, notch | measured, no notch |")
    print("| --- | ---: | ---: |")
    for name, kwargs in cases:
        kwargs = dict(kwargs)
        extra = {"jerk_weight": kwargs.pop("jerk_weight")} if "jerk_weight" in kwargs else {}
        notched = simulate(control=ControlParameters.measured(**NOTCH, **extra), **kwargs)
        raw = simulate(control=ControlParameters.measured(**extra), **kwargs)
        print(f"| {name} | {summary_cell(notched)} | {summary_cell(raw)} |", flush=True)


if __name__ == "__main__":
    main()
