"""Regenerate every published result (docs/results, docs/validation.md, the figures) with
the commands that make them, in order; nothing in those files is typed by hand.

    python bench/regenerate_results.py                      # everything (~1 h on 2 cores)
    python bench/regenerate_results.py --steps sweep,evals  # some steps
    python bench/regenerate_results.py --list               # the steps and their commands

The scripted policies compared on the held-out seeds are chosen from the sweep's own
JSON (best constant by return, best return within +10 % loading time, lowest VDV
within +10 %, best return overall), so the comparison follows the physics when it
changes. The trained agent is evaluated if ``agents/trained/sac_gentle_dump.zip``
exists; training itself (`hislo-train`, 60 min) is not a step here.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from contextlib import nullcontext
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Paths relative to the project root, where every command runs.
RESULTS = Path("docs/results")
FIGURES = Path("docs/figures")
SAC_MODEL = Path("agents/trained/sac_gentle_dump.zip")
HELD_OUT = ["--episodes", "20", "--seed", "1000"]


def _sweep_selections() -> dict[str, tuple[str, dict]]:
    """name -> (policy, params) of the scripted policies that matter, from the sweep."""
    sweep = json.loads((ROOT / RESULTS / "sweep.json").read_text())
    points = sweep["points"]
    impulse = next(p for p in points if p["point"]["policy"] == "impulse")
    within = [p for p in points if p["cycle_time_s"] <= 1.10 * impulse["cycle_time_s"]]
    pick = {
        "best_constant": sweep["best_constant_by_reward"]["point"],
        "best_within_10pct": max(within, key=lambda p: p["total_reward"])["point"],
        "lowest_vdv_within_10pct": min(within, key=lambda p: p["seat_vdv_total"])["point"],
        "best_return_scripted": sweep["best_by_reward"]["point"],
    }
    # A selection that is impulse itself or an earlier selection says nothing new: dropped.
    out, seen = {}, {impulse["point"]["label"]}
    for name, p in pick.items():
        if p["label"] not in seen:
            out[name] = (p["policy"], p["params"])
            seen.add(p["label"])
    return out


SELECTIONS = ("best_constant", "best_within_10pct", "lowest_vdv_within_10pct", "best_return_scripted")


def _eval_command(name: str, policy: str, params: dict) -> list[str]:
    cmd = ["hislo-eval", "--policy", policy, *HELD_OUT, "--quiet", "--json", str(RESULTS / f"{name}.json")]
    for key, value in params.items():
        cmd += ["--param", f"{key}={value}"]
    return cmd


def _absorption_summary(py: str, stem: str) -> tuple[list[str], Path]:
    """The absorption bench's summary of its stored rows (``<stem>_rows.jsonl``)."""
    return (
        [
            py,
            "bench/absorption_validation.py",
            "--from-rows",
            str(RESULTS / f"{stem}_rows.jsonl"),
            "--policies",
            "impulse",
            "--models",
            "absorbing",
            "full contact",
            "--json",
            str(RESULTS / f"{stem}.json"),
        ],
        RESULTS / f"{stem}.txt",
    )


def steps() -> dict[str, list[tuple[list[str], Path | None]]]:
    """step -> [(command, file its standard output goes to)]."""
    py = "python"
    out = {
        "physics": [
            (
                [py, "bench/physics_checks.py", "--json", str(RESULTS / "physics_checks.json")],
                RESULTS / "physics_checks.txt",
            )
        ],
        # Two passes: the shipped model on seeds 0-3, full contact seed by seed (18-58 min
        # of one core each; separate commands run side by side on two cores), then the summary.
        "absorption": [
            (
                [
                    py,
                    "bench/absorption_validation.py",
                    "--seeds",
                    "4",
                    "--passes",
                    "2",
                    "--policies",
                    "impulse",
                    "--models",
                    "absorbing",
                    "--rows",
                    str(RESULTS / "absorption_rows.jsonl"),
                ],
                None,
            )
        ]
        + [
            (
                [
                    py,
                    "bench/absorption_validation.py",
                    "--first-seed",
                    str(s),
                    "--seeds",
                    "1",
                    "--passes",
                    "2",
                    "--policies",
                    "impulse",
                    "--models",
                    "full contact",
                    "--rows",
                    str(RESULTS / "absorption_rows.jsonl"),
                ],
                None,
            )
            for s in range(4)
        ]
        + [_absorption_summary(py, "absorption")],
        "absorption_1pass": [
            (
                [
                    py,
                    "bench/absorption_validation.py",
                    "--first-seed",
                    str(first),
                    "--seeds",
                    str(n),
                    "--passes",
                    "1",
                    "--policies",
                    "impulse",
                    "--models",
                    "absorbing",
                    "full contact",
                    "--rows",
                    str(RESULTS / "absorption_1pass_rows.jsonl"),
                ],
                None,
            )
            for first, n in ((0, 4), (4, 12))
        ]
        + [_absorption_summary(py, "absorption_1pass")],
        "report": [(["hislo-report", "--episodes", "20", "--seed", "1000"], None)],
        "sweep": [
            (
                [
                    "hislo-sweep",
                    "--seeds",
                    "2",
                    "--json",
                    str(RESULTS / "sweep.json"),
                    "--plot",
                    str(FIGURES / "sweep_pareto.png"),
                    "--markdown",
                    str(RESULTS / "sweep.md"),
                ],
                None,
            )
        ],
        "evals": [
            (
                _eval_command("impulse", "impulse", {}) + ["--plot", str(FIGURES / "impulse_episode.png")],
                RESULTS / "impulse.txt",
            )
        ],
        "compare": [],
        "figures": [
            (
                ["hislo-dump-physics", "--out", str(FIGURES / "dump_physics.png")],
                RESULTS / "dump_physics.txt",
            ),
        ],
        "speed": [
            (
                [py, "bench/env_speed.py", "--repeat", "5", "--json", str(RESULTS / "env_speed.json")],
                RESULTS / "env_speed.txt",
            ),
            # valgrind's callgrind: ~13-20 min on 2 cores, the same counts on every run
            (
                [
                    py,
                    "bench/env_instructions.py",
                    "--json",
                    str(RESULTS / "env_instructions.json"),
                    "--txt",
                    str(RESULTS / "env_instructions.txt"),
                ],
                None,
            ),
        ],
        # 1,000 random-action episodes over the grounds and 1-3 passes (~3 h on 2 cores);
        # --rows keeps each finished episode, so a run may be split (--first-seed) and summarised.
        "robustness": [
            (
                [
                    py,
                    "bench/robustness.py",
                    "--episodes",
                    "1000",
                    "--workers",
                    "2",
                    "--rows",
                    str(RESULTS / "robustness_rows.jsonl"),
                ],
                None,
            ),
            (
                [
                    py,
                    "bench/robustness.py",
                    "--from-rows",
                    str(RESULTS / "robustness_rows.jsonl"),
                    "--json",
                    str(RESULTS / "robustness.json"),
                ],
                RESULTS / "robustness.txt",
            ),
        ],
    }
    compared = ["impulse"]
    if (ROOT / RESULTS / "sweep.json").exists():
        chosen = _sweep_selections()
        for name, (policy, params) in chosen.items():
            out["evals"].append((_eval_command(name, policy, params), RESULTS / f"{name}.txt"))
            compared.append(name)
    if (ROOT / SAC_MODEL).exists():
        out["evals"].append(
            (
                _eval_command("sac", str(SAC_MODEL), {}) + ["--plot", str(FIGURES / "sac_episode.png")],
                RESULTS / "sac.txt",
            )
        )
        compared.insert(1, "sac")
        out["figures"].append(
            (
                [
                    "hislo-profiles",
                    "--policy",
                    "impulse",
                    "--policy",
                    "lower-then-release:height_m=2.5,rate_fraction=0.5",
                    "--policy",
                    str(SAC_MODEL),
                    "--seeds",
                    "1000,1001",
                    "--out",
                    str(FIGURES / "profiles.png"),
                    "--json",
                    str(RESULTS / "profiles.json"),
                ],
                RESULTS / "profiles.txt",
            )
        )
    out["compare"].append(
        (
            [
                "hislo-compare",
                *[str(RESULTS / f"{n}.json") for n in compared],
                "--markdown",
                str(RESULTS / "comparison.md"),
                "--json",
                str(RESULTS / "comparison.json"),
            ],
            None,
        )
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", help="comma-separated steps (default: all, in order)")
    ap.add_argument("--list", action="store_true", help="print the steps and their commands")
    args = ap.parse_args(argv)
    plan = steps()
    chosen = list(plan) if not args.steps else args.steps.split(",")
    unknown = [s for s in chosen if s not in plan]
    if unknown:
        ap.error(f"--steps: unknown step(s) {unknown}; known: {list(plan)}")
    for step in chosen:
        plan = steps()  # the sweep step changes what the evals are
        if step in ("absorption", "absorption_1pass", "robustness") and not args.list:
            # Appended episode by episode.
            (ROOT / RESULTS / f"{step}_rows.jsonl").unlink(missing_ok=True)
        if step == "evals" and not args.list:
            # Results of a selection the current sweep no longer makes must not linger.
            for name in set(SELECTIONS) - set(_sweep_selections()):
                for suffix in (".json", ".txt"):
                    (ROOT / RESULTS / f"{name}{suffix}").unlink(missing_ok=True)
        for cmd, stdout in plan[step]:
            line = shlex.join(cmd) + (f" > {stdout}" if stdout else "")
            print(f"[{step}] {line}", flush=True)
            if args.list:
                continue
            start = time.perf_counter()
            run = [sys.executable, *cmd[1:]] if cmd[0] == "python" else cmd
            with open(ROOT / stdout, "w") if stdout else nullcontext() as sink:
                rc = subprocess.run(run, cwd=ROOT, stdout=sink, check=False).returncode
            print(f"[{step}] done in {time.perf_counter() - start:.0f} s (rc {rc})", flush=True)
            if rc != 0:
                return rc
    return 0


if __name__ == "__main__":
    sys.exit(main())
