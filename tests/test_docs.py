"""Docs that cannot drift: every result column and every hook is documented."""

from pathlib import Path

import pytest

from tslp_core import hookspecs
from tslp_core.benchmark.store import SCHEMAS

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("table", sorted(SCHEMAS))
def test_every_result_column_is_in_the_benchmark_guide(table):
    guide = (ROOT / "docs" / "benchmark.md").read_text()
    section = guide[guide.index(f"`{table}`: one row per"):]
    missing = [name for name in SCHEMAS[table].names if f"`{name}`" not in section]
    assert not missing, f"docs/benchmark.md does not describe {table} columns {missing}"


def test_every_hook_is_named_in_contributing():
    text = (ROOT / "CONTRIBUTING.md").read_text()
    hooks = [name for name in dir(hookspecs) if name.startswith("tslp_")]
    assert hooks and not [h for h in hooks if f"`{h}`" not in text]
