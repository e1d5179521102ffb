"""The QP back end named by :attr:`QpParameters.solver <mpcwalk.com.qp.params.QpParameters.solver>`."""

from __future__ import annotations

from ...errors import ParameterError
from ...optional import import_optional
from .backends import ProxsuiteBackend, QpsolversBackend
from .condensed import CondensedQp
from .params import QpParameters

#: The back ends of mpcwalk's own, by name; any other name is a qpsolvers back end.
OWN_SOLVERS = ("daqp", "proxsuite", "daqp-direct", "casadi")


def solver_names() -> list[str]:
    """Every name :func:`make_backend` accepts here: :data:`OWN_SOLVERS`, then qpsolvers' installed."""
    import qpsolvers

    others = [name for name in qpsolvers.available_solvers if name not in OWN_SOLVERS]
    return [*OWN_SOLVERS, *others, *(f"qpsolvers:{name}" for name in qpsolvers.available_solvers)]


def make_backend(solver: str, condensed: CondensedQp, qp_params: QpParameters):
    """The back end named ``solver``: ``'proxsuite'``, ``'casadi'``, ``'daqp-direct'``, qpsolvers'.

    ``'daqp'`` (the default of :class:`QpParameters`) is not built here: the controller solves it
    on its own buffers (:mod:`mpcwalk.com.qp.fast`); ``'qpsolvers:NAME'`` names a qpsolvers back
    end explicitly (``'qpsolvers:daqp'``).
    """
    if solver.startswith("qpsolvers:") and solver in solver_names():
        return QpsolversBackend(condensed, qp_params, solver.split(":", 1)[1])
    if solver == "proxsuite":
        return ProxsuiteBackend(condensed, qp_params)
    if solver == "casadi":
        from .casadi_backend import CasadiBackend

        return CasadiBackend(condensed, qp_params)
    if solver == "daqp-direct":
        import_optional("daqp", "daqp", "solvers")
        from .daqp_backend import DaqpBackend

        return DaqpBackend(condensed, qp_params)
    if solver not in solver_names():
        raise ParameterError("solver", solver, f"one of {', '.join(solver_names())} (installed here; "
                             "pip install 'mpcwalk[solvers]' for more)")
    return QpsolversBackend(condensed, qp_params, solver)
