"""bench/publish_run.py: a run's committed folder carries the selected model, the versions the
run ran on, and its model-selection evaluations as they are in eval/evaluations.npz."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import publish_run  # noqa: E402

VERSIONS = {"hislo_env": "0.5.0", "mujoco": "4.1.0", "gymnasium": "1.2.2"}


def _run(tmp_path: Path, versions=VERSIONS) -> Path:
    run = tmp_path / "runs" / "ppo-x"
    (run / "best").mkdir(parents=True)
    (run / "eval").mkdir()
    (run / "best" / "best_model.zip").write_bytes(b"model")
    (run / "best" / "vecnormalize.pkl").write_bytes(b"stats")
    (run / "config.yaml").write_text(yaml.safe_dump({"algo": "ppo", "versions": versions}))
    results = np.array([[-6.0, -7.0], [-5.0, -6.0]])
    np.savez(
        run / "eval" / "evaluations.npz",
        timesteps=np.array([100, 200]),
        results=results,
        ep_lengths=np.array([[70, 72], [71, 71]]),
    )
    return run


def test_publish_copies_the_model_and_writes_the_evaluations_with_versions(tmp_path):
    dst = tmp_path / "docs" / "ppo_x"
    publish_run.main([str(_run(tmp_path)), str(dst)])
    assert (dst / "best" / "best_model.zip").read_bytes() == b"model"
    assert (dst / "best" / "vecnormalize.pkl").read_bytes() == b"stats"
    ev = json.loads((dst / "evaluations.json").read_text())
    assert ev["versions"]["mujoco"] == "4.1.0"
    assert ev["timesteps"] == [100, 200]
    assert ev["mean_return"] == [-6.5, -5.5]
    assert ev["mean_length"] == [71.0, 71.0]


def test_a_run_without_the_mujoco_version_is_refused(tmp_path):
    run = _run(tmp_path, versions={"hislo_env": "0.5.0"})
    with pytest.raises(SystemExit, match="MuJoCo"):
        publish_run.main([str(run), str(tmp_path / "out")])


def test_add_versions_keeps_the_data_and_is_idempotent(tmp_path):
    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "config.yaml").write_text(yaml.safe_dump({"versions": VERSIONS}))
    (folder / "evaluations.json").write_text(
        json.dumps({"note": "n", "timesteps": [1], "mean_return": [-1.0]})
    )
    publish_run.main(["--add-versions", str(folder)])
    once = (folder / "evaluations.json").read_text()
    publish_run.main(["--add-versions", str(folder)])
    assert (folder / "evaluations.json").read_text() == once
    ev = json.loads(once)
    assert list(ev) == ["note", "versions", "timesteps", "mean_return"]
    assert ev["versions"] == VERSIONS and ev["mean_return"] == [-1.0]
