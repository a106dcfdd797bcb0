"""Both iPod generations, replayed from their own source (robots_firmware/server/ipods.py),
run a full trial against the server in their dialect and every reply they
get is one their code applies or ignores, never one that would crash it;
against the other generation's dialect they break as their code says they
would. All traffic is to 127.0.0.1; robot time runs faster than wall time."""

import csv
import plistlib
from collections import Counter

import numpy as np
import pytest
from server_support import memory_dir, running_server

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.robots_firmware.server.inputs import load_server_config
from heteroswarm.robots_firmware.server.ipods import (
    APPLIED,
    CRASH,
    IGNORED,
    Arena,
    CommitWatch,
    Ipod2013,
    Ipod2015,
    Replay,
    summary,
)

MACS = ["00:1E:C2:B4:2A:1F", "00:1E:C2:B4:2A:20"]
# The sample evolvedParameters.plist of iAnt-Sim-CLI (robots facts section 3), all 8 keys.
SAMPLE_PLIST = {
    "informedSearchCorrelationDecayRate": 0.2517, "pheromoneDecayRate": 0.00828,
    "pheromoneLayingRate": 4.42, "searchGiveUpProbability": 0.00077, "siteFidelityRate": 3.533,
    "stepSizeVariation": 0.970, "travelGiveUpProbability": 0.3228,
    "uninformedSearchCorrelation": 0.2799,
}
TRIAL_2015_S = 40 * 60.0  # past 2^31 us = 35.8 min, where the iPod's %d goes negative
TRIAL_2013_S = 30 * 60.0  # the paper's trial


@pytest.fixture
def fast_path(tmp_path):
    """A replay sends thousands of lines one at a time, each fsynced before its reply."""
    with memory_dir(tmp_path) as path:
        yield path


def plist_config(tmp_path):
    path = tmp_path / "evolvedParameters.plist"
    path.write_bytes(plistlib.dumps(SAMPLE_PLIST, fmt=plistlib.FMT_XML))
    return load_server_config("testbed", path)


def arena(seed, centres, per_cluster=12, radius=25.0):
    return Arena.clusters(np.random.default_rng(seed), centres, per_cluster, radius)


def replay(tmp_path, cfg, robots, until_s, dialect, name="t"):
    # every line gives a row (the replay waits for it), refused ones too
    with running_server(tmp_path / name, cfg, dialect=dialect, seed=7, refused_per_s=10**9) as srv:
        watch = CommitWatch()
        srv.server.add_listener(watch)
        transcript = Replay(srv.address, watch, srv.clock).run(robots, until_s)
        found = set(srv.trial.found)
        laid = srv.trial.store.laid
    print(f"{type(robots[0]).__name__} x{len(robots)}, {until_s / 60:g} min, dialect {dialect}:",
          summary(transcript), f"finds {sum(len(r.finds) for r in robots)}, pheromones laid {laid}")
    return transcript, found, laid, srv.dir


def replies(transcript, robot=None):
    return [e for e in transcript if e.reply is not None and (robot is None or e.robot == robot)]


def events(path):
    with open(path / "events.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def ipods_2015(seed, tags):
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
    return [Ipod2015(mac, tags, rng, start_s=3.0 * i) for i, (mac, rng) in enumerate(zip(MACS, rngs))]


def robots_2013(seed, tags):
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
    return [Ipod2013(mac, tags, rng, start_s=3.0 * i) for i, (mac, rng) in enumerate(zip(MACS, rngs))]


CENTRES_2015 = [(90, 0), (0, 110), (-80, -60), (60, -100)]
CENTRES_2013 = [(60, 30), (-50, 60), (-40, -70), (70, -50)]


def test_a_2015_ipod_runs_a_full_trial_clean_against_the_2015_dialect(fast_path):
    tmp_path = fast_path
    cfg = plist_config(tmp_path)
    tags = arena(1, CENTRES_2015)
    robots = ipods_2015(2, tags)
    transcript, found, laid, path = replay(tmp_path, cfg, robots, TRIAL_2015_S, "2015")
    got = replies(transcript)
    assert got and not [e for e in got if e.outcome == CRASH]
    assert not [e for e in got if e.reply.startswith("error")]
    kinds = Counter((e.reply.split(",")[0], e.outcome) for e in got)
    # every reply is one of the three its code handles; "ok" is never sent
    assert set(k for k, _ in kinds) <= {"parameters", "tag", "pheromone"}
    for r in robots:
        # the plist's five values, applied unchanged (as float32) at connect
        assert r.applied_parameters == 1
        want = {k: float(np.float32(SAMPLE_PLIST[k])) for k in r.parameters}
        assert r.parameters == want
        # every home answered, and the answer started the next trip
        homes = [e for e in replies(transcript, r.mac) if e.reply.startswith("pheromone")]
        assert len(homes) == r.homes and all(e.outcome == APPLIED for e in homes)
    finds = [t for r in robots for t in r.finds]
    assert finds and set(finds) == found and laid > 0
    # the iPod's clock went negative after 35.8 min, and the server took it
    rows = events(path)
    stamps = [int(r["t_us"]) for r in rows if r["kind"] in ("status", "home", "tag")]
    assert min(stamps) < 0 < max(stamps)
    assert not [r for r in rows if r["kind"] == "error"]
    # tags reported new were new when asked; a find is logged with the iPod's count
    tag_rows = [r for r in rows if r["kind"] == "tag"]
    assert all(int(r["neighbours"]) >= 1 for r in tag_rows)  # the found tag is in its count


def test_a_2013_robot_runs_a_full_trial_clean_against_the_2013_dialect(fast_path):
    tmp_path = fast_path
    cfg = load_config("testbed")
    tags = arena(3, CENTRES_2013, per_cluster=8, radius=16.0)
    robots = robots_2013(4, tags)
    transcript, found, laid, path = replay(tmp_path, cfg, robots, TRIAL_2013_S, "2013")
    got = replies(transcript)
    assert got and all(e.outcome == APPLIED for e in got), [e for e in got if e.outcome != APPLIED][:3]
    assert {e.reply.split(",")[0] for e in got} <= {"tag", "pheromone"}  # no parameters, no ok
    sent = [e.sent for e in transcript if e.sent is not None]
    queries = [s for s in sent if s.count(",") == 1]
    assert len([e for e in got if e.reply.startswith("tag,")]) == len(queries)  # each answered
    finds = [t for r in robots for t in r.finds]
    assert finds and set(finds) == found
    rows = events(path)
    assert not [r for r in rows if r["kind"] == "error"]
    homes = [r for r in rows if r["kind"] == "home"]
    # a home with no pheromone was answered with nothing, one with a pheromone with it
    assert {r["reply"] == "" for r in homes} == {True, False}
    # the robot's file holds every status line, under its name (the MAC without a table)
    for mac in MACS:
        lines = (path / f"{mac.replace(':', '-')}.csv").read_text().splitlines()
        want = [r["line"] for r in rows if r["mac"] == mac and r["kind"] in ("status", "tag", "home")]
        assert lines == want and len(lines) > 100


def test_a_2015_ipod_crashes_on_the_2013_dialect_s_tag_reply(fast_path):
    tmp_path = fast_path
    """tag,new (one field) is read at index 1 by Forage.mm:277: NSRangeException."""
    cfg = load_config("testbed")  # iant13: what the 2013 dialect serves
    robots = ipods_2015(2, arena(1, CENTRES_2015))
    transcript, *_ = replay(tmp_path, cfg, robots, 600.0, "2013")
    crashes = [e for e in replies(transcript) if e.outcome == CRASH]
    assert crashes and crashes[0].reply in ("tag,new", "tag,old")
    assert all(r.applied_parameters == 0 for r in robots)  # the 2013 server sends none


def test_a_2013_robot_never_learns_a_tag_s_status_from_the_2015_dialect(fast_path):
    tmp_path = fast_path
    """tag,<id>,new has three fields: Communication.m:147-153 takes only pheromone there."""
    cfg = plist_config(tmp_path)
    robots = robots_2013(4, arena(3, CENTRES_2013, per_cluster=8, radius=16.0))
    transcript, found, *_ = replay(tmp_path, cfg, robots, 600.0, "2015")
    got = replies(transcript)
    tag_replies = [e for e in got if e.reply.startswith("tag,")]
    assert tag_replies and all(e.outcome == IGNORED for e in tag_replies)
    assert [e.outcome for e in got if e.reply.startswith("parameters,")] == [IGNORED] * 2
    assert all(r.finds == [] for r in robots) and found == set()


def test_the_testbed_s_ten_values_are_ignored_by_a_2015_ipod(fast_path):
    tmp_path = fast_path
    """Issue 19 item 1: a 10-value parameters line leaves the iPod on its
    defaults (Forage.mm:257); the 2015 dialect refuses such a set at start."""
    cfg = load_config("testbed")
    robots = ipods_2015(5, arena(1, CENTRES_2015))
    defaults = dict(robots[0].parameters)
    transcript, *_ = replay(tmp_path, cfg, robots, 60.0, "heteroswarm")
    first = next(e for e in replies(transcript, MACS[0]) if e.reply.startswith("parameters,"))
    assert first.reply.count(",") == 10 and first.outcome == IGNORED
    assert robots[0].parameters == defaults
    from heteroswarm.abm.errors import ConfigError

    with pytest.raises(ConfigError, match="--dialect 2015 cannot serve the iant13 parameter set"):
        replay(tmp_path, cfg, robots, 60.0, "2015", name="refused")
