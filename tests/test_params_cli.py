"""`hislo-params`: every embedded configuration lists every parameter with its value and a
source, and docs/parameters.md is what it prints (so the published table cannot go stale)."""

from pathlib import Path

import pytest

from hislo_env.cli import params
from hislo_env.config import loader

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("kind", sorted(loader.KINDS))
def test_every_embedded_config_has_a_source_for_every_value(kind):
    for name in loader.available(kind):
        rows = params.rows(kind, name)
        assert rows, (kind, name)
        assert all(source.strip() for _, _, source in rows), (kind, name)


def test_a_field_left_to_its_default_cites_the_schema():
    """The fast tier's default file sets no door or landing model: their source is the schema."""
    by_path = {p: (v, s) for p, v, s in params.rows("fast", "default")}
    value, source = by_path["door_model"]
    assert value == "'throughput'" and "FastTierConfig.door_model" in source


def test_docs_parameters_md_is_the_commands_output(capsys):
    assert params.main(["--markdown"]) == 0
    printed = capsys.readouterr().out
    assert printed == (ROOT / "docs" / "parameters.md").read_text(), (
        "docs/parameters.md is stale: regenerate it with `hislo-params --markdown > docs/parameters.md`"
    )
