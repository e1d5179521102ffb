"""What a velocity walk produced: the chosen plan, its reference and its trajectory.

:class:`WalkResults` is the results half of :class:`~mpcwalk.com.velocity.walker.VelocityWalker`
(a mixin: it reads the walker's ``standing``, ``supports``, ``sample``, ``start``, ``final``,
``params``, ``qp``, ``history_seconds`` and records). :meth:`WalkResults.trajectory` gives the usual
:class:`~mpcwalk.trajectory.WalkTrajectory` (feet and support labels from
:func:`~mpcwalk.steps.reference.zmp_reference` of the chosen :attr:`~WalkResults.plan`, so whole
body, plots and the simulator take it unchanged; its ZMP reference is the centring reference the
QP tracked).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...errors import CommandError, MpcwalkError
from ...params import WalkingParameters
from ...steps.footsteps import FootstepPlan
from ...steps.reference import ZmpReference, zmp_reference
from ...trajectory import WalkTrajectory
from ..streaming_run import truncate_reference
from .diagnostics import cycle_diagnostics


class WalkResults:
    """The results of a :class:`~mpcwalk.com.velocity.walker.VelocityWalker` (mixin).

    They need the whole walk: with ``history_seconds`` set they raise
    :class:`~mpcwalk.errors.MpcwalkError` (the walker's ``records`` hold the last seconds).
    """

    def _whole_walk(self, what: str) -> None:
        if self.history_seconds is not None:
            raise MpcwalkError(f"{what} needs the whole walk, and this VelocityWalker keeps the last "
                               f"history_seconds = {self.history_seconds:g} s only: read "
                               "walker.records, collect on_cycle's records, or walk with "
                               "history_seconds=None")

    @property
    def plan(self) -> FootstepPlan:
        """The footsteps chosen so far (the standing left foot alone before the walk starts)."""
        self._whole_walk("the plan")
        left, right = self.standing
        return FootstepPlan(left, right, tuple(self.supports) or (left,))

    def reference_parameters(self) -> WalkingParameters:
        """The walking parameters whose schedule of :attr:`plan` is the walk's (see :meth:`reference`).

        The initial phase ends at the first ZMP shift; the final phase lasts until the last
        sample walked (when the walk has stopped), so that ``zmp_reference(plan, params)`` of a
        stopped walk has exactly the samples walked.

        Raises:
            CommandError: Before the first cycle.
        """
        self._whole_walk("reference_parameters()")
        count, period = self.sample, self.params.sampling_period
        if count == 0:
            raise CommandError("trajectory", "no cycle has run yet: call advance() first")
        step = self.double + self.single
        initial = max(count * period, self.params.preview_time) if self.start is None else (
            self.start * period)
        final = period
        if self.final is not None:
            final = max(1, count - (self.start + self.final * step + self.double)) * period
        return replace(self.params, initial_phase_time=initial, final_phase_time=final)

    def reference(self) -> ZmpReference:
        """The reference of the samples walked: phases, feet and polygons of the chosen plan.

        Built by :func:`~mpcwalk.steps.reference.zmp_reference` from :attr:`plan` and
        :meth:`reference_parameters`; its ZMP is the centring reference the QP tracked.

        Raises:
            CommandError: Before the first cycle.
        """
        params = self.reference_parameters()
        reference = truncate_reference(zmp_reference(self.plan, params), self.sample)
        return replace(reference, zmp=np.array(self._centres[: self.sample]))

    def landed_at(self) -> int | None:
        """Sample at which the last step lands (the end of its single support), once it has begun."""
        if self.final is None:
            return None
        return self.start + (self.final - 1) * (self.double + self.single) + self.double + self.single

    def trajectory(self) -> WalkTrajectory:
        """The samples walked so far as a :class:`~mpcwalk.trajectory.WalkTrajectory`.

        ``diagnostics`` holds per cycle ``cycle_times``, ``build_times``, ``solve_times`` [s],
        ``statuses``, ``iterations``, ``active_rows``, ``rows``, ``footstep_variables`` and
        ``commands``, and the settings.
        """
        self._whole_walk("trajectory()")
        reference = self.reference()
        diagnostics = cycle_diagnostics(self._cycles, self.qp, self.m)
        diagnostics["plan"] = self.plan
        return WalkTrajectory.from_states(reference, np.concatenate(self._states),
                                          np.concatenate(self._jerks), self.name, diagnostics)

