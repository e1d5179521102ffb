"""G1 and step adjustment's ZMP margin: python docs/sim_g1_margin.py (4-15 min on 2 workers, by the load).

The sole rule of :meth:`mpcwalk.sim.ControlParameters.step_margins` gives G1 min(3 cm, f x 2.5 cm)
across its sole (3 cm along it for f >= 0.36). Two tables, both generators, the default 10 ms
contact and the default loop:

1. G1's default walk and a lateral push (towards +y for 0.1 s from the middle of the second single
   support) for a few fractions f and fixed footsteps; 57 N is hrp2like's 100 N acceptance push
   scaled by the mass (33.3 / 58.4 kg).
2. The default walk under a small measurement noise (CoM 0.1 mm, velocity 1 mm/s, seeds 1-8):
   how many of the 8 runs end upright, for f = 0.5 (the default), f = 0.99 (0.25 mm of lateral
   reach: nearly the none that the 3 cm margin left) and fixed footsteps.

``python docs/sim_g1_margin.py jerk-weight`` (about 1 min): preview control at R = 1e-4
(``ControlParameters(jerk_weight=1e-4)``) instead of the seed's 1e-6, on the default walk for a few
fractions and under the same noise at f = 0.5.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

from sim_cases import summary_cell

from mpcwalk.sim import (
    ControlParameters,
    Disturbances,
    Push,
    SimulationParameters,
    simulate,
    simulation_reference,
)

GENERATORS = ("preview", "qp")
FRACTIONS = (0.3, 0.4, 0.5, 0.55, 0.6, 0.7)
SEEDS = tuple(range(1, 9))


def push_at_mid_single_support(force_y: float) -> Disturbances:
    reference = simulation_reference(None, None, "g1")
    single = [p for p in reference.schedule.phases if p.kind.value == "single"][1]
    middle = (single.start_sample + single.sample_count / 2) * reference.params.sampling_period
    return Disturbances(pushes=(Push(middle, 0.0, force_y, 0.1),))


def control_for(variant, jerk_weight=None) -> ControlParameters:
    if variant == "fixed":
        return ControlParameters(step_adjustment=False, jerk_weight=jerk_weight)
    return ControlParameters(step_zmp_margin_fraction=variant, jerk_weight=jerk_weight)


def run(job, jerk_weight=None):
    generator, variant, force, seed = job
    sim = None if seed is None else SimulationParameters(measurement_noise_com=1e-4,
                                                         measurement_noise_velocity=1e-3, seed=seed)
    disturbances = push_at_mid_single_support(force) if force else None
    result = simulate(robot="g1", generator=generator, control=control_for(variant, jerk_weight), sim=sim,
                      disturbances=disturbances)
    return job, result.summary["upright"], summary_cell(result), result.summary["max_tilt_deg"]


def name(variant) -> str:
    if variant == "fixed":
        return "fixed footsteps"
    return f"f = {variant:g} (margin across {min(0.03, variant * 0.025) * 100:.3g} cm)"


def main() -> None:
    cases = [(None, "default walk"), (30.0, "push 30 N"), (57.0, "push 57 N")]
    variants = (*FRACTIONS, "fixed")
    first = [(g, v, force, None) for force, _ in cases for v in variants for g in GENERATORS
             if force != 57.0 or v in (0.5, "fixed")]
    second = [(g, v, None, seed) for v in (0.5, 0.99, "fixed") for g in GENERATORS for seed in SEEDS]
    with ProcessPoolExecutor(2) as pool:
        results = {job: rest for job, *rest in pool.map(run, first + second)}
    heads = [f"{label}, {g}" for _, label in cases for g in GENERATORS]
    print("| step adjustment | " + " | ".join(heads) + " |")
    print("| --- |" + " ---: |" * (len(cases) * len(GENERATORS)))
    for v in variants:
        cells = []
        for force, _ in cases:
            for g in GENERATORS:
                found = results.get((g, v, force, None))
                cells.append("" if found is None else f"{found[1]}, max tilt {found[2]:.1f}°")
        print(f"| {name(v)} | " + " | ".join(cells) + " |")
    print()
    print("| noise, seeds 1-8 | " + " | ".join(GENERATORS) + " |")
    print("| --- | ---: | ---: |")
    for v in (0.5, 0.99, "fixed"):
        counts = [sum(results[(g, v, None, seed)][0] for seed in SEEDS) for g in GENERATORS]
        print(f"| {name(v)} | " + " | ".join(f"{c} / {len(SEEDS)} upright" for c in counts) + " |")


def run_slow_preview(job):
    return run(job, jerk_weight=1e-4)


def jerk_weight_study() -> None:
    jobs = [("preview", v, None, None) for v in (0.3, 0.5, 0.7, 0.99)]
    jobs += [("preview", 0.5, None, seed) for seed in SEEDS]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(run_slow_preview, jobs))
    print("| preview control, R = 1e-4, default walk | result |")
    print("| --- | ---: |")
    for (_, v, _, seed), _upright, cell, tilt in results:
        if seed is None:
            print(f"| {name(v)} | {cell}, max tilt {tilt:.1f}° |")
    upright = sum(up for (_, _, _, seed), up, _, _ in results if seed is not None)
    tilts = [tilt for (_, _, _, seed), _, _, tilt in results if seed is not None]
    print(f"| {name(0.5)}, noise seeds 1-8 | {upright} / {len(SEEDS)} upright, max tilt "
          f"{min(tilts):.1f}-{max(tilts):.1f}° |")


if __name__ == "__main__":
    import sys

    if sys.argv[1:] == ["jerk-weight"]:
        jerk_weight_study()
    else:
        main()
