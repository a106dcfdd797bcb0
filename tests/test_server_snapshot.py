"""Trial snapshots: a restart from the snapshot and the events after it
rebuilds exactly the state a replay of the whole log does (robots, tags, the
pheromone list and its log, every random stream), which is the state the
server had; a snapshot that does not match the log is ignored; the robot
files are made to agree with the log either way. (The restart time on a
large log is in make bench.)"""

import json

import pytest

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.robots_firmware.server.journal import TrialDirectory

MACS = [f"02:00:00:00:04:{i:02X}" for i in range(3)]
CFG = load_config("testbed", {"controller": "cpfa7", "parameters.pheromoneDecayRate": 0.05,
                              "drone.waypoint_weight": 1.0})


def lines(j0, j1):
    """Three robots' lines (2015 dialect) and a drone, for rounds j0 to j1."""
    for j in range(j0, j1):
        for k, mac in enumerate(MACS):
            yield mac if j == 0 else f"{mac},{j},{k},{j},"
            yield f"{mac},{100 * k + j}"
            yield f"{mac},{j},{10 * k + j % 7},{j % 5},tag,{100 * k + j},{1 + j % 4}"
            yield f"{mac},{j},0,0,home"
        if j % 10 == 3:
            yield f"roundel,{j},{-j}"


def feed(directory, trial, source, t0):
    """Handle and log lines as the server does, one second of trial time apart."""
    t = t0
    for line in source:
        out = trial.handle(line, None, t)
        assert not out.error, out.reply
        directory.journal.append({**out.record, "kind": out.kind, "line": line, "reply": out.reply,
                                  "elapsed_s": t, "received_utc": "2026-01-01T00:00:00+00:00"},
                                 out.tag_line)
        t += 1.0
    directory.journal.flush()
    return t


def crashed_trial(path):
    """A trial with a snapshot at its middle, then more events, then no clean close."""
    d, trial = TrialDirectory.open(path, CFG, seed=2, dialect="2015")
    t = feed(d, trial, lines(0, 40), 0.0)
    d.snapshots.write()
    feed(d, trial, lines(40, 70), t)
    state = json.loads(json.dumps(trial.state()))
    d.journal.close()  # the process dies here: no final snapshot, no closing summary
    return state


def reopen(path, log=None):
    log = [] if log is None else log
    d, trial = TrialDirectory.open(path, CFG, seed=2, dialect="2015", log=log.append)
    return d, trial, log


def test_a_restart_from_the_snapshot_rebuilds_the_state_a_full_replay_does(tmp_path):
    path = tmp_path / "t"
    state = crashed_trial(path)
    files = {f.name: f.read_bytes() for f in path.glob("02-*.csv")}
    d, trial, log = reopen(path)
    assert "from its snapshot at event" in log[-1]
    replayed = int(log[-1].split(" and ")[1].split()[0])
    assert 0 < replayed < sum(1 for _ in lines(40, 70)) + 5
    assert trial.state() == state
    d.journal.close()

    (path / "snapshot.json").unlink()  # the same log, from the start
    d, full, log = reopen(path)
    assert "from the start" in log[-1] and full.state() == state
    assert {f.name: f.read_bytes() for f in path.glob("02-*.csv")} == files
    d.close(full)


def test_the_trial_goes_on_the_same_after_a_restart_from_a_snapshot(tmp_path):
    """The continuation's replies (roulette and laying draws) are those of the
    trial that never stopped."""
    path = tmp_path / "t"
    d, trial = TrialDirectory.open(path, CFG, seed=2, dialect="2015")
    t = feed(d, trial, lines(0, 40), 0.0)
    d.snapshots.write()
    t = feed(d, trial, lines(40, 50), t)
    d.journal.close()
    want = [trial.handle(line, None, t + i).reply for i, line in enumerate(lines(50, 60))]
    d, again, _ = reopen(path)
    got = [again.handle(line, None, t + i).reply for i, line in enumerate(lines(50, 60))]
    assert got == want and any(r and r.startswith("pheromone,") for r in got)
    d.journal.close()


@pytest.mark.parametrize("damage", ["older log", "changed row", "not json", "robot file cut"])
def test_a_snapshot_that_does_not_match_the_log_is_ignored(tmp_path, damage):
    path = tmp_path / "t"
    state = crashed_trial(path)
    snap = json.loads((path / "snapshot.json").read_text())
    if damage == "older log":  # the log ends before the snapshot's event
        data = (path / "events.csv").read_bytes()
        (path / "events.csv").write_bytes(data[: snap["events_bytes"] - snap["last_row_bytes"] - 1])
    elif damage == "changed row":
        data = bytearray((path / "events.csv").read_bytes())
        i = snap["events_bytes"] - 3
        data[i] = ord("X") if data[i] != ord("X") else ord("Y")
        (path / "events.csv").write_bytes(bytes(data))
    elif damage == "not json":
        (path / "snapshot.json").write_text("{")
    else:
        f = path / sorted(snap["robot_files"])[0]
        f.write_bytes(f.read_bytes()[:10])
    if damage == "changed row":  # the whole log replays, and refuses the changed event
        with pytest.raises(Exception, match="does not replay|not a heteroswarm"):
            reopen(path)
        return
    if damage == "robot file cut":  # the log is intact: the replay rebuilds the file
        d, trial, log = reopen(path)
        assert "does not match" in " ".join(log) and trial.state() == state
        d.journal.close()
        return
    d, trial, log = reopen(path)
    assert any("replaying the whole log" in line for line in log)
    if damage == "not json":
        assert trial.state() == state
    d.journal.close()


def test_robot_files_are_made_to_agree_with_the_log(tmp_path):
    """A tag line written for an event the log never got (a crash between the
    two writes) is dropped; the lines before the snapshot are kept as they are."""
    path = tmp_path / "t"
    crashed_trial(path)
    f = path / f"{MACS[1].replace(':', '-')}.csv"
    good = f.read_bytes()
    f.write_bytes(good + f"{MACS[1]},999,1,1,tag,99999,3\n".encode())
    d, trial, _ = reopen(path)
    assert f.read_bytes() == good
    assert 99999 not in trial.found
    d.journal.close()
