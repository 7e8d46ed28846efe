"""Physics self-check: the invariants of hislo_env.evaluation.physics_checks on the
installed MuJoCo, as a table; exits 1 if any fails.

    python bench/physics_checks.py [--json out.json]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
from rich.console import Console
from rich.table import Table

from hislo_env.evaluation import physics_checks
from hislo_env.evaluation.results import write_json


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--json", type=Path, help="write the results to this file")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    results = physics_checks.run_all()
    wall = time.perf_counter() - start
    table = Table(title=f"hislo_env physics checks on MuJoCo {mujoco.__version__} ({wall:.0f} s)")
    for col in ("check", "quantity", "measured", "expected", "error", "tolerance", ""):
        table.add_column(col, overflow="fold")
    for r in results:
        table.add_row(
            r.name,
            r.quantity,
            f"{r.measured:.6g}",
            f"{r.expected:.6g}",
            f"{r.error:.1e}" + ("" if r.relative else " abs"),
            f"{r.tolerance:g}",
            "[green]pass" if r.passed else "[red]FAIL",
        )
    Console(width=200).print(table)
    failed = [r for r in results if not r.passed]
    print(f"{len(results) - len(failed)} passed, {len(failed)} failed")
    if args.json:
        write_json(args.json, {"wall_s": wall, "checks": [r.as_dict() for r in results]})
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
