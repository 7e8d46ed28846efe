"""Operating conditions of a loading episode, and domain randomisation over them.

`schema.Conditions` is one episode's set (material, lump sizes, payload already in the
truck, ground, truck parameters; a condition left out keeps the configured value);
`schema.RandomizationSpec` gives conditions a range or choices (``configs/randomize/``,
each range with its source); `schema.ConditionSets` names held-out sets
(``configs/conditions/``). Here: reading them (errors name the field and the value),
drawing a spec with a generator (`draw`), filling a set with the configured values and
checking the truck's load limit (`resolve`), and the material and truck configs an
episode is built from (`material`, `truck`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from hislo_env.config import loader, schema
from hislo_env.config.schema import Choices, Conditions, RandomizationSpec, Range

__all__ = ["Conditions", "RandomizationSpec", "condition_sets", "conditions", "draw", "resolve"]

NAMES = tuple(Conditions.model_fields)

# The heaviest load a CAT 793 may carry: Caterpillar's 10/10/20 payload policy (no load
# above 120 % of the rated payload), checked for the initial payload plus every pass.
MAX_LOAD_SHARE = 1.2


def material(cond: Conditions, base: schema.MaterialConfig) -> schema.MaterialConfig:
    """The material config with the conditions' densities and lump-size distribution."""
    fields = ("particle_density_kg_per_m3", "bulk_density_kg_per_m3", "median_diameter_m", "geometric_std")
    return _override("material", base, {f: getattr(cond, f) for f in fields})


def truck(cond: Conditions, base: schema.TruckConfig) -> schema.TruckConfig:
    """The truck config with the conditions' suspension, tires and seat."""
    s, t = base.suspension, base.tire
    k, c, kt = (
        1.0 if v is None else v
        for v in (cond.suspension_stiffness_scale, cond.suspension_damping_scale, cond.tire_stiffness_scale)
    )
    changes: dict[str, Any] = {}
    if k != 1.0 or c != 1.0:
        changes["suspension"] = {
            "rear_stiffness_n_per_m": s.rear_stiffness_n_per_m * k,
            "front_stiffness_n_per_m": s.front_stiffness_n_per_m * k,
            "rear_damping_ns_per_m": s.rear_damping_ns_per_m * c,
            "front_damping_ns_per_m": s.front_damping_ns_per_m * c,
        }
    if kt != 1.0:
        # The lateral and longitudinal stiffnesses are set as shares of the vertical one.
        stiffnesses = ("vertical", "lateral", "longitudinal")
        changes["tire"] = {
            f"{d}_stiffness_n_per_m": getattr(t, f"{d}_stiffness_n_per_m") * kt for d in stiffnesses
        }
    seat = {"stiffness_n_per_m": cond.seat_stiffness_n_per_m, "damping_ns_per_m": cond.seat_damping_ns_per_m}
    if any(v is not None for v in seat.values()):
        changes["seat"] = seat
    return _override("truck", base, changes)


def flat(cond: Conditions) -> dict[str, float | str]:
    """The set conditions as a flat dict (``condition_<name>``), for info and loggers."""
    return {f"condition_{k}": v for k, v in cond.model_dump().items() if v is not None}


def _override(kind: str, base: BaseModel, changes: Mapping[str, Any]) -> Any:
    """``base`` with the non-None ``changes`` merged in, validated (errors name the field)."""
    changes = {k: v for k, v in changes.items() if v is not None}
    if not changes:
        return base
    data = base.model_dump()
    for key, value in changes.items():
        if isinstance(value, Mapping):
            data[key] = {**data[key], **{k: v for k, v in value.items() if v is not None}}
        else:
            data[key] = value
    return loader.validate(kind, data, where=f"conditions ({kind})")


def check_ground(name: str, where: str = "conditions") -> None:
    """A ground condition names a ground config (embedded or a YAML path)."""
    try:
        loader.load("ground", name)
    except loader.ConfigError as err:
        raise loader.ConfigError(f"{where}: ground = {name!r}: {err}") from None


def randomization_spec(spec: str | Path | Mapping | RandomizationSpec) -> RandomizationSpec:
    """A spec from a shipped name (``"default"``), a YAML path, a dict or a spec."""
    if isinstance(spec, RandomizationSpec):
        out = spec
    elif isinstance(spec, (str, Path)):
        out = loader.load("randomize", spec)
    elif isinstance(spec, Mapping):
        data = {k: v for k, v in spec.items() if k != "sources"}
        out = loader.validate("randomize", data, where="randomize")
    else:
        raise TypeError(
            f"randomize must be a spec name, YAML path, mapping or RandomizationSpec, got {spec!r:.80}"
        )
    if out.ground is not None:
        for choice in out.ground.choices:
            check_ground(choice, "randomize")
    return out


def conditions(value: Mapping | Conditions) -> Conditions:
    """Explicit conditions (``reset(options={"conditions": ...})``; the ``condition_``
    prefix of info's keys is accepted), validated."""
    if isinstance(value, Conditions):
        cond = value
    elif isinstance(value, Mapping):
        data = {str(k).removeprefix("condition_"): v for k, v in value.items()}
        cond = loader.validate_as(Conditions, data, where="conditions")
    else:
        raise TypeError(f"conditions must be a mapping of condition names to values, got {value!r:.80}")
    if cond.ground is not None:
        check_ground(cond.ground)
    return cond


def condition_sets(name_or_path: str | Path) -> dict[str, Conditions]:
    """Named sets from a shipped name (``"heldout"``) or a YAML path."""
    sets = loader.load("conditions", name_or_path)
    for name, cond in sets.sets.items():
        if cond.ground is not None:
            check_ground(cond.ground, f"condition set {name!r}")
    return dict(sets.sets)


def draw(spec: RandomizationSpec, rng: np.random.Generator) -> Conditions:
    """One episode's conditions: each ranged condition uniform in its range, each choice
    uniform over its set, drawn in the order of the spec's fields."""
    values: dict[str, Any] = {}
    for name in RandomizationSpec.model_fields:
        s = getattr(spec, name)
        if isinstance(s, Range):
            values[name] = float(rng.uniform(s.low, s.high))
        elif isinstance(s, Choices):
            values[name] = s.choices[int(rng.integers(len(s.choices)))]
    return Conditions(**values)


def resolve(cond: Conditions, env: schema.EnvConfig) -> Conditions:
    """Every condition set: the given ones, the env's configured values for the rest;
    checked against the configs' rules and the truck's load limit."""
    base_material = loader.load("material", env.material)
    base_truck = loader.load("truck", env.truck)
    shovel = loader.load("shovel", env.shovel)
    nominal = {
        "particle_density_kg_per_m3": base_material.particle_density_kg_per_m3,
        "bulk_density_kg_per_m3": base_material.bulk_density_kg_per_m3,
        "median_diameter_m": base_material.median_diameter_m,
        "geometric_std": base_material.geometric_std,
        "initial_payload_kg": 0.0,
        "ground": env.ground,
        "suspension_stiffness_scale": 1.0,
        "suspension_damping_scale": 1.0,
        "tire_stiffness_scale": 1.0,
        "seat_stiffness_n_per_m": base_truck.seat.stiffness_n_per_m,
        "seat_damping_ns_per_m": base_truck.seat.damping_ns_per_m,
    }
    out = Conditions(**{**nominal, **{k: v for k, v in cond.model_dump().items() if v is not None}})
    # Cross-field rules (bulk density <= particle density, the median inside the clip range) fail here.
    material(out, base_material)
    truck(out, base_truck)
    limit = max_initial_payload_kg(env)
    if out.initial_payload_kg > limit:
        raise loader.ConfigError(
            f"conditions: initial_payload_kg = {out.initial_payload_kg!r} plus {env.n_passes} pass(es) of "
            f"{shovel.pass_mass_kg:g} kg exceeds {MAX_LOAD_SHARE:g} x the rated payload "
            f"{base_truck.masses.rated_payload_kg:g} kg (at most {max(limit, 0.0):g} kg)"
        )
    return out


def max_initial_payload_kg(env: schema.EnvConfig) -> float:
    """The most material that may be in the truck at the start: every pass on top of it
    keeps the load within MAX_LOAD_SHARE of the rated payload."""
    rated = loader.load("truck", env.truck).masses.rated_payload_kg
    return MAX_LOAD_SHARE * rated - env.n_passes * loader.load("shovel", env.shovel).pass_mass_kg
