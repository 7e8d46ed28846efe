"""The one YAML reader of the project: safe, alias-free, bounded, YAML 1.2 numbers.

Every parameter file, environment override file and training hyperparameter file is
read here, so three properties hold for all of them:

- **No code.** It is PyYAML's ``SafeLoader`` (no Python tags).
- **No alias bombs.** A file of nested anchors and aliases (9 levels of 9 aliases
  is 702 bytes) expands to gigabytes when it is turned into Python objects. Config
  files never need aliases, so an alias is refused at the place it appears, before
  anything is expanded; and a file larger than ``MAX_BYTES`` is refused unread.
- **Numbers as people write them.** PyYAML follows YAML 1.1, where ``1.0e9`` and
  ``2e7`` are *strings* (1.1 wants ``1.0e+9``). With strict config types a string is
  an error, so this reader resolves floats as YAML 1.2 does (``1e9``, ``1.0e9``,
  ``-2.5E-3``, ``.inf``, ``.nan``); integers and booleans stay as PyYAML reads them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 1_000_000  # the largest embedded file is ~10 kB


class YamlError(ValueError):
    """A YAML file is unreadable, too large, or uses a construct configs do not allow."""


class _ConfigLoader(yaml.SafeLoader):
    """SafeLoader without aliases and with YAML 1.2 floats."""

    def compose_node(self, parent, index):  # noqa: ANN001 - PyYAML's signature
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None,
                None,
                f"alias '*{event.anchor}' found: aliases are not allowed in hislo_env YAML files",
                event.start_mark,
            )
        return super().compose_node(parent, index)


# SafeLoader's resolvers are class-level and shared: copy them before adding ours.
_ConfigLoader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
for _first in "-+0123456789.":
    _resolvers = _ConfigLoader.yaml_implicit_resolvers.setdefault(_first, [])
    _resolvers[:] = [(tag, rx) for tag, rx in _resolvers if tag != "tag:yaml.org,2002:float"]
    _resolvers.insert(0, ("tag:yaml.org,2002:float", _FLOAT_12))
# Integers must win over floats for "12": put the int resolver first again.
for _first, _resolvers in _ConfigLoader.yaml_implicit_resolvers.items():
    _resolvers.sort(key=lambda pair: pair[0] != "tag:yaml.org,2002:int")


def loads(text: str, where: str = "<string>") -> Any:
    """Parse YAML text; errors are `YamlError` naming ``where``."""
    if len(text.encode("utf-8", errors="replace")) > MAX_BYTES:
        raise YamlError(f"{where}: larger than {MAX_BYTES:,} bytes; hislo_env YAML files are small")
    try:
        return yaml.load(text, Loader=_ConfigLoader)  # noqa: S506 - _ConfigLoader is a SafeLoader
    except ValueError as err:  # a scalar the float resolver matched but float() refuses
        raise YamlError(f"{where}: not valid YAML: {err}") from None
    except yaml.YAMLError as err:
        raise YamlError(f"{where}: not valid YAML: {err}") from None


def load(path: str | Path) -> Any:
    """Parse a YAML file (see `loads`)."""
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as err:
        raise YamlError(f"{path}: cannot read ({err.strerror})") from None
    if size > MAX_BYTES:
        raise YamlError(f"{path}: {size:,} bytes, larger than {MAX_BYTES:,}; hislo_env YAML files are small")
    return loads(path.read_text(), where=str(path))
