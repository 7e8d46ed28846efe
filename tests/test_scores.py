"""The benchmark's normalised score (hislo_env.evaluation.scores): 0 at impulse, 100 at the
oracle, per seed; given only for the env, config and seeds its reference was measured on."""

import json

import mujoco
import numpy as np
import pytest

import hislo_env
from hislo_env.envs.gentle_dump import default_config
from hislo_env.evaluation import scores

REF = scores.ScoreReference(
    env_id=hislo_env.ENV_ID,
    impulse={1000: -8.0, 1001: -7.0, 1002: -6.0},
    oracle={1000: -6.0, 1001: -6.0, 1002: -6.5},  # seed 1002: the oracle is no better than impulse
    source="test",
    mujoco="4.1.0",
)


def test_score_is_zero_at_impulse_and_hundred_at_the_oracle():
    s = scores.score({1000: -8.0, 1001: -6.0}, hislo_env.ENV_ID, None, REF)
    assert s["available"] and s["n"] == 2
    assert s["per_seed"] == {"1000": pytest.approx(0.0), "1001": pytest.approx(100.0)}
    assert s["mean"] == pytest.approx(50.0)
    # score of the means: (mean R - mean impulse) / (mean oracle - mean impulse) = 1 / 1.5
    assert s["of_means"] == pytest.approx(100.0 * (-7.0 + 7.5) / (-6.0 + 7.5))
    half = scores.score({1000: -7.0}, hislo_env.ENV_ID, default_config(), REF)
    assert half["mean"] == pytest.approx(50.0)
    above = scores.score({1001: -5.0}, hislo_env.ENV_ID, None, REF)
    assert above["mean"] == pytest.approx(200.0) and above["above_oracle"] == 1


def test_score_leaves_out_what_the_reference_cannot_score():
    s = scores.score({1000: -7.0, 1002: -6.0, 5: -1.0}, hislo_env.ENV_ID, None, REF)
    assert s["n"] == 1 and s["seeds_without_gap"] == [1002] and s["seeds_not_in_reference"] == [5]
    assert s["per_seed"]["1002"] is None
    assert not scores.score({5: -1.0}, hislo_env.ENV_ID, None, REF)["available"]
    other = scores.score({1000: -7.0}, hislo_env.FAST_ENV_ID, None, REF)
    assert not other["available"] and hislo_env.FAST_ENV_ID in other["reason"]
    cfg = default_config()
    cfg["n_passes"] = 3
    changed = scores.score({1000: -7.0}, hislo_env.ENV_ID, cfg, REF)
    assert not changed["available"] and "config" in changed["reason"]


def test_reference_round_trip_and_from_the_oracle():
    back = scores.ScoreReference.from_json(json.loads(json.dumps(REF.to_json())))
    assert back == REF
    with pytest.raises(ValueError, match="format"):
        scores.ScoreReference.from_json({"format": "other"})
    run = {
        "objective": "return",
        "mujoco": "4.1.0",
        "results": [{"seed": 3, "full": {"return": -5.0}, "impulse_full": {"return": -6.0}}],
    }
    ref = scores.reference_from_oracle(run, hislo_env.ENV_ID, "test")
    assert ref.oracle == {3: -5.0} and ref.impulse == {3: -6.0}
    with pytest.raises(ValueError, match="objective vdv"):
        scores.reference_from_oracle({**run, "objective": "vdv"}, hislo_env.ENV_ID, "test")


def test_shipped_reference_matches_this_install():
    """The shipped reference was measured on this env id and this MuJoCo version (another
    version moves the episodes: the reference must be re-measured with it), it covers the
    20 held-out seeds, and on none is the oracle below impulse (its search starts from
    impulse's schedule, so it cannot end below it; where it found nothing better, the seed
    has no gap and is left out of the score, as the synthetic case above checks)."""
    ref = scores.load_reference()
    assert ref.env_id == hislo_env.ENV_ID
    assert ref.mujoco == mujoco.__version__
    assert ref.seeds == list(range(1000, 1020))
    gap = np.array([ref.oracle[s] - ref.impulse[s] for s in ref.seeds])
    assert np.all(gap >= 0.0), (
        f"oracle below impulse on seeds {[s for s, g in zip(ref.seeds, gap, strict=True) if g < 0]}"
    )


def test_impulse_scores_zero_through_hislo_eval():
    """The path a user takes: hislo-eval's evaluation of impulse on a reference seed scores
    0 (its return is the reference's own, to 1e-9): a physics or version change that moves
    the episode breaks this, and the shipped reference must then be measured again.

    The reference was measured on the kind of CPU that wrote the golden fixtures
    (tests/golden.py): on a CPU with other vector instructions a full-env episode rounds
    differently and its lumps amplify that (up to ~0.1 % of return per seed), so there the
    score is only held near 0 (0.16 measured on an AVX-512 machine for this seed)."""
    import golden

    from hislo_env.agents.scripted import make_policy
    from hislo_env.evaluation.policy_eval import evaluate

    res, _ = evaluate(make_policy("impulse"), "impulse", {}, {}, 1, 1000, 8.0, progress=False)
    ns = res["summary"]["normalised_score"]
    assert ns["available"], ns
    same_cpu = golden.load(golden.EPISODES[0][0]).get("machine") == golden.machine()
    assert ns["n"] == 1 and abs(ns["mean"]) < (1e-6 if same_cpu else 2.0), (same_cpu, ns["mean"])
