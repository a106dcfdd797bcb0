"""Fairness and limits: a client flooding the server delays another's line by
at most a slice of its own lines (counted in the event log, not timed),
refused lines are logged and answered at most 20 a second per connection,
idle connections are closed, the descriptor limit is raised so idle
connections cannot lock robots out, and the socket listens before numba,
pandas or matplotlib are imported. All traffic is to 127.0.0.1, bounded in
count and time; no test asserts a duration (the round trip under a flood is
in make bench)."""

import csv
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
from server_support import MAC_A, MAC_B, link, memory_dir, raw_socket, read_reply, running_server

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.robots_firmware.server.tcp import LINES_PER_TURN, REFUSED_PER_S

TIMEOUT = 30.0  # s: a bound on every wait, never a measurement
CFG15 = load_config("testbed", {"controller": "cpfa7"})


def events(path):
    with open(path / "events.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def flooder(address, first: bytes, line: bytes, stop: threading.Event, sent: list):
    """Send ``first``, then ``line`` as fast as the socket takes it until ``stop``."""
    s = raw_socket(address)
    chunk = line * (65536 // len(line))
    try:
        s.sendall(first)
        while not stop.is_set():
            s.sendall(chunk)
            sent[0] += len(chunk) // len(line)
    except OSError:
        pass
    finally:
        s.close()


def test_a_flood_delays_another_robot_by_at_most_a_slice_of_its_lines(tmp_path):
    """While one client floods status lines (the 2015 dialect answers none), a
    query from another robot is sent from inside the server's loop as a flood
    row is reported; between that row and the query's own row the server may
    log at most three of the flooder's slices of LINES_PER_TURN lines (the rest
    of the batch being reported, the turn under way, the next). Reading a whole
    receive buffer of the flood at once, as before, put thousands of its lines
    first."""
    with memory_dir(tmp_path) as root:
        with running_server(root / "t", CFG15, dialect="2015") as srv, link(srv.address) as victim:
            victim.send(MAC_B)
            assert victim.readline().startswith("parameters,")
            stop, sent = threading.Event(), [0]
            t = threading.Thread(target=flooder, args=(srv.address, f"{MAC_A}\n".encode(),
                                                       f"{MAC_A},1,2,3,\n".encode(), stop, sent),
                                 daemon=True)
            state = {"armed": None, "trigger": None, "between": [], "rounds": 0, "last": -1}
            lock = threading.Lock()
            done = threading.Event()

            def listener(row):  # in the server's loop, after each commit
                if row.get("kind") == "status" and row.get("mac") == MAC_A:
                    with lock:  # a flood row after the last query: send the next query now
                        if state["armed"] is not None and row["seq"] > state["last"]:
                            k, state["armed"] = state["armed"], None
                            state["trigger"] = row["seq"]
                            victim.sock.send(f"{MAC_B},{k}\n".encode())  # a few bytes: never blocks
                elif row.get("kind") == "query" and row.get("mac") == MAC_B:
                    with lock:
                        state["between"].append((state["trigger"], row["seq"]))
                        state["last"] = row["seq"]
                        state["rounds"] += 1
                        if state["rounds"] >= 30:
                            done.set()

            srv.server.add_listener(listener)
            t.start()
            try:
                deadline = time.monotonic() + TIMEOUT
                for k in range(30):
                    with lock:
                        state["armed"] = k
                    assert victim.readline() == f"tag,{k},new"
                    assert time.monotonic() < deadline
                assert done.wait(TIMEOUT)
            finally:
                stop.set()
                t.join(TIMEOUT)
        rows = events(root / "t")
    flood_seqs = [int(r["seq"]) for r in rows if r["kind"] == "status" and r["mac"] == MAC_A]
    worst = 0
    for trigger, mine in state["between"]:
        worst = max(worst, sum(1 for s in flood_seqs if trigger < s < mine))
    assert sent[0] > 100 * LINES_PER_TURN  # it did flood
    assert worst <= 3 * LINES_PER_TURN, state["between"]


def test_refused_lines_are_logged_and_answered_at_most_20_a_second(tmp_path):
    """100 000 empty lines: at most REFUSED_PER_S rows and replies a second, one
    count row for the rest; the log stays small and the connection is served."""
    n = 100_000
    with running_server(tmp_path / "t", CFG15) as srv:
        s = raw_socket(srv.address)
        got = []

        def reader():
            buf = bytearray()
            try:
                while True:
                    got.append(read_reply(s, buf))
            except OSError:
                return

        r = threading.Thread(target=reader, daemon=True)
        r.start()
        t0 = time.monotonic()
        s.sendall(b"\n" * n)
        s.sendall(f"{MAC_A}\n".encode())
        deadline = time.monotonic() + TIMEOUT
        while not any(g.startswith("parameters,") for g in got):
            assert time.monotonic() < deadline
            time.sleep(0.01)
        seconds = time.monotonic() - t0
        s.shutdown(socket.SHUT_RDWR)  # wakes the reader
        r.join(TIMEOUT)
        s.close()
    rows = [r for r in events(srv.dir) if r["kind"] == "error"]
    single = [r for r in rows if r["note"] == "empty line"]
    counted = [r for r in rows if "more refused lines in the same second" in r["note"]]
    windows = int(seconds) + 2
    assert len(single) <= REFUSED_PER_S * windows
    assert sum(int(r["note"].split()[0]) for r in counted) + len(single) == n
    assert got.count("error,empty line") == len(single)
    assert (srv.dir / "events.csv").stat().st_size < 100 * n  # it was 126 bytes a line
    assert srv.trial.counts["errors"] == n


def test_idle_connections_are_closed_and_busy_ones_kept(tmp_path):
    with running_server(tmp_path / "t", CFG15, idle_timeout_s=0.4) as srv:
        idle = raw_socket(srv.address)
        with link(srv.address) as busy:
            busy.request(MAC_A)
            deadline = time.monotonic() + TIMEOUT
            while not any(r["kind"] == "disconnect" and "idle" in r["note"] for r in events(srv.dir)):
                assert busy.request(f"{MAC_A},1,2,3,") == "ok"  # one line every 50 ms
                assert time.monotonic() < deadline
                time.sleep(0.05)
            assert busy.request(f"{MAC_A},1,2,3,") == "ok"
        idle.settimeout(TIMEOUT)
        assert idle.recv(10) == b""  # the server closed it
        idle.close()
    notes = [r["note"] for r in events(srv.dir) if r["kind"] == "disconnect"]
    assert "idle for over 0.4 s (--idle-timeout)" in notes


def _limit_64():
    hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
    resource.setrlimit(resource.RLIMIT_NOFILE, (64, hard))


def start_cli(tmp_path, cli_env, python_options=(), preexec=None):
    """``heteroswarm serve`` with stdout and stderr in one pipe."""
    proc = subprocess.Popen([sys.executable, *python_options, "-m", "heteroswarm.cli", "serve", "testbed",
                             "--port", "0", "--log-dir", str(tmp_path / "t"), "--dialect", "heteroswarm"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=cli_env,
                            cwd=tmp_path, preexec_fn=preexec)
    return proc


def read_until(proc, prefix: str) -> tuple[str, list[str]]:
    lines: list[str] = []
    box: list[str] = []

    def reader():
        for line in proc.stdout:
            lines.append(line)
            if line.startswith(prefix):
                box.append(line)
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(TIMEOUT)
    assert box, "".join(lines[-20:])
    return box[0], lines


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_NOFILE semantics")
def test_the_descriptor_limit_is_raised_so_idle_connections_lock_no_robot_out(tmp_path, cli_env):
    """Started with a soft limit of 64 descriptors, 100 idle connections and then a
    robot: the server raised its limit to the hard one at start."""
    hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
    assert hard > 256, "this machine's hard descriptor limit is too low for the test"
    proc = start_cli(tmp_path, cli_env, preexec=_limit_64)
    try:
        line, _ = read_until(proc, "iAnt server on 127.0.0.1:")
        port = int(line.split("127.0.0.1:")[1].split(":")[0])
        idle = [socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT) for _ in range(100)]
        with link(("127.0.0.1", port), timeout=TIMEOUT) as robot:
            assert robot.request(MAC_A).startswith("parameters,")
            assert robot.request(f"{MAC_A},1,2,3,") == "ok"
        for s in idle:
            s.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=TIMEOUT)
    log = (tmp_path / "t" / "server.log").read_text()
    assert f"descriptor limit {hard} (was 64)" in log


def test_the_socket_listens_before_numba_pandas_or_matplotlib_are_imported(tmp_path, cli_env):
    """python -X importtime writes each import to stderr as it happens; with
    stderr and stdout in one pipe, the listening line comes before any of them."""
    proc = start_cli(tmp_path, cli_env, ("-X", "importtime"))
    try:
        _, lines = read_until(proc, "iAnt server listening on 127.0.0.1:")
        ready, _ = read_until(proc, "iAnt server on 127.0.0.1:")
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=TIMEOUT)
    before = [ln.split("|")[-1].strip() for ln in lines if ln.startswith("import time:")]
    assert before and "heteroswarm.robots_firmware.server.run" in before
    heavy = [m for m in before if m.split(".")[0] in ("numba", "pandas", "matplotlib", "scipy")]
    assert heavy == [], heavy
    assert proc.returncode == 0


def test_a_client_that_closes_right_after_a_burst_has_every_line_handled(tmp_path):
    """Lines waiting their turn when their client closes are still handled."""
    n = 20 * LINES_PER_TURN
    with running_server(tmp_path / "t", CFG15) as srv:
        s = raw_socket(srv.address)
        s.sendall((f"{MAC_A}\n" + "".join(f"{MAC_A},{k},0,0,\n" for k in range(n))).encode())
        s.shutdown(socket.SHUT_WR)
        deadline = time.monotonic() + TIMEOUT
        while not any(r["kind"] == "disconnect" for r in events(srv.dir)):
            assert time.monotonic() < deadline
            time.sleep(0.01)
        s.close()
    assert srv.trial.robots[MAC_A].statuses == n
    assert os.path.getsize(srv.dir / "events.csv") > 0
