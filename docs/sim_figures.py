"""The README's simulation table and figure: python docs/sim_figures.py (a few minutes).

The simulator's defaults: the 10 ms contact, the default loop with step adjustment; "fixed
footsteps" rows turn step adjustment off.
"""

from __future__ import annotations

from pathlib import Path

from sim_cases import acceptance_setting

from mpcwalk.sim import simulate
from mpcwalk.sim.figure import plot_simulation
from mpcwalk.sim.params import ControlParameters

HERE = Path(__file__).resolve().parent


def row(name, result):
    s = result.summary
    fall = "yes" if s["upright"] else f"no (falls at {s['fall_time']:.2f} s)"
    moves = len(s.get("step_adjustments") or ())
    moved = f"{s['com_error_final_moved'] * 1e3:.2f} mm" if moves and s["upright"] else ""
    return (f"| {name} | {fall} | {s['com_error_final'] * 1e3:.2f} mm | {moved} | {moves} | "
            f"{s['com_error_max'] * 1e3:.2f} mm | {s['cop_margin_min'] * 1e3:.1f} mm |")


def main() -> None:
    middle, push, straight, heavy = acceptance_setting()
    fixed = ControlParameters(step_adjustment=False)
    cases = {
        "default walk, QP closed loop": dict(generator="qp"),
        "default walk, preview closed loop": dict(generator="preview"),
        "default walk, open loop": dict(generator="qp", open_loop=True),
        "seed's straight walk, trunk +10 % and CoM +2 cm, QP closed loop":
            dict(plan=straight, disturbances=heavy),
        "same, open loop": dict(plan=straight, disturbances=heavy, open_loop=True),
        f"lateral push 100 N 0.1 s at {middle:.2f} s (mid single support), QP": dict(disturbances=push),
        "same push, preview closed loop": dict(generator="preview", disturbances=push),
        "same push, QP closed loop, fixed footsteps": dict(disturbances=push, control=fixed),
        "same push, preview closed loop, fixed footsteps": dict(generator="preview", disturbances=push,
                                                                control=fixed),
        "same push, open loop": dict(disturbances=push, open_loop=True),
        "Talos default walk, QP closed loop": dict(robot="talos"),
        "G1 default walk, QP closed loop": dict(robot="g1"),
        "G1 default walk, preview closed loop": dict(robot="g1", generator="preview"),
    }
    print("| case | upright | final CoM error | to the moved plan | moves | max CoM error | CoP margin min |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, kwargs in cases.items():
        result = simulate(**kwargs)
        print(row(name, result), flush=True)
        if name == "default walk, QP closed loop":
            plot_simulation(result, HERE / "sim_qp.png")
        if name.startswith("lateral push"):
            plot_simulation(result, HERE / "sim_push_qp.png")


if __name__ == "__main__":
    main()
