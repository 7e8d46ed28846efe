"""The installed physics is the one the project's numbers were measured with."""

import json
import re
from importlib import metadata
from pathlib import Path

import mujoco

from hislo_env.evaluation.results import dumps, provenance

ROOT = Path(__file__).resolve().parents[1]


def _pinned_mujoco() -> str:
    # The requirement lines of pyproject.toml (tomllib is not in Python 3.10).
    deps = re.findall(r'^\s*"(mujoco[^"]*)"', (ROOT / "pyproject.toml").read_text(), flags=re.MULTILINE)
    pins = [re.fullmatch(r"mujoco==([0-9.]+)", d.replace(" ", "")) for d in deps]
    assert len(pins) == 1 and pins[0], f"mujoco must be pinned to one version in pyproject.toml, found {deps}"
    return pins[0].group(1)


def test_mujoco_is_pinned_and_installed_at_the_pin():
    assert mujoco.__version__ == _pinned_mujoco()
    assert metadata.version("mujoco") == mujoco.__version__


def test_results_files_record_the_mujoco_version():
    text = dumps({"value": float("nan"), "rows": [1.0, float("inf")]})
    data = json.loads(text)
    assert data["provenance"]["mujoco"] == mujoco.__version__
    assert data["value"] is None and data["rows"] == [1.0, None]  # strict JSON: no NaN tokens
    assert "NaN" not in text and "Infinity" not in text
    assert provenance()["provenance"]["hislo_env"] is not None
