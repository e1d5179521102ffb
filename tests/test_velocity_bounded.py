"""A velocity walker with ``history_seconds``: the same walk as the full one, in bounded memory.

The full walker (the default, every record kept) is the reference: the bounded one must choose
the same footsteps and jerks and pass through the same CoM states, bit for bit, on a walk with
command changes and a stop; its records must be the last seconds of the full walker's, and what
it keeps (records, supports, the walk's history, caches) must not grow with the walk (counted,
not timed).
"""

import math
import tracemalloc

import numpy as np
import pytest

from mpcwalk.com.velocity import VelocityCycleRecord, VelocityWalker
from mpcwalk.com.velocity.bounded import FORGET_CHUNK, KEEP_SUPPORTS, StepCache
from mpcwalk.errors import MpcwalkError, ParameterError

#: (time [s], command): changes of speed, direction and turn, then a stop.
SCHEDULE = [(0.0, (0.25, 0.0, 0.1)), (12.0, (0.1, 0.1, -0.2)), (24.0, (0.15, -0.08, 0.0)),
            (33.0, (0.0, 0.0, 0.0))]


def walk(duration_s, schedule=SCHEDULE, whole_plans=False, **options):
    """A walker after ``schedule`` for ``duration_s``; ``options`` go to VelocityWalker.

    ``whole_plans``: every cycle's plan holds every support (no window, as before windows).
    """
    walker = VelocityWalker(**options)
    if whole_plans:
        walker.plan_window = lambda: 0
    end = round(duration_s / walker.params.sampling_period)
    while walker.sample < end:
        command = [c for t, c in schedule if t <= walker.time + 1e-9][-1]
        if command != (walker.command.vx, walker.command.vy, walker.command.wz):
            walker.set_velocity(*command)
        walker.advance()
    return walker


def pose(step):
    return (step.x, step.y, step.yaw, step.side)


def test_bounded_walker_walks_the_full_walk_bit_for_bit():
    full = walk(40.0)
    streamed = []
    bounded = walk(40.0, history_seconds=5.0, on_cycle=streamed.append)
    assert full.final is not None, "the walk ends with a stop"
    assert bounded.forgotten >= 2 * FORGET_CHUNK, "supports were forgotten along the walk"
    # Footsteps: the ones kept are the full walk's last ones, and every footstep fixed was
    # streamed, in order, equal to the full walk's.
    assert bounded.support_count == len(full.supports)
    assert [pose(s) for s in bounded.supports] == [pose(s) for s in full.supports[bounded.forgotten:]]
    assert bounded.final + bounded.forgotten == full.final
    assert bounded.landed_at() == full.landed_at()
    assert [pose(s) for r in streamed for s in r.footsteps] == [pose(s) for s in full.supports]
    for record in streamed:
        for offset, step in enumerate(record.footsteps):
            assert pose(full.supports[record.support_index + offset]) == pose(step)
    # Samples: the ring holds the last 5 s of the full walk's states, jerks and references.
    states, jerks = np.concatenate(full._states), np.concatenate(full._jerks)
    centres = np.array(full._centres)
    records = bounded.records
    first = records.first_sample
    assert first == full.sample - 1000 and len(records.com_states) == 1000
    assert np.array_equal(records.com_states, states[first:])
    assert np.array_equal(records.jerks, jerks[first:])
    assert np.array_equal(records.zmp_reference, centres[first:])
    # The stream has every cycle of the walk: all of its samples, equal to the full walk's.
    assert all(isinstance(r, VelocityCycleRecord) for r in streamed)
    assert [r.first_sample for r in streamed] == list(range(0, full.sample, full.m))
    assert np.array_equal(np.concatenate([r.com_states for r in streamed]), states)
    assert np.array_equal(np.concatenate([r.jerks for r in streamed]), jerks)
    assert np.array_equal(np.concatenate([r.zmp_reference for r in streamed]), centres)
    # Cycle diagnostics (times aside): the last cycles' equal the full walk's.
    untimed = ("status", "iterations", "active_rows", "rows", "footstep_variables",
               "stop_deferred", "fine_sampling", "command")
    held = records.cycles
    assert len(held) == records.cycle_capacity
    assert [{k: c[k] for k in untimed} for c in held] == \
        [{k: c[k] for k in untimed} for c in full._cycles[-len(held):]]
    assert bounded.cycle_count == len(full._cycles) == len(streamed)
    assert np.array_equal(bounded.com_state, full.com_state)


def test_plans_of_a_window_of_supports_walk_as_plans_of_all_of_them():
    """The full walker's plans start 4 to 11 supports before the current one: the same walk."""
    windowed, whole = walk(40.0), walk(40.0, whole_plans=True)
    assert windowed.plan_window() >= 2 * FORGET_CHUNK and whole.plan_window() == 0
    assert [pose(s) for s in windowed.supports] == [pose(s) for s in whole.supports]
    assert windowed.final == whole.final is not None
    for name in ("_states", "_jerks"):
        assert np.array_equal(np.concatenate(getattr(windowed, name)), np.concatenate(getattr(whole, name)))
    assert np.array_equal(np.array(windowed._centres), np.array(whole._centres))
    assert [c["status"] for c in windowed._cycles] == [c["status"] for c in whole._cycles]


def _kept(walker):
    """The lengths of everything a walker keeps that could grow with the walk."""
    history = walker.history
    return {"supports": len(walker.supports), "known_refs": len(walker._known_refs),
            "history_arrays": len(history.positions), "history_held": history.count - history.offset,
            "record_samples": len(walker.records._states), "record_cycles": len(walker.records._cycles),
            "polygon_cache": walker._polygons.size,
            "key_patterns": len(walker.sampler._cache) + len(walker.fine_sampler._cache)}


def test_what_a_bounded_walker_keeps_stays_bounded_over_two_minutes():
    """Counts at every step of two simulated minutes with command changes (no timing)."""
    commands = [(0.25, 0.0, 0.1), (0.1, 0.1, -0.2), (0.2, -0.05, 0.25), (0.15, 0.08, -0.1)]
    changes = [(15.0 * i, commands[i % 4]) for i in range(8)]  # the same changes each minute
    walker = VelocityWalker(history_seconds=5.0)
    counts, traced = [], []
    tracemalloc.start()
    try:
        end = round(120.0 / walker.params.sampling_period)
        while walker.sample < end:
            command = [c for t, c in changes if t <= walker.time + 1e-9][-1]
            if command != (walker.command.vx, walker.command.vy, walker.command.wz):
                walker.set_velocity(*command)
            walker.advance()
            if walker.sample % 160 == 0:  # once per step (0.8 s)
                counts.append((walker.time, _kept(walker)))
            if walker.sample in (12000, 24000):  # at 60 s and 120 s
                traced.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    assert walker.support_count > 140 and walker.forgotten > 120
    first = [c for t, c in counts if t <= 60.0]
    second = [c for t, c in counts if t > 60.0]
    for name in first[0]:
        early, late = max(c[name] for c in first), max(c[name] for c in second)
        assert late <= early, f"{name} grew from {early} to {late} in the second minute"
    assert max(c["supports"] for _, c in counts) <= KEEP_SUPPORTS + FORGET_CHUNK + 3
    assert len({c["history_arrays"] for _, c in counts}) == 1  # never reallocated
    assert min(c["history_held"] for t, c in counts if t > 10.0) >= 2 * 160  # the longest window
    assert max(c["polygon_cache"] for _, c in counts) < 200
    assert traced[1] - traced[0] < 200_000, f"traced memory grew by {traced[1] - traced[0]} B"


def test_step_cache_drops_what_a_step_did_not_use():
    cache = StepCache()
    cache["a"], cache["b"] = 1, 2
    cache.new_step()
    assert cache.get("a") == 1 and cache.size == 2  # "a" used in this step, "b" still held
    cache["c"] = 3
    cache.new_step()
    assert cache.get("b") is None and cache.get("b", 5) == 5  # unused for a whole step
    assert cache.get("a") == 1 and cache.get("c") == 3 and cache.size == 2


def test_results_of_the_whole_walk_need_the_full_walker():
    walker = walk(3.0, history_seconds=1.0)
    for call in (walker.trajectory, lambda: walker.plan, walker.reference):
        with pytest.raises(MpcwalkError, match="history_seconds = 1 s"):
            call()
    assert walk(3.0).trajectory().sample_count == 600
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ParameterError, match="history_seconds"):
            VelocityWalker(history_seconds=bad)
