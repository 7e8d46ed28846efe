"""`hislo-params`: every parameter of a configuration with its value and its source."""

from __future__ import annotations

import argparse
import sys

from hislo_env.config import loader


def rows(kind: str, name: str) -> list[tuple[str, str, str]]:
    cfg, sources = loader.load_with_sources(kind, name)
    data = cfg.model_dump()
    out = []
    for path, value in loader.leaves(data):
        if value is None:  # an optional part the config does not have (e.g. no backrest)
            continue
        out.append(
            (
                path,
                repr(value)
                if isinstance(value, str)
                else f"{value:g}"
                if isinstance(value, float)
                else str(value),
                _source(cfg, sources, path),
            )
        )
    return out


def _source(cfg, sources: dict[str, str], path: str) -> str:
    """The citation of a field; one the file leaves out takes the schema's default, whose
    comment in hislo_env/config/schema.py is its source."""
    try:
        return loader.source_of(sources, path)
    except KeyError:
        return f"not set in the file: the default of {type(cfg).__name__}.{path} (config/schema.py)"


def markdown(kind: str, name: str) -> str:
    lines = [f"### {kind}: `{name}`", "", "| parameter | value | source |", "|---|---|---|"]
    lines += [f"| `{p}` | {v} | {s} |" for p, v, s in rows(kind, name)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hislo-params", description=__doc__.splitlines()[0])
    ap.add_argument(
        "kind", nargs="?", choices=sorted(loader.KINDS), help="config kind (all embedded files if omitted)"
    )
    ap.add_argument("name", nargs="?", help="embedded name or YAML path")
    ap.add_argument("--markdown", action="store_true", help="print Markdown tables")
    args = ap.parse_args(argv)
    targets = (
        [(args.kind, args.name)]
        if args.kind and args.name
        else [(k, n) for k in sorted(loader.KINDS) if args.kind in (None, k) for n in loader.available(k)]
    )
    try:
        for kind, name in targets:
            if args.markdown:
                print(markdown(kind, name))
            else:
                print(f"[{kind}: {name}]")
                for p, v, s in rows(kind, name):
                    print(f"  {p:45s} {v:>14s}  {s}")
    except loader.ConfigError as err:
        print(f"hislo-params: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
