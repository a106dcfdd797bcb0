"""The server over TCP: 200 robots at once, every class of malformed input
(bad fields, binary junk, over-long lines, a line without its newline), a
client that stops reading, and robots that reconnect; none of it disturbs
another connection. All traffic is to 127.0.0.1, bounded in count and time."""

import asyncio
import csv
import math
import socket
import time

import pytest
from server_support import MAC_A, MAC_B, link, raw_socket, read_reply, running_server

from heteroswarm.abm.foraging.config import load_config

# the cpfa7 set's travel give-up is per 0.5 s of driving: check it as often, so it is sent as it is
CFG = load_config("testbed", {"controller": "cpfa7", "robots.drop_check_s": 0.5})
TIMEOUT = 20.0  # s: a bound on each exchange, never a measurement


def events(path):
    with open(path / "events.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_200_concurrent_robots_are_all_served(tmp_path):
    n = 200
    macs = [f"02:00:00:00:{i // 256:02X}:{i % 256:02X}" for i in range(n)]

    async def robot(host, port, i, mac):
        r, w = await asyncio.wait_for(asyncio.open_connection(host, port), TIMEOUT)

        async def ask(line):
            w.write((line + "\n").encode())
            await w.drain()
            return (await asyncio.wait_for(r.readline(), TIMEOUT)).decode().rstrip("\n")

        got = [await ask(mac),
               await ask(f"{mac},{i},{i},{-i},"),
               await ask(f"{mac},{1000 + i}"),
               await ask(f"{mac},{i},{i},{-i},tag,{1000 + i},2,1"),
               await ask(f"{mac},{1000 + i}"),
               await ask(f"{mac},{i},0,0,home")]
        w.close()
        return got

    async def main(address):
        return await asyncio.gather(*(robot(*address, i, m) for i, m in enumerate(macs)))

    with running_server(tmp_path / "t", CFG) as srv:
        results = asyncio.run(main(srv.address))
        positions = {f"pheromone,{i},{-i}" for i in range(n)}
        for i, got in enumerate(results):
            assert got[0] == "parameters,0.3228,0.00077,0.2799,0.2517,3.533"
            assert got[1:3] == ["ok", f"tag,{1000 + i},new"]
            assert got[3:5] == ["ok", f"tag,{1000 + i},old"]
            assert got[5] in positions  # a pheromone laid by one of the robots home so far
        assert len(srv.trial.robots) == n and srv.trial.found == set(range(1000, 1000 + n))
        assert len(srv.trial.store) == n
    rows = events(srv.dir)
    assert sum(r["kind"] == "register" for r in rows) == n
    assert sum(r["kind"] == "home" for r in rows) == n
    for i, mac in enumerate(macs):
        assert (srv.dir / f"{mac.replace(':', '-')}.csv").read_text() == f"{mac},{i},{i},{-i},tag,{1000 + i},2,1\n"


JUNK = bytes(b for b in range(256) if b != 0x0A)
MALFORMED = {
    "bad fields": (b"00:1E:C2:B4:2A:1F,12,x,4,\n", ["error,x is not an integer: 'x'"]),
    "wrong field count": (b"00:1E:C2:B4:2A:1F,12,3,4,tag,5\n", ["error,tag: wrong number of fields (6)"]),
    "binary junk": (JUNK + b"\n", ["error,bad byte 0x00 in line"]),
    "NUL and UTF-8": (b"\x00\x00ok\n" + "pheromon\u00e9\n".encode(),
                      ["error,bad byte 0x00 in line", "error,bad byte 0xc3 in line"]),
    "over-long": (b"A" * 100_000 + b"\n", ["error,line too long (over 256 bytes)"]),
    "over-long then more": (b"B" * 300 + b"\n" + b"C" * 5000 + b"\n",
                            ["error,line too long (over 256 bytes)"] * 2),
    "CR LF line ending": (b"00:1E:C2:B4:2A:1F,1,2,3,\r\n", ["ok"]),
    "empty line": (b"\n", ["error,empty line"]),
}


@pytest.mark.parametrize("kind", list(MALFORMED))
def test_malformed_input_is_refused_and_disturbs_no_connection(tmp_path, kind):
    data, want = MALFORMED[kind]
    with running_server(tmp_path / "t", CFG) as srv, link(srv.address) as b:
        a = raw_socket(srv.address)
        buf = bytearray()
        a.sendall(MAC_A.encode() + b"\n")
        assert read_reply(a, buf).startswith("parameters,")
        b.request(MAC_B)
        assert b.request(f"{MAC_B},1,1,1,tag,7,0,1") == "ok"
        a.sendall(data)
        assert [read_reply(a, buf) for _ in want] == want
        # the same connection goes on, and so does the other one
        a.sendall(f"{MAC_A},2,5,5,tag,8,0,1\n{MAC_A},8\n".encode())
        assert [read_reply(a, buf), read_reply(a, buf)] == ["ok", "tag,8,old"]
        assert b.request(f"{MAC_B},3,0,0,home") == "pheromone,1,1"
        a.close()
    notes = [r["note"] for r in events(srv.dir) if r["kind"] == "error"]
    assert notes == [w.removeprefix("error,") for w in want if w.startswith("error,")]


def test_a_line_without_its_newline_is_dropped_with_a_log_entry(tmp_path):
    with running_server(tmp_path / "t", CFG) as srv, link(srv.address) as b:
        b.request(MAC_B)
        a = raw_socket(srv.address)
        a.sendall(f"{MAC_A}\n{MAC_A},5,1,1,tag,3,0,1".encode())  # registered; the find is cut off
        buf = bytearray()
        assert read_reply(a, buf).startswith("parameters,")
        a.close()
        deadline = time.monotonic() + TIMEOUT
        while not any(r["kind"] == "disconnect" and r["mac"] == MAC_A for r in events(srv.dir)):
            assert time.monotonic() < deadline
            time.sleep(0.01)
        assert b.request(f"{MAC_B},3") == "tag,3,new"  # the partial tag event did nothing
    rows = events(srv.dir)
    cut = [r for r in rows if r["note"] == "no newline before the connection closed"]
    assert len(cut) == 1 and cut[0]["line"] == f"{MAC_A},5,1,1,tag,3,0,1" and cut[0]["reply"] == ""


def test_a_client_that_stops_reading_never_blocks_the_others(tmp_path):
    """Its replies pile up; the server drops it after write_timeout_s while
    another robot is served throughout."""
    with running_server(tmp_path / "t", CFG, max_unsent=4096, write_timeout_s=0.5,
                        send_buffer=4096) as srv, link(srv.address) as b:
        b.request(MAC_B)
        stalled = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
        stalled.connect(srv.address)
        stalled.settimeout(TIMEOUT)
        line = (MAC_A + "\n").encode()
        sent, dropped = 0, False
        deadline = time.monotonic() + TIMEOUT
        while not dropped:
            assert time.monotonic() < deadline
            try:
                stalled.sendall(line * 200)  # registrations: each answered with the parameters
                sent += 200
            except (BrokenPipeError, ConnectionResetError):
                dropped = True
            assert b.request(f"{MAC_B},{sent},0,0,") == "ok"  # served all along
            dropped = dropped or any(r["note"].startswith("stalled") for r in events(srv.dir))
        assert b.request(f"{MAC_B},9") == "tag,9,new"
        stalled.close()
    assert any(r["kind"] == "disconnect" and r["note"].startswith("stalled") for r in events(srv.dir))


def test_a_robot_that_reconnects_keeps_its_state(tmp_path):
    with running_server(tmp_path / "t", CFG) as srv:
        with link(srv.address) as a:
            a.request(MAC_A)
            assert a.request(f"{MAC_A},1,60,70,tag,4,2,1") == "ok"
        # back on a new connection: the pending pheromone is still its own
        with link(srv.address) as a2:
            assert a2.request(MAC_A).startswith("parameters,")
            assert a2.request(f"{MAC_A},2,0,0,home") == "pheromone,60,70"
        robot = srv.trial.robots[MAC_A]
        assert (robot.registrations, robot.finds, robot.homes, robot.laid) == (2, 1, 1, 1)
        # an iPod that reconnects without sending its MAC again is still recognised
        with link(srv.address) as a3:
            assert a3.request(f"{MAC_A},3,1,2,tag,5,0,1") == "ok"
            assert a3.request(f"{MAC_A},4,0,0,home") in ("pheromone,60,70", "pheromone,1,2")
        # a second connection for the same robot takes over; the first is closed
        old, new = link(srv.address), link(srv.address)
        old.request(MAC_A)
        new.request(MAC_A)
        old.send(f"{MAC_A},5,0,0,")
        with pytest.raises(Exception):  # noqa: B017 - a reset or end of stream, either way closed
            old.readline()
        assert new.request(f"{MAC_A},5,0,0,") == "ok"
        old.close()
        new.close()
        assert srv.trial.robots[MAC_A].registrations == 4


def test_a_failure_inside_the_server_costs_the_robot_one_reply_not_its_connection(tmp_path):
    with running_server(tmp_path / "t", CFG) as srv, link(srv.address) as a:
        a.request(MAC_A)
        real = srv.trial.store.select

        def broken(tick):
            raise RuntimeError("injected")

        srv.trial.store.select = broken
        assert a.request(f"{MAC_A},1,0,0,home") == "error,internal error (RuntimeError); see server.log"
        srv.trial.store.select = real
        assert a.request(f"{MAC_A},2,0,0,home") == "pheromone"


def test_listeners_see_each_row_once_it_is_on_disk_and_the_trial_state(tmp_path):
    """The observers' seam: a listener is called in seq order with each row,
    only after that row is in events.csv; one that raises changes nothing;
    ``pheromones_at`` decays copies (cpfa7: w exp(-lambda dt), worked here)."""
    seen, on_disk = [], []

    def listener(row):
        seen.append(row)
        on_disk.append(any(r["seq"] == str(row["seq"]) for r in events(srv.dir)))

    def broken(row):
        raise RuntimeError("a listener's bug")

    with running_server(tmp_path / "t", CFG) as srv:
        # the listeners before the connection: its "connect" row is committed as it opens
        srv.server.add_listener(broken)
        srv.server.add_listener(listener)
        with link(srv.address) as a:
            a.request(MAC_A)
            assert a.request(f"{MAC_A},1,60,70,tag,4,2,1") == "ok"
            assert a.request(f"{MAC_A},2,0,0,home") == "pheromone,60,70"
            srv.clock.t = 100.0
            (wp,) = srv.trial.pheromones_at(100.0)
            rate = srv.trial.store.params[srv.trial.rule_set.names.index("pheromoneDecayRate")]
            assert (wp.x, wp.y) == (60, 70)
            assert wp.weight == pytest.approx(math.exp(-rate * srv.trial.store.tick_of(100.0)))
            assert srv.trial.store.waypoints()[0].weight == 1.0  # the trial itself is unchanged
            assert a.request(f"{MAC_A},3,0,0,") == "ok"
    kinds = [r["kind"] for r in seen]
    assert kinds[:4] == ["connect", "register", "tag", "home"] and "status" in kinds
    assert [r["seq"] for r in seen] == sorted(r["seq"] for r in seen)
    assert all(on_disk)
    assert seen[2]["tag"] == 4 and seen[2]["line"] == f"{MAC_A},1,60,70,tag,4,2,1"
