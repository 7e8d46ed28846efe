"""Read the zoo's ``policy_kwargs`` / ``normalize`` strings as data, never as code.

rl-baselines3-zoo writes ``policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``
and evaluates it. `hislo-train` parses it instead: the text is parsed with `ast` and only
literals (numbers, strings, booleans, None, lists, tuples, dict displays), ``dict(...)``
with keyword arguments, a minus sign, and the names in `CLASSES` (activations and
optimisers) are accepted; anything else (a call, an attribute of a module, a
subscript, a lambda) is an error naming the part that is not allowed. So
``"nn.init.torch.os.system('touch marker') or dict()"`` is refused before anything runs,
and every file the project ships still reads (tests/test_training.py).

The same names, written as strings, are accepted in a YAML mapping
(``policy_kwargs: {net_arch: [64, 64], activation_fn: nn.Tanh}``), and `to_data` turns
parsed kwargs back into that JSON-safe form (classes as their names) for a model's
sidecar, from which `hislo-eval` rebuilds the policy without unpickling anything.
"""

from __future__ import annotations

import ast
from typing import Any

# Names a zoo file may use for a class, resolved lazily (torch is imported on use).
_CLASS_NAMES = {
    "ReLU": "torch.nn.ReLU",
    "Tanh": "torch.nn.Tanh",
    "ELU": "torch.nn.ELU",
    "LeakyReLU": "torch.nn.LeakyReLU",
    "GELU": "torch.nn.GELU",
    "SiLU": "torch.nn.SiLU",
    "Sigmoid": "torch.nn.Sigmoid",
    "Softplus": "torch.nn.Softplus",
    "Adam": "torch.optim.Adam",
    "AdamW": "torch.optim.AdamW",
    "RMSprop": "torch.optim.RMSprop",
    "SGD": "torch.optim.SGD",
}
# The spellings a zoo file uses for each: nn.ReLU, th.nn.ReLU, torch.nn.ReLU (optim likewise).
_PREFIXES = {
    name: (module, f"th.{module}", f"torch.{module}")
    for name, path in _CLASS_NAMES.items()
    for module in [path.split(".")[1]]
}
CLASSES = sorted(f"{prefix}.{name}" for name, prefixes in _PREFIXES.items() for prefix in prefixes)
_ALLOWED = (
    "nn.{"
    + ",".join(n for n, p in _PREFIXES.items() if p[0] == "nn")
    + "}, optim.{"
    + ",".join(n for n, p in _PREFIXES.items() if p[0] == "optim")
    + "} (also as th.nn., torch.nn., ...)"
)


def resolve_class(name: str, key: str = "policy_kwargs") -> type:
    """The class a zoo file names (``nn.Tanh``, ``th.optim.Adam``, ...)."""
    import importlib

    short = name.rpartition(".")[2]
    if name not in CLASSES or short not in _CLASS_NAMES:
        raise ValueError(f"{key}: {name!r} is not an allowed class name; allowed: {_ALLOWED}")
    module, _, attr = _CLASS_NAMES[short].rpartition(".")
    return getattr(importlib.import_module(module), attr)


def _dotted(node: ast.AST) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


def _value(node: ast.AST, key: str, text: str) -> Any:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool, type(None))):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        inner = _value(node.operand, key, text)
        if isinstance(inner, (int, float)) and not isinstance(inner, bool):
            return -inner if isinstance(node.op, ast.USub) else inner
    if isinstance(node, ast.List):
        return [_value(e, key, text) for e in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_value(e, key, text) for e in node.elts)
    if isinstance(node, ast.Dict) and all(k is not None for k in node.keys):
        out = {}
        for k, v in zip(node.keys, node.values, strict=True):
            name = _value(k, key, text)
            if not isinstance(name, (str, int, float, bool, type(None), tuple)):
                raise ValueError(f"{key}: a dict key must be a string or a number, got {name!r} in {text!r}")
            out[name] = _value(v, key, text)
        return out
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "dict"
        and not node.args
    ):
        if any(kw.arg is None for kw in node.keywords):
            raise ValueError(f"{key}: '**' is not allowed in {text!r}")
        names = [kw.arg for kw in node.keywords]
        if len(set(names)) != len(names):
            raise ValueError(f"{key}: a keyword is repeated in {text!r}")
        return {kw.arg: _value(kw.value, key, text) for kw in node.keywords}
    if isinstance(node, ast.Name) and node.id in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[node.id]
    dotted = _dotted(node)
    if dotted is not None and dotted in CLASSES:
        return resolve_class(dotted, key)
    snippet = ast.get_source_segment(text, node) or type(node).__name__
    raise ValueError(
        f"{key}: {snippet!r} is not allowed in {text!r}: only literals, dict(...) and the class names "
        f"{_ALLOWED} are (the text is read as data, not run)"
    )


def parse(text: str, key: str = "policy_kwargs") -> Any:
    """Parse a zoo kwargs string as data (see the module docstring)."""
    text = text.strip()  # the same text for the parse and the error snippets
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as err:
        raise ValueError(f"{key}: cannot read {text!r} ({err.msg})") from None
    return _value(tree.body, key, text)


def from_yaml(value: Any, key: str = "policy_kwargs") -> dict[str, Any]:
    """policy_kwargs as written in a YAML file: a zoo string, or a mapping whose class
    names are strings (``activation_fn: nn.Tanh``)."""
    if isinstance(value, str):
        parsed = parse(value, key)
    elif isinstance(value, dict):
        parsed = _resolve_names(value, key)
    else:
        raise ValueError(
            f'{key}: expected a mapping or a zoo string like "dict(net_arch=[64, 64])", got {value!r}'
        )
    if not isinstance(parsed, dict):
        raise ValueError(f"{key}: must be a mapping, got {value!r}")
    return parsed


def _resolve_names(value: Any, key: str) -> Any:
    """Class names written as strings in a YAML mapping, at any depth; a string that
    looks like one (nn.X, th.X, torch.X, optim.X) but is not on the list is refused."""
    if isinstance(value, dict):
        return {k: _resolve_names(v, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        return [_resolve_names(v, key) for v in value]
    if isinstance(value, str) and value.split(".")[0] in ("nn", "th", "torch", "optim"):
        return resolve_class(value, key)
    return value


def to_data(value: Any) -> Any:
    """Parsed kwargs as JSON-safe data: classes by the name `from_yaml` reads back."""
    if isinstance(value, dict):
        return {str(k): to_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_data(v) for v in value]
    if isinstance(value, type):
        for name, path in _CLASS_NAMES.items():
            short = f"{path.rpartition('.')[0].removeprefix('torch.')}.{name}"  # nn.Tanh, optim.Adam
            if resolve_class(short) is value:
                return short
        raise ValueError(f"cannot record class {value!r} as data")
    return value
