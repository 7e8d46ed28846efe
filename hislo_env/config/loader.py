"""Load parameter files from YAML, check their provenance, validate them.

A parameter file is a mapping with three reserved keys:

- ``extends``: name of another file of the same kind whose values this file overrides;
- ``sources``: mapping from a dotted field path (``masses.body_kg``) or a section
  prefix (``operator.segments``) to the citation of that value;
- everything else is data, validated by the schema of its kind.

Every leaf value must be covered by a source, every source must name a field that
exists, and a file that overrides a value must cite the new value itself. Errors are
`ConfigError` and name the file, the field and the offending value.
"""

from __future__ import annotations

import copy
import importlib.resources
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, TypeAdapter, ValidationError

from hislo_env.config import schema, yaml_io

KINDS: dict[str, Any] = {
    "truck": schema.TruckConfig,
    "operator": schema.OperatorConfig,
    "ground": schema.HalfSpaceGround,
    "simulation": schema.SimulationConfig,
    "ninedof": schema.NineDofConfig,
    "material": schema.MaterialConfig,
    "fast": schema.FastTierConfig,
    "shovel": schema.ShovelConfig,
    "env": schema.EnvConfig,
    "randomize": schema.RandomizationSpec,
    "conditions": schema.ConditionSets,
}
_RESERVED = ("extends", "sources")


class ConfigError(ValueError):
    """A parameter file or dict is malformed, out of range or lacks a source."""


def config_dir(kind: str) -> Path:
    """Folder of the embedded parameter files of one kind."""
    _check_kind(kind)
    return Path(str(importlib.resources.files("hislo_env.configs") / kind))


def available(kind: str) -> list[str]:
    """Names of the embedded parameter files of one kind."""
    return sorted(p.stem for p in config_dir(kind).glob("*.yaml"))


def load(kind: str, name_or_path: str | Path) -> BaseModel:
    """Load, resolve ``extends``, check sources and validate one parameter file.

    ``name_or_path`` is an embedded name (``"cat793d"``) or a path to a YAML file.
    """
    data, sources, where = _read_resolved(kind, name_or_path)
    _check_sources(data, sources, where)
    return validate(kind, data, where=where)


def load_with_sources(kind: str, name_or_path: str | Path) -> tuple[BaseModel, dict[str, str]]:
    """Like `load`, and also return the resolved ``sources`` mapping."""
    data, sources, where = _read_resolved(kind, name_or_path)
    _check_sources(data, sources, where)
    return validate(kind, data, where=where), sources


def load_overrides(path: str | None) -> dict:
    """GentleDump settings from a YAML file (a ``--config`` option): the keys of
    configs/env/gentle_dump.yaml; ``None`` gives none. Validated by `env_config`."""
    if path is None:
        return {}
    if not Path(path).is_file():
        raise FileNotFoundError(f"--config {path}: no such file")
    try:
        data = yaml_io.load(path)
    except yaml_io.YamlError as err:
        raise ValueError(f"--config {err}") from None
    if not isinstance(data, dict):
        raise ValueError(
            f"--config {path}: expected a mapping of GentleDump settings, got {type(data).__name__}"
        )
    data.pop("sources", None)
    return data


def env_config(*overrides: Mapping[str, Any] | None, where: str = "GentleDump config") -> BaseModel:
    """The embedded GentleDump configuration (configs/env/gentle_dump.yaml) with
    ``overrides`` merged in (nested mappings deeply, later ones win), validated: the
    one way to check a set of env settings without building an env."""
    merged = load("env", "gentle_dump").model_dump()
    for override in overrides:
        if override is not None and not isinstance(override, Mapping):
            raise ConfigError(
                f"{where}: expected a mapping of GentleDump settings, "
                f"got {type(override).__name__} {override!r:.80}"
            )
        merged = _deep_merge(merged, override or {})
    return validate("env", merged, where=where)


# The env config's fields that name other configs (configs/<kind>/<name>.yaml).
_ENV_PARTS = {
    "truck": "truck",
    "ground": "ground",
    "operator": "operator",
    "simulation": "simulation",
    "material": "material",
    "shovel": "shovel",
}


def check_env_config(*overrides: Mapping[str, Any] | None, where: str = "GentleDump config") -> BaseModel:
    """`env_config`, and every configuration it names (truck, ground, operator,
    simulation, material, shovel) loaded and validated too: what a command checks before
    it hands the settings to worker processes, so that a bad name fails here, named."""
    cfg = env_config(*overrides, where=where)
    for field, kind in _ENV_PARTS.items():
        try:
            load(kind, getattr(cfg, field))
        except ConfigError as err:
            raise ConfigError(f"{where}: {field} = {getattr(cfg, field)!r}: {err}") from None
    return cfg


def validate(kind: str, data: Mapping[str, Any], where: str = "<dict>") -> BaseModel:
    """Validate a plain mapping against the schema of ``kind`` (no provenance check).

    Types are strict (``True`` is not an int, ``"2"`` not a number, ``"no"`` not a
    bool). An env config is also checked against the files it names (see
    `_check_env`)."""
    _check_kind(kind)
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{where}: the {kind} config must be a mapping of field names to values, "
            f"got {type(data).__name__} {data!r:.80}"
        )
    try:
        model = TypeAdapter(KINDS[kind]).validate_python(dict(data))
    except ValidationError as err:
        raise ConfigError(_format_validation_error(err, where, data)) from None
    if kind == "env":
        _check_env(model, where)
    return model


def validate_as(model: type[BaseModel], data: Mapping[str, Any], where: str = "<dict>") -> Any:
    """Validate a plain mapping against one schema model, with `validate`'s errors."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of field names to values, got {data!r:.80}")
    try:
        return TypeAdapter(model).validate_python(dict(data))
    except ValidationError as err:
        raise ConfigError(_format_validation_error(err, where, data)) from None


def _check_env(cfg: schema.EnvConfig, where: str) -> None:
    """Cross-file rules of an env config: the control period is a whole number of
    physics steps of the simulation config it names (otherwise every control step
    would silently last round(period / dt) steps, one step for any period below dt)."""
    sim = load("simulation", cfg.simulation)
    dt = sim.timestep_s
    ratio = cfg.control_period_s / dt
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        hint = f"e.g. {max(n, 1) * dt:g}"
        raise ConfigError(
            f"{where}: control_period_s = {cfg.control_period_s!r}: must be a positive whole multiple of the "
            f"physics timestep {dt:g} s (simulation config {cfg.simulation!r}), {hint}"
        )


def embedded_name(kind: str, values: Mapping[str, Any]) -> str:
    """The name of the embedded config of ``kind`` whose values these are (a results file
    records the values, not the name), or ``"custom"``."""
    for name in available(kind):
        if load(kind, name).model_dump() == dict(values):
            return name
    return "custom"


def source_of(sources: Mapping[str, str], path: str) -> str:
    """The citation that covers a dotted field path (the longest matching prefix)."""
    parts = path.split(".")
    for n in range(len(parts), 0, -1):
        key = ".".join(parts[:n])
        if key in sources:
            return sources[key]
    raise KeyError(path)


# ---------------------------------------------------------------------------- helpers
def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise ConfigError(f"unknown config kind {kind!r}; expected one of {sorted(KINDS)}")


def _resolve_path(kind: str, name_or_path: str | Path) -> Path:
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ConfigError(f"{kind} config file not found: {path}")
        return path
    embedded = config_dir(kind) / f"{name_or_path}.yaml"
    if not embedded.is_file():
        raise ConfigError(f"no embedded {kind} config named {name_or_path!r}; available: {available(kind)}")
    return embedded


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml_io.load(path)
    except yaml_io.YamlError as err:
        raise ConfigError(str(err)) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    return data


def _read_resolved(
    kind: str, name_or_path: str | Path, _seen: tuple[Path, ...] = ()
) -> tuple[dict[str, Any], dict[str, str], str]:
    path = _resolve_path(kind, name_or_path).resolve()
    if path in _seen:
        raise ConfigError(f"{path}: circular 'extends' chain {[str(p) for p in _seen]}")
    raw = _read_yaml(path)
    sources = raw.get("sources", {})
    if not isinstance(sources, dict) or not all(isinstance(v, str) for v in sources.values()):
        raise ConfigError(f"{path}: 'sources' must map field paths to citation strings")
    data = {k: v for k, v in raw.items() if k not in _RESERVED}
    parent = raw.get("extends")
    if parent is None:
        return data, dict(sources), str(path)
    base_data, base_sources, _ = _read_resolved(kind, parent, _seen + (path,))
    for leaf_path, _ in leaves(data):
        if not any(leaf_path == key or leaf_path.startswith(key + ".") for key in sources):
            raise ConfigError(f"{path}: overrides '{leaf_path}' of '{parent}' without citing a source for it")
    merged = _deep_merge(base_data, data)
    merged_sources = {k: v for k, v in base_sources.items() if k not in sources}
    merged_sources.update(sources)
    return merged, merged_sources, str(path)


def _deep_merge(base: dict[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def leaves(data: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(data, Mapping):
        for key, value in data.items():
            yield from leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(data, list) and data and all(isinstance(v, Mapping) for v in data):
        for i, value in enumerate(data):
            yield from leaves(value, f"{prefix}.{i}")
    else:
        yield prefix, data


def _check_sources(data: Mapping[str, Any], sources: Mapping[str, str], where: str) -> None:
    paths = [p for p, _ in leaves(data)]
    uncovered = [p for p in paths if not any(p == k or p.startswith(k + ".") for k in sources)]
    if uncovered:
        raise ConfigError(f"{where}: no source cited for {', '.join(uncovered)}")
    dangling = [k for k in sources if not any(p == k or p.startswith(k + ".") for p in paths)]
    if dangling:
        raise ConfigError(f"{where}: 'sources' names fields that do not exist: {', '.join(dangling)}")


def _value_at(data: Any, loc: tuple[Any, ...]) -> Any:
    for key in loc:
        try:
            data = data[key]
        except (KeyError, IndexError, TypeError):
            return "<missing>"
    return data


def _format_validation_error(err: ValidationError, where: str, data: Mapping[str, Any]) -> str:
    lines = []
    for e in err.errors():
        loc = tuple(e["loc"])
        path = ".".join(str(p) for p in loc) or "<top level>"
        if e["type"] == "missing":
            lines.append(f"{path}: missing required field")
        elif e["type"] == "extra_forbidden":
            lines.append(f"{path}: unknown field (value {e['input']!r})")
        elif e["type"] in ("value_error", "assertion_error") and not loc:
            lines.append(e["msg"].removeprefix("Value error, "))
        else:
            lines.append(f"{path} = {_value_at(data, loc)!r}: {e['msg']}")
    return f"{where}: " + "; ".join(lines)
