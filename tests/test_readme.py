"""The README documents every config field, parameter and output column."""

from pathlib import Path

import pytest

from abm.foraging.config import FIELDS
from abm.foraging.params import RULE_SETS
from abm.foraging.simulate import RUN_COLUMNS, TRACE_COLUMNS

README = (Path(__file__).resolve().parent.parent / "README.md").read_text()


def test_the_two_set_up_and_go_commands_are_given():
    assert "make demo" in README and "make test" in README


@pytest.mark.parametrize("field", FIELDS, ids=[f.key for f in FIELDS])
def test_config_fields_are_documented_with_their_default(field):
    row = next((line for line in README.splitlines() if line.startswith(f"| `{field.key}` |")), None)
    assert row is not None, field.key
    assert field.allowed() in row and field.meaning in row


def test_every_parameter_is_documented():
    for rs in RULE_SETS.values():
        for p in rs.params:
            assert f"| `{p.name}` | {p.meaning} |" in README, p.name


def test_every_output_column_is_documented():
    for name, meaning in {**RUN_COLUMNS, **TRACE_COLUMNS}.items():
        assert f"| `{name}` | {meaning} |" in README, name
