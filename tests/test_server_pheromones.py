"""The server's pheromones behave as the model's and as the original servers':
roulette frequencies match the decayed weights (chi-square against the
closed forms of simulator facts 1.5 and 2.4), each roulette draw picks the
waypoint the rule names (the uniform recomputed with the plain-Python PCG32
and looked up in the weights' cumulative sums worked out here), the laying
draw lays at the rate of its rule (scipy's Poisson CDF, the linear rule,
the 2013 server's [0, 2) draw), weak pheromones are forgotten at the
predicted tick, drone waypoints never decay, and a seed fixes every draw."""

import math

import numpy as np
import pytest
from scipy import stats

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.abm.rng import PCG32
from heteroswarm.robots_firmware.server.trial import Trial

MACS = [f"02:00:00:00:00:{i:02X}" for i in range(8)]


def config(controller, **params):
    return load_config("testbed", {"controller": controller, "drone.waypoint_weight": 1.0,
                                   **{f"parameters.{k}": v for k, v in params.items()}})


def base_tick(cfg) -> float:
    """The time base (s) the parameter set's per-tick rates are counted in."""
    return float(cfg.parameters_tick_s)


def say(trial, line, t):
    out = trial.handle(line, None, t)
    assert not out.error, out.reply
    return out


def registered(cfg, seed=0, n=8, dialect="heteroswarm", laying="original"):
    trial = Trial(cfg, seed, dialect=dialect, laying=laying)
    for mac in MACS[:n]:
        say(trial, mac, 0.0)
    return trial


LAID_AT = [0.0, 20.0, 40.0, 60.0]  # s; robot pheromones at x = 10, 20, 30, 40 cm
NOW = 100.0


def lay_four_and_a_waypoint(trial):
    for i, t in enumerate(LAID_AT):
        say(trial, f"{MACS[i]},1,{10 * (i + 1)},0,tag,{i},2,1", t)
        say(trial, f"{MACS[i]},2,0,0,home", t)
    say(trial, "roundel,50,0", 80.0)


def decayed_weights(controller, rate, cfg):
    """The five weights at NOW from the closed forms: cpfa7 w exp(-lambda dt),
    iant13 w (1 - r)^dt, dt in ticks of the set's base (facts 2.4, 1.5, 1.9),
    rounded to the world ticks the server counts in; the drone's never decays."""
    dt0, tick = base_tick(cfg), cfg["tick_s"]
    ticks = [round(NOW / tick) - round(t / tick) for t in LAID_AT]
    if controller == "cpfa7":
        w = [math.exp(-rate * k * tick / dt0) for k in ticks]
    else:
        w = [(1.0 - rate) ** (k * tick / dt0) for k in ticks]
    return np.array(w + [cfg["drone.waypoint_weight"]])


@pytest.mark.parametrize("controller, params", [
    ("cpfa7", {"pheromoneDecayRate": 0.01}),
    ("iant13", {"decayRate": 0.01}),
])
def test_roulette_frequencies_match_the_decayed_weights(controller, params):
    cfg = config(controller, **params)
    trial = registered(cfg, seed=11)
    lay_four_and_a_waypoint(trial)
    weights = decayed_weights(controller, next(iter(params.values())), cfg)
    n = 20000
    replies = [say(trial, f"{MACS[5]},3,0,0,home", NOW).reply for _ in range(n)]
    keys = [f"pheromone,{10 * (i + 1)},0" for i in range(5)]
    counts = np.array([replies.count(k) for k in keys])
    assert counts.sum() == n
    assert stats.chisquare(counts, n * weights / weights.sum()).pvalue > 1e-3


@pytest.mark.parametrize("controller, params", [
    ("cpfa7", {"pheromoneDecayRate": 0.02}),
    ("iant13", {"decayRate": 0.02}),
])
def test_each_roulette_draw_picks_the_waypoint_its_uniform_falls_on(controller, params):
    """The roulette of the original servers (S15 PheromoneController.m:204-221):
    u = U * (sum of weights), the first waypoint whose running sum passes u.
    The uniform is recomputed from the stream's state with the plain-Python
    PCG32 (a multiple of 2**-24 from the top 24 bits), the running sums from
    the closed-form weights; every draw must agree."""
    cfg = config(controller, **params)
    trial = registered(cfg, seed=4)
    lay_four_and_a_waypoint(trial)
    cum = np.cumsum(decayed_weights(controller, next(iter(params.values())), cfg))
    for _ in range(500):
        state, inc = (int(v) for v in trial.store.stream[0])
        u = (PCG32(state, inc).next_u32() >> 8) / 2.0**24
        k = int(np.searchsorted(cum, u * cum[-1], side="right"))
        got = say(trial, f"{MACS[5]},3,0,0,home", NOW).reply
        assert got == f"pheromone,{10 * (k + 1)},0", (u, cum, got)


def linear(n, t, c):
    return n / t + c


@pytest.mark.parametrize("dialect, controller, params, laying, prob", [
    # the model's rules: cpfa7 PoissonCDF(n + 1) on the model's count, iant13 n/t + c
    ("heteroswarm", "cpfa7", {"pheromoneLayingRate": 2.0}, "original",
     lambda n: stats.poisson.cdf(n + 1, 2.0)),
    ("heteroswarm", "iant13", {"densityThreshold": 4.0, "densityConstant": 0.1}, "original",
     lambda n: min(linear(n, 4.0, 0.1), 1.0)),
    # the 2015 server: PoissonCDF(n) on the iPod's count, which holds the found tag
    # (S15 PheromoneController.m:76, I15 Forage.mm:66-67); the model's rule on the
    # model's count (n - 1) is the same probability
    ("2015", "cpfa7", {"pheromoneLayingRate": 2.0}, "original", lambda n: stats.poisson.cdf(n, 2.0)),
    ("2015", "cpfa7", {"pheromoneLayingRate": 2.0}, "model",
     lambda n: stats.poisson.cdf(max(n - 1, 0) + 1, 2.0)),
    # the 2013 server: (float)arc4random()/INT_MAX <= n/t + c, a uniform on [0, 2)
    # (S13 ABSServerController.m:316); the model's rule draws on [0, 1)
    ("2013", "iant13", {"densityThreshold": 4.0, "densityConstant": 0.1}, "original",
     lambda n: min(linear(n, 4.0, 0.1) / 2.0, 1.0)),
    ("2013", "iant13", {"densityThreshold": 4.0, "densityConstant": 0.1}, "model",
     lambda n: min(linear(n, 4.0, 0.1), 1.0)),
])
def test_the_server_lays_at_the_rate_of_its_laying_rule(dialect, controller, params, laying, prob):
    """Finds without a laying decision: the server draws it, one uniform of
    the robot's stream per find."""
    trial = registered(config(controller, **params), seed=5, dialect=dialect, laying=laying)
    status = "," if dialect != "2013" else ""
    m, ns = 3000, range(1, 6)
    for n in ns:
        laid = sum(say(trial, f"{MACS[n]},1,5,5,tag,{n * m + k},{n}", 1.0).record["laid"]
                   for k in range(m))
        p = prob(n)
        if p >= 1.0:
            assert laid == m
            continue
        assert stats.binomtest(laid, m, p).pvalue > 1e-3 / len(ns), (n, laid, p)
    assert say(trial, f"{MACS[1]},2,0,0{status}", 2.0).kind == "status"


def test_the_2013_draw_is_the_original_s_not_the_model_s():
    """n = 2, t = 4, c = 0.1: the 2013 server lays with chance 0.3 (U[0, 2) <=
    0.6), the model with 0.6; 4000 finds tell them apart."""
    cfg = config("iant13", densityThreshold=4.0, densityConstant=0.1)
    rates = {}
    for laying in ("original", "model"):
        trial = registered(cfg, seed=9, dialect="2013", laying=laying)
        rates[laying] = sum(say(trial, f"{MACS[0]},1,5,5,tag,{k},2", 1.0).record["laid"]
                            for k in range(4000)) / 4000
    assert abs(rates["original"] - 0.3) < 0.03 and abs(rates["model"] - 0.6) < 0.03


def test_weak_pheromones_are_forgotten_at_the_predicted_time():
    """exp(-0.05 t / dt0) first drops below 0.001 in the world tick after
    t = ln(1000) dt0 / 0.05 (69.08 s for dt0 = 0.5 s)."""
    cfg = config("cpfa7", pheromoneDecayRate=0.05)
    dt0, tick = base_tick(cfg), cfg["tick_s"]
    k = math.ceil(math.log(1.0 / cfg["pheromones.removal_threshold"]) * dt0 / 0.05 / tick)
    for t, alive in (((k - 1) * tick, True), (k * tick, False)):
        trial = registered(cfg, n=2)
        say(trial, f"{MACS[0]},1,30,40,tag,1,0,1", 0.0)
        say(trial, f"{MACS[0]},2,0,0,home", 0.0)
        reply = say(trial, f"{MACS[1]},3,0,0,home", t).reply
        assert reply == ("pheromone,30,40" if alive else "pheromone")


def test_drone_waypoints_never_decay():
    cfg = config("cpfa7", pheromoneDecayRate=20.0)
    trial = registered(cfg, n=2)
    say(trial, f"{MACS[0]},1,30,40,tag,1,0,1", 0.0)
    say(trial, f"{MACS[0]},2,0,0,home", 0.0)
    say(trial, "roundel,-70,15", 0.0)
    for t in (1.0, 1e3, 1e5):
        assert say(trial, f"{MACS[1]},3,0,0,home", t).reply == "pheromone,-70,15"
    assert len(trial.store) == 1


@pytest.mark.parametrize("dialect", ["2015", "heteroswarm"])
def test_a_seed_fixes_the_server_s_draws_and_another_seed_changes_them(dialect):
    cfg = config("cpfa7", pheromoneLayingRate=1.0, pheromoneDecayRate=0.0)

    def replies(seed):
        trial = registered(cfg, seed=seed, n=4, dialect=dialect)
        out = []
        for j in range(200):
            mac = MACS[j % 4]
            out.append(say(trial, f"{mac},1,{j},{-j},tag,{j},{j % 3 + 1}", float(j)).record["laid"])
            out.append(say(trial, f"{mac},2,0,0,home", float(j)).reply)
        return out

    assert replies(5) == replies(5)
    assert replies(5) != replies(6)
