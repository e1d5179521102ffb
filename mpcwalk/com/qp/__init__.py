"""The constrained QP behind :class:`~mpcwalk.com.mpc.QpWalkingMpc`.

A pipeline of plain values, one module per step:

- :mod:`~mpcwalk.com.qp.params`: :class:`QpParameters` (period, horizon, cost, constraints, solver);
- :mod:`~mpcwalk.com.qp.problem`: condensed prediction matrices (:func:`prediction`), the costs
  (:func:`preview_cost`, :func:`herdt_cost`) and the per-cycle data (:class:`CycleData`);
- :mod:`~mpcwalk.com.qp.sampling`: where the ZMP is constrained (:class:`KeySampler`);
- :mod:`~mpcwalk.com.qp.constraints`: support-polygon rows and terminal conditions;
- :mod:`~mpcwalk.com.qp.condensed`: :class:`QpProblem` of one cycle and its builder;
- :mod:`~mpcwalk.com.qp.workspace`: the persistent proxsuite workspace with its cold fallback;
- :mod:`~mpcwalk.com.qp.backends`, :mod:`~mpcwalk.com.qp.casadi_backend`: qpsolvers and casadi;
- :mod:`~mpcwalk.com.qp.solution`: :class:`QpSolution` with its diagnostics.
"""

from .backends import ProxsuiteBackend, QpsolversBackend
from .condensed import CondensedQp, QpProblem
from .factory import make_backend
from .params import ConstraintSampling, CostKind, QpParameters, TerminalCondition
from .problem import CycleData, Prediction, herdt_cost, prediction, preview_cost
from .sampling import KeySampler
from .solution import QpSolution
from .workspace import ProxsuiteWorkspace

__all__ = [
    "CondensedQp",
    "ConstraintSampling",
    "CostKind",
    "CycleData",
    "KeySampler",
    "Prediction",
    "ProxsuiteBackend",
    "ProxsuiteWorkspace",
    "QpParameters",
    "QpProblem",
    "QpSolution",
    "QpsolversBackend",
    "TerminalCondition",
    "herdt_cost",
    "make_backend",
    "prediction",
    "preview_cost",
]
