"""Scripted policies (determinism, parameters, behaviour), hislo-eval's JSON schema,
the sweep's Pareto logic and the validation report on a short configuration."""

import json

import numpy as np
import pytest

from hislo_env.agents import POLICIES, make_policy
from hislo_env.cli import compare, profiles, report
from hislo_env.cli import eval as ev
from hislo_env.envs import make_gentle_dump
from hislo_env.envs.contract import OBSERVATION_NAMES, ActionLimits
from hislo_env.evaluation import policy_eval
from hislo_env.evaluation import sweep as sw
from hislo_env.evaluation.episode import run_episode

SHORT = {"n_passes": 1, "settle_time_limit_s": 2.0}
LIMITS = ActionLimits(  # the default shovel (configs/shovel/)
    max_rate_kg_per_s=50_000.0,
    min_height_m=1.8,
    max_height_m=6.25,
    pile_clearance_m=1.8,
    hoist_speed_mps=1.0,
    door_opening_time_s=0.5,
)


def _obs(**values) -> np.ndarray:
    obs = np.zeros(len(OBSERVATION_NAMES), dtype=np.float32)
    obs[OBSERVATION_NAMES.index("dipper_fill")] = 1.0
    for k, v in values.items():
        obs[OBSERVATION_NAMES.index(k)] = v
    return obs


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_policies_are_deterministic_in_the_env(name):
    env = make_gentle_dump(SHORT)
    a = run_episode(env, make_policy(name), seed=3)
    b = run_episode(env, make_policy(name), seed=3)
    assert a.steps == b.steps
    assert [r["release_rate_kg_s"] for r in a.step_records] == [
        r["release_rate_kg_s"] for r in b.step_records
    ]
    assert a.total_reward == b.total_reward
    assert a.final_info["mass_body_kg"] + a.final_info["mass_spilled_kg"] == pytest.approx(
        100_000.0, rel=1e-9
    )


def test_policy_parameters_are_checked():
    with pytest.raises(ValueError, match="rate_fraction"):
        make_policy("constant", rate_fraction=1.5)
    with pytest.raises(ValueError, match="no parameter"):
        make_policy("constant", speed=1.0)
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("gentle")
    with pytest.raises(ValueError, match="height_m"):
        make_policy("feathered", height_m=-1.0)


def test_impulse_is_full_rate_from_the_top():
    act = make_policy("impulse").act(_obs(dipper_height_m=6.25), LIMITS)
    assert act.tolist() == [1.0, 1.0]


def test_lower_then_release_waits_then_releases_also_over_a_pile():
    pol = make_policy("lower-then-release", height_m=1.5, rate_fraction=0.5)
    assert pol.command(_obs(dipper_height_m=4.0), LIMITS)[0] == 0.0  # still hoisting down
    assert pol.command(_obs(dipper_height_m=1.55), LIMITS)[0] == pytest.approx(25_000.0)
    # A pile 3 m high under the door: the door cannot go below 3.3 m, so it releases there.
    assert pol.command(_obs(dipper_height_m=3.35, pile_under_door_m=3.0), LIMITS)[0] == pytest.approx(
        25_000.0
    )


def test_feathered_ramps_up_as_the_dipper_empties():
    pol = make_policy("feathered", height_m=2.0, start_fraction=0.1, end_fraction=0.9)
    full = pol.command(_obs(dipper_fill=1.0), LIMITS)[0]
    half = pol.command(_obs(dipper_fill=0.5), LIMITS)[0]
    assert full == pytest.approx(5_000.0) and half == pytest.approx(25_000.0)


def test_eval_json_has_the_documented_schema(tmp_path):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("n_passes: 1\nsettle_time_limit_s: 2.0\n")
    out = tmp_path / "eval.json"
    png = tmp_path / "eval.png"
    assert (
        ev.main(
            [
                "--policy",
                "constant",
                "--param",
                "rate_fraction=0.5",
                "--param",
                "height_m=2",
                "--config",
                str(cfg),
                "--json",
                str(out),
                "--plot",
                str(png),
                "--quiet",
            ]
        )
        == 0
    )
    res = json.loads(out.read_text())
    assert res["schema_version"] == policy_eval.SCHEMA_VERSION
    assert res["policy"] == {"name": "constant", "params": {"rate_fraction": 0.5, "height_m": 2.0}}
    assert res["config"]["n_passes"] == 1
    ep = res["episodes"][0]
    for key in (
        "seed",
        "total_reward",
        "reward_terms",
        "cycle_time_s",
        "over_truck_s",
        "spilled_kg",
        "seat_vdv_total",
        "seat_aw_total_mps2",
        "spine_dose_mps2",
        "bed_force_peak_n",
        "seat_exposure",
        "passes",
    ):
        assert key in ep, key
    p = ep["passes"][0]
    assert len(p["window_s"]) == 2 and p["window_s"][1] - p["window_s"][0] == pytest.approx(5.6)
    for site in ("seat", "lumbar", "cervical", "cab_floor", "chassis", "body"):
        assert len(p["rms_mps2"][site]) == 3
    for key in ("aw_mps2", "vdv", "mtvv_mps2", "crest_factor"):
        assert len(p["seat_weighted"][key]) == 3
    assert set(res["summary"]) >= {"total_reward", "seat_vdv_total", "cycle_time_s", "a8_mps2", "passes"}
    assert res["reference"]["kumar_table_6_6_rms_mps2"]["seat"][0] == [1.47, 1.19, 3.49]
    assert sum(ep["reward_terms"].values()) == pytest.approx(ep["total_reward"], abs=1e-9)
    assert png.stat().st_size > 10_000
    # hislo-compare: the savings against a reference are computed from the summaries.
    ref = tmp_path / "impulse.json"
    assert ev.main(["--policy", "impulse", "--config", str(cfg), "--json", str(ref), "--quiet"]) == 0
    md = tmp_path / "cmp.md"
    assert compare.main([str(ref), str(out), "--markdown", str(md)]) == 0
    row = compare.rows([json.loads(ref.read_text()), res])[1]
    impulse_vdv = json.loads(ref.read_text())["summary"]["seat_vdv_total"]["mean"]
    assert row["vdv_saved"] == pytest.approx(1 - res["summary"]["seat_vdv_total"]["mean"] / impulse_vdv)
    assert row["meets_bars"] == (row["vdv_saved"] >= 0.5 and row["time_added"] <= 0.1)
    assert f"| {row['vdv_saved']:.0%} |" in md.read_text() and "| reference |" in md.read_text()
    # A shortened config changes the episodes: the normalised score's reference does not apply.
    ns = res["summary"]["normalised_score"]
    assert ns["available"] is False and "config" in ns["reason"] and row["normalised_score"] is None
    other_seed = tmp_path / "other.json"
    assert (
        ev.main(
            ["--policy", "impulse", "--config", str(cfg), "--seed", "5", "--json", str(other_seed), "--quiet"]
        )
        == 0
    )
    assert compare.main([str(ref), str(other_seed)]) == 2  # different seeds: refused


def test_compare_refuses_to_mix_envs_unless_asked(tmp_path, capsys):
    full = {"policy": {"name": "impulse", "params": {}}, "env": "hislo/GentleDump-v2", "config": {}}
    episodes = [{"seed": s, "total_reward": -7.0, "seat_vdv_total": 2.4} for s in (1, 2)]
    summary = {
        k: {"mean": v, "std": 0.1, "n": 2}
        for k, v in (
            ("seat_vdv_total", 2.4),
            ("cycle_time_s", 42.0),
            ("total_reward", -7.0),
            ("spilled_kg", 1000.0),
            ("bed_force_peak_n", 6e6),
        )
    }
    a, b = tmp_path / "full.json", tmp_path / "fast.json"
    a.write_text(json.dumps({**full, "episodes": episodes, "summary": summary}))
    b.write_text(
        json.dumps({**full, "env": "hislo/GentleDumpFast-v2", "episodes": episodes, "summary": summary})
    )
    assert compare.main([str(a), str(b)]) == 2
    err = capsys.readouterr().err
    assert "different envs" in err and "hislo/GentleDumpFast-v2" in err and "--mixed-envs" in err
    assert compare.main([str(a), str(b), "--mixed-envs"]) == 0
    assert "hislo/GentleDumpFast-v2" in capsys.readouterr().out
    c = tmp_path / "other_seeds.json"
    c.write_text(json.dumps({**full, "episodes": [{**episodes[0], "seed": 7}], "summary": summary}))
    assert compare.main([str(a), str(c)]) == 2
    assert "seeds 1-2" in capsys.readouterr().err


def test_profiles_show_what_a_policy_does(tmp_path):
    ltr = profiles.profile(
        make_policy("lower-then-release", height_m=2.5, rate_fraction=0.5), seed=0, overrides=SHORT
    )
    (p,) = profiles.pass_summary(ltr["rows"])
    assert p["release_s"] > 3.0 and p["height_m"] == pytest.approx(
        2.5, abs=0.15
    )  # lowered first, then released
    assert p["peak_rate_t_s"] == pytest.approx(25.0, rel=0.05) and p["empty_s"] > p["release_s"] + 4.0
    # The outflow is the mass ledger's: over the pass the whole 100 t leaves the dipper, at a mean
    # rate no faster than the door's flow allows.
    left_kg = sum(r["outflow_kg_s"] * r["step_s"] for r in ltr["rows"])
    assert left_kg == pytest.approx(100_000.0, rel=1e-9)
    assert 0.0 < p["mean_outflow_t_s"] <= p["peak_rate_t_s"] * 1.05
    impulse = profiles.profile(make_policy("impulse"), seed=0, overrides=SHORT)
    (q,) = profiles.pass_summary(impulse["rows"])
    top = make_gentle_dump(SHORT).unwrapped.action_limits.max_height_m
    assert q["release_s"] == 0.0 and q["height_m"] == pytest.approx(top) and q["peak_rate_t_s"] > 45.0
    assert all(r["outflow_kg_s"] >= 0.0 for r in impulse["rows"])
    assert profiles.main(["--policy", "nonsense:x=1"]) == 2


def test_eval_rejects_bad_input(tmp_path, capsys):
    assert ev.main(["--policy", "constant", "--param", "rate_fraction=abc"]) == 2
    assert "rate_fraction" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("n_passes: 0\n")
    assert ev.main(["--config", str(bad), "--quiet"]) == 2
    assert "n_passes" in capsys.readouterr().err


def _summary(label, vdv, cycle, reward=0.0):
    policy, _, _ = label.partition("(")
    return sw.Summary(
        sw.Point(policy, {"x": float(len(label))} if "(" in label else {}),
        1,
        vdv,
        0.0,
        cycle,
        0.0,
        reward,
        0.0,
        0.0,
    )


def test_pareto_front_and_savings():
    s = [
        _summary("impulse", 10.0, 40.0, -12),
        _summary("a(1)", 6.0, 41.0, -8),
        _summary("b(22)", 7.0, 43.0, -9),
        _summary("c(333)", 3.0, 45.0, -5),
        _summary("d(4444)", 2.0, 60.0, -6),
    ]
    sw.mark_pareto(s)
    assert [x.pareto for x in s] == [True, True, False, True, True]
    rows = sw.savings(s)
    assert rows[0]["best"].startswith("a") and rows[0]["vdv_saving_fraction"] == pytest.approx(0.4)
    assert rows[1]["best"].startswith("a")  # +10 %: 44 s, c needs 45 s
    assert rows[2]["best"].startswith("c") and rows[2]["vdv_saving_fraction"] == pytest.approx(0.7)
    assert sw.best_by_reward(s).point.policy == "c"


def test_sweep_runs_points_on_common_seeds():
    points = sw.grid_points({"impulse": {}, "constant": {"rate_fraction": [0.5], "height_m": [1.8]}})
    assert [p.label for p in points] == ["impulse", "constant(rate_fraction=0.5, height_m=1.8)"]
    outcomes = sw.run_local(points, [0], SHORT, workers=1)
    summaries = sw.summarise(outcomes)
    assert {s.point.label for s in summaries} == {p.label for p in points}
    assert all(np.isfinite(s.seat_vdv_total) and s.cycle_time_s > 0 for s in summaries)
    assert sw.grid_points(sw.DEFAULT_GRID).__len__() == 47


def test_report_runs_on_a_short_configuration(tmp_path):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("n_passes: 1\nsettle_time_limit_s: 2.0\n")
    out = tmp_path / "docs" / "validation.md"
    assert (
        report.main(["--episodes", "1", "--config", str(cfg), "--out", str(out), "--scripted-end-s", "8"])
        == 0
    )
    text = out.read_text()
    assert "| seat | z |" in text and "Kumar" in text and "9-DOF" in text
    assert "calibration (hislo-calibrate" in text
    numbers = json.loads((out.parent / "validation.json").read_text())
    seat_z = numbers["impulse"]["passes"][0]["rms_mps2"]["seat"][2]["mean"]
    assert f"| seat | z | {seat_z:.2f} ± 0.00 |" in text
    for fig in ("validation_rms_bars.png", "validation_impulse_episode.png", "validation_scripted_load.png"):
        assert (out.parent / "figures" / fig).stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.skipif(
    __import__("importlib").util.find_spec("ray") is None, reason="needs the distributed extra (ray)"
)
def test_sweep_as_ray_tune_trials_matches_the_local_run():
    import ray

    points = sw.grid_points({"impulse": {}, "constant": {"rate_fraction": [0.5], "height_m": [2.0]}})
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    try:
        remote = sw.summarise(sw.run_ray(points, [0], SHORT))
    finally:
        ray.shutdown()
    local = sw.summarise(sw.run_local(points, [0], SHORT, workers=1))
    assert {s.point.label: s.seat_vdv_total for s in remote} == {
        s.point.label: s.seat_vdv_total for s in local
    }


def test_compare_pairs_episodes_by_seed():
    ref = {"episodes": [{"seed": s, "total_reward": r} for s, r in ((1, -7.0), (2, -6.0), (3, -8.0))]}
    # listed in another order: paired by seed, not by position
    other = {"episodes": [{"seed": s, "total_reward": r} for s, r in ((3, -7.5), (1, -6.0), (2, -6.0))]}
    mean, se = compare.paired(other, ref, "total_reward")
    d = np.array([1.0, 0.0, 0.5])
    assert mean == pytest.approx(d.mean()) and se == pytest.approx(d.std(ddof=1) / np.sqrt(3))
    assert compare.paired(ref, ref, "total_reward") is None
    assert compare._fmt_paired({"mean": 0.5, "se": 0.2}, 2) == "+0.50 ± 0.20*"
    assert compare._fmt_paired({"mean": -0.3, "se": 0.2}, 2) == "-0.30 ± 0.20"
    assert compare._fmt_paired(None, 2) == ""


def test_eval_plays_the_fast_tier_config_it_is_given(tmp_path, capsys):
    out = tmp_path / "slope.json"
    argv = ["--policy", "impulse", "--env", "fast", "--fast", "slope", "--episodes", "1", "--quiet"]
    assert ev.main([*argv, "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "on hislo/GentleDumpFast-v2 (fast tier config: slope), seed 1000" in printed
    assert "reduced-order model" in printed and "when not to trust it" in printed
    assert "comparisons" in printed and " met on these episodes" in printed
    res = json.loads(out.read_text())
    assert res["fast_config"]["landing_model"] == "slope"
    assert ev.main(["--policy", "impulse", "--fast", "slope", "--episodes", "1", "--quiet"]) == 2
    assert "needs the fast tier" in capsys.readouterr().err


def test_sweep_refuses_a_grid_point_outside_the_shovels_range_before_any_episode(capsys):
    from hislo_env.cli import sweep as sweep_cli

    argv = ["--policy", "constant", "--grid", "rate_fraction=0.5", "--grid", "height_m=1,3", "--seeds", "1"]
    assert sweep_cli.main(argv) == 2
    captured = capsys.readouterr()
    assert "height_m = 1.0 m is outside this shovel's door-height range" in captured.err
    assert "episode/s" not in captured.err  # no progress bar: no episode ran
