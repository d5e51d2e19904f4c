"""Docs that cannot drift: every result column and every hook is documented."""

from pathlib import Path

import pytest

from tslp_core import hookdoc, hookspecs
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


def test_the_hook_reference_is_generated_from_the_hook_specs_as_they_are():
    assert hookdoc.REFERENCE.read_text() == hookdoc.render(), (
        f"docs/hooks.md is stale: regenerate it with `{hookdoc.REGENERATE}`"
    )


def test_the_hook_reference_documents_every_hook_with_its_parameters():
    reference = hookdoc.render()
    grouped = [name for _, names in hookdoc.hook_groups() for name in names]
    assert sorted(grouped) == sorted(name for name in dir(hookspecs) if name.startswith("tslp_"))
    assert "### `tslp_policy_evaluated(experiment: ExperimentInfo, arm_set: ArmSet, policy: str, result: RolloutResult) -> None`" in reference
    assert "- `policy`: the policy's name as the user gave it" in reference
    assert ":class:" not in reference and "``" not in reference
