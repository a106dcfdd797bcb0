"""Flash and RAM use of the firmware builds, checked against the boards' limits.

The limits are the Arduino core's own (``boards.txt``: ``upload.maximum_size``,
the flash left by the bootloader, and ``upload.maximum_data_size``, the SRAM).
Flash = .text + .data (the initialised data is stored in flash too); static
RAM = .data + .bss + .noinit, the rest of the SRAM being left to the stack.

Usage: ``python -m heteroswarm.robots_firmware.sizes --boards-txt FILE [--out JSON] BOARD=ELF ...``
(BOARD: uno, uno-robot or mega). Exits 1 when a build does not fit.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path

from heteroswarm.abm.io import atomic_write_text

#: Our build name -> (boards.txt prefix for flash, for RAM, MCU).
BOARDS = {
    "uno": ("uno", "uno", "atmega328p"),
    "uno-robot": ("uno", "uno", "atmega328p"),
    "mega": ("mega.menu.cpu.atmega2560", "mega", "atmega2560"),
}


def read_boards_txt(path: Path) -> dict[str, str]:
    out = {}
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#") and "=" in line:
            k, v = line.split("=", 1)
            out[k.strip()] = v.strip()
    return out


def limits(board: str, boards_txt: dict[str, str]) -> tuple[int, int]:
    """(flash bytes, RAM bytes) available on ``board``."""
    flash_key, ram_key, _ = BOARDS[board]
    flash = boards_txt.get(f"{flash_key}.upload.maximum_size") or boards_txt[f"{ram_key}.upload.maximum_size"]
    ram = boards_txt.get(f"{ram_key}.upload.maximum_data_size") or boards_txt[
        f"{flash_key}.upload.maximum_data_size"
    ]
    return int(flash), int(ram)


def section_sizes(elf: Path, size_tool: str = "avr-size") -> dict[str, int]:
    """Section name -> bytes, from ``avr-size -A``."""
    text = subprocess.run([size_tool, "-A", str(elf)], check=True, capture_output=True, text=True).stdout
    out = {}
    for line in text.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+\d+", line)
        if m:
            out[m.group(1)] = int(m.group(2))
    return out


def usage(elf: Path) -> tuple[int, int]:
    """(flash bytes, static RAM bytes) of a firmware ELF."""
    s = section_sizes(elf)
    flash = s.get(".text", 0) + s.get(".data", 0)
    ram = s.get(".data", 0) + s.get(".bss", 0) + s.get(".noinit", 0)
    return flash, ram


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m heteroswarm.robots_firmware.sizes")
    ap.add_argument("--boards-txt", type=Path, required=True)
    ap.add_argument("--out", type=Path)
    ap.add_argument("builds", nargs="+", help="BOARD=ELF")
    args = ap.parse_args(argv)
    btxt = read_boards_txt(args.boards_txt)
    report, ok = {}, True
    print(f"{'board':<10} {'flash used':>10} {'of':>8} {'RAM used':>9} {'of':>6}")
    for item in args.builds:
        board, elf = item.split("=", 1)
        flash, ram = usage(Path(elf))
        fmax, rmax = limits(board, btxt)
        fits = flash <= fmax and ram <= rmax
        ok &= fits
        report[board] = {
            "mcu": BOARDS[board][2],
            "elf": elf,
            "flash_bytes": flash,
            "flash_max": fmax,
            "ram_bytes": ram,
            "ram_max": rmax,
            "fits": fits,
        }
        print(
            f"{board:<10} {flash:>10} {fmax:>8} {ram:>9} {rmax:>6}"
            f"  ({100 * flash / fmax:.1f}% flash, {100 * ram / rmax:.1f}% RAM){'' if fits else '  DOES NOT FIT'}"
        )
    if args.out:
        atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
