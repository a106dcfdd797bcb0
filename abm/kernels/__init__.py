"""Compiled numba kernels of the foraging ABM (no Python per tick).

Each module holds plain ``@njit(cache=True)`` functions over state arrays,
named for what they advance. The Python in ``abm.world`` and ``abm.simulate``
validates the config, allocates the state once and calls
:func:`abm.kernels.foraging.run_foraging`.
"""
