"""The README's simulation table and figure: python docs/sim_figures.py (a few minutes)."""

from __future__ import annotations

from pathlib import Path

from mpcwalk.com.pipeline import plan_from_steps, straight_steps
from mpcwalk.sim import Disturbances, Push, robot_walking_parameters, simulate, simulation_reference
from mpcwalk.sim.figure import plot_simulation

HERE = Path(__file__).resolve().parent


def row(name, result):
    s = result.summary
    fall = "yes" if s["upright"] else f"no (falls at {s['fall_time']:.2f} s)"
    return (f"| {name} | {fall} | {s['com_error_final'] * 1e3:.2f} mm | {s['com_error_max'] * 1e3:.2f} mm | "
            f"{s['cop_margin_min'] * 1e3:.1f} mm |")


def main() -> None:
    params = robot_walking_parameters(None, "hrp2like")
    reference = simulation_reference(None, None)
    single = [p for p in reference.schedule.phases if p.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * params.sampling_period
    push = Disturbances(pushes=(Push(middle, 0.0, 100.0, 0.1),))
    straight = plan_from_steps(straight_steps(feet_spacing=params.feet_spacing), params)
    heavy = Disturbances(trunk_mass_scale=1.1, trunk_com_offset=(0.02, 0.0, 0.0))
    cases = {
        "default walk, QP closed loop": dict(generator="qp"),
        "default walk, preview closed loop": dict(generator="preview"),
        "default walk, open loop": dict(generator="qp", open_loop=True),
        "seed's straight walk, trunk +10 % and CoM +2 cm, QP closed loop":
            dict(plan=straight, disturbances=heavy),
        "same, open loop": dict(plan=straight, disturbances=heavy, open_loop=True),
        f"lateral push 100 N 0.1 s at {middle:.2f} s (mid single support), QP": dict(disturbances=push),
        "same push, preview closed loop": dict(generator="preview", disturbances=push),
        "same push, open loop": dict(disturbances=push, open_loop=True),
        "Talos default walk, QP closed loop": dict(robot="talos"),
        "G1 default walk, preview closed loop": dict(robot="g1", generator="preview"),
    }
    for name, kwargs in cases.items():
        result = simulate(**kwargs)
        print(row(name, result), flush=True)
        if name == "default walk, QP closed loop":
            plot_simulation(result, HERE / "sim_qp.png")
        if name.startswith("lateral push"):
            plot_simulation(result, HERE / "sim_push_qp.png")


if __name__ == "__main__":
    main()
