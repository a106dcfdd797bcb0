"""The firmware on the simulated AVR decides as the numba kernel does: for the
same seed and inputs, 1000 decisions of each kind give the same yes/no answers
and turning angles within 1e-5 rad (in practice within 1e-7: the firmware
computes in float-float and prints 9 significant digits)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from heteroswarm.abm import rng
from heteroswarm.abm.foraging.kernels import decisions as dk
from heteroswarm.abm.foraging.params import CPFA7, IANT13, RULE_SETS
from heteroswarm.robots_firmware import protocol as pr
from heteroswarm.robots_firmware.testing import SimulatedBoard

KINDS = ("travel", "search", "turn", "lay", "fidelity", "follow")
# decisions of each kind: the defaults 1000 (issue 4), the other parameter sets and the
# seeds fewer (a float-float turn costs the simulated AVR ~30 ms of host CPU)
OTHER, SEEDS = 60, 20


def compare(link, rule_set, values, seed, per_kind, tmax=60, firmware_seed=None):
    """Interleave ``per_kind`` decisions of each kind, in a random order, on the
    firmware and in the kernel; return per kind [count, mismatches, worst |angle
    difference|, 'yes' answers (for turns: the largest |angle|)].
    ``firmware_seed``: seed the firmware with this instead (to show a wrong
    seed is caught)."""
    link.set_parameters(pr.parameters_line(rule_set, values))
    v64 = pr.robot_values(rule_set, values).astype(np.float64)  # what the robot holds
    link.seed(seed if firmware_seed is None else firmware_seed)
    st = rng.streams_array([rng.decision_stream(seed)])
    g = np.random.default_rng(seed)
    order = np.repeat(np.arange(len(KINDS)), per_kind)
    g.shuffle(order)
    cid = rule_set.id
    requests = []
    for k in order:
        kind = KINDS[k]
        if kind in ("travel", "turn"):
            args = (int(g.integers(0, 3)),)
            if kind == "turn":
                args += (int(g.integers(1 if cid == IANT13.id else 0, tmax)),)
        elif kind == "search":
            args = ()
        else:
            args = (int(g.integers(-1, 9)),)
        requests.append((kind, args))
    replies = link.command_many(",".join([kind, *map(str, args)]) for kind, args in requests)
    fns = {"travel": dk.travel_giveup, "search": dk.search_giveup, "turn": dk.turn_angle,
           "lay": dk.lay_pheromone, "fidelity": dk.site_fidelity, "follow": dk.follow_pheromone}
    stats = {k: [0, 0, 0.0, 0] for k in KINDS}
    for (kind, args), reply in zip(requests, replies):
        name, value = reply.split(",")
        assert name == kind, reply
        want = fns[kind](cid, v64, st, 0, *args)  # the kernel, in the same order
        s = stats[kind]
        s[0] += 1
        if kind == "turn":
            s[2] = max(s[2], abs(float(value) - want))
            s[3] = max(s[3], abs(float(value)))
        else:
            assert value in ("0", "1"), reply
            s[1] += (value == "1") != bool(want)
            s[3] += bool(want)
    if firmware_seed is None:  # both streams are still in step
        assert link.ask_bool("search", "search") == dk.search_giveup(cid, v64, st, 0)
    return stats


def run_case(name, values, seed, per_kind, tmax=60, firmware_seed=None):
    with SimulatedBoard("uno") as board:
        return compare(board.link, RULE_SETS[name], values, seed, per_kind, tmax, firmware_seed)


@pytest.fixture(scope="module")
def results(firmware_build):
    """All cases, two simulated boards at a time (each is one harness process)."""
    g = np.random.default_rng(2015)
    cases = {
        "iant13 defaults": ("iant13", IANT13.defaults(), 101, 1000, 60),
        "cpfa7 defaults": ("cpfa7", CPFA7.defaults(), 202, 1000, 60),
        # a GA-like genome, and the bounds: the widest turns (SD up to 4 pi)
        "iant13 random": ("iant13", IANT13.random(g), 303, OTHER, 60),
        "cpfa7 random": ("cpfa7", CPFA7.random(g), 404, OTHER, 60),
        "iant13 highs": ("iant13", np.where(np.arange(13) == IANT13.index("dirTimePow"), 0.01,
                                            IANT13.highs), 505, OTHER, 4),
        "cpfa7 highs": ("cpfa7", CPFA7.highs * np.where(np.arange(7) == CPFA7.index(
            "informedSearchCorrelationDecayRate"), 0.0, 1.0), 606, OTHER, 60),
        # 64-bit seeds (world.decision_seeds): above 2^32, above 2^63, the largest
        "seed 2^32 + 5": ("iant13", IANT13.defaults(), 2**32 + 5, SEEDS, 60),
        "seed 2^63 + 12345": ("cpfa7", CPFA7.defaults(), 2**63 + 12345, SEEDS, 60),
        "seed 2^64 - 1": ("iant13", IANT13.random(g), 2**64 - 1, SEEDS, 60),
        # the firmware given only the low 32 bits of 2^63 + 12345
        "seed 2^63 + 12345, low half": ("cpfa7", CPFA7.defaults(), 2**63 + 12345, SEEDS, 60,
                                        12345),
    }
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {k: pool.submit(run_case, *v) for k, v in cases.items()}
        return {k: f.result() for k, f in futures.items()}


@pytest.mark.parametrize("case", ["iant13 defaults", "cpfa7 defaults"])
def test_thousand_decisions_of_each_kind_agree(results, case):
    stats = results[case]
    for kind, (count, wrong, worst, yes) in stats.items():
        assert count == 1000, kind
        assert wrong == 0, (kind, wrong)
        if kind == "turn":
            assert worst < 1e-5, worst
            assert worst < 1e-6  # the float-float margin, far inside the requirement
        elif not (case.startswith("cpfa7") and kind == "search"):  # p_r = 0.00077
            assert 0 < yes < count, (kind, yes)  # both answers occur: not a constant


@pytest.mark.parametrize("case", ["iant13 random", "cpfa7 random", "iant13 highs", "cpfa7 highs"])
def test_other_parameter_sets_agree(results, case):
    """A GA-like genome and the widest turning SDs agree as well."""
    for kind, (count, wrong, worst, _) in results[case].items():
        assert count == OTHER and wrong == 0, (kind, wrong)
        assert worst < 1e-5, (kind, worst)


@pytest.mark.parametrize("case", ["seed 2^32 + 5", "seed 2^63 + 12345", "seed 2^64 - 1"])
def test_seeds_above_32_bits_decide_like_python(results, case):
    """Seeded with a 64-bit number, the firmware makes its decisions (SEEDS of each
    kind) exactly as abm.rng.decision_stream(seed) makes them in Python."""
    for kind, (count, wrong, worst, _) in results[case].items():
        assert count == SEEDS and wrong == 0, (kind, wrong)
        assert worst < 1e-6, (kind, worst)


def test_a_firmware_keeping_only_32_bits_would_be_caught(results):
    """The comparison can fail: seeded with the low half of 2^63 + 12345 (what
    a 32-bit seed would keep), the firmware's decisions are not Python's."""
    stats = results["seed 2^63 + 12345, low half"]
    assert stats["turn"][2] > 1e-3 or sum(s[1] for s in stats.values()) > 0


def test_wide_turns_were_exercised(results):
    """The bounds cases turned by more than 4 pi at times, where plain float32
    arithmetic would be off by about 1e-5 rad."""
    assert results["iant13 highs"]["turn"][3] > 4 * np.pi
    assert results["cpfa7 highs"]["turn"][3] == pytest.approx(np.pi)  # clipped


def test_near_ties_decide_like_the_kernel(firmware_build):
    """Probabilities built to sit within float32 rounding of the first draw:
    the AVR still answers as the float64 kernel, where plain float32
    arithmetic would not (the host-built check counts those)."""
    answers, naive_wrong = [], 0
    with SimulatedBoard("uno") as board:
        for seed in range(40):
            u = rng.PCG32(*rng.decision_stream(seed)).uniform()
            vec = IANT13.defaults()
            vec[IANT13.index("densityThreshold")] = 3.0
            vec[IANT13.index("densityConstant")] = float(np.float32(u - 1.0 / 3.0))
            v64 = pr.robot_values(IANT13, vec).astype(np.float64)
            board.link.set_parameters(pr.parameters_line(IANT13, vec))
            board.link.seed(seed)
            st = rng.streams_array([rng.decision_stream(seed)])
            want = dk.lay_pheromone(IANT13.id, v64, st, 0, 1)
            answers.append((board.link.ask_bool("lay,1", "lay"), want))
            naive = u < float(np.float32(np.float32(1) / np.float32(3) + np.float32(v64[8])))
            naive_wrong += naive != want
    assert all(got == want for got, want in answers)
    assert naive_wrong > 0 and 0 < sum(w for _, w in answers) < len(answers)
