"""The firmware builds for the Uno and the Mega with Debian's AVR toolchain,
fits both, and takes its names, bounds and defaults from the schema."""

from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from abm.foraging.params import CPFA7, IANT13, RULE_SETS
from robots_firmware import export as ex
from robots_firmware import protocol as pr
from robots_firmware import sizes
from robots_firmware import testing as fw
from robots_firmware.headers import render_default_params_header
from robots_firmware.testing import BUILD, HERE, SimulatedBoard

# fixtures shared by the firmware tests (robots_firmware/testing.py)
firmware_build = fw.firmware_build

# From the datasheets, minus the Arduino bootloaders (optiboot 0.5 KiB, the
# Mega's stk500v2 8 KiB): (flash bytes, SRAM bytes, avr-objdump architecture).
LIMITS = {
    "uno": (32768 - 512, 2048, "avr:5"),
    "uno-robot": (32768 - 512, 2048, "avr:5"),
    "mega": (262144 - 8192, 8192, "avr:6"),
}


@pytest.mark.parametrize("board", list(LIMITS))
def test_board_builds_and_fits(firmware_build, board):
    """flash and static RAM within the board's limits, for the right MCU family."""
    elf = BUILD / board / "firmware.elf"
    assert elf.is_file() and (BUILD / board / "firmware.hex").is_file()
    flash_max, ram_max, arch = LIMITS[board]
    flash, ram = sizes.usage(elf)
    assert 8000 < flash <= flash_max
    assert 200 < ram <= ram_max
    head = subprocess.run(["avr-objdump", "-f", str(elf)], capture_output=True, text=True, check=True)
    assert f"architecture: {arch}" in head.stdout
    report = json.loads((BUILD / "sizes.json").read_text())
    assert report[board]["flash_bytes"] == flash and report[board]["ram_bytes"] == ram
    assert report[board]["fits"] and report[board]["flash_max"] == flash_max
    assert report[board]["ram_max"] == ram_max


def test_robot_build_links_softwareserial_and_the_others_do_not(firmware_build):
    """The uno-robot build talks over SoftwareSerial (D4/D5); the simulated builds over Serial."""
    def symbols(board):
        out = subprocess.run(["avr-nm", "-C", str(BUILD / board / "firmware.elf")],
                             capture_output=True, text=True, check=True).stdout
        return out
    assert "SoftwareSerial" in symbols("uno-robot")
    assert "SoftwareSerial" not in symbols("uno") and "SoftwareSerial" not in symbols("mega")


def parse_schema_header(text):
    """(rule set name -> (ids by name, lows, highs, names)) from the generated header."""
    out = {}
    for rs in RULE_SETS.values():
        up = rs.name.upper()
        idx = {m[0]: int(m[1]) for m in re.findall(rf"#define HS_{up}_(\w+) (\d+)\n", text)
               if m[0] != "COUNT"}
        lows = re.search(rf"hs_{rs.name}_low\[(\d+)\] PROGMEM = {{ (.*?) }};", text)
        highs = re.search(rf"hs_{rs.name}_high\[(\d+)\] PROGMEM = {{ (.*?) }};", text)
        names = re.search(rf'hs_{rs.name}_names\[\] PROGMEM = "(.*?)";', text).group(1)
        def f(m):
            return [pr.decimal_to_f32(v.rstrip("f")) for v in m.group(2).split(", ")]

        out[rs.name] = (idx, f(lows), f(highs), names.split("\\0")[:-1],
                        int(re.search(rf"#define HS_{up}_COUNT (\d+)", text).group(1)),
                        int(re.search(rf"#define HS_RULESET_{up} (\d+)", text).group(1)))
    return out


def test_generated_headers_follow_the_schema(firmware_build):
    """Index macros, names, float32 bounds, sizes and limits all come from abm/params.py."""
    text = (BUILD / "gen" / "hs_generated_schema.h").read_text()
    parsed = parse_schema_header(text)
    for rs in RULE_SETS.values():
        idx, lows, highs, names, count, rid = parsed[rs.name]
        assert idx == {n: i for i, n in enumerate(rs.names)}
        assert names == list(rs.names) and count == rs.size and rid == rs.id
        assert lows == [np.float32(p.low) for p in rs.params]
        assert highs == [np.float32(p.high) for p in rs.params]
    assert f"#define HS_MAX_LINE {pr.MAX_LINE}" in text
    assert f"#define HS_MAX_PARAMS {max(r.size for r in RULE_SETS.values())}" in text
    assert "#define HS_DECISION_STREAM 0x68657465UL" in text  # abm.rng.DECISION_STREAM, "hete"
    params_h = (BUILD / "gen" / "hs_generated_params.h").read_text()
    assert params_h == render_default_params_header()
    assert params_h == ex.render_header(IANT13, IANT13.defaults(),
                                        {"source": "schema defaults (abm/params.py)"})


def test_no_parameter_name_or_bound_is_written_by_hand_in_c():
    """The firmware's C names parameters only through the generated macros."""
    src = HERE / "firmware"
    text = "".join(p.read_text() for p in src.rglob("*") if p.suffix in (".c", ".cpp", ".h", ".ino"))
    for rs in RULE_SETS.values():
        for name in rs.names:
            for m in re.finditer(rf"\b\w*{name}\b", text):
                assert m.group(0) == f"HS_{rs.name.upper()}_{name}", m.group(0)


def test_run_parameters_compile_in_as_defaults(firmware_build, tmp_path):
    """make PARAMS=<run dir> bakes a run's set in; the firmware boots with it."""
    vec = CPFA7.random(np.random.default_rng(9))
    run = tmp_path / "run"
    run.mkdir()
    (run / "best.json").write_text(json.dumps({"controller": "cpfa7", "parameters": CPFA7.as_dict(vec),
                                               "fitness": 1.0, "provenance": {"seed": 1}}))
    build = tmp_path / "build"
    for target in (["headers"], [str(build / "uno" / "firmware.elf")]):
        subprocess.run(["make", "-C", str(HERE), "-j2", f"BUILD={build}", f"PARAMS={run}",
                        f"PYTHON={__import__('sys').executable}", *target],
                       check=True, capture_output=True)
    header = (build / "gen" / "hs_generated_params.h").read_text()
    assert header == ex.export(run, "header")
    with SimulatedBoard("uno", elf=build / "uno" / "firmware.elf") as board:
        name, source, crc = board.link.status()
        assert (name, source) == ("cpfa7", "default")
        assert crc == pr.crc32_values(pr.robot_values(CPFA7, vec))
        assert f"0x{crc:08X}UL" in header
        got_name, values = board.link.get_parameters()
        assert got_name == "cpfa7"
        assert [pr.decimal_to_f32(v) for v in values] == list(pr.robot_values(CPFA7, vec))
