"""A server killed at any moment loses no acknowledged event, and a restart
with the same --log-dir continues the trial exactly: the same pheromones,
found tags, robot state and random streams as a server that was never
stopped. The control is a second server fed the same events with its clock
running as the trial's did, pheromones decaying and a drone waypoint that
does not, so a restart that resets the trial clock or skips the decay over
the outage answers differently. The second restart starts from the
snapshot the first one wrote. Ctrl-C and SIGTERM close a trial cleanly.
The servers run as the real command line."""

import csv
import json
import plistlib
import signal
import subprocess
import sys
import threading
import time

import pandas as pd
import pytest
from server_support import link, running_server

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.robots_firmware.bridge import BridgeError
from heteroswarm.robots_firmware.server.inputs import load_server_config
from heteroswarm.robots_firmware.server.journal import REPLAYED

TIMEOUT = 60.0  # s: bounds, never measurements
# pheromones lose 1 - e^-4.5 = 99 % of their weight over an outage and reach the removal
# threshold in 2.3 s (exp(-1.5 t / 0.5 s) < 0.001): less than the two outages, so what was
# laid before the first kill has decayed away by the end however fast the robots ran
PARAMS = {"controller": "cpfa7", "pheromoneDecayRate": 1.5, "pheromoneLayingRate": 1.5}
MACS = [f"02:00:00:00:01:{i:02X}" for i in range(6)]
OUTAGE_S = 1.5  # s the server stays down before each restart


_SPAWNED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _no_server_left_behind():
    """A failed assertion must not leave a server running."""
    yield
    while _SPAWNED:
        proc = _SPAWNED.pop()
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=TIMEOUT)


def world(tmp_path):
    """The test bed with a drone waypoint that weighs as a fresh pheromone (not FLT_MAX), so
    the roulette's odds between them move as the robots' pheromones decay."""
    path = tmp_path / "world.toml"
    if not path.exists():
        path.write_text(load_config("testbed", {"drone.waypoint_weight": 1.0}).to_toml())
        (tmp_path / "params.json").write_text(json.dumps(PARAMS))
    return path


def start(tmp_path, log_dir, cli_env, *extra):
    """``heteroswarm serve`` (heteroswarm dialect: every line answered) on a free port of
    127.0.0.1; (process, address), as soon as it listens."""
    proc = subprocess.Popen([sys.executable, "-m", "heteroswarm.cli", "serve", str(world(tmp_path)),
                             "--port", "0", "--log-dir", str(log_dir), "--seed", "3",
                             "--params", str(tmp_path / "params.json"), "--dialect", "heteroswarm",
                             *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=cli_env,
                            cwd=tmp_path)
    _SPAWNED.append(proc)
    first: list[str] = []
    reader = threading.Thread(target=lambda: first.append(proc.stdout.readline()), daemon=True)
    reader.start()
    reader.join(TIMEOUT)
    assert first and first[0].startswith("iAnt server listening on 127.0.0.1:"), (
        first, proc.stderr.read())
    port = int(first[0].split("127.0.0.1:")[1].split()[0])
    return proc, ("127.0.0.1", port)


def script(mac, k):
    """A robot's lines: register, then status, query, find (the server draws
    the laying rule), home and now and then a drone roundel, over and over."""
    yield mac
    j = 0
    while True:
        tag = 10000 * k + j
        yield f"{mac},{j},{k},{j},"
        yield f"{mac},{tag}"
        yield f"{mac},{j},{10 * k + j},{j},tag,{tag},{j % 4}"
        yield f"{mac},{j},0,0,home"
        if j % 25 == k:
            yield f"roundel,{-k},{j}"
        j += 1


def run_robot(address, mac, k, acked, stop):
    try:
        with link(address, timeout=TIMEOUT) as c:
            for line in script(mac, k):
                if stop.is_set():
                    return
                c.send(line)
                acked.append((line, c.readline()))  # only what the server answered
    except (BridgeError, OSError):
        return  # the server was killed


def rows_of(log_dir):
    with open(log_dir / "events.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def busy_then_kill(proc, address, n_lines):
    """Six robots until ``n_lines`` more lines are answered, then SIGKILL; what each got."""
    acked = {mac: [] for mac in MACS}
    stop = threading.Event()
    robots = [threading.Thread(target=run_robot, args=(address, mac, k, acked[mac], stop))
              for k, mac in enumerate(MACS)]
    for t in robots:
        t.start()
    deadline = time.monotonic() + TIMEOUT
    while sum(map(len, acked.values())) < n_lines:  # mid-trial: every robot busy
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait(TIMEOUT)
    stop.set()
    for t in robots:
        t.join(TIMEOUT)
    return acked


def continuation(address):
    """More lines after the last restart: homes and finds in every robot's name."""
    conns = {mac: link(address, timeout=TIMEOUT) for mac in MACS}
    try:
        for j in range(40):
            mac = MACS[j % len(MACS)]
            c = conns[mac]
            for line in (f"{mac},{900 + j},0,0,home", f"{mac},{900 + j},5,{j},tag,{77000 + j},{j % 5}",
                         f"{mac},{900 + j},0,0,home"):
                assert c.request(line).startswith(("pheromone", "ok"))
    finally:
        for c in conns.values():
            c.close()


def test_kill_9_mid_trial_then_restart_loses_nothing_acknowledged(tmp_path, cli_env):
    log_dir = tmp_path / "trial"
    proc, address = start(tmp_path, log_dir, cli_env)
    acked = busy_then_kill(proc, address, 600)
    # every acknowledged event is in the log, with the reply the robot got
    rows = rows_of(log_dir)
    logged = {(r["line"], r["reply"]) for r in rows}
    for mac in MACS:
        assert acked[mac] and set(acked[mac]) <= logged, mac
    # a write cut short by the kill (or a power cut) leaves a partial last line
    with open(log_dir / "events.csv", "ab") as fh:
        fh.write(b"99999,2031-01-01T00:00:00.000000+00:00,1.5,3,1,127.0.0.1:1,home,02:00")
    gaps = [float(rows[-1]["elapsed_s"])]
    time.sleep(OUTAGE_S)

    proc, address = start(tmp_path, log_dir, cli_env)
    with link(address, timeout=TIMEOUT) as c:  # answered once the trial is rebuilt
        found = [int(line.split(",")[5]) for mac in MACS for line, _ in acked[mac] if ",tag," in line]
        assert found and all(c.request(f"{MACS[0]},{t}") == f"tag,{t},old" for t in found)
    assert "partial line" in (log_dir / "server.log").read_text()
    # each robot's tag file holds its logged finds
    for mac in MACS:
        want = "".join(r["line"] + "\n" for r in rows if r["kind"] == "tag" and r["mac"] == mac)
        assert (log_dir / f"{mac.replace(':', '-')}.csv").read_text() == want
    assert (log_dir / "snapshot.json").is_file()  # written after the replay
    acked2 = busy_then_kill(proc, address, 300)  # the second kill; the restart takes the snapshot
    rows = rows_of(log_dir)
    logged = {(r["line"], r["reply"]) for r in rows}
    assert all(set(acked2[mac]) <= logged for mac in MACS)
    gaps.append(float(rows[-1]["elapsed_s"]))
    time.sleep(OUTAGE_S)

    proc, address = start(tmp_path, log_dir, cli_env)
    try:
        continuation(address)
    finally:
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, err
    assert "trial closed" in out
    assert "from its snapshot at event" in (log_dir / "server.log").read_text()

    # the trial clock ran on over both outages (the restarted servers' own rows say so)
    rows = rows_of(log_dir)
    starts = [r for r in rows if r["kind"] == "start"]
    assert len(starts) == 3
    for last, restart in zip(gaps, starts[1:]):
        assert float(restart["elapsed_s"]) >= last + OUTAGE_S

    # a server that was never stopped, its clock at each event's time, fed the logged
    # events: every reply, before and after the restarts, must be the one logged
    cfg = load_server_config(world(tmp_path), tmp_path / "params.json")
    with running_server(tmp_path / "control", cfg, seed=3) as srv:
        conns = {}
        for r in rows:
            if r["kind"] in REPLAYED:
                srv.clock.t = float(r["elapsed_s"])
                c = conns.setdefault(r["mac"], link(srv.address, timeout=TIMEOUT))
                assert c.request(r["line"]) == r["reply"], r
        for c in conns.values():
            c.close()
        assert len(srv.trial.store) > 0 and srv.trial.store.laid > len(srv.trial.store)  # some decayed away

    # the closed trial: its summary, and the event table as Parquet
    meta = plistlib.loads((log_dir / "trial.plist").read_bytes())
    assert meta["heteroswarm"]["closed"] is True and meta["heteroswarm"]["restarts"] == 2
    assert meta["tagCount"] == 32 and meta["valid"] is True
    table = pd.read_parquet(log_dir / "events.parquet")
    assert list(table["seq"]) == list(range(len(rows)))
    assert not (table["line"].str.startswith("99999")).any()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_close_the_trial_cleanly(tmp_path, cli_env, sig):
    log_dir = tmp_path / "trial"
    proc, address = start(tmp_path, log_dir, cli_env)
    with link(address, timeout=TIMEOUT) as c:
        c.request(MACS[0])
        assert c.request(f"{MACS[0]},1,5,6,tag,1,2,1") == "ok"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0, err
    assert "trial closed: 1 robots, 1 tags found" in out
    hs = plistlib.loads((log_dir / "trial.plist").read_bytes())["heteroswarm"]
    assert hs["closed"] is True and hs["summary"]["tag_events"] == 1
    kinds = list(pd.read_parquet(log_dir / "events.parquet")["kind"])
    assert kinds[:2] == ["start", "connect"] and kinds[-1] == "stop"
    assert (log_dir / "02-00-00-00-01-00.csv").read_text() == f"{MACS[0]},1,5,6,tag,1,2,1\n"


def test_a_restart_that_would_not_continue_the_trial_is_refused(tmp_path, cli_env):
    log_dir = tmp_path / "trial"
    proc, _ = start(tmp_path, log_dir, cli_env)
    proc.send_signal(signal.SIGTERM)  # while it loads: it closes once loaded
    out, err = proc.communicate(timeout=TIMEOUT)
    assert proc.returncode == 0 and "trial closed" in out, err
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**PARAMS, "pheromoneLayingRate": 2.0}))
    same = [str(world(tmp_path)), "--params", str(tmp_path / "params.json")]
    for extra, message in (
            ([*same, "--dialect", "heteroswarm", "--seed", "4"],
             "holds a trial seeded 3; --seed 4 would not continue it"),
            ([*same, "--dialect", "2015"],
             "holds a trial served with --dialect heteroswarm; --dialect 2015 would not continue it"),
            ([*same, "--dialect", "heteroswarm", "--laying", "model"],
             "holds a trial served with --laying original; --laying model would not continue it"),
            ([str(world(tmp_path)), "--params", str(other)], "holds a trial with config"),
            (["testbed"], "holds a trial with config")):
        p = subprocess.run([sys.executable, "-m", "heteroswarm.cli", "serve", *extra, "--port", "0",
                            "--log-dir", str(log_dir)],
                           capture_output=True, text=True, env=cli_env, timeout=TIMEOUT)
        assert p.returncode == 2 and message in p.stderr and len(p.stderr.splitlines()) == 1, p.stderr
        assert p.stdout == ""  # refused before it listens


def test_bad_input_is_one_line_and_exit_status_2(tmp_path, cli_env):
    import socket

    (tmp_path / "names.json").write_text('{"00:1E:C2:B4:2A": "Alice"}')
    (tmp_path / "junk.plist").write_text("not a plist")
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    cases = [
        (["--robots", "names.json"], "names.json: not a MAC address: '00:1E:C2:B4:2A'"),
        (["--params", "junk.plist"], "as a plist"),
        (["--known-only"], "--known-only needs a --robots table"),
        (["--port", "70000"], "expected a TCP port in [0, 65535]"),
        (["--port", str(busy.getsockname()[1])], f"cannot listen on 127.0.0.1:{busy.getsockname()[1]}"),
        (["--dialect", "2015"], "--dialect 2015 cannot serve the iant13 parameter set: the 2015 "
                                "iPod applies exactly five cpfa7 values"),
        (["--dialect", "2042"], "argument --dialect: invalid choice: '2042'"),
        (["--laying", "always"], "argument --laying: invalid choice: 'always'"),
        (["--idle-timeout", "-1"], "expected seconds in [0, 86400] (0: never), got -1"),
    ]
    try:
        for extra, message in cases:
            p = subprocess.run([sys.executable, "-m", "heteroswarm.cli", "serve", "testbed",
                                "--log-dir", str(tmp_path / "t"), *extra], capture_output=True,
                               text=True, env=cli_env, cwd=tmp_path, timeout=TIMEOUT)
            assert p.returncode == 2 and message in p.stderr, (extra, p.stderr)
            assert len(p.stderr.splitlines()) == 1, p.stderr
            assert not (tmp_path / "t").exists()  # no partial output
    finally:
        busy.close()
