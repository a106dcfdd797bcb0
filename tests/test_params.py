"""The parameter schema: the one place for names, units, bounds and defaults."""

import numpy as np
import pytest

from abm.errors import ConfigError
from abm.foraging.params import CPFA7, IANT13, RULE_SETS, rule_set

# iAnt-Sim's bestParameters.csv header (facts 1.7) and HEAD's (facts 2.7).
IANT13_CSV = ("decayRate,walkDropRate,searchGiveupRate,trailDropRate,dirDevConst,dirDevCoeff,"
              "dirTimePow,densityThreshold,densityConstant,densityPatchThreshold,"
              "densityPatchConstant,densityInfluenceThreshold,densityInfluenceConstant")
CPFA7_CSV = ("pheromoneDecayRate,travelGiveUpProbability,searchGiveUpProbability,"
             "uninformedSearchCorrelation,informedSearchCorrelationDecayRate,"
             "pheromoneLayingRate,siteFidelityRate")


def test_rule_sets_have_the_original_parameters_in_csv_order():
    assert ",".join(IANT13.names) == IANT13_CSV
    assert ",".join(CPFA7.names) == CPFA7_CSV
    assert IANT13.size == 13 and CPFA7.size == 7


@pytest.mark.parametrize("rs", list(RULE_SETS.values()), ids=list(RULE_SETS))
def test_defaults_lie_inside_bounds_and_every_field_is_documented(rs):
    for p in rs.params:
        assert p.low <= p.default <= p.high, p.name
        assert p.meaning and p.unit
    assert np.all(rs.lows < rs.highs)


def test_paper_robot_values_are_the_iant13_defaults():
    """The evolved values run on the physical iAnts (facts 1.9)."""
    d = IANT13.as_dict(IANT13.defaults())
    assert d["walkDropRate"] == 0.133447 and d["dirDevCoeff"] == 2.189899
    assert d["densityThreshold"] == 0.582126 and d["decayRate"] == 0.004753


@pytest.mark.parametrize("rs", list(RULE_SETS.values()), ids=list(RULE_SETS))
def test_random_genomes_stay_inside_bounds(rs):
    g = np.random.default_rng(1)
    for _ in range(200):
        v = rs.random(g)
        assert np.all(v >= rs.lows) and np.all(v <= rs.highs)


def test_vector_rejects_unknown_names_and_out_of_bounds_values():
    with pytest.raises(ConfigError, match=r"unknown parameter walkDrop for controller iant13"):
        IANT13.vector({"walkDrop": 0.1})
    with pytest.raises(ConfigError, match=r"walkDropRate = 1.5 is out of bounds; allowed range \[0, 1\]"):
        IANT13.vector({"walkDropRate": 1.5})
    with pytest.raises(ConfigError, match="must be a number"):
        CPFA7.vector({"siteFidelityRate": "high"})
    with pytest.raises(ConfigError, match="out of bounds"):
        CPFA7.vector({"siteFidelityRate": float("nan")})


def test_validate_vector_checks_length():
    with pytest.raises(ConfigError, match="expected 7 values for cpfa7"):
        CPFA7.validate_vector(np.zeros(13))


def test_rule_set_lookup():
    assert rule_set("cpfa7") is CPFA7
    with pytest.raises(ConfigError, match="allowed: iant13, cpfa7"):
        rule_set("cpfa9")
