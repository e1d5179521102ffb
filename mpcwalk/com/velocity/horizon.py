"""The support phases and polygons over one cycle's horizon, with the next footsteps as variables.

The walk follows the phases of :func:`mpcwalk.steps.schedule.build_schedule`: an initial phase
with the ZMP between the standing feet; for every step ``i`` a double support ``DS_i`` that shifts
the ZMP onto support ``s_i`` and a single support ``SS_i`` on ``s_i`` while the other foot swings
to ``s_{i+1}``; then, after the last landing ``s_L``, a double support to the middle of the feet
and the final phase. A footstep is a QP variable until its swing begins (the seed's descendant
keeps re-planning the flying foot; here it is fixed at lift-off, so that the swing is the
reference's quintic, unchanged), and its yaw is set before the QP (:class:`FootRef`).

Polygons, all linear in the footstep variables ``f``:

- single support on ``s_i``: the sole rectangle rotated by its yaw, translated by ``f_i``;
- double support with both feet on the ground and known: the convex hull of both soles (the
  schedule's polygon);
- double support towards a variable ``s_i``: the blend ``(1 - s) A + s B`` (Minkowski sum) of the
  two soles, ``s`` growing linearly over the phase. Its edges have the normals of both soles and
  offsets ``(1 - s) h_A(n) + s h_B(n)`` (support functions), so it is convex in ``(p, f)``, lies
  inside the hull of the soles, and varies linearly in time: the chord argument of
  :mod:`mpcwalk.com.qp.sampling` still bounds the ZMP between key samples. (The hull itself is
  not convex in the footstep.)

The ZMP centring reference is the support's centre, blended with the reference's quintic
``sigma`` in double support, as :func:`mpcwalk.steps.reference.zmp_reference` does.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ...geometry import rotation_2d
from ...params import WalkingParameters
from ...steps.footsteps import Footstep, Side
from ...steps.reference import quintic
from .sole_hull import two_sole_hull_compiled


class Phase(enum.Enum):
    """Kind of phase of a sample."""

    INITIAL = "initial"
    DOUBLE = "double"
    SINGLE = "single"
    FINAL_DOUBLE = "final_double"
    FINAL = "final"


#: The kinds by the integer codes of :meth:`Timing.phases`.
KINDS = (Phase.INITIAL, Phase.DOUBLE, Phase.SINGLE, Phase.FINAL_DOUBLE, Phase.FINAL)


@dataclass(frozen=True)
class FootRef:
    """A support foot of the horizon: known, or a QP variable with a yaw fixed beforehand.

    Attributes:
        side: Which foot.
        yaw: Heading [rad], world frame.
        position: ``(2,)`` sole centre [m] if known, else None.
        slot: Index among the cycle's footstep variables, or None if known.
    """

    side: Side
    yaw: float
    position: np.ndarray | None = None
    slot: int | None = None

    @classmethod
    def known(cls, step: Footstep) -> FootRef:
        """A foot already placed."""
        return cls(step.side, step.yaw, step.position, None)


@dataclass(frozen=True)
class Timing:
    """Samples of the phases: ``start`` of ``DS_0`` (None: standing), ``final`` index ``L`` or None."""

    double: int
    single: int
    start: int | None
    final: int | None

    @property
    def step(self) -> int:
        """Samples of one step (double plus single support)."""
        return self.double + self.single

    def phase(self, sample: int) -> tuple[Phase, int, float]:
        """``(kind, step index, progress in (0, 1])`` of an absolute sample."""
        if self.start is None or sample < self.start:
            return Phase.INITIAL, -1, 1.0
        offset = sample - self.start
        index, within = divmod(offset, self.step)
        if self.final is not None and index >= self.final:
            rest = sample - (self.start + self.final * self.step)
            if rest < self.double:
                return Phase.FINAL_DOUBLE, self.final, (rest + 1) / self.double
            return Phase.FINAL, self.final, 1.0
        if within < self.double:
            return Phase.DOUBLE, index, (within + 1) / self.double
        return Phase.SINGLE, index, 1.0

    def phases(self, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`phase` of many samples: kind codes (:data:`KINDS`), step indices, progress."""
        samples = np.asarray(samples)
        count = len(samples)
        if self.start is None:
            return np.zeros(count, dtype=int), np.full(count, -1), np.ones(count)
        offset = samples - self.start
        started = offset >= 0
        index, within = np.divmod(offset, self.step)
        double = started & (within < self.double)
        kind = np.where(double, 1, np.where(started, 2, 0))
        progress = np.where(double, (within + 1) / self.double, 1.0)
        index = np.where(started, index, -1)
        if self.final is not None:
            final = started & (index >= self.final)
            rest = samples[final] - (self.start + self.final * self.step)
            closing = rest < self.double
            kind[final] = np.where(closing, 3, 4)
            index[final] = self.final
            progress[final] = np.where(closing, (rest + 1) / self.double, 1.0)
        return kind, index, progress

    def double_start(self, index: int) -> int:
        """First sample of ``DS_index``."""
        return self.start + index * self.step

    def swing_start(self, index: int) -> int:
        """First sample of the swing that lands on support ``index`` (``SS_{index-1}``)."""
        return self.start + (index - 1) * self.step + self.double

    def phase_starts(self, first: int, last: int) -> np.ndarray:
        """Absolute first samples of the phases starting in ``(first, last]``."""
        if self.start is None:
            return np.zeros(0, dtype=int)
        starts = []
        index = max(0, (first - self.start) // self.step - 1)
        while True:
            ds = self.start + index * self.step
            if ds > last:
                break
            if self.final is not None and index >= self.final:
                starts += [ds, ds + self.double]
                break
            starts += [ds, ds + self.double]
            index += 1
        starts = np.array(starts, dtype=int)
        return starts[(starts > first) & (starts <= last)]


def _sole_planes(yaw: float, params: WalkingParameters) -> tuple[np.ndarray, np.ndarray]:
    """Normals ``(4, 2)`` and half-extents ``(4,)`` of a sole rectangle centred at the origin."""
    rotation = rotation_2d(yaw)
    normals = np.array([rotation[:, 0], rotation[:, 1], -rotation[:, 0], -rotation[:, 1]])
    half = np.array([params.foot_length, params.foot_width, params.foot_length, params.foot_width]) / 2
    return normals, half


def _support(normals: np.ndarray, yaw: float, params: WalkingParameters) -> np.ndarray:
    """Support function ``h(n)`` [m] of a sole centred at the origin, for each row of ``normals``."""
    rotation = rotation_2d(yaw)
    along, across = normals @ rotation[:, 0], normals @ rotation[:, 1]
    return params.foot_length / 2 * np.abs(along) + params.foot_width / 2 * np.abs(across)


@dataclass(frozen=True)
class SupportRows:
    """One support polygon as ``n_e . p <= offset_e + sum_q weight_q n_e . f_q``.

    Attributes:
        normals: ``(E, 2)`` unit outward normals.
        offsets: ``(E,)`` constant part [m] (known feet folded in).
        weights: ``(F,)`` weight of every footstep variable.
    """

    normals: np.ndarray
    offsets: np.ndarray
    weights: np.ndarray


def foot_key(foot: FootRef) -> tuple:
    """What a foot's polygon rows depend on (kept on the foot)."""
    key = foot.__dict__.get("_key")
    if key is None:
        if foot.slot is None:  # the side by its value: an enum member hashes in Python
            key = foot.side.value, foot.yaw, float(foot.position[0]), float(foot.position[1])
        else:
            key = foot.side.value, foot.yaw, None, foot.slot
        object.__setattr__(foot, "_key", key)
    return key


class HorizonPlan:
    """The supports of one cycle's horizon and their polygons and centres at any sample.

    Args:
        feet: Support feet ``s_0 .. s_J`` (known ones first, then variables).
        timing: Phase timing.
        standing: ``(left, right)`` standing feet of the initial phase (footsteps or known FootRefs).
        params: Walking parameters (sole size).
        cache: Polygon rows by what they depend on (kind, blend progress, the feet, the number
            of footstep variables), shared from cycle to cycle by the walker; a fresh one if
            None. It is emptied beyond 4096 entries.
        first: Walk index of ``feet[0]``: a plan may hold only the walk's last supports, its
            timing counting steps from ``feet[0]`` (its step 0 then never is in the horizon).
    """

    def __init__(self, feet: list[FootRef], timing: Timing, standing: tuple[Footstep, Footstep],
                 params: WalkingParameters, cache: dict | None = None, first: int = 0):
        self.feet, self.timing, self.params, self.first = feet, timing, params, first
        count = 0  # the variables: the last feet
        for foot in reversed(feet):
            if foot.slot is None:
                break
            count += 1
        self.slot_count = count
        self.standing = standing if type(standing[0]) is type(standing[1]) is FootRef else tuple(
            step if isinstance(step, FootRef) else FootRef.known(step) for step in standing)
        self._middle: FootRef | None = None
        self._cycle_centres: tuple | None = None
        self.polygon_cache: dict[tuple, SupportRows] = {} if cache is None else cache
        if len(self.polygon_cache) > 4096:
            self.polygon_cache.clear()

    def _pair(self, index: int) -> tuple[FootRef, FootRef]:
        """``(previous, this)`` support of step ``index``, with the horizon's tail held."""
        feet = self.feet
        if index == 0:
            if self._middle is None:
                self._middle = _middle(*self.standing)
            return self._middle, feet[0]
        if index >= len(feet):  # support beyond the horizon's variables: stay on the last one
            return feet[-1], feet[-1]
        return feet[index - 1], feet[index]

    def _weights(self, *terms: tuple[FootRef, float]) -> tuple[np.ndarray, np.ndarray]:
        """Constant ``(2,)`` and variable ``(F,)`` parts of ``sum weight * position``."""
        constant, weights = np.zeros(2), np.zeros(self.slot_count)
        for foot, weight in terms:
            if foot.slot is None:
                constant = constant + weight * foot.position
            else:
                weights[foot.slot] += weight
        return constant, weights

    def _endpoints(self, kind: Phase, index: int) -> tuple[tuple, tuple]:
        """Centres at ``sigma = 0`` and ``sigma = 1`` of a phase: the centre is linear in sigma."""
        standing = ((self.standing[0], 0.5), (self.standing[1], 0.5))
        if kind is Phase.INITIAL:
            return standing, standing
        if kind is Phase.SINGLE:
            after = ((self._pair(index)[1], 1.0),)
            return after, after
        if kind is Phase.DOUBLE:
            before, after = self._pair(index)
            return (standing if index == 0 else ((before, 1.0),)), ((after, 1.0),)
        last, previous = self.feet[index], self.feet[index - 1]
        middle = ((previous, 0.5), (last, 0.5))
        return (((previous, 1.0),) if kind is Phase.FINAL_DOUBLE else middle), middle

    def centres(self, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ZMP centring references at ``samples``: constants ``(S, 2)``, footstep weights ``(S, F)``.

        In double support the reference moves from the previous support to the next with the
        reference's quintic ``sigma`` of the progress (to the middle in the final one).
        """
        kinds, indices, progress = self.timing.phases(samples)
        codes = kinds * (1 << 32) + indices + 1
        _, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
        ends = np.zeros((2, len(first), 2 + self.slot_count))  # [sigma = 0, sigma = 1] per phase
        for group, row in enumerate(first.tolist()):
            for end, terms in enumerate(self._endpoints(KINDS[kinds[row]], int(indices[row]))):
                for foot, weight in terms:
                    if foot.slot is None:
                        ends[end, group, :2] += weight * foot.position
                    else:
                        ends[end, group, 2 + foot.slot] += weight
        start = ends[0][inverse]
        values = start + quintic(progress)[:, None] * (ends[1][inverse] - start)
        return values[:, :2], values[:, 2:]

    def cycle_centres(self, sample: int, m: int, n: int, evaluate=None) -> tuple[np.ndarray, ...]:
        """:meth:`centres` of a cycle, computed once per plan.

        ``evaluate()``: gives them (the compiled
        :func:`~mpcwalk.com.velocity.cycle_kernels.describe_arrays`'s); :meth:`centres` if None.

        Returns:
            ``(constants, weights)`` of the ``m`` samples of its first period, then of its
            ``n`` MPC samples ``sample + m i``.
        """
        if self._cycle_centres is None or self._cycle_centres[0] != (sample, m, n):
            constant, weights = evaluate() if evaluate is not None else self.centres(
                np.concatenate([sample + np.arange(m), sample + m * np.arange(1, n + 1)]))
            self._cycle_centres = ((sample, m, n), constant[:m], weights[:m], constant[m:], weights[m:])
        return self._cycle_centres[1:]

    def polygons(self, samples: np.ndarray) -> tuple[list[SupportRows], np.ndarray]:
        """The distinct support polygons at ``samples`` and, per sample, which one (not shrunk)."""
        kinds, indices, progress = self.timing.phases(samples)
        blend = np.where(kinds == 1, np.round(progress * self.timing.double), 0).astype(np.int64)
        codes = (kinds * (1 << 20) + indices + 1) * (1 << 20) + blend
        unique, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
        polygons = [self._polygon(KINDS[kinds[i]], int(indices[i]), float(progress[i])) for i in first]
        return polygons, inverse

    def zmp_rows(self, sample: int, steps: np.ndarray, coefficients: np.ndarray, limit: float,
                 margin: float) -> tuple[np.ndarray, ...]:
        """``(steps, normals, offsets, weights)`` of the ZMP rows at the key ``steps``, shrunk.

        The shrink is ``coefficients * limit * (|n_x| + |n_y|) + margin``; the numpy reference
        of :func:`~mpcwalk.com.velocity.cycle_kernels.describe`.
        """
        # Every key sample's polygon, gathered from the distinct ones by row index.
        polygons, which = self.polygons(sample + np.asarray(steps))
        sizes = np.array([len(p.offsets) for p in polygons])
        firsts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        per_sample = sizes[which]
        rows = (np.repeat(firsts[which] - np.cumsum(per_sample) + per_sample, per_sample)
                + np.arange(per_sample.sum()))
        all_normals = np.concatenate([p.normals for p in polygons])
        zmp_normals = all_normals[rows]
        shrink = np.repeat(coefficients, per_sample) * limit * np.abs(zmp_normals).sum(axis=1)
        zmp_offsets = np.concatenate([p.offsets for p in polygons])[rows] - shrink - margin
        zmp_weights = np.repeat(np.array([p.weights for p in polygons]).reshape(len(polygons), -1),
                                sizes, axis=0)[rows]
        zmp_steps = np.repeat(np.asarray(steps, dtype=int), per_sample)
        return zmp_steps, zmp_normals, zmp_offsets, zmp_weights

    def polygon(self, sample: int) -> SupportRows:
        """Support polygon rows at ``sample`` (not shrunk)."""
        return self._polygon(*self.timing.phase(sample))

    def _polygon(self, kind: Phase, index: int, progress: float) -> SupportRows:
        if kind is Phase.INITIAL or (kind is Phase.DOUBLE and index == 0):
            feet, shape = self.standing, "hull"
        elif kind in (Phase.FINAL_DOUBLE, Phase.FINAL):
            feet, shape = (self.feet[index - 1], self.feet[index]), "hull"
        else:
            before, after = self._pair(index)
            if kind is Phase.SINGLE or before is after:
                feet, shape = ((after if kind is Phase.SINGLE else before),), "sole"
            elif before.slot is None and after.slot is None:
                feet, shape = (before, after), "hull"
            else:
                feet, shape = (before, after), "blend"
        # A hull does not depend on the number of footstep variables (its weights are zeros).
        key = (shape, progress if shape == "blend" else 0.0,
               -1 if shape == "hull" else self.slot_count, *[foot_key(f) for f in feet])
        rows = self.polygon_cache.get(key)
        if rows is not None and len(rows.weights) != self.slot_count:
            rows = SupportRows(rows.normals, rows.offsets, np.zeros(self.slot_count))
        if rows is None:
            if shape == "hull":
                rows = self._hull(*feet)
            elif shape == "sole":
                rows = self._sole(feet[0])
            else:
                rows = self._blend(*feet, progress)
            self.polygon_cache[key] = rows
        return rows

    def hull_rows(self, first: FootRef, second: FootRef) -> tuple[np.ndarray, np.ndarray]:
        """``(normals, offsets)`` of the hull of two known feet, by the cache of :meth:`_polygon`."""
        key = ("hull", 0.0, -1, foot_key(first), foot_key(second))
        rows = self.polygon_cache.get(key)
        if rows is None:
            rows = self.polygon_cache[key] = self._hull(first, second)
        return rows.normals, rows.offsets

    def _hull(self, first: FootRef, second: FootRef) -> SupportRows:
        """The hull of two known soles (compiled, sole_hull), made once per pair (the rows are cached)."""
        feet = np.array([[*foot.position, foot.yaw] for foot in (first, second)])
        normals, offsets = two_sole_hull_compiled(feet, self.params.foot_length, self.params.foot_width)
        return SupportRows(normals, offsets, np.zeros(self.slot_count))

    def _sole(self, foot: FootRef) -> SupportRows:
        normals, half = _sole_planes(foot.yaw, self.params)
        constant, weights = self._weights((foot, 1.0))
        return SupportRows(normals, half + normals @ constant, weights)

    def _blend(self, before: FootRef, after: FootRef, s: float) -> SupportRows:
        normals_a, _ = _sole_planes(before.yaw, self.params)
        normals_b, _ = _sole_planes(after.yaw, self.params)
        same = abs(np.remainder(before.yaw - after.yaw + np.pi, 2 * np.pi) - np.pi) < 1e-9
        normals = normals_a if same else np.vstack([normals_a, normals_b])
        offsets = ((1 - s) * _support(normals, before.yaw, self.params)
                   + s * _support(normals, after.yaw, self.params))
        constant, weights = self._weights((before, 1 - s), (after, s))
        return SupportRows(normals, offsets + normals @ constant, weights)


def _middle(left: FootRef, right: FootRef) -> FootRef:
    """A known point midway between two known feet (for the first ZMP shift)."""
    return FootRef(left.side, 0.5 * (left.yaw + right.yaw), 0.5 * (left.position + right.position))
