"""Parameter files: every embedded file loads, every class of bad input is refused with
a message that names the field and the value."""

from pathlib import Path

import pytest
import yaml

from hislo_env.config import loader
from hislo_env.config.loader import ConfigError


@pytest.mark.parametrize("kind", sorted(loader.KINDS))
def test_every_embedded_config_loads_with_sources(kind):
    names = loader.available(kind)
    assert names, f"no embedded {kind} configs"
    for name in names:
        cfg, sources = loader.load_with_sources(kind, name)
        assert sources, name
        assert all(isinstance(v, str) and v.strip() for v in sources.values())


def _truck_data() -> dict:
    path = loader.config_dir("truck") / "cat793d.yaml"
    return yaml.safe_load(path.read_text())


def _write(tmp_path: Path, data: dict, name: str = "t.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _error(tmp_path, data) -> str:
    with pytest.raises(ConfigError) as exc:
        loader.load("truck", _write(tmp_path, data))
    return str(exc.value)


def test_unknown_key_is_named(tmp_path):
    data = _truck_data()
    data["masses"]["bodyy_kg"] = 5.0
    data["sources"]["masses.bodyy_kg"] = "typo"
    msg = _error(tmp_path, data)
    assert "masses.bodyy_kg" in msg and "unknown field" in msg and "5.0" in msg


def test_missing_key_is_named(tmp_path):
    data = _truck_data()
    del data["masses"]["body_kg"]
    del data["sources"]["masses.body_kg"]
    msg = _error(tmp_path, data)
    assert "masses.body_kg" in msg and "missing" in msg


def test_wrong_type_names_field_and_value(tmp_path):
    data = _truck_data()
    data["tire"]["vertical_stiffness_n_per_m"] = "stiff"
    msg = _error(tmp_path, data)
    assert "tire.vertical_stiffness_n_per_m" in msg and "'stiff'" in msg


@pytest.mark.parametrize(
    "section, field, value",
    [
        ("masses", "body_kg", -54431.0),
        ("suspension", "rear_stiffness_n_per_m", 0.0),
        ("suspension", "rear_damping_ns_per_m", -1.0),
        ("masses", "empty_front_axle_share", 1.2),
        ("seat", "travel_m", 0.5),
        ("tire", "lateral_stiffness_n_per_m", float("nan")),
    ],
)
def test_out_of_range_values_are_refused(tmp_path, section, field, value):
    data = _truck_data()
    data[section][field] = value
    msg = _error(tmp_path, data)
    assert f"{section}.{field}" in msg
    assert repr(value) in msg or str(value) in msg


def test_inconsistent_geometry_is_refused(tmp_path):
    data = _truck_data()
    data["geometry"]["body_pivot_x_m"] = 9.0  # ahead of the headboard
    msg = _error(tmp_path, data)
    assert "body_pivot_x_m" in msg


def test_value_without_source_is_refused(tmp_path):
    data = _truck_data()
    del data["sources"]["tire.vertical_damping_ns_per_m"]
    msg = _error(tmp_path, data)
    assert "no source cited for tire.vertical_damping_ns_per_m" in msg


def test_source_for_missing_field_is_refused(tmp_path):
    data = _truck_data()
    data["sources"]["tire.camber_deg"] = "made up"
    msg = _error(tmp_path, data)
    assert "tire.camber_deg" in msg


def test_extends_needs_a_source_for_each_override(tmp_path):
    child = {"extends": "cat793d", "tire": {"vertical_stiffness_n_per_m": 5.0e6}}
    with pytest.raises(ConfigError, match="overrides 'tire.vertical_stiffness_n_per_m'"):
        loader.load("truck", _write(tmp_path, child))
    child["sources"] = {"tire.vertical_stiffness_n_per_m": "test override"}
    cfg, sources = loader.load_with_sources("truck", _write(tmp_path, child))
    assert cfg.tire.vertical_stiffness_n_per_m == 5.0e6
    assert (
        cfg.tire.lateral_stiffness_n_per_m == loader.load("truck", "cat793d").tire.lateral_stiffness_n_per_m
    )
    assert sources["tire.vertical_stiffness_n_per_m"] == "test override"


def test_unknown_name_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="no embedded truck config named 'cat797'"):
        loader.load("truck", "cat797")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        loader.load("truck", bad)


def test_operator_segment_checks(tmp_path):
    data = yaml.safe_load((loader.config_dir("operator") / "two_mass.yaml").read_text())
    data["lumbar_segment"] = "pelvis"
    with pytest.raises(ConfigError, match="lumbar_segment = 'pelvis'"):
        loader.load("operator", _write(tmp_path, data))
