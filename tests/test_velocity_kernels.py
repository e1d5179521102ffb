"""The compiled velocity cycle against its numpy reference (mpcwalk.com.velocity.kernels).

The numpy path (``walker.builder.compiled = False``: :meth:`VelocityQp.build_numpy` and
:func:`~mpcwalk.com.qp.solution.check_solution`) is the reference: the compiled assembly must
give the same QP data on every cycle, and whole walks (forward, lateral, turning, each ending
with a stop) the same jerks and footsteps.
"""

import dataclasses

import numpy as np
import pytest

from mpcwalk.com.qp.solution import check_solution
from mpcwalk.com.velocity import VelocityWalker
from mpcwalk.com.velocity.kernels import check_compiled
from mpcwalk.com.velocity.reference import instant_reference, window_terms
from mpcwalk.com.velocity.reference_kernels import window_terms_compiled
from mpcwalk.com.velocity.whitening import whiten

COMMANDS = {"forward": (0.25, 0.0, 0.0), "lateral": (0.0, 0.1, 0.0), "turning": (0.2, 0.0, 0.2),
            "mixed": (0.1, -0.08, 0.25)}


def walk(command, compiled, walk_s=4.0, stop_s=2.5, on_cycle=None):
    """A walk at ``command`` then a stop; ``on_cycle(walker)`` before every cycle."""
    walker = VelocityWalker()
    walker.builder.compiled = compiled
    walker.set_velocity(*command)
    period = walker.params.sampling_period
    stop, end = round(walk_s / period), round((walk_s + stop_s) / period)
    while walker.sample < end:
        if walker.sample >= stop and not walker.command.is_zero:
            walker.set_velocity(0.0, 0.0, 0.0)
        if on_cycle is not None:
            on_cycle(walker)
        walker.advance()
    return walker


def relative_gap(a, b):
    """Largest difference relative to the larger magnitude (infinite entries must match)."""
    assert a.shape == b.shape
    finite = np.isfinite(a)
    assert np.array_equal(finite, np.isfinite(b)) and np.array_equal(a[~finite], b[~finite])
    if not finite.any():
        return 0.0
    return float(np.abs(a[finite] - b[finite]).max() / max(1.0, np.abs(a[finite]).max()))


def field_gaps(reference, cycle) -> list[float]:
    """Relative gaps of two cycle descriptions' array fields (NaN read as 7); other fields equal."""
    gaps = []
    for field in dataclasses.fields(reference):
        a, b = getattr(reference, field.name), getattr(cycle, field.name)
        if isinstance(a, np.ndarray):
            gaps.append(relative_gap(np.nan_to_num(a, nan=7.0), np.nan_to_num(b, nan=7.0)))
        else:
            assert a == b, field.name
    return gaps


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_compiled_assembly_and_check_equal_numpy_every_cycle(name):
    """Cycle data (references, ZMP rows, centres), H, g, C, l, u and the check, every cycle."""
    gaps, checked, stopping = [], 0, 0

    def compare(walker):
        nonlocal checked, stopping
        plan = walker.horizon()
        walking, heading = walker._walking(plan), walker._heading_reference()
        args = (walker.windows, walker.sample, walker.m, walker.n, walker.com_state[0], heading,
                walker.command, walker.history, walking)
        compiled_terms = window_terms_compiled(*args)
        current = instant_reference(np.arange(walker.sample, walker.sample + walker.m),
                                    walker.sample, heading, walker.command, walker.history, walking)
        for a, b in zip((*window_terms(*args), current), compiled_terms):
            nan = np.isnan(a)
            assert np.array_equal(nan, np.isnan(b))
            gaps.append(relative_gap(np.where(nan, 0.0, a), np.where(nan, 0.0, b)))
        for fine in (False, True):
            _, cycle = walker.describe(fine)
            reference = walker.builder.build_numpy(cycle)
            walker.builder.compiled = True
            _, compiled_cycle = walker.describe(fine)
            compiled = walker.builder.build(compiled_cycle)
            walker.builder.compiled = False
            gaps.extend(field_gaps(cycle, compiled_cycle))
            for a, b in ((reference.H, compiled.H), (reference.g, compiled.g), (reference.C, compiled.C),
                         (reference.l, compiled.l), (reference.u, compiled.u)):
                gaps.append(relative_gap(a, b))
            white = whiten(reference).problem
            rng = np.random.default_rng(checked)
            x = 0.1 * rng.normal(size=len(white.g))
            z = np.maximum(rng.normal(size=len(white.u)), 0.0)
            ok, primal, dual, _ = check_solution(white, x, np.zeros(0), z, 1e-6)
            ok_c, primal_c, dual_c, _ = check_compiled(white, x, z, 1e-6)
            assert ok == ok_c
            assert abs(primal - primal_c) <= 1e-12 * max(1.0, primal)
            assert abs(dual - dual_c) <= 1e-12 * max(1.0, dual)
            checked += 1
            stopping += cycle.stopping

    walk(COMMANDS[name], compiled=False, on_cycle=compare)
    assert checked > 100 and stopping > 10
    assert max(gaps) < 1e-12


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_compiled_walk_equals_numpy_walk(name):
    """The same jerks (1e-9 relative), footsteps (1e-9 m) and stop, compiled or in numpy."""
    reference = walk(COMMANDS[name], compiled=False)
    compiled = walk(COMMANDS[name], compiled=True)
    assert reference.final is not None and compiled.final == reference.final
    assert len(reference.supports) == len(compiled.supports)
    for a, b in zip(reference.supports, compiled.supports):
        assert a.side is b.side and abs(a.yaw - b.yaw) < 1e-12
        assert np.abs(a.position - b.position).max() < 1e-9
    jerks_a, jerks_b = np.concatenate(reference._jerks), np.concatenate(compiled._jerks)
    # Relative to the largest jerk (up to 40 m/s^3 in a stop): the condition number of the
    # Hessian (1e6) turns rounding-order differences of 1e-16 in the data into 1e-10 here.
    assert np.abs(jerks_a - jerks_b).max() < 1e-9 * max(1.0, np.abs(jerks_a).max())
    assert [c["stop_deferred"] for c in reference._cycles] == [c["stop_deferred"] for c in compiled._cycles]
    assert [c["fine_sampling"] for c in reference._cycles] == [c["fine_sampling"] for c in compiled._cycles]


def test_two_sole_hull_equals_geometry_halfplanes_of_scipy_hull():
    """Random pairs of soles: the compiled corners and half-planes equal mpcwalk.geometry's."""
    from mpcwalk.com.velocity.sole_hull import two_sole_hull
    from mpcwalk.errors import FootstepError
    from mpcwalk.geometry import convex_hull, halfplanes, sole_rectangle

    generator = np.random.default_rng(3)
    for _ in range(200):
        feet = np.column_stack([generator.uniform(-1, 1, 2), generator.uniform(-1, 1, 2),
                                generator.uniform(-np.pi, np.pi, 2)])
        length, width = generator.uniform(0.1, 0.3), generator.uniform(0.05, 0.15)
        corners = np.vstack([sole_rectangle(*foot, length, width) for foot in feet])
        normals, offsets = halfplanes(convex_hull(corners))
        got_normals, got_offsets = two_sole_hull(feet, length, width)
        assert np.abs(got_normals - normals).max() < 1e-12
        assert np.abs(got_offsets - offsets).max() < 1e-12
    with pytest.raises(FootstepError, match="degenerate"):
        two_sole_hull(np.zeros((2, 3)), 1e-14, 1e-14)


def test_kinematic_rows_kept_per_step_equal_fresh_ones_every_cycle():
    """The kinematic rows kept in the walker's cache equal rows made afresh (an empty cache)."""
    from mpcwalk.com.velocity.kinematic import kinematic_rows

    checked = 0

    def compare(walker):
        nonlocal checked
        plan = walker.horizon()
        kept = kinematic_rows(plan, walker.region, plan.polygon_cache)  # the walker's cache
        fresh = kinematic_rows(plan, dataclasses.replace(walker.region), {})
        for a, b in zip(kept, fresh):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        checked += len(kept[1]) > 0

    for name in ("mixed", "turning"):
        walk(COMMANDS[name], compiled=True, on_cycle=compare)
    assert checked > 50


def test_rest_samples_and_one_sample_polygon_equal_the_phases_every_cycle():
    """Rest weights from the final double support's start, and ``polygon(sample)`` from
    ``Timing.phase``, equal what ``Timing.phases`` and ``polygons`` give, every cycle of stops."""
    from mpcwalk.com.velocity.horizon import KINDS, Phase
    from mpcwalk.com.velocity.problem import rest_samples

    final_phases = (KINDS.index(Phase.FINAL_DOUBLE), KINDS.index(Phase.FINAL))
    checked = 0

    def compare(walker):
        nonlocal checked
        plan = walker.horizon()
        samples = walker.sample + np.arange(0, walker.m * walker.n + 1, 5)
        for sample in samples.tolist():
            one, many = plan.polygon(sample), plan.polygons(np.array([sample]))[0][0]
            for field in ("normals", "offsets", "weights"):
                assert np.array_equal(getattr(one, field), getattr(many, field))
        if plan.timing.final is not None and plan.timing.start is not None:
            weights, _ = rest_samples(plan, samples)
            kinds = plan.timing.phases(samples)[0]
            assert np.array_equal(weights, np.isin(kinds, final_phases).astype(float))
            checked += int(weights.any())

    for name in ("forward", "lateral"):
        walk(COMMANDS[name], compiled=True, on_cycle=compare)
    assert checked > 20


def test_compiled_key_steps_equal_timing_and_key_sampler_on_random_phases():
    """The compiled key samples and coefficients (cycle_kernels.key_steps) equal the numpy
    reference, ``KeySampler.steps_and_coefficients`` of ``Timing.phase_starts``, on random
    timings, samples, final steps and samplings (m = 1 included: the grid alone)."""
    from mpcwalk.com.qp.params import QpParameters
    from mpcwalk.com.qp.sampling import KeySampler
    from mpcwalk.com.velocity.cycle_kernels import key_capacity, key_steps
    from mpcwalk.com.velocity.horizon import Timing

    generator = np.random.default_rng(11)
    for _ in range(400):
        m, n = int(generator.choice([1, 2, 5, 20])), int(generator.integers(2, 17))
        points = int(generator.integers(1, m + 1))
        sampler = KeySampler(QpParameters(period=m * 0.005, horizon_time=n * m * 0.005,
                                          points_per_period=points), m, n, 0.005)
        double, single = int(generator.integers(1, 30)), int(generator.integers(1, 150))
        start = None if generator.random() < 0.15 else int(generator.integers(0, 400))
        final = None if generator.random() < 0.5 or start is None else int(generator.integers(1, 8))
        sample = int(generator.integers(0, 1200))
        timing = Timing(double, single, start, final)
        steps, coefficients = sampler.steps_and_coefficients(
            sample, timing.phase_starts(sample, sample + m * n))
        capacity = key_capacity(sampler, double, single)
        out_steps, out_coefficients = np.empty(capacity, dtype=np.int64), np.empty(capacity)
        count = key_steps(sample, m * n, double, single, -1 if start is None else start,
                          -1 if final is None else final, sampler.fixed_steps(),
                          sampler.sampling_period, sampler.bounds_acceleration, out_steps,
                          out_coefficients)
        assert np.array_equal(out_steps[:count], steps)
        assert np.abs(out_coefficients[:count] - coefficients).max(initial=0.0) <= 1e-12 * max(
            1e-6, np.abs(coefficients).max(initial=0.0))


def test_compiled_two_sole_hull_equals_scipy_hull_up_to_its_first_vertex():
    """The walker's monotone-chain hull (sole_hull.two_sole_hull_compiled) against scipy's Qhull
    (two_sole_hull): random pairs of soles, and soles side by side or one before the other
    (corners on an edge): the same edges in the same counter-clockwise order, to 1e-12."""
    from mpcwalk.com.velocity.sole_hull import two_sole_hull, two_sole_hull_compiled
    from mpcwalk.errors import FootstepError

    generator = np.random.default_rng(5)
    checked = 0
    for trial in range(600):
        feet = np.column_stack([generator.uniform(-1, 1, 2), generator.uniform(-1, 1, 2),
                                generator.uniform(-np.pi, np.pi, 2)])
        length, width = generator.uniform(0.1, 0.3), generator.uniform(0.05, 0.15)
        if trial % 3:  # the same yaw, beside or ahead by a distance: edges through four corners
            feet[1, 2] = feet[0, 2]
            along = generator.uniform(-0.3, 0.3)
            across = generator.choice([-1, 1]) * generator.uniform(0.1, 0.3)
            if trial % 3 == 2:
                along = 0.0
            c, s = np.cos(feet[0, 2]), np.sin(feet[0, 2])
            feet[1, :2] = feet[0, :2] + along * np.array([c, s]) + across * np.array([-s, c])
        normals, offsets = two_sole_hull(feet, length, width)
        got_normals, got_offsets = two_sole_hull_compiled(feet, length, width)
        assert got_normals.shape == normals.shape
        shift = int(np.argmin(np.abs(normals - got_normals[0]).sum(axis=1)))
        assert np.abs(np.roll(normals, -shift, axis=0) - got_normals).max() < 1e-12
        assert np.abs(np.roll(offsets, -shift) - got_offsets).max() < 1e-12
        checked += len(normals) == 6
    assert checked > 100  # side by side or one ahead: a hexagon
    with pytest.raises(FootstepError, match="degenerate"):
        two_sole_hull_compiled(np.zeros((2, 3)), 1e-14, 1e-14)


def test_advance_samples_equals_rollout_and_heading_reference():
    """The compiled apply (cycle_kernels.advance_samples) equals the prediction's fine rollout,
    the states shifted by one sample and HeadingReference.at, on random states and headings."""
    from mpcwalk.com.velocity.cycle_kernels import advance_samples
    from mpcwalk.com.velocity.reference import HeadingReference

    walker = VelocityWalker()
    m, pred = walker.m, walker.pred
    generator = np.random.default_rng(2)
    for _ in range(50):
        state, jerk = generator.normal(size=(3, 2)), generator.normal(size=(1, 2))
        heading = HeadingReference(generator.uniform(-4, 4), generator.uniform(-1, 1),
                                   int(generator.integers(0, 400)), 0.005)
        sample = int(generator.integers(0, 400))
        fine, states, headings = np.empty((m, 3, 2)), np.empty((m, 3, 2)), np.empty(m)
        advance_samples(walker._fine_from_state, walker._fine_from_jerk, state, jerk, heading.heading,
                        heading.rate, heading.period, heading.origin, sample, fine, states, headings)
        expected = np.einsum("jab,bx->jax", pred.state_from_state[:m], state) + (
            pred.state_from_input[:m, :, 0][:, :, None] * jerk[0][None, None, :])
        assert np.abs(fine - expected).max() < 1e-12 * max(1.0, np.abs(expected).max())
        assert np.array_equal(states, np.concatenate([state[None], fine[:-1]]))
        assert np.array_equal(headings, heading.at(np.arange(sample, sample + m)))


def test_advance_recorded_equals_advance_samples_and_history_extend():
    """The walker's compiled apply with its history writes (cycle_kernels.advance_recorded, the
    rows from WalkHistory.reserve) equals advance_samples plus WalkHistory.extend, period after
    period, on a bounded history that slides and on one that grows."""
    from mpcwalk.com.velocity.cycle_kernels import advance_recorded, advance_samples
    from mpcwalk.com.velocity.reference import WalkHistory

    walker = VelocityWalker()
    m = walker.m
    generator = np.random.default_rng(5)
    for keep in (3 * m, None):
        compiled, reference = WalkHistory(capacity=2 * m, keep=keep), WalkHistory(capacity=2 * m, keep=keep)
        for period in range(12):
            state, jerk = generator.normal(size=(3, 2)), generator.normal(size=(1, 2))
            velocity = generator.normal(size=(m, 2))
            heading, rate, sample = generator.uniform(-3, 3), generator.uniform(-1, 1), period * m
            arrays = [np.empty((m, 3, 2)), np.empty((m, 3, 2)), np.empty(m)]
            expected = [np.empty((m, 3, 2)), np.empty((m, 3, 2)), np.empty(m)]
            jerks = np.empty((m, 2))
            held = compiled.reserve(m)
            advance_recorded(walker._fine_from_state, walker._fine_from_jerk, state, jerk, heading,
                             rate, 0.005, 0, sample, *arrays, jerks, velocity, compiled.positions,
                             compiled.references, compiled.headings, held)
            compiled.count += m
            advance_samples(walker._fine_from_state, walker._fine_from_jerk, state, jerk, heading,
                            rate, 0.005, 0, sample, *expected)
            reference.extend(expected[1][:, 0], velocity, expected[2])
            for got, want in zip(arrays, expected):
                assert np.array_equal(got, want)
            assert np.array_equal(jerks, np.repeat(jerk, m, axis=0))
            assert (compiled.count, compiled.offset) == (reference.count, reference.offset)
            rows = compiled.count - compiled.offset
            for name in ("positions", "references", "headings"):
                assert np.array_equal(getattr(compiled, name)[:rows], getattr(reference, name)[:rows])
        if keep is not None:
            assert compiled.offset > 0  # it slid


def test_compiled_describe_equals_numpy_with_one_sample_per_period():
    """m = 1 (the MPC period the sampling period: the key samples are the MPC samples, no
    shrink): the compiled cycle data equal the numpy reference's, standing and into the first
    ZMP shift (a 0.1 s horizon at 5 ms)."""
    from mpcwalk.com.velocity.params import VelocityQpParameters

    walker = VelocityWalker(qp=VelocityQpParameters(period=0.005, horizon_time=0.1))
    assert walker.m == 1
    walker.set_velocity(0.2)
    gaps, shifting = [], 0
    while walker.sample < 455:
        for fine in (False, True):
            walker.builder.compiled = False
            _, reference = walker.describe(fine)
            walker.builder.compiled = True
            plan, cycle = walker.describe(fine)
            gaps.extend(field_gaps(reference, cycle))
            shifting += plan.timing.start is not None and walker.sample >= plan.timing.start
        walker.advance()
    assert shifting > 20 and max(gaps) < 1e-12
