"""Evolution of controller parameters (DESIGN.md section 6; issue 3).

Modules, one concern each: :mod:`evolve.presets` (GA settings, ``iant2013`` and
``default``), :mod:`evolve.operators` (seeded selection, crossover, mutation),
:mod:`evolve.objective` (what is maximised), :mod:`evolve.parallel` (joblib
evaluation on loky, Dask or Ray), :mod:`evolve.loop` (the generational loop,
checkpoint and resume), :mod:`evolve.rundir` (the run directory),
:mod:`evolve.command` (``heteroswarm evolve``) and :mod:`evolve.demo`
(``heteroswarm demo``). Entry point: :func:`evolve.loop.evolve`.
"""
