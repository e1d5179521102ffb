"""Footsteps to ZMP reference: the footstep stack, arcs, text commands, support phases, reference.

Data flow inside the stage: :mod:`~mpcwalk.steps.footsteps` and :mod:`~mpcwalk.steps.arcs` build
a :class:`~mpcwalk.steps.footsteps.FootstepPlan` (the seed's ``stepseq``, ``arc``,
``arccentered``, ``lastsupport``; :mod:`~mpcwalk.steps.commands` is the text adapter over them);
:mod:`~mpcwalk.steps.schedule` turns it into support phases and polygons, and
:mod:`~mpcwalk.steps.reference` samples the ZMP reference and the feet every period.
Imports only the root modules.
"""
