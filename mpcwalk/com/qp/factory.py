"""The QP back end named by :attr:`QpParameters.solver <mpcwalk.com.qp.params.QpParameters.solver>`."""

from __future__ import annotations

from .backends import ProxsuiteBackend, QpsolversBackend
from .condensed import CondensedQp
from .params import QpParameters


def make_backend(solver: str, condensed: CondensedQp, qp_params: QpParameters):
    """The back end named ``solver``: ``'proxsuite'``, ``'casadi'``, ``'daqp-direct'``, qpsolvers'."""
    if solver == "proxsuite":
        return ProxsuiteBackend(condensed, qp_params)
    if solver == "casadi":
        from .casadi_backend import CasadiBackend

        return CasadiBackend(condensed, qp_params)
    if solver == "daqp-direct":
        from .daqp_backend import DaqpBackend

        return DaqpBackend(condensed, qp_params)
    return QpsolversBackend(condensed, qp_params, solver)
