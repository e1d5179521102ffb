"""Which capture points a fixed footstep sequence can still bring to rest (LIPM viability).

On the linear inverted pendulum (the cart-table model's dynamics, ``c'' = omega^2 (c - p)``,
``omega = sqrt(g / z_c)``) the capture point ``xi = c + c' / omega`` obeys
``xi' = omega (xi - p)``, so that

.. math::

    \\xi(t) = e^{\\omega t} \\Big( \\xi_0 - \\omega \\int_0^t e^{-\\omega s} p(s)\\, ds \\Big).

The CoM stays bounded if and only if the bracket vanishes as ``t -> oo``:
``xi_0 = omega int_0^oo e^{-omega s} p(s) ds`` (Pratt et al. 2006; Englsberger et al. 2011;
Wieber 2008 calls the set of such states the viability kernel of the walk). When the ZMP may lie
anywhere in ``[lo(s), hi(s)]`` along one world axis (the extent of the support polygon there),
the capture points that some admissible ZMP brings to rest form the interval

.. math::

    \\Big[ \\omega \\int_0^\\infty e^{-\\omega s} lo(s)\\, ds,\\;
           \\omega \\int_0^\\infty e^{-\\omega s} hi(s)\\, ds \\Big],

with the last support held for ever. For a single support held for ever it is the sole's own
extent, the classical capture-point condition. In the plane the ZMP must lie in the polygon, not
merely in its extent along each axis, so the interval is a necessary condition there: a capture
point outside it diverges whatever the controller does, on those footsteps. Any extra limit
(a finite horizon, a CoM acceleration bound, key samples) only narrows it.

The integral is exact over the phases of the schedule (the extent is constant over a phase):
``omega int_a^b e^{-omega s} ds = e^{-omega a} - e^{-omega b}``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..steps.reference import ZmpReference

AXES = {"x": 0, "y": 1}


def capture_interval(reference: ZmpReference, sample: int, axis: str, omega: float) -> tuple[float, float]:
    """The capture points along ``axis`` that the reference's supports can bring to rest.

    Args:
        reference: The ZMP reference; its phases' polygons are the supports, the last held
            for ever.
        sample: Row of the reference the capture point is taken at (time ``reference.time[sample]``).
        axis: ``"x"`` or ``"y"`` (world frame).
        omega: ``sqrt(g / z_c)`` [1/s].

    Returns:
        ``(lo, hi)`` [m], world frame: a capture point outside diverges on these footsteps.

    Raises:
        ParameterError: For an unknown axis, a non-positive ``omega`` or a sample out of range.
    """
    if axis not in AXES:
        raise ParameterError("axis", axis, "'x' or 'y'")
    if not (omega > 0.0 and math.isfinite(omega)):
        raise ParameterError("omega", omega, "a positive finite number [1/s]")
    if not 0 <= sample < reference.sample_count:
        raise ParameterError("sample", sample, f"a row of the reference, 0 .. {reference.sample_count - 1}")
    column = AXES[axis]
    period = reference.params.sampling_period
    first = int(reference.phase_index[sample])
    t_now = reference.time[sample]
    phases = reference.schedule.phases[first:]
    low = high = 0.0
    weight_start = 1.0  # e^{-omega (a - t_now)} at the start a of the phase's remaining part
    for position, phase in enumerate(phases):
        end = (phase.start_sample + phase.sample_count) * period
        last = position == len(phases) - 1
        weight_end = 0.0 if last else math.exp(-omega * max(end - t_now, 0.0))
        share = weight_start - weight_end
        low += share * float(np.min(phase.polygon[:, column]))
        high += share * float(np.max(phase.polygon[:, column]))
        weight_start = weight_end
    return low, high


def recoverable_velocity_errors(reference: ZmpReference, sample: int, axis: str, omega: float,
                                com_position: float, com_velocity: float) -> tuple[float, float]:
    """The largest CoM velocity errors, both ways along ``axis``, the footsteps can still catch.

    A velocity error ``dv`` moves the capture point by ``dv / omega``; the CoM state
    ``(com_position, com_velocity)`` at ``sample`` can take up to ``omega (hi - xi)`` forward and
    ``omega (xi - lo)`` backward, with ``(lo, hi)`` from :func:`capture_interval`. A negative
    value means the state already diverges.

    Returns:
        ``(towards_negative, towards_positive)`` [m/s].
    """
    low, high = capture_interval(reference, sample, axis, omega)
    xi = com_position + com_velocity / omega
    return omega * (xi - low), omega * (high - xi)
