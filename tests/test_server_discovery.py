"""DNS-SD: the server publishes the record the 2015 iPod browses for
(``_abs._tcp.``, named ``ABS``: iAnt-Server aa83a1b Server.m:80-82, iAnt-iOS
9ade974 RouterServer.m:5-17, 132-145), with IPv4 addresses only (the iPod
reads the first one as a sockaddr_in). In two network namespaces this test
makes, joined by a veth pair, a zeroconf browser in one finds the server in
the other, resolves it and talks to it as an iPod would; all the traffic
stays inside the namespaces. The test fails, naming why, where namespaces
cannot be made (it needs root and iproute2)."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading

import pytest

from heteroswarm.robots_firmware.server.discovery import (
    SERVICE_NAME,
    SERVICE_TYPE,
    advertised_addresses,
    service_info,
)

TIMEOUT = 30.0  # s: a bound on each wait, never a measurement


def test_the_service_record_is_the_one_the_2015_ipod_browses_for():
    info = service_info(["10.1.2.3", "192.168.7.9"], 2223)
    assert (SERVICE_TYPE, SERVICE_NAME) == ("_abs._tcp.local.", "ABS")
    assert info.type == "_abs._tcp.local." and info.name == "ABS._abs._tcp.local."
    assert info.port == 2223
    assert info.addresses == [socket.inet_aton("10.1.2.3"), socket.inet_aton("192.168.7.9")]
    assert all(len(a) == 4 for a in info.addresses)  # IPv4: what the iPod casts to sockaddr_in
    assert advertised_addresses("10.1.2.3") == ["10.1.2.3"]
    everywhere = advertised_addresses("0.0.0.0")
    assert everywhere and all(len(socket.inet_aton(a)) == 4 for a in everywhere)


BROWSER = r"""
import json, socket, sys, time
from zeroconf import IPVersion, ServiceBrowser, Zeroconf
ip, mac = sys.argv[1], sys.argv[2]
zc = Zeroconf(interfaces=[ip], ip_version=IPVersion.V4Only)
found = []
class Listener:
    def add_service(self, zc, kind, name):
        found.append(name)
    def update_service(self, *a): pass
    def remove_service(self, *a): pass
browser = ServiceBrowser(zc, "_abs._tcp.local.", Listener())
deadline = time.monotonic() + 20
while not found and time.monotonic() < deadline:
    time.sleep(0.05)
out = {"found": found}
if found:
    info = zc.get_service_info("_abs._tcp.local.", found[0], 5000)
    out.update(addresses=info.parsed_addresses(), port=info.port)
    # RouterServer.m:138-145: the first address, as IPv4, and the port
    s = socket.create_connection((info.parsed_addresses()[0], info.port), timeout=10)
    s.sendall((mac + "\n" + mac + ",5\n").encode())
    f = s.makefile("rb")
    out["reply"] = f.readline().decode().strip()
    s.close()
zc.close()
print(json.dumps(out))
"""


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=TIMEOUT, check=check)


@pytest.fixture
def namespaces():
    """Two network namespaces joined by a veth pair: (server ns, its address,
    browser ns, its address); removed afterwards."""
    tag = f"{os.getpid() % 100000}"
    a, b = f"hs{tag}s", f"hs{tag}b"
    va, vb = f"hv{tag}s", f"hv{tag}b"
    try:
        _ip("netns", "add", a)
    except (OSError, subprocess.CalledProcessError) as exc:
        why = getattr(exc, "stderr", "") or exc
        pytest.fail(f"cannot make a network namespace here ({str(why).strip()}); the DNS-SD "
                    "test needs root and iproute2 (ip netns)")
    try:
        _ip("netns", "add", b)
        _ip("link", "add", va, "type", "veth", "peer", "name", vb)
        _ip("link", "set", va, "netns", a)
        _ip("link", "set", vb, "netns", b)
        _ip("-n", a, "addr", "add", "10.77.0.1/24", "dev", va)
        _ip("-n", b, "addr", "add", "10.77.0.2/24", "dev", vb)
        for ns, dev in ((a, va), (b, vb)):
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
        yield a, "10.77.0.1", b, "10.77.0.2"
    finally:
        _ip("netns", "del", a, check=False)
        _ip("netns", "del", b, check=False)


def _lines_until(proc, prefix, lines):
    box = []

    def reader():
        for line in proc.stdout:
            lines.append(line)
            if line.startswith(prefix):
                box.append(line)
                return

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    t.join(TIMEOUT)
    return box[0] if box else None


def test_a_browser_in_another_namespace_finds_the_server_and_talks_to_it(tmp_path, cli_env,
                                                                       namespaces):
    server_ns, server_ip, browser_ns, browser_ip = namespaces
    mac = "00:1E:C2:B4:2A:1F"
    proc = subprocess.Popen(["ip", "netns", "exec", server_ns, sys.executable, "-m", "heteroswarm.cli",
                             "serve", "testbed", "--host", server_ip, "--port", "0",
                             "--log-dir", str(tmp_path / "t")],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=cli_env,
                            cwd=tmp_path)
    lines: list[str] = []
    try:
        first = _lines_until(proc, "iAnt server listening on", lines)
        assert first, "".join(lines)
        port = int(first.split(f"{server_ip}:")[1].split()[0])
        advert = _lines_until(proc, "advertised as ABS", lines)
        assert advert == f"advertised as ABS (_abs._tcp.) at {server_ip}:{port}\n", "".join(lines)
        got = subprocess.run(["ip", "netns", "exec", browser_ns, sys.executable, "-c", BROWSER,
                              browser_ip, mac], capture_output=True, text=True, env=cli_env,
                             timeout=TIMEOUT)
        assert got.returncode == 0, got.stderr
        out = json.loads(got.stdout.strip().splitlines()[-1])
    finally:
        proc.send_signal(signal.SIGTERM)
        rest, _ = proc.communicate(timeout=TIMEOUT)
    assert out["found"] == ["ABS._abs._tcp.local."]
    assert out["addresses"] == [server_ip] and out["port"] == port
    assert out["reply"] == "tag,new"  # the testbed's robots speak 2013: the MAC gets no reply
    assert proc.returncode == 0, "".join(lines) + rest


def test_a_server_on_loopback_advertises_only_when_asked(tmp_path, cli_env, namespaces):
    """Inside a namespace (so the multicast stays there): 127.0.0.1 alone is not
    advertised; with --advertise it is."""
    server_ns = namespaces[0]
    outs = []
    for extra in ([], ["--advertise"]):
        proc = subprocess.Popen(["ip", "netns", "exec", server_ns, sys.executable, "-m",
                                 "heteroswarm.cli", "serve", "testbed", "--port", "0",
                                 "--log-dir", str(tmp_path / f"t{len(extra)}"), *extra],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                env=cli_env, cwd=tmp_path)
        lines: list[str] = []
        try:
            assert _lines_until(proc, "iAnt server on", lines), "".join(lines)
            if extra:
                assert _lines_until(proc, "advertised as ABS", lines), "".join(lines)
        finally:
            proc.send_signal(signal.SIGTERM)
            rest, _ = proc.communicate(timeout=TIMEOUT)
        outs.append("".join(lines) + rest)
    assert "advertised" not in outs[0]
    assert "advertised as ABS (_abs._tcp.) at 127.0.0.1:" in outs[1]
