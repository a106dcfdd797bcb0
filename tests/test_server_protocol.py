"""The iAnt server speaks each dialect line by line as its robots and their
server did (robots facts sections 3, 4 and 6; the sources are cited in
robots_firmware/server/lines.py and docs/robots/server.md): registration,
status lines, tag queries, tag events, home and its pheromone, the drone's
roundels and motion capture, the heading relay. Expected lines are written
out from the sources, not computed by the server's code."""

import plistlib

import pytest
from server_support import MAC_A, MAC_B, Talker, link, running_server

from heteroswarm.abm.foraging.config import load_config
from heteroswarm.robots_firmware.server.inputs import load_server_config

# The sample evolvedParameters.plist of iAnt-Sim-CLI (robots facts section 3), all 8 keys.
SAMPLE_PLIST = {
    "informedSearchCorrelationDecayRate": 0.2517, "pheromoneDecayRate": 0.00828,
    "pheromoneLayingRate": 4.42, "searchGiveUpProbability": 0.00077, "siteFidelityRate": 3.533,
    "stepSizeVariation": 0.970, "travelGiveUpProbability": 0.3228,
    "uninformedSearchCorrelation": 0.2799,
}
SAMPLE_LINE = "parameters,0.3228,0.00077,0.2799,0.2517,3.533"


def write_plist(path, data):
    path.write_bytes(plistlib.dumps(data, fmt=plistlib.FMT_XML))
    return path


# ------------------------------------------------------------------- 2015 --
@pytest.mark.parametrize("drop_check_s", [0.25, 0.5])
def test_a_2015_ipod_gets_the_plist_s_five_values_unchanged_whatever_the_world(tmp_path, drop_check_s):
    """travelGiveUp, searchGiveUp, uninformedSearchCorrelation,
    informedSearchCorrelationDecayRate, siteFidelityRate (S15
    ServerController.m:58-63, I15 Forage.mm:256-264), in the iPod's own
    time base: the iPod applies travelGiveUp per 8.15 cm step (Forage.mm:376-377),
    whatever the world's drop checks are (issue 19 item 2). The two pheromone
    rates stay on the server; stepSizeVariation is not sent (S@97425eb)."""
    plist = write_plist(tmp_path / "evolvedParameters.plist", SAMPLE_PLIST)
    cfg = load_server_config("testbed", plist, {"robots.drop_check_s": drop_check_s})
    assert cfg["controller"] == "cpfa7"
    with running_server(tmp_path / "t", cfg, dialect="2015") as srv, Talker(srv) as ipod:
        assert ipod.say(MAC_A) == [SAMPLE_LINE]


def test_a_set_evolved_on_another_clock_reaches_the_ipod_in_its_own(tmp_path):
    """A travel give-up per 0.25 s tick keeps its meaning per 0.5 s, the iPod's
    base (its defaults' and the plist's): survival over two ticks,
    (1 - 0.2)^2 = 0.64, so 0.36 per step; the per-step and dimensionless values
    go out unchanged."""
    src = tmp_path / "set.json"
    src.write_text('{"controller": "cpfa7", "tick_s": 0.25, "travelGiveUpProbability": 0.2,'
                   ' "siteFidelityRate": 7.25, "pheromoneDecayRate": 0.1, "pheromoneLayingRate": 1.5,'
                   ' "searchGiveUpProbability": 0.01, "uninformedSearchCorrelation": 0.4,'
                   ' "informedSearchCorrelationDecayRate": 0.3}')
    cfg = load_server_config("testbed", src)
    with running_server(tmp_path / "t", cfg, dialect="2015") as srv, Talker(srv) as ipod:
        (line,) = ipod.say(MAC_A)
    fields = line.split(",")
    assert fields[0] == "parameters" and len(fields) == 6
    assert float(fields[1]) == pytest.approx(1 - (1 - 0.2) ** 2, rel=1e-8)
    assert fields[2:] == ["0.01", "0.4", "0.3", "7.25"]


def test_the_plist_heteroswarm_export_writes_is_what_a_2015_ipod_gets(tmp_path):
    from heteroswarm.robots_firmware.export import export

    src = tmp_path / "set.json"
    src.write_text('{"controller": "cpfa7", "travelGiveUpProbability": 0.5, "siteFidelityRate": 7.25,'
                   ' "pheromoneDecayRate": 0.1, "pheromoneLayingRate": 1.5, "searchGiveUpProbability": 0.01,'
                   ' "uninformedSearchCorrelation": 0.4, "informedSearchCorrelationDecayRate": 0.3}')
    plist = tmp_path / "evolvedParameters.plist"
    export(src, "plist", plist)
    cfg = load_server_config("testbed", plist)
    assert cfg.parameter_dict["pheromoneLayingRate"] == 1.5
    assert cfg.parameter_sources["travelGiveUpProbability"] == str(plist)
    with running_server(tmp_path / "t", cfg, dialect="2015") as srv, Talker(srv) as ipod:
        assert ipod.say(MAC_A.lower()) == ["parameters,0.5,0.01,0.4,0.3,7.25"]


def test_the_2015_dialect_line_by_line(tmp_path):
    """Status lines, finds and drone lines get no reply (the 2015 server sent
    none); queries get tag,<id>,new|old (S15 PheromoneController.m:51-57); home
    gets pheromone,x,y or a bare pheromone (:131-140)."""
    cfg = load_server_config("testbed", write_plist(tmp_path / "p.plist", SAMPLE_PLIST))
    with running_server(tmp_path / "t", cfg, dialect="2015") as srv, Talker(srv) as a, \
            Talker(srv) as b, Talker(srv) as drone:
        assert a.say(MAC_A) == [SAMPLE_LINE] and b.say(MAC_B) == [SAMPLE_LINE]
        assert a.say(f"{MAC_A},1000000,-35,120,") == []  # the trailing comma is the iPod's
        # the iPod's clock printed by %d: negative after 2^31 us (35.8 min)
        assert a.say(f"{MAC_A},-2147000000,-35,120,") == []
        assert a.say(f"{MAC_A},17") == ["tag,17,new"]
        assert a.say(f"{MAC_A},17") == ["tag,17,new"]  # a query does not mark the tag
        # a find: the iPod's count includes the found tag (Forage.mm:66-67)
        assert a.say(f"{MAC_A},2000000,80,-40,tag,17,3") == []
        assert a.say(f"{MAC_A},17") == ["tag,17,old"] and b.say(f"{MAC_B},17") == ["tag,17,old"]
        assert drone.say("mocap,ardrone,1000,-2000") == [] and drone.say("roundel,-30,45") == []
        assert b.say(f"{MAC_B},3000000,0,0,home")[0].startswith("pheromone,")
        # the forms of the other dialects are refused, and said so
        assert a.say(f"{MAC_A},1,2,3") == ["error,a 2015 status line is MAC,t,x,y, or MAC,t,x,y,home "
                                          "or MAC,t,x,y,tag,<id>,<n>; got 4 fields"]
        assert a.say(f"{MAC_A},1,2,3,tag,5,2,1")[0].startswith("error,a 2015 status line")
        assert a.say(f"{MAC_A},2147483648,2,3,") == ["error,t_us 2147483648 is out of range "
                                                    "[-2147483648, 2147483647]"]
    assert (srv.dir / "00-1E-C2-B4-2A-1F.csv").read_text() == f"{MAC_A},2000000,80,-40,tag,17,3\n"


def test_the_2015_server_s_laying_draw_is_poissoncdf_of_the_ipod_s_count(tmp_path):
    """U < PoissonCDF(n; lambda) with n the iPod's count (S15 PheromoneController.m:76):
    n = 1 and lambda = 0 lay always; lambda = 20 gives PoissonCDF(1; 20) = 21 e^-20,
    about 4e-8: never in 20 finds."""
    for rate, laid in ((0.0, True), (20.0, False)):
        cfg = load_config("testbed", {"controller": "cpfa7", "parameters.pheromoneLayingRate": rate})
        with running_server(tmp_path / f"r{rate}", cfg, dialect="2015") as srv, Talker(srv) as a:
            a.say(MAC_A)
            for k in range(20):
                assert a.say(f"{MAC_A},10,50,60,tag,{k},1") == []
                assert a.say(f"{MAC_A},20,0,0,home") == ["pheromone,50,60" if laid else "pheromone"]


# ------------------------------------------------------------------- 2013 --
def test_the_2013_dialect_line_by_line(tmp_path):
    """The Feb 2013 robots: no reply to the MAC (S13 ABSServerController.m:257-264:
    the connection is named, nothing sent; the sketch holds its parameters),
    status MAC,t,x,y (A13 Ant.cpp:425-440), queries answered tag,new|old
    (ABSServerController.m:270-281), home answered pheromone,x,y or nothing
    (:338-352), every status line in the robot's file under its name (:251, 367-377)."""
    cfg = load_config("testbed", {"parameters.densityConstant": 1.0})  # lay every find
    with running_server(tmp_path / "t", cfg, dialect="2013", names={MAC_A: "Alice"}) as srv, \
            Talker(srv) as a, Talker(srv) as b:
        assert a.say(MAC_A) == [] and b.say(MAC_B) == []
        assert a.say(f"{MAC_A},2000000,0,0,home") == []  # no pheromone yet: nothing
        assert a.say(f"{MAC_A},4294967295,-35,120") == []  # unsigned long micros()
        assert a.say(f"{MAC_A},17") == ["tag,new"]
        assert a.say(f"{MAC_A},5000000,80,-40,tag,17,2") == []  # n excludes the found tag
        assert b.say(f"{MAC_B},17") == ["tag,old"]
        assert b.say(f"{MAC_B},6000000,0,0,home") == []  # laid when its finder is home
        assert a.say(f"{MAC_A},7000000,10,10,home") == ["pheromone,80,-40"]
        assert b.say(f"{MAC_B},8000000,0,0,home") == ["pheromone,80,-40"]
        assert a.say(f"{MAC_A},1,2,3,")[0].startswith("error,a 2013 status line is MAC,t,x,y or")
        assert a.say(f"{MAC_A},-1,2,3") == ["error,t_us -1 is out of range [0, 4294967295]"]
        assert a.say("roundel,5,5") == []
    assert (srv.dir / "Alice.csv").read_text().splitlines() == [
        "Alice,2000000,0,0,home", "Alice,4294967295,-35,120", "Alice,5000000,80,-40,tag,17,2",
        "Alice,7000000,10,10,home"]
    assert (srv.dir / "00-1E-C2-B4-2A-20.csv").read_text().splitlines() == [
        f"{MAC_B},6000000,0,0,home", f"{MAC_B},8000000,0,0,home"]


# ------------------------------------------------------------ heteroswarm --
def test_the_heteroswarm_firmware_gets_its_rule_set_s_values_on_the_world_s_clock(tmp_path):
    """The bridge's robots are the model's robots: iant13's ten (the Feb 2013
    sketch's floats, A@b41e916 and A@43beb4b), and a cpfa7 travel give-up per
    0.5 s checked every 0.25 s in the test bed keeps its per-second meaning:
    1 - (1 - 0.3228)^(0.25 / 0.5)."""
    with running_server(tmp_path / "a", load_config("testbed")) as srv, link(srv.address) as robot:
        assert robot.request(MAC_A) == ("parameters,0.133447,0.075,0.001625,0.538335,2.189899,"
                                        "0.016253,1.9153,0.893526,7.27226,-0.111618")
    plist = write_plist(tmp_path / "evolvedParameters.plist", SAMPLE_PLIST)
    cfg = load_server_config("testbed", plist)
    with running_server(tmp_path / "b", cfg) as srv, link(srv.address) as robot:
        fields = robot.request(MAC_A).split(",")
    assert float(fields[1]) == pytest.approx(1 - (1 - 0.3228) ** 0.5, rel=1e-8)
    assert fields[2:] == ["0.00077", "0.2799", "0.2517", "3.533"]


def test_status_tag_query_tag_event_and_home_line_by_line(tmp_path):
    with running_server(tmp_path / "t", load_config("testbed", {"controller": "cpfa7"})) as srv, \
            link(srv.address) as a, link(srv.address) as b:
        a.request(MAC_A)
        b.request(MAC_B)
        # status lines: MAC,t_us,x_cm,y_cm, (the iPod's trailing comma), acknowledged
        assert a.request(f"{MAC_A},1000000,-35,120,") == "ok"
        # a query does not mark the tag found; the tag event does
        assert a.request(f"{MAC_A},17") == "tag,17,new"
        assert a.request(f"{MAC_A},17") == "tag,17,new"
        assert a.request(f"{MAC_A},2000000,80,-40,tag,17,3,1") == "ok"
        assert a.request(f"{MAC_A},17") == "tag,17,old"
        assert b.request(f"{MAC_B},17") == "tag,17,old"  # the server's list, not the robot's
        # the pending pheromone is laid when its robot is home, not before
        assert b.request(f"{MAC_B},3000000,0,0,home") == "pheromone"
        assert a.request(f"{MAC_A},4000000,0,0,home") == "pheromone,80,-40"
        assert b.request(f"{MAC_B},5000000,0,0,home") == "pheromone,80,-40"
    # the robot's file holds the raw tag line (facts 4: MAC,t_us,x,y,tag,tagId,neighbours)
    assert (srv.dir / "00-1E-C2-B4-2A-1F.csv").read_text() == f"{MAC_A},2000000,80,-40,tag,17,3,1\n"
    assert not (srv.dir / "00-1E-C2-B4-2A-20.csv").exists()


@pytest.mark.parametrize("rate, laid", [(0.0, True), (20.0, False)])
def test_without_a_laying_field_the_server_draws_the_model_s_laying_rule(tmp_path, rate, laid):
    """cpfa7: lay if U < PoissonCDF(n + 1; lambda): 1 for lambda = 0, ~4e-8 for
    lambda = 20, n = 0."""
    cfg = load_config("testbed", {"controller": "cpfa7", "parameters.pheromoneLayingRate": rate})
    with running_server(tmp_path / "t", cfg) as srv, link(srv.address) as a:
        a.request(MAC_A)
        assert a.request(f"{MAC_A},10,50,60,tag,4,0") == "ok"
        assert a.request(f"{MAC_A},20,0,0,home") == ("pheromone,50,60" if laid else "pheromone")


# ------------------------------------------------------------------ drone --
def test_the_drone_lays_waypoints_from_motion_capture_and_from_its_own_position(tmp_path):
    """mocap,<id>,<x_mm>,<y_mm> sets the drone's position (cm, y negated); a bare
    roundel lays a waypoint there; roundel,<x>,<y> lays one at (x, y)."""
    cfg = load_config("testbed", {"controller": "cpfa7", "drone.waypoint_weight": 1e30})
    with running_server(tmp_path / "t", cfg) as srv, link(srv.address) as drone, \
            link(srv.address) as a:
        assert drone.request("roundel").startswith("error,roundel: no drone position")
        assert drone.request("mocap,ardrone,1000,-2000") == "ok"
        assert drone.request("roundel") == "ok"
        a.request(MAC_A)
        assert a.request(f"{MAC_A},1,0,0,home") == "pheromone,100,200"
        assert drone.request("roundel,-30,45") == "ok"
        replies = {a.request(f"{MAC_A},{t},0,0,home") for t in range(2, 60)}
        assert replies == {"pheromone,100,200", "pheromone,-30,45"}


@pytest.mark.parametrize("dialect", ["2013", "2015"])
def test_a_heading_is_relayed_by_mac_or_by_name_spaces_and_all(tmp_path, dialect):
    """mocap,<who>,<heading> goes to that robot as heading,<heading>: the 2015
    server found the connection by MAC (S15 DroneController.m:26,
    ServerController.m:91), the 2013 one by name (S13 ABSServerController.m:220,
    260); a robot with no name in the table is reached by its MAC (issue 19
    item 4)."""
    cfg = (load_config("testbed") if dialect == "2013"
           else load_config("testbed", {"controller": "cpfa7"}))
    with running_server(tmp_path / "t", cfg, dialect=dialect, names={MAC_A: "iAnt-3"}) as srv, \
            Talker(srv) as vicon, Talker(srv) as a, Talker(srv) as b:
        a.say(MAC_A)
        b.say(MAC_B)
        for line, robot, heading in (("mocap,iAnt-3,123.5", a, "123.5"),
                                     (f"mocap,{MAC_A},90", a, "90"),
                                     ("mocap, iAnt-3 , 90 ", a, "90"),
                                     (f"mocap,{MAC_B.lower()}, -45.25", b, "-45.25")):
            assert vicon.say(line) == []
            assert robot.pending() == [f"heading,{heading}"], line
        assert vicon.say("mocap,iAnt-9,10") == ["error,mocap: no robot called 'iAnt-9' has registered"]
        assert vicon.say("mocap,iAnt 3?,10") == ["error,mocap: not a robot name or MAC: 'iAnt 3?'"]


# ----------------------------------------------------------------- robots --
def test_named_unknown_and_refused_robots(tmp_path):
    """Known MACs are logged under their name; unknown ones under their MAC, or
    refused with --known-only."""
    cfg = load_config("testbed")
    with running_server(tmp_path / "open", cfg, names={MAC_A: "Alice"}) as srv, \
            link(srv.address) as a, link(srv.address) as b:
        assert a.request(MAC_A).startswith("parameters,")
        assert b.request(MAC_B).startswith("parameters,")
        a.request(f"{MAC_A},5,1,2,tag,1,0,0")
        b.request(f"{MAC_B},5,1,2,tag,2,0,0")
    assert (srv.dir / "Alice.csv").is_file() and (srv.dir / "00-1E-C2-B4-2A-20.csv").is_file()
    with running_server(tmp_path / "closed", cfg, names={MAC_A: "Alice"}, known_only=True) as srv, \
            link(srv.address) as a, link(srv.address) as b:
        assert b.request(MAC_B) == f"error,unknown robot {MAC_B} (the server takes known robots only)"
        assert b.request(f"{MAC_B},5,1,2,") == f"error,{MAC_B} has not registered; send the MAC alone first"
        assert a.request(MAC_A).startswith("parameters,")


@pytest.mark.parametrize("line, reason", [
    (f"{MAC_A},1,2,3", "a status line has 5, 7 or 8 fields, got 4"),
    (f"{MAC_A},1,2,3,home,", "home: wrong number of fields (6)"),
    (f"{MAC_A},1,2,3,tag,5", "tag: wrong number of fields (6)"),
    (f"{MAC_A},1,2,3,tag,5,-1", "neighbours -1 is out of range [0, 1000]"),
    (f"{MAC_A},1,2,3,tag,5,2,yes", "laying decision must be 0 or 1, got 'yes'"),
    (f"{MAC_A},1,2.5,3,", "x is not an integer: '2.5'"),
    (f"{MAC_A},1,2,3,dance", "unknown event 'dance'; expected tag or home"),
    (f"{MAC_A},abc", "tag id is not a non-negative integer: 'abc'"),
    ("00:1E:C2:B4:2A", "not a MAC address: '00:1E:C2:B4:2A'"),
    (f"{MAC_B},1,2,3,", f"this connection is robot {MAC_A}, not {MAC_B}"),
    ("roundel,1", "roundel takes no fields or x,y"),
    ("mocap,d,1e400,2", "x 1e400 is out of range"),
    ("", "empty line"),
])
def test_refused_lines_get_their_reason_and_change_nothing(tmp_path, line, reason):
    with running_server(tmp_path / "t", load_config("testbed")) as srv, link(srv.address) as a:
        a.request(MAC_A)
        before = (len(srv.trial.store), set(srv.trial.found), srv.trial.robots[MAC_A].statuses)
        assert a.request(line) == f"error,{reason}"
        assert (len(srv.trial.store), set(srv.trial.found), srv.trial.robots[MAC_A].statuses) == before
        assert a.request(f"{MAC_A},1,2,3,") == "ok"  # the connection goes on
