"""The arithmetic of bench/oracle_transfer.py on a synthetic matrix (the run itself, 400
full-env episodes, is ``python bench/oracle_transfer.py``)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from oracle_transfer import _load_done, analyse  # noqa: E402

# R[i, j]: the schedule of seed i on seed j; the diagonal is each seed's oracle (-1)
R = np.array(
    [
        [-1.0, -3.0, -2.0],
        [-2.0, -1.0, -4.0],
        [-2.5, -2.0, -1.0],
    ]
)
IMP = np.full(3, -5.0)
ORC = np.full(3, -1.0)


def test_leave_one_out_picks_without_looking_at_the_held_out_seed():
    res = analyse(R, IMP, ORC)
    loo = res["leave_one_out"]
    # j = 0: u_1 has mean -2.5 on seeds {1, 2}, u_2 -1.5: u_2 is picked although u_1 is the
    # better one on seed 0 itself (-2 > -2.5); a rule that peeked at j would pick u_1.
    assert loo["pick"] == [2, 0, 1]
    assert loo["return_per_seed"] == [-2.5, -3.0, -4.0]
    assert loo["score_per_seed"] == pytest.approx([62.5, 50.0, 25.0])
    assert loo["score_mean"] == pytest.approx(137.5 / 3)
    assert loo["score_std"] == pytest.approx(np.std([62.5, 50.0, 25.0], ddof=1))
    assert loo["score_of_means"] == pytest.approx(100 * (-9.5 / 3 + 5) / 4)
    assert res["leave_one_out_excluding_own_seed"]["pick"] == [2, 0, 1]


def test_transfer_best_single_spill_and_diagonal():
    sp = np.array([[0.0, 10.0, 20.0], [30.0, 5.0, 40.0], [50.0, 60.0, 1.0]])
    res = analyse(R, IMP, ORC, sp, np.array([0.0, 5.0, 1.0]))
    j0 = res["per_seed"][0]
    assert j0["transferred_return"] == pytest.approx(-2.25)
    assert j0["transferred_score"] == pytest.approx(100 * (2.75 / 4))
    assert j0["transferred_spilled_kg"] == pytest.approx(40.0)
    assert res["best_single_in_sample"]["i"] == 2  # mean -5.5 / 3
    assert res["spill"]["own_seed_kg"] == pytest.approx(2.0)
    assert res["spill"]["transferred_kg"] == pytest.approx(35.0)
    assert res["diagonal"]["max_abs_return_difference"] == 0.0


def test_partial_matrix_uses_whole_rows_only_and_score_of_means_weights_the_seeds():
    Rp = R.copy()
    Rp[1, 2] = np.nan  # schedule 1 not run on every seed: left out
    imp = np.array([-5.0, -3.0, -7.0])
    orc = np.array([-1.0, -1.0, -3.0])
    res = analyse(Rp, imp, orc)
    assert res["schedules_run"] == [0, 2]
    assert res["per_seed"][0]["transferred_n"] == 1  # only u_2 on seed 0
    loo = res["leave_one_out"]
    assert loo["pick"] == [2, 0, 0]  # j = 2: only u_0 is a candidate
    r = np.array([-2.5, -3.0, -2.0])
    assert loo["score_of_means"] == pytest.approx(100 * (r.mean() - imp.mean()) / (orc.mean() - imp.mean()))
    assert loo["score_of_means"] != pytest.approx(loo["score_mean"])


def test_rows_are_resumed_by_schedule_and_seed(tmp_path):
    p = tmp_path / "rows.jsonl"
    p.write_text(
        "\n".join(
            json.dumps({"schedule_seed": i, "seed": j, "return": -1.0})
            for i, j in ((1000, 1001), (1001, 1000))
        )
        + "\n"
    )
    assert set(_load_done(p)) == {(1000, 1001), (1001, 1000)}
    assert _load_done(tmp_path / "absent.jsonl") == {}


def test_a_seed_where_the_oracle_does_not_beat_impulse_has_no_score():
    # as hislo_env.evaluation.scores.score: seed 2 (oracle = impulse) is out of both scores
    orc = np.array([-1.0, -1.0, -5.0])
    res = analyse(R, IMP, orc)
    loo = res["leave_one_out"]
    assert np.isnan(loo["score_per_seed"][2])
    assert loo["score_mean"] == pytest.approx(56.25)
    assert loo["score_of_means"] == pytest.approx(100 * (-2.75 + 5) / 4)
    assert res["per_seed"][2]["transferred_score"] is None
