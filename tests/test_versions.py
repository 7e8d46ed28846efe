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


def _requirements() -> list[str]:
    """Every requirement string of pyproject.toml's dependencies and extras (tomllib is not in
    Python 3.10): the quoted entries of its `[project]` arrays."""
    text = (ROOT / "pyproject.toml").read_text()
    project = text.split("[project]", 1)[1].split("[project.scripts]", 1)[0]
    return re.findall(r'^\s*"([A-Za-z0-9_.-]+(?:\[[^\]]*\])?\s*[<>=!~][^"]*)"', project, flags=re.MULTILINE)


def test_every_dependency_is_bounded_to_a_tested_series():
    """A fresh install cannot pull an untested major (or, for the physics, minor) release:
    every requirement has an upper bound or a pin."""
    from packaging.requirements import Requirement

    reqs = [Requirement(r) for r in _requirements()]
    assert {"mujoco", "numpy", "gymnasium", "stable-baselines3", "torch"} <= {r.name for r in reqs}
    unbounded = [str(r) for r in reqs if not any(s.operator in ("<", "<=", "==", "~=") for s in r.specifier)]
    assert not unbounded, f"requirements without an upper bound in pyproject.toml: {unbounded}"
