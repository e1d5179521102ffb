"""The README's table of replanning from the Kalman estimate: python docs/sim_estimator.py (about 4 min).

The loop replans from the offset that :class:`mpcwalk.sim.observer.SwayKalman` estimates past the
identified sway mode (``ControlParameters.estimated()``, gains 1), beside the default loop (gains 0,
model-error correction and drift integral), both with step adjustment on the default 10 ms contact;
hrp2like unless said. It prints the identified sway models first.
"""

from __future__ import annotations

from sim_cases import acceptance_setting, summary_cell

from mpcwalk.sim import Disturbances, Push, SimulationParameters, simulate
from mpcwalk.sim.loop import identify_sway
from mpcwalk.sim.params import ControlParameters


def main() -> None:
    sim = SimulationParameters()
    for robot in ("hrp2like", "talos", "g1"):
        models = identify_sway(robot, sim.timestep, sim.friction, sim.contact_time_constant)
        for axis, m in zip("xy", models):
            pairs = ((m.pole_frequency, m.pole_damping, m.zero_frequency, m.zero_damping), *m.sections)
            print(robot, axis, "; ".join(f"poles {fp:.2f} Hz zeta {zp:.3f}, zeros {fz:.2f} Hz zeta {zz:.3f}"
                                          for fp, zp, fz, zz in pairs), f"; lag {m.lag * 1e3:.1f} ms")
    middle, push, straight, heavy = acceptance_setting()

    def pushed(force: float) -> Disturbances:
        return Disturbances(pushes=(Push(middle, 0.0, force, 0.1),))

    cases = [("default walk, QP", {}), ("default walk, preview", {"generator": "preview"}),
             ("straight walk, trunk +10 % and CoM +2 cm, QP", {"plan": straight, "disturbances": heavy}),
             ("same, preview", {"plan": straight, "disturbances": heavy, "generator": "preview"}),
             ("lateral push 100 N 0.1 s mid single support, QP", {"disturbances": push}),
             ("same push, preview", {"disturbances": push, "generator": "preview"}),
             ("same push, 120 N, QP", {"disturbances": pushed(120.0)}),
             ("same push, 140 N, QP", {"disturbances": pushed(140.0)}),
             ("same push, 160 N, QP", {"disturbances": pushed(160.0)}),
             ("Talos default walk, QP", {"robot": "talos"}),
             ("Talos default walk, preview", {"robot": "talos", "generator": "preview"}),
             ("G1 default walk, QP", {"robot": "g1"}),
             ("G1 default walk, preview", {"robot": "g1", "generator": "preview"})]
    print("| case | from the Kalman estimate | default loop |")
    print("| --- | ---: | ---: |")
    for name, kwargs in cases:
        estimated = simulate(control=ControlParameters.estimated(), **kwargs)
        default = simulate(control=ControlParameters(), **kwargs)
        print(f"| {name} | {summary_cell(estimated)} | {summary_cell(default)} |", flush=True)


if __name__ == "__main__":
    main()
