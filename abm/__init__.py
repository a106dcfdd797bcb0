"""heteroswarm's agent-based models: the worlds and what they share.

Worlds, each in its own package: :mod:`abm.foraging` (the iAnt arena with
its drone, paper section 4) and :mod:`abm.coverage` (relays, mobile sensors
and manipulators kept connected, paper section 3); :mod:`abm.worlds` loads a
config of either. Shared by every world, one concern per module:
:mod:`abm.rng` (the portable PCG32 generator of kernels, reference and
firmware), :mod:`abm.seeding` (SeedSequence normalisation and children),
:mod:`abm.fields` (validated config fields, TOML, ``--set``),
:mod:`abm.io` (atomic writes, Parquet with provenance), :mod:`abm.stats`
(standard errors) and :mod:`abm.errors`.

Public API (imported lazily, so ``import abm.seeding`` compiles nothing)::

    from abm import load_config, simulate
    cfg = load_config("testbed", ["drone.enabled=false"])
    result = simulate(cfg, replicates=10, seed=1, jobs=2)
    result.runs        # one row per replicate (abm.foraging.simulate.RUN_COLUMNS)
    result.summary()   # mean and standard error

Nothing in this package imports ``evolve``, ``analysis`` or ``heteroswarm``.
"""

from __future__ import annotations

import importlib

# name -> module that defines it
_EXPORTS = {
    "ConfigError": "abm.errors",
    "Config": "abm.foraging.config",
    "load_config": "abm.foraging.config",
    "load_parameter_file": "abm.foraging.config",
    "CPFA7": "abm.foraging.params",
    "IANT13": "abm.foraging.params",
    "RULE_SETS": "abm.foraging.params",
    "rule_set": "abm.foraging.params",
    "SimulationResult": "abm.foraging.simulate",
    "run_once": "abm.foraging.simulate",
    "simulate": "abm.foraging.simulate",
    "summarize": "abm.foraging.simulate",
    "build_world": "abm.foraging.world",
    "read_metadata": "abm.io",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'abm' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
