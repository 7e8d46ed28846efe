"""Golden results: fixed-seed episodes and CLI outputs stored before a restructuring,
compared bit for bit after it (tests/test_golden.py).

    python tests/golden.py                 # compare the installed code with the fixtures, print a table
    python tests/golden.py --write         # (re)write tests/fixtures/golden/ (only on purpose: say why
                                             in the commit)
    python tests/golden.py --add-machine   # add this kind of CPU's record, after proving that the
                                             fixtures' own commit computes it here too

The fixtures are what the code computed at the commit that wrote them, on the MuJoCo
version and the kind of CPU they record. The test refuses to compare across MuJoCo
versions (the physics is that version's, see pyproject.toml). Across CPUs with other
vector instructions the same code rounds differently (measured: the physics checks'
pass momentum differs by 1e-13 relative between two machines of this project, the
20-seed impulse evaluation by up to 0.1 % per seed, and these fixtures' two-pass
feathered episode by 2e-5 of its return, because the lumps' contacts amplify rounding).

So each fixture file holds one record per kind of CPU: its first (the primary, the CPU of
the commit that wrote them) and any others added with ``--add-machine``. The test compares
with the record of this machine's kind bit for bit; with none, it skips the episodes
(saying why) and compares the CLI outputs, which involve no lumps, with the primary to
``CROSS_MACHINE_RTOL``. ``--add-machine`` cannot take the installed code's word for what
the old code computed: it checks out the commit that last wrote the fixture files (a git
worktree), runs that commit's own harness on this machine with that commit's package first
on ``PYTHONPATH``, and adds the record only if the installed code computes exactly the
same; the record names both commits. ``--write`` (a deliberate change of behaviour) keeps
only this machine's record, since the others record the old behaviour; add them again on
their machines.

An episode is played through the public interface (``gymnasium.make``, the scripted
policies acting on the observation and the env's published action limits); the harness
follows the public names if they move, the fixtures stay as written. Every float is stored as
JSON, whose repr round-trips float64 exactly; the observations of every step are stored as
a SHA-256 of their float32 bytes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

FIXTURES = Path(__file__).parent / "fixtures" / "golden"

# (name, policy, policy parameters, n_passes, seed): the issue asks for impulse, a
# constant and a feathered policy, one and two passes.
EPISODES: tuple[tuple[str, str, dict[str, float], int, int], ...] = (
    ("impulse_1pass_seed11", "impulse", {}, 1, 11),
    ("constant_1pass_seed12", "constant", {"rate_fraction": 0.3, "height_m": 3.0}, 1, 12),
    (
        "feathered_2pass_seed13",
        "feathered",
        {"height_m": 2.5, "start_fraction": 0.2, "end_fraction": 1.0},
        2,
        13,
    ),
    ("impulse_2pass_seed14", "impulse", {}, 2, 14),
)

# CLI outputs: argv of the console command, and how its JSON comes out.
COMMANDS: tuple[tuple[str, list[str]], ...] = (
    ("hislo-modes", ["hislo-modes", "--json"]),
    # The second pass comes at 38 s; 50 s keeps both passes and their ringing and halves
    # the run time of the default 100 s.
    ("hislo-truck", ["hislo-truck", "--end-time-s", "50", "--json", "{out}"]),
)


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _action(policy, obs: np.ndarray, env) -> np.ndarray:
    """The policy's physical command (rate kg/s, height m) as the env's normalised
    action, with the env's published ranges."""
    from hislo_env.envs.contract import ActionLimits

    limits = ActionLimits.of(env)
    return policy.act(obs, limits)


def play(policy_name: str, params: dict[str, float], n_passes: int, seed: int) -> dict[str, Any]:
    import gymnasium as gym

    import hislo_env  # noqa: F401  (registers the env)
    from hislo_env.agents import make_policy

    env = gym.make("hislo/GentleDump-v2", config={"n_passes": n_passes})
    policy = make_policy(policy_name, **params)
    policy.reset()
    obs, info = env.reset(seed=seed)
    obs_hash = hashlib.sha256(np.asarray(obs, dtype=np.float32).tobytes())
    rewards, terms = [], []
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(_action(policy, obs, env))
        obs_hash.update(np.asarray(obs, dtype=np.float32).tobytes())
        rewards.append(float(reward))
        terms.append(
            [float(info["reward_exposure"]), float(info["reward_time"]), float(info["reward_spill"])]
        )
    env.close()
    return {
        "steps": len(rewards),
        "terminated": bool(terminated),
        "truncated": bool(truncated),
        "rewards": rewards,
        "reward_terms": terms,
        "observation_sha256": obs_hash.hexdigest(),
        "final_observation": np.asarray(obs, dtype=np.float32).astype(float).tolist(),
        "final_info": _plain(info),
    }


def run_command(argv: list[str]) -> Any:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        to_file = "{out}" in argv
        argv = [a.replace("{out}", str(out)) for a in argv]
        proc = subprocess.run(
            argv, capture_output=True, text=True, check=True, env={**os.environ, "COLUMNS": "200"}
        )
        data = json.loads(out.read_text() if to_file else proc.stdout)
    data.pop("provenance", None)
    return data


CROSS_MACHINE_RTOL = 1e-6


def mujoco_version() -> str:
    import mujoco

    return mujoco.__version__


def machine() -> dict[str, Any]:
    """What decides the rounding besides the code: the architecture and the vector
    instructions numpy dispatches to on this CPU."""
    import platform

    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    return {"arch": platform.machine(), "cpu_features": sorted(k for k, v in features.items() if v)}


def is_episode(name: str) -> bool:
    return any(case == name for case, *_ in EPISODES)


def compute(name: str) -> Any:
    for case, policy, params, passes, seed in EPISODES:
        if case == name:
            return play(policy, params, passes, seed)
    for case, argv in COMMANDS:
        if case == name:
            return run_command(argv)
    raise KeyError(name)


def names() -> list[str]:
    return [e[0] for e in EPISODES] + [c[0] for c in COMMANDS]


def _path(name: str) -> Path:
    return FIXTURES / f"{name}.json"


def records(name: str) -> list[dict[str, Any]]:
    """Every record of a fixture, the primary first (a file of the one-record form that
    came before ``--add-machine`` reads as one record)."""
    data = json.loads(_path(name).read_text())
    return data["records"] if "records" in data else [data]


def load(name: str) -> dict[str, Any]:
    """The primary record: the CPU and MuJoCo of the commit that wrote the fixtures."""
    return records(name)[0]


def this_machines(name: str) -> dict[str, Any] | None:
    """The record written on this kind of CPU with the installed MuJoCo, if there is one."""
    here, version = machine(), mujoco_version()
    for rec in records(name):
        if rec.get("machine") == here and rec.get("mujoco") == version:
            return rec
    return None


def _save(name: str, recs: list[dict[str, Any]]) -> None:
    _path(name).write_text(json.dumps({"records": recs}, indent=1) + "\n")


def _git(*args: str) -> str:
    root = Path(__file__).resolve().parent.parent
    return subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


_DUMP = """
import json, sys
tree, out, names = sys.argv[1], sys.argv[2], sys.argv[3:]
sys.path.insert(0, tree + "/tests")
import golden
import hislo_env
if not hislo_env.__file__.startswith(tree):
    raise SystemExit(f"imported {hislo_env.__file__}, not the package of {tree}")
json.dump({n: golden.compute(n) for n in names}, open(out, "w"))
"""


def _writer(name: str) -> str:
    """The commit whose code computed the primary record: named in it, or the first commit
    after the one ``--write`` ran on that touched the file."""
    primary = load(name)
    if "written_by" in primary:
        return primary["written_by"]
    if "written_on" not in primary:
        raise SystemExit(f"{name}: the primary record names no commit")
    after = _git("log", "--reverse", "--format=%H", f"{primary['written_on']}..HEAD", "--", str(_path(name)))
    if not after:
        raise SystemExit(f"{name}: the fixture written on {primary['written_on'][:10]} is not committed yet")
    return after.split()[0]


def add_machine(cases: list[str]) -> int:
    """This kind of CPU's records, proven to be what the fixtures' own commit computes here."""
    here = machine()
    todo = [n for n in cases if this_machines(n) is None]
    if not todo:
        print("this kind of CPU has a record in every fixture asked for: nothing to add")
        return 0
    wrote = {_writer(n) for n in todo}
    if len(wrote) != 1:
        raise SystemExit(f"the fixtures {todo} were written by different commits ({sorted(wrote)})")
    (commit,) = wrote
    head = _git("rev-parse", "HEAD")
    if _git("status", "--porcelain", "--untracked-files=no"):
        raise SystemExit(
            "the work tree has changes: commit them first (the record names the commit it checked)"
        )
    with tempfile.TemporaryDirectory() as tmp:
        tree, out = Path(tmp) / "tree", Path(tmp) / "old.json"
        _git("worktree", "add", "--detach", "--force", str(tree), commit)
        try:
            print(
                f"running the fixtures' commit {commit[:10]} on this machine ({len(todo)} cases) ...",
                flush=True,
            )
            env = {**os.environ, "PYTHONPATH": str(tree)}
            subprocess.run(
                [sys.executable, "-c", _DUMP, str(tree), str(out), *todo], check=True, env=env, cwd=tree
            )
            old = json.loads(out.read_text())
        finally:
            _git("worktree", "remove", "--force", str(tree))
    failed = 0
    for name in todo:
        result = compute(name)
        diff = differences(old[name], result)
        if diff:
            failed += 1
            print(f"{name:28s} NOT added: {len(diff)} values differ from {commit[:10]} here: {diff[0]}")
            continue
        primary = load(name)
        cross = differences(primary["result"], result, rtol=0.0)
        rec = {
            "mujoco": mujoco_version(),
            "machine": here,
            "written_by": commit,
            "checked_at": head,
            "note": f"commit {commit[:10]} (which wrote the primary record) and commit {head[:10]} compute "
            f"this bit for bit on this CPU; {len(cross)} values differ from the primary record's CPU",
            "result": result,
        }
        _save(name, [*records(name), rec])
        print(f"{name:28s} added: as {commit[:10]} computes here ({len(cross)} differ on the primary CPU)")
    return 1 if failed else 0


def differences(expected: Any, actual: Any, path: str = "", rtol: float = 0.0) -> list[str]:
    """Every place where two JSON values differ (floats exactly, or to ``rtol``)."""
    if isinstance(expected, dict) and isinstance(actual, dict):
        out = [f"{path}/{k}: missing" for k in expected if k not in actual]
        out += [f"{path}/{k}: unexpected" for k in actual if k not in expected]
        for k in expected:
            if k in actual:
                out += differences(expected[k], actual[k], f"{path}/{k}", rtol)
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{path}: length {len(expected)} -> {len(actual)}"]
        out = []
        for i, (e, a) in enumerate(zip(expected, actual, strict=True)):
            out += differences(e, a, f"{path}[{i}]", rtol)
        return out
    if rtol and isinstance(expected, float) and isinstance(actual, float):
        if abs(actual - expected) > rtol * max(abs(expected), abs(actual)):
            return [f"{path}: {expected!r} -> {actual!r} (beyond rtol {rtol:g})"]
        return []
    if expected != actual or type(expected) is not type(actual):
        return [f"{path}: {expected!r} -> {actual!r}"]
    return []


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite the fixtures from the installed code")
    ap.add_argument(
        "--add-machine",
        action="store_true",
        help="add this kind of CPU's record, after checking that the fixtures' commit computes it here",
    )
    ap.add_argument("cases", nargs="*", help=f"a subset of {names()}")
    args = ap.parse_args(argv)
    FIXTURES.mkdir(parents=True, exist_ok=True)
    if args.add_machine:
        return add_machine(args.cases or names())
    failed = 0
    for name in args.cases or names():
        result = compute(name)
        if args.write:
            others = (
                [r for r in records(name) if r.get("machine") != machine()] if _path(name).exists() else []
            )
            rec = {"mujoco": mujoco_version(), "machine": machine(), "written_on": _git("rev-parse", "HEAD")}
            _save(name, [{**rec, "result": result}])
            dropped = (
                f" (dropped {len(others)} other CPU kinds' records: add them again there)" if others else ""
            )
            print(f"{name:28s} written{dropped}")
            continue
        rec = this_machines(name)
        if rec is None and is_episode(name):
            print(f"{name:28s} not compared: no record for this kind of CPU (--add-machine adds one)")
            continue
        rec = rec or load(name)
        diff = differences(
            rec["result"], result, rtol=0.0 if rec.get("machine") == machine() else CROSS_MACHINE_RTOL
        )
        failed += bool(diff)
        print(f"{name:28s} {'identical' if not diff else f'{len(diff)} differences, first: ' + diff[0]}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
