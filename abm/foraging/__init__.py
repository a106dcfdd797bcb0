"""The foraging world: iAnt ground robots running the central-place foraging
algorithm on a grid, with pheromone waypoints held by a server and an aerial
drone that reports tag clusters (paper section 4; DESIGN.md sections 1-4).

Modules: :mod:`~abm.foraging.params` (the controllers' parameter schema),
:mod:`~abm.foraging.config` (fields, presets, parameter files),
:mod:`~abm.foraging.layouts` (tag layouts), :mod:`~abm.foraging.world`
(units to cells and ticks, state allocated once), :mod:`~abm.foraging.kernels`
(the compiled run), :mod:`~abm.foraging.simulate` (seeded replicates, tidy
tables) and :mod:`~abm.foraging.reference` (the plain-Python oracle).
"""
