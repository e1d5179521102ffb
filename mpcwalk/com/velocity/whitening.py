"""The velocity QP in whitened variables: the Hessian made the identity, shared by the back ends.

The condensed Hessian spans six decades: a footstep moved together with the ZMP around it costs
only the CoP centring ``beta`` (1e-6), a jerk the velocity terms (up to 0.2), so its smallest
eigenvalue is about 1e-6. A solver that stops on an absolute dual residual (proxsuite:
``|H z + g + C^T lambda| <= eps_abs``) then leaves the minimiser ``eps_abs / 1e-6`` off: 1e-5 m
on the footsteps at ``eps_abs = 1e-10``, where the active-set solvers (DAQP, qpOASES), which
solve the KKT system of their active set exactly, agree to 1e-11. The condensed back ends
therefore solve the same problem in ``w = L^T z`` with ``H = L L^T`` (Cholesky): Hessian the
identity, linear term ``L^{-1} g``, rows ``C L^{-T}``, bounds unchanged, ``z = L^{-T} w``. The
minimiser is the same; a dual residual of ``eps`` now means ``|w - w*| <= eps``.

``L`` and ``L^{-1}`` (32 to 40 variables) are computed by a small compiled kernel: LAPACK's
triangular solve through scipy wakes OpenBLAS's threads, which on a loaded machine costs
milliseconds at the 99th percentile (8 ms measured on the shared 2-core machine, against 10 us
for the kernel).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ...errors import NoSolutionFound
from ..qp.condensed import QpProblem
from ..qp.kernels import FASTMATH


@njit(cache=True, nogil=True, fastmath=FASTMATH)
def cholesky_factor(hessian, factor):  # pragma: no cover - compiled
    """Lower ``L`` of ``hessian = L L^T`` into ``factor`` (upper part zeroed); False if not PD."""
    n = hessian.shape[0]
    for j in range(n):
        pivot = hessian[j, j]
        for k in range(j):
            pivot -= factor[j, k] * factor[j, k]
        if not pivot > 0.0:
            return False
        diagonal = np.sqrt(pivot)
        factor[j, j] = diagonal
        for i in range(j + 1, n):
            value = hessian[i, j]
            for k in range(j):
                value -= factor[i, k] * factor[j, k]
            factor[i, j] = value / diagonal
            factor[j, i] = 0.0
    return True


@njit(cache=True, nogil=True)
def cholesky_inverse(hessian, out):  # pragma: no cover - compiled
    """Write ``L^{-1}`` of ``hessian = L L^T`` into ``out``; False if not positive definite."""
    n = hessian.shape[0]
    factor = np.zeros((n, n))
    if not cholesky_factor(hessian, factor):
        return False
    out[:, :] = 0.0
    for j in range(n):
        out[j, j] = 1.0 / factor[j, j]
        for i in range(j + 1, n):
            value = 0.0
            for k in range(j, i):
                value -= factor[i, k] * out[k, j]
            out[i, j] = value / factor[i, i]
    return True


@dataclass(frozen=True)
class WhitenedQp:
    """A QP in whitened variables ``w = L^T z`` (module docstring).

    Attributes:
        problem: The QP in ``w``: Hessian the identity, linear term ``L^{-1} g``, rows
            ``C L^{-T}``, bounds unchanged.
        inverse: ``L^{-1}``, inverse of the lower Cholesky factor of the physical Hessian.
    """

    problem: QpProblem
    inverse: np.ndarray

    def physical(self, w: np.ndarray) -> np.ndarray:
        """``z = L^{-T} w``."""
        return self.inverse.T @ w


def whiten(problem: QpProblem) -> WhitenedQp:
    """The same QP in whitened variables (no equality rows: the velocity QP has none).

    Raises:
        NoSolutionFound: If the Hessian is not positive definite.
    """
    size = len(problem.g)
    inverse = np.empty((size, size))
    if not cholesky_inverse(np.ascontiguousarray(problem.H), inverse):
        raise NoSolutionFound("NOT_CONVEX", None, problem, "the Hessian is not positive definite")
    whitened = QpProblem(np.eye(size), inverse @ problem.g, np.zeros((0, size)), np.zeros(0),
                         problem.C @ inverse.T, problem.l, problem.u)
    return WhitenedQp(whitened, inverse)
