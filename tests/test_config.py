"""Config loading: presets, dotted overrides, parameter files, validation."""

import json

import numpy as np
import pytest

from abm.errors import ConfigError
from abm.fields import parse_overrides
from abm.foraging.config import FIELDS, load_config, load_parameter_file, resolve
from abm.foraging.params import CPFA7, IANT13
from abm.foraging.world import grid_size, make_settings, tick_count


@pytest.mark.parametrize("preset,cells,ticks,robots,tags", [
    ("testbed", (31, 31), 3600, 2, 32),
    ("iant-sim", (90, 90), 6750, 6, 256),
    ("cpfa-argos", (125, 125), 7200, 6, 256),
])
def test_presets_describe_their_worlds(preset, cells, ticks, robots, tags):
    """The presets are the worlds the design card names, in cells and ticks."""
    cfg = load_config(preset)
    assert grid_size(cfg) == cells
    assert tick_count(cfg) == ticks
    assert cfg["robots.count"] == robots and cfg["tags.count"] == tags


def test_si_units_are_converted_once():
    cfg = load_config("testbed")
    s = make_settings(cfg)
    # 0.3 m/s at 0.5 s ticks on 8 cm cells: 1.875 cells per tick
    assert s.drone_speed == pytest.approx(0.3 * 0.5 / 0.08)
    assert s.view_radius == pytest.approx(0.5 / 0.08)
    assert s.scan_ticks == 20
    assert (s.nest_x, s.nest_y) == (15, 15)


def test_the_three_interface_keys_override():
    cfg = load_config("testbed", ["drone.enabled=false", "tags.clusters=[8,8,8,8]",
                                  "robots.count=6"])
    assert cfg["drone.enabled"] is False
    assert cfg["tags.clusters"] == [8, 8, 8, 8] and cfg["tags.count"] == 32
    assert cfg["robots.count"] == 6


def test_override_values_parse_as_toml_with_bare_strings():
    assert parse_overrides(["a=1", "b=2.5", "c=true", "d=[1, 2]", "e=cpfa7", 'f="x y"']) == {
        "a": 1, "b": 2.5, "c": True, "d": [1, 2], "e": "cpfa7", "f": "x y"}
    with pytest.raises(ConfigError, match="expected key=value"):
        parse_overrides(["robots.count"])


@pytest.mark.parametrize("override,message", [
    ({"robots.cout": 3}, r"unknown config key 'robots.cout'; known keys: robots.count"),
    ({"robots.count": -3}, r"robots.count = -3 is not allowed; expected an integer in \[1, 100000\]"),
    ({"robots.count": "six"}, r"robots.count = 'six' is not allowed; expected an integer"),
    ({"robots.count": 2.5}, r"robots.count = 2.5 is not allowed"),
    ({"drone.enabled": 1}, r"drone.enabled = 1 is not allowed; expected true or false"),
    ({"controller": "cpfa9"}, r"controller = 'cpfa9' is not allowed; expected one of 'iant13', 'cpfa7'"),
    ({"tick_s": 0.0}, r"tick_s = 0.0 is not allowed; expected a number in \(0, 3600\]"),
    ({"tags.layout": "power_law", "tags.count": 100}, "needs a multiple of 64"),
    ({"tags.count": 40}, "tags.clusters sums to 32"),
    ({"arena.width_m": 0.1}, "at least 3 cells"),
    ({"tags.clusters": [2000]}, "does not fit"),
    ({"parameters.walkDropRate": 2}, r"parameters.walkDropRate = 2.0 is out of bounds; allowed range \[0, 1\]"),
    ({"parameters.bogus": 2}, "unknown parameter parameters.bogus"),
])
def test_bad_fields_are_named_with_their_allowed_range(override, message):
    with pytest.raises(ConfigError, match=message):
        load_config("testbed", override)


def test_error_messages_are_one_line():
    for override in ({"robots.count": -1}, {"nosuch.key": 1}, {"tags.count": 40}):
        with pytest.raises(ConfigError) as exc:
            load_config("testbed", override)
        assert "\n" not in str(exc.value)


def test_malformed_toml_names_the_file_and_position(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[robots]\ncount = = 3\n")
    with pytest.raises(ConfigError, match=r"cannot parse .*bad.toml: .*line 2"):
        load_config(bad)


def test_unknown_section_in_a_file(tmp_path):
    f = tmp_path / "w.toml"
    f.write_text("[robot]\ncount = 3\n")
    with pytest.raises(ConfigError, match="unknown config key 'robot'"):
        load_config(f)


def test_resolved_config_round_trips_through_toml(tmp_path):
    cfg = load_config("cpfa-argos", {"robots.count": 4, "parameters.siteFidelityRate": 2.5})
    f = tmp_path / "resolved.toml"
    f.write_text(cfg.to_toml())
    again = load_config(f)
    assert again.config_hash() == cfg.config_hash()
    assert dict(again.values) == dict(cfg.values)
    assert np.array_equal(again.parameters, cfg.parameters)


def test_config_hash_ignores_the_name_but_not_the_parameters():
    a = load_config("testbed")
    assert load_config("testbed", {"name": "other"}).config_hash() == a.config_hash()
    assert load_config("testbed", {"parameters.walkDropRate": 0.2}).config_hash() != a.config_hash()


def test_every_field_default_is_valid():
    cfg = resolve({})
    for f in FIELDS:
        assert f.check(cfg[f.key]) == cfg[f.key]


def test_switching_controller_resets_parameters():
    cfg = load_config("testbed").with_overrides({"controller": "cpfa7"})
    assert np.array_equal(cfg.parameters, CPFA7.defaults())


# ----------------------------------------------------------- parameter files --
def test_parameter_files_in_every_format(tmp_path):
    vals = IANT13.as_dict(IANT13.defaults())
    vals["walkDropRate"] = 0.25
    (tmp_path / "p.json").write_text(json.dumps(vals))
    (tmp_path / "best.json").write_text(json.dumps({"controller": "iant13", "parameters": vals}))
    header = ",".join(IANT13.names) + ",tagsCollected"
    rows = [",".join(str(vals[n] if i else 0.5) for n in IANT13.names) + ",3" for i in range(2)]
    (tmp_path / "p.csv").write_text("\n".join([header, *rows]) + "\n")
    (tmp_path / "p.toml").write_text('controller = "iant13"\n[parameters]\n'
                                     + "".join(f"{k} = {v}\n" for k, v in vals.items()))
    for name in ("p.json", "best.json", "p.csv", "p.toml"):
        rs, vec = load_parameter_file(tmp_path / name)
        assert rs is IANT13
        assert vec[IANT13.index("walkDropRate")] == 0.25, name
    rs, vec = load_parameter_file(tmp_path)  # a run directory: its best.json
    assert rs is IANT13


def test_params_file_sets_the_controller(tmp_path):
    vals = CPFA7.as_dict(CPFA7.defaults())
    (tmp_path / "c.json").write_text(json.dumps(vals))
    cfg = load_config("testbed", params_file=tmp_path / "c.json")
    assert cfg["controller"] == "cpfa7"
    with pytest.raises(ConfigError, match="holds cpfa7 parameters"):
        load_config("testbed", {"controller": "iant13"}, params_file=tmp_path / "c.json")


@pytest.mark.parametrize("name,text,message", [
    ("a.json", "{not json", "cannot parse"),
    ("b.json", "[1, 2]", "expected a JSON object"),
    ("c.json", '{"walkDropRate": 0.1}', "missing iant13 parameters: decayRate, searchGiveupRate"),
    ("h.json", '{"walkDropRate": 0.1, "flyRate": 2}', "not a parameter set of any rule set; closest is iant13, unknown flyRate"),
    ("i.json", '{"controller": "cpfa7", "walkDropRate": 0.1}', "unknown cpfa7 parameters: walkDropRate"),
    ("j.json", '{"controller": "cpfa9"}', "controller = 'cpfa9' is not a rule set"),
    ("d.csv", "walkDropRate\n", "at least one row"),
    ("e.csv", "a,b\n1\n", "last row has 1 fields"),
    ("f.yaml", "x: 1", "unknown parameter file type"),
    ("g.toml", "[parameters\n", "cannot parse"),
])
def test_malformed_parameter_files(tmp_path, name, text, message):
    (tmp_path / name).write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_parameter_file(tmp_path / name)


def test_a_partial_parameter_file_keeps_the_configs_other_values_and_says_so(tmp_path):
    """{"decayRate": 0.01} overrides one parameter; the preset's and the defaults' stay,
    and the config records where each came from."""
    (tmp_path / "p.json").write_text('{"decayRate": 0.01}')
    (tmp_path / "w.toml").write_text("[parameters]\nwalkDropRate = 0.3\n")
    cfg = load_config(tmp_path / "w.toml", ["parameters.dirTimePow=0.5"],
                      params_file=tmp_path / "p.json")
    p = cfg.parameter_dict
    assert p["decayRate"] == 0.01 and p["walkDropRate"] == 0.3 and p["dirTimePow"] == 0.5
    assert p["dirDevConst"] == IANT13.params[IANT13.index("dirDevConst")].default
    src = cfg.parameter_sources
    assert src["decayRate"] == str(tmp_path / "p.json")
    assert src["walkDropRate"] == str(tmp_path / "w.toml")
    assert src["dirTimePow"] == "--set" and src["dirDevConst"] == "default"
    from abm.io import provenance

    assert provenance(cfg, 0)["parameter_sources"] == dict(src)


def test_a_flat_json_may_name_its_rule_set(tmp_path):
    (tmp_path / "c.json").write_text('{"controller": "cpfa7", "siteFidelityRate": 2.5}')
    cfg = load_config("testbed", params_file=tmp_path / "c.json")
    assert cfg["controller"] == "cpfa7" and cfg.parameter_dict["siteFidelityRate"] == 2.5
    # the testbed's iant13 values mean nothing to cpfa7: the rest are cpfa7's defaults
    assert cfg.parameter_dict["pheromoneLayingRate"] == CPFA7.defaults()[CPFA7.index("pheromoneLayingRate")]


def test_with_parameters_takes_a_mapping_or_a_full_vector_and_says_what_it_wants(testbed):
    cfg = testbed.with_parameters({"walkDropRate": 0.5})
    assert cfg.parameter_dict["walkDropRate"] == 0.5
    assert cfg.parameter_dict["decayRate"] == testbed.parameter_dict["decayRate"]
    with pytest.raises(ConfigError, match="unknown parameter parameters.walkdrop"):
        testbed.with_parameters({"walkdrop": 0.5})
    with pytest.raises(ConfigError, match="expected 13 values for iant13"):
        testbed.with_parameters([0.1, 0.2])
    with pytest.raises(ConfigError, match="13 numbers in schema order"):
        testbed.with_parameters(0.5)


def test_parameter_file_values_are_bounds_checked(tmp_path):
    vals = IANT13.as_dict(IANT13.defaults())
    vals["dirTimePow"] = 9.0
    (tmp_path / "p.json").write_text(json.dumps(vals))
    with pytest.raises(ConfigError, match=r"dirTimePow = 9.0 is out of bounds; allowed range \[0, 5\]"):
        load_parameter_file(tmp_path / "p.json")
