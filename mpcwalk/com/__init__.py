"""CoM generators on the cart-table model: preview control, the walking QP, online walking.

:mod:`~mpcwalk.com.cart_table` is the model, :mod:`~mpcwalk.com.preview` Kajita's LQ preview
control, :mod:`~mpcwalk.com.mpc` and :mod:`~mpcwalk.com.qp` the constrained QP on the same model,
:mod:`~mpcwalk.com.online` cycle-by-cycle walking with plan changes, and
:mod:`~mpcwalk.com.pipeline` the walk pipeline that the command line and the benchmarks share.
Imports the root modules and :mod:`mpcwalk.steps`.
"""
