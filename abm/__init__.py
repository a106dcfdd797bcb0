"""heteroswarm's foraging ABM: the iAnt arena with its drone (paper section 4).

Public API::

    from abm import load_config, simulate
    cfg = load_config("testbed", ["drone.enabled=false"])
    result = simulate(cfg, replicates=10, seed=1, jobs=2)
    result.runs        # one row per replicate (abm.simulate.RUN_COLUMNS)
    result.summary()   # mean and standard error

Nothing in this package imports ``evolve`` or ``analysis``.
"""

from abm.config import Config, load_config, load_parameter_file
from abm.errors import ConfigError
from abm.params import CPFA7, IANT13, RULE_SETS, rule_set
from abm.simulate import SimulationResult, run_once, simulate, summarize
from abm.world import build_world

__all__ = [
    "CPFA7",
    "IANT13",
    "RULE_SETS",
    "Config",
    "ConfigError",
    "SimulationResult",
    "build_world",
    "load_config",
    "load_parameter_file",
    "rule_set",
    "run_once",
    "simulate",
    "summarize",
]
