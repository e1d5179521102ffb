"""The constrained QP behind :class:`~mpcwalk.mpc.QpWalkingMpc`.

A pipeline of plain values, one module per step:

- :mod:`~mpcwalk.qp.params`: :class:`QpParameters` (period, horizon, cost, constraints, solver);
- :mod:`~mpcwalk.qp.problem`: condensed prediction matrices (:func:`prediction`), the costs
  (:func:`preview_cost`, :func:`herdt_cost`) and the per-cycle data (:class:`CycleData`);
- :mod:`~mpcwalk.qp.sampling`: where the ZMP is constrained (:class:`KeySampler`);
- :mod:`~mpcwalk.qp.constraints`: support-polygon rows and terminal conditions;
- :mod:`~mpcwalk.qp.condensed`: :class:`QpProblem` of one cycle and its builder;
- :mod:`~mpcwalk.qp.workspace`: the persistent proxsuite workspace with its cold fallback;
- :mod:`~mpcwalk.qp.backends`, :mod:`~mpcwalk.qp.casadi_backend`: qpsolvers and casadi;
- :mod:`~mpcwalk.qp.solution`: :class:`QpSolution` with its diagnostics.
"""

from .backends import ProxsuiteBackend, QpsolversBackend, make_backend
from .condensed import CondensedQp, QpProblem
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
