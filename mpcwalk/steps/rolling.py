"""The reference of a walk that goes on for hours: a window from the phase under way to the end.

An online walker cannot keep the reference of the whole walk (it grows with every step) nor
rebuild it after every change (the cost would grow with the walk). A :class:`RollingReference`
keeps the phases and samples from the phase under way to the end of the plan, and:

- on a change of the supports from index ``j`` (append: ``j`` is the support count), rebuilds
  only the phases from the ZMP shift onto support ``j - 1`` to the final hold
  (:func:`~mpcwalk.steps.schedule.continue_schedule`); their samples are the only ones sampled
  again (:attr:`RollingReference.rebuilt_samples`), so the cost of a change depends on the
  steps changed and the final phases, never on the length of the walk;
- checks every change like ``stepseq`` does (:func:`check_continuation`,
  each new support in the frame of the one before it, from the support under way), and
  refuses a change that would alter a sample already walked;
- drops the phases that are over (:meth:`RollingReference.forget_before`).

Walk indexing. Phases are numbered in the walk as by :func:`~mpcwalk.steps.schedule.build_schedule`:
phase 0 is the initial phase, phase ``2 i + 1`` shifts the ZMP onto support ``i`` and phase
``2 i + 2`` is the single support on support ``i`` while the other foot swings to support
``i + 1``; the last two are the closing shift and the final hold. Support ``j`` can change as
long as its swing (phase ``2 j``) has not begun.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import FootstepError, MpcwalkError, ParameterError
from ..params import FeasibilityLimits, WalkingParameters
from .footsteps import Footstep, FootstepPlan, Side, check_feasibility
from .reference import ZmpReference, phase_samples, zmp_reference
from .schedule import SupportPhase, SupportSchedule, continue_schedule


def check_continuation(previous: Footstep, steps: Sequence[Footstep], first_index: int,
                       params: WalkingParameters, limits: FeasibilityLimits) -> None:
    """:func:`~mpcwalk.steps.footsteps.check_feasibility` for a change made while walking.

    ``steps[0]`` follows ``previous`` (the support under way, or the last one kept) and
    ``steps[i]`` is support ``first_index + i`` of the walk. The steps are checked as the
    landings of a plan that starts on ``previous`` (the other standing foot is put where it
    cannot fail the standing check), so the rules, and the frame each step is expressed in,
    are exactly ``stepseq``'s; the cost is ``len(steps)`` checks, whatever the walk's length.

    Args:
        previous: The support the first new step is made from.
        steps: The new supports, in order.
        first_index: Walk index of ``steps[0]``.
        params: Walking parameters (the sole size).
        limits: Step limits.

    Raises:
        FootstepError: For the first ill-formed or infeasible step, with its walk index.
    """
    for index, step in enumerate(steps, start=first_index):
        if not isinstance(step, Footstep):
            raise FootstepError(index, f"a support is a Footstep, not {step!r}")
    # A partner foot on the far side of ``previous``: no crossing, no overlap.
    side = previous.side
    apart = limits.min_width + params.foot_length + params.foot_width
    partner = previous.relative(0.0, -side.sign * apart, 0.0, side.other)
    left, right = (previous, partner) if side is Side.LEFT else (partner, previous)
    try:
        check_feasibility(FootstepPlan(left, right, (previous, *steps)), params, limits)
    except FootstepError as error:
        index = None if error.step_index is None else error.step_index - 1 + first_index
        raise FootstepError(index, error.reason) from None


class RollingReference:
    """A walk's ZMP reference and foot trajectories, kept from the phase under way to the end.

    Args:
        plan: The footsteps known at the start (checked with :func:`check_feasibility`).
        params: Walking parameters.
        limits: Step limits every change is checked against.
        lead_time: A change may not alter the reference (ZMP or feet) of the samples less than
            this long ahead of the next sample [s]; 0 protects only the samples walked. A
            constrained QP needs time to move the CoM for a new step: a change that comes too
            late can leave it without a solution some cycles later.

    Attributes:
        reference: The current window as a :class:`~mpcwalk.steps.reference.ZmpReference`
            (``first_sample`` is its first sample in the walk); a new object after every change.
        rebuilt_samples: Samples sampled by the last change (all of them at the start).
        rebuilt_phases: Phases built by the last change.
    """

    def __init__(self, plan: FootstepPlan, params: WalkingParameters | None = None,
                 limits: FeasibilityLimits | None = None, lead_time: float = 0.0):
        self.params = params = params or WalkingParameters()
        self.limits = limits or FeasibilityLimits()
        if not (math.isfinite(lead_time) and lead_time >= 0.0):
            raise ParameterError("lead_time", lead_time, "finite and >= 0 [s]")
        self.lead_samples = int(math.ceil(lead_time / params.sampling_period - 1e-9))
        check_feasibility(plan, params, self.limits)
        whole = zmp_reference(plan, params)
        self._phases: list[SupportPhase] = list(whole.schedule.phases)
        self._phase_offset = 0  # walk index of _phases[0]
        self._supports: list[Footstep] = list(plan.supports)
        self._support_offset = 0  # walk index of _supports[0]
        self._zmp, self._left, self._right = whole.zmp, whole.left_foot, whole.right_foot
        self.rebuilt_samples = whole.sample_count
        self.rebuilt_phases = len(self._phases)
        self.reference = whole

    # ----------------------------------------------------------------------------------------
    # Where the walk is.

    @property
    def support_count(self) -> int:
        """Number of supports in the whole walk so far (walked and planned)."""
        return self._support_offset + len(self._supports)

    @property
    def support_offset(self) -> int:
        """Walk index of ``plan.supports[0]``."""
        return self._support_offset

    @property
    def first_sample(self) -> int:
        """Walk index of the first sample kept."""
        return self._phases[0].start_sample

    @property
    def end_sample(self) -> int:
        """Walk index one past the last sample of the plan."""
        return self._phases[-1].end_sample

    @property
    def plan(self) -> FootstepPlan:
        """The window's plan: the feet at the start of the window and the supports from there."""
        return self.reference.schedule.plan

    def support(self, index: int) -> Footstep:
        """Support number ``index`` of the walk (it must still be in the window)."""
        local = index - self._support_offset
        if not 0 <= local < len(self._supports):
            raise FootstepError(index, f"support {index} is not in the window "
                                f"{self._support_offset}..{self.support_count - 1}")
        return self._supports[local]

    def _phase(self, walk_index: int) -> SupportPhase:
        return self._phases[walk_index - self._phase_offset]

    def first_open_support(self, sample: int) -> int:
        """Walk index of the first support that can still change when ``sample`` is next.

        Support ``j`` can change while its swing (phase ``2 j``) has not begun; the support
        count means "only appending" (which is refused once the closing shift has begun).
        """
        count = self.support_count
        first = max(1, self._support_offset + 1)
        for index in range(first, count):
            if self._phase(2 * index).start_sample >= sample:
                return index
        return count

    # ----------------------------------------------------------------------------------------
    # Changes.

    def _rebuild(self, first_index: int, steps: Sequence[Footstep], sample: int):
        """The phases and samples replacing those from the shift onto ``first_index - 1``."""
        count = self.support_count
        if not self._support_offset + 1 <= first_index <= count:
            raise FootstepError(first_index, f"supports {self._support_offset + 1}..{count} can be "
                                "replaced or appended to; earlier ones are walked")
        steps = tuple(steps)
        if 2 * first_index - 1 < self._phase_offset:  # the shift onto the support before is over
            raise self._under_way(first_index, sample)
        previous = self.support(first_index - 1)
        check_continuation(previous, steps, first_index, self.params, self.limits)
        anchor = self._phase(2 * first_index - 1)  # the ZMP shift onto the support kept last
        kept = self._supports[: first_index - self._support_offset]
        supports = kept[-1:] + list(steps)
        phases = continue_schedule(anchor.left_foot, anchor.right_foot, supports,
                                   anchor.start_sample, anchor.zmp_start, self.params)
        pieces = [phase_samples(phase, self.params) for phase in phases]
        zmp, left, right = (np.vstack([piece[i] for piece in pieces]) for i in range(3))
        # The samples walked, and those less than the lead time ahead, must not change.
        row = anchor.start_sample - self.first_sample
        protected = max(0, sample + self.lead_samples - anchor.start_sample)
        common = min(protected, len(zmp), len(self._zmp) - row)
        differs = np.zeros(common, dtype=bool)
        for new, old in ((zmp, self._zmp), (left, self._left), (right, self._right)):
            differs |= ~np.isclose(new[:common], old[row: row + common], rtol=0.0, atol=1e-12).all(axis=1)
        changed_at = int(np.argmax(differs)) if differs.any() else common
        if changed_at < protected and (changed_at < len(zmp) or changed_at < len(self._zmp) - row):
            changed = anchor.start_sample + changed_at
            if changed < sample:
                raise self._under_way(first_index, sample)
            period = self.params.sampling_period
            raise FootstepError(
                first_index,
                f"at t = {sample * period:.3f} s this change comes too late: it alters the ZMP "
                f"reference or a foot from t = {changed * period:.3f} s, less than the lead time "
                f"{self.lead_samples * period:g} s ahead; make it earlier or change a later support",
            )
        return first_index, steps, phases, (zmp, left, right)

    def _under_way(self, first_index: int, sample: int) -> FootstepError:
        return FootstepError(
            first_index,
            f"at t = {sample * self.params.sampling_period:.3f} s this change would alter "
            "footsteps or ZMP shifts already under way; only supports from index "
            f"{self.first_open_support(sample)} on can change",
        )

    def change(self, first_index: int, steps: Sequence[Footstep], sample: int) -> ZmpReference:
        """Replace the supports from walk index ``first_index`` by ``steps``.

        Args:
            first_index: Walk index of the first support replaced (the support count appends).
            steps: The new supports.
            sample: Walk index of the next sample to compute (earlier ones are walked).

        Returns:
            The new window reference (also in :attr:`reference`).

        Raises:
            FootstepError: Naming the step, if a new step is infeasible from the one before it,
                or the change would alter samples already walked. Nothing changes then.
        """
        first_index, steps, phases, (zmp, left, right) = self._rebuild(first_index, steps, sample)
        anchor = 2 * first_index - 1 - self._phase_offset
        row = phases[0].start_sample - self.first_sample
        self._phases = self._phases[:anchor] + phases
        self._supports = self._supports[: first_index - self._support_offset] + list(steps)
        self._zmp = np.concatenate([self._zmp[:row], zmp])
        self._left = np.concatenate([self._left[:row], left])
        self._right = np.concatenate([self._right[:row], right])
        self.rebuilt_samples, self.rebuilt_phases = len(zmp), len(phases)
        self.reference = self._snapshot()
        return self.reference

    def saved(self) -> tuple:
        """What :meth:`change` replaces, for :meth:`restore` (a change tried, then taken back)."""
        return (self._phase_offset, self._support_offset, self._phases, self._supports, self._zmp,
                self._left, self._right, self.rebuilt_samples, self.rebuilt_phases, self.reference)

    def restore(self, saved: tuple) -> None:
        """Undo the changes made since :meth:`saved` gave ``saved``.

        Raises:
            MpcwalkError: If phases were forgotten since (:meth:`forget_before`): the window moved.
        """
        if saved[:2] != (self._phase_offset, self._support_offset):
            raise MpcwalkError("RollingReference.restore: phases were forgotten since saved(); "
                               "a tried change can only be taken back before the walk goes on")
        (_, _, self._phases, self._supports, self._zmp, self._left, self._right,
         self.rebuilt_samples, self.rebuilt_phases, self.reference) = saved

    def forget_before(self, sample: int) -> bool:
        """Drop the phases that ended before ``sample`` (the phase ending at it is kept).

        Returns:
            Whether anything was dropped (:attr:`reference` is then a new, shorter window).
        """
        drop = 0
        while drop < len(self._phases) - 1 and self._phases[drop].end_sample < sample:
            drop += 1
        if not drop:
            return False
        rows = self._phases[drop].start_sample - self.first_sample
        self._phases = self._phases[drop:]
        self._phase_offset += drop
        first_support = max(0, (self._phase_offset - 1) // 2)
        self._supports = self._supports[first_support - self._support_offset:]
        self._support_offset = first_support
        self._zmp, self._left, self._right = self._zmp[rows:], self._left[rows:], self._right[rows:]
        self.rebuilt_samples = self.rebuilt_phases = 0
        self.reference = self._snapshot()
        return True

    def _snapshot(self) -> ZmpReference:
        first = self._phases[0]
        plan = FootstepPlan(first.left_foot, first.right_foot, tuple(self._supports))
        schedule = SupportSchedule(plan, self.params, tuple(self._phases))
        counts = [phase.sample_count for phase in self._phases]
        phase_index = np.repeat(np.arange(len(counts)), counts)
        start = first.start_sample
        time = (start + np.arange(len(self._zmp))) * self.params.sampling_period
        return ZmpReference(schedule, time, self._zmp, phase_index, self._left, self._right, start)

