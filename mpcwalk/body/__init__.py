"""Whole-body motion: robot descriptions, leg IK, placo IK, multibody ZMP, second preview stage.

:mod:`~mpcwalk.body.robots` reads the ``robots/`` folders, :mod:`~mpcwalk.body.leg_ik` is the
seed's closed-form leg IK, :mod:`~mpcwalk.body.wholebody` the placo whole-body IK (feet, CoM,
trunk, momentum), :mod:`~mpcwalk.body.multibody` the multibody ZMP with pinocchio,
:mod:`~mpcwalk.body.two_stage` the correction by a second preview stage and
:mod:`~mpcwalk.body.arm_swing` the arm-swing heuristic and walk modes. Imports the root modules,
:mod:`mpcwalk.steps` and :mod:`mpcwalk.com`.
"""
