"""The layers of docs/architecture.md, enforced: each subpackage imports only the ones
below it (lazy imports inside functions count too), so there are no cycles."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# subpackage -> the hislo_env subpackages it may import (docs/architecture.md).
ALLOWED = {
    "config": set(),
    "iso2631": set(),
    "model": {"config"},
    "measurement": {"config", "iso2631", "model"},
    "simulation": {"config", "iso2631", "model", "measurement"},
    "envs": {"config", "simulation"},
    "agents": {"config", "envs"},
    "reference": {"config", "iso2631", "model", "measurement"},
    "evaluation": {"config", "iso2631", "model", "measurement", "simulation", "envs", "agents", "reference"},
    "cli": {
        "config",
        "iso2631",
        "model",
        "measurement",
        "simulation",
        "envs",
        "agents",
        "reference",
        "evaluation",
    },
}


def _modules():
    for path in sorted((ROOT / "hislo_env").rglob("*.py")):
        parts = path.relative_to(ROOT / "hislo_env").parts
        if len(parts) > 1:
            yield parts[0], path
    for path in sorted((ROOT / "agents").rglob("*.py")):
        yield "agents", path


def _package_of(path: Path) -> list[str]:
    """The dotted package of a module file, as installed (agents/ is hislo_env.agents)."""
    rel = path.relative_to(ROOT).with_suffix("").parts
    parts = ["hislo_env", *rel] if rel[0] == "agents" else list(rel)
    return parts[:-1]


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level > 0:  # from ..envs import x
            base = _package_of(path)[: len(_package_of(path)) - (node.level - 1)]
            module = ".".join(base + ([node.module] if node.module else []))
            yield from ([module] if node.module else (f"{module}.{a.name}" for a in node.names))
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.module == "hislo_env":  # from hislo_env import iso2631
                yield from (f"hislo_env.{a.name}" for a in node.names)
            else:
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names)


def test_every_subpackage_is_in_the_table():
    found = {pkg for pkg, _ in _modules()}
    assert found - {"configs"} <= set(ALLOWED), (
        f"add {sorted(found - set(ALLOWED))} to ALLOWED and docs/architecture.md"
    )


@pytest.mark.parametrize(
    "pkg, path", list(_modules()), ids=lambda v: str(v).rsplit("/", 2)[-1] if isinstance(v, Path) else v
)
def test_imports_follow_the_layers(pkg, path):
    bad = []
    for module in _imports(path):
        parts = module.split(".")
        if parts[0] != "hislo_env" or len(parts) < 2:
            continue
        target = parts[1]
        if target in ("__version__", "ENV_ID", "FAST_ENV_ID"):
            continue
        if target != pkg and target not in ALLOWED.get(pkg, set()):
            bad.append(module)
    assert not bad, (
        f"{path.relative_to(ROOT)} ({pkg}) imports {bad}; allowed: {sorted(ALLOWED.get(pkg, set()))}"
    )
