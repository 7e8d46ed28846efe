"""Copy the parts of a training run that the results cite into docs/results/<name>/: the
selected model with its VecNormalize statistics (``best/``), the run's config (with the
versions it ran on), its learning curves, its training cost, and hislo-train's
model-selection evaluations as JSON (from ``eval/evaluations.npz``, with the run's versions).
Checkpoints, TensorBoard logs and the final model stay in ``runs/`` (too large to commit).

    python bench/publish_run.py runs/ppo-fastsp-seed0 docs/results/ppo_fastsp_seed0
    python bench/publish_run.py --add-versions docs/results/*/   # evaluations.json of older copies
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import yaml

NOTE = (
    "hislo-train's held-out model-selection evaluations (fast tier, seeds 1,000,000 + seed + i), "
    "from eval/evaluations.npz"
)


def run_versions(folder: Path) -> dict:
    """The versions a run ran on, from the ``versions`` block hislo-train writes to its config."""
    config = folder / "config.yaml"
    if not config.exists():
        raise SystemExit(f"{config}: no such file (not a hislo-train run folder)")
    versions = (yaml.safe_load(config.read_text()) or {}).get("versions")
    if not versions or "mujoco" not in versions:
        raise SystemExit(f"{config}: no 'versions' block with the MuJoCo version")
    return versions


def publish(src: Path, dst: Path) -> None:
    for part in ("best/best_model.zip", "eval/evaluations.npz", "config.yaml"):
        if not (src / part).exists():
            raise SystemExit(f"{src / part}: no such file (has the run finished?)")
    versions = run_versions(src)
    dst.mkdir(parents=True, exist_ok=True)
    shutil.copytree(src / "best", dst / "best", dirs_exist_ok=True)
    for name in ("config.yaml", "learning_curves.png", "training_cost.json"):
        if (src / name).exists():
            shutil.copy2(src / name, dst / name)
    z = np.load(src / "eval" / "evaluations.npz")
    evaluations = {
        "note": NOTE,
        "versions": versions,
        "timesteps": z["timesteps"].tolist(),
        "mean_return": z["results"].mean(axis=1).tolist(),
        "mean_length": z["ep_lengths"].mean(axis=1).tolist(),
    }
    (dst / "evaluations.json").write_text(json.dumps(evaluations, indent=1) + "\n")
    print(f"{src} -> {dst} (MuJoCo {versions['mujoco']})")


def add_versions(folder: Path) -> None:
    path = folder / "evaluations.json"
    if not path.exists() or not (folder / "config.yaml").exists():
        return
    evaluations = json.loads(path.read_text())
    if "versions" in evaluations:
        return
    versions = run_versions(folder)
    # (after the note, where publish() writes it)
    note = {"note": evaluations.pop("note")} if "note" in evaluations else {}
    out = {**note, "versions": versions, **evaluations}
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{path}: versions added (MuJoCo {versions['mujoco']})")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="+", type=Path, help="RUN DEST, or with --add-versions the folders")
    ap.add_argument("--add-versions", action="store_true", help="add the run's versions to evaluations.json")
    args = ap.parse_args(argv)
    if args.add_versions:
        for folder in args.paths:
            add_versions(folder)
        return 0
    if len(args.paths) != 2:
        ap.error(f"paths: expected RUN DEST, got {len(args.paths)} paths")
    publish(*args.paths)
    return 0


if __name__ == "__main__":
    sys.exit(main())
