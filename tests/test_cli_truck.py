"""The truck-study commands run and report what they promise."""

import json

from hislo_env.cli import modes, truck_study


def test_hislo_modes_json(capsys):
    assert modes.main(["--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    for key in (
        "dissertation_A6_hz",
        "A5_roots_hz",
        "A3_eigen_hz",
        "ninedof_dissertation_parameters",
        "ninedof_project_parameters",
        "mujoco_3d_empty",
        "mujoco_3d_loaded",
    ):
        assert key in res
    assert len(res["A5_negative_roots"]) == 1
    for key in ("ninedof_dissertation_parameters", "ninedof_project_parameters"):
        assert res[key]["mujoco_max_relative_difference"] < 0.01
        assert len(res[key]["frequencies_hz"]) == 9
    assert res["mujoco_3d_loaded"][0]["frequency_hz"] < res["mujoco_3d_empty"][0]["frequency_hz"]


def test_hislo_modes_text_and_bad_config(capsys):
    assert modes.main([]) == 0
    out = capsys.readouterr().out
    assert "negative root" in out and "3D empty" in out
    assert modes.main(["--ground", "lava"]) == 2
    assert "no embedded ground config named 'lava'" in capsys.readouterr().err


def test_hislo_truck_short_run(tmp_path, capsys):
    out_json, out_png = tmp_path / "truck.json", tmp_path / "truck.png"
    assert truck_study.main(["--end-time-s", "44", "--json", str(out_json), "--plot", str(out_png)]) == 0
    text = capsys.readouterr().out
    assert "Static sag" in text and "Kumar" in text
    res = json.loads(out_json.read_text())
    dirac, streamed = res["two_pass_case"]["cases"]
    assert streamed["spread_s"] == 3.0
    seat_dirac = dirac["windows"][0]["model_3d"]["seat"][2]
    seat_stream = streamed["windows"][0]["model_3d"]["seat"][2]
    assert seat_stream < seat_dirac  # spreading the same momentum over 3 s is gentler
    assert out_png.stat().st_size > 10_000


def test_hislo_truck_rejects_bad_input(capsys):
    assert truck_study.main(["--drop-height-m", "-2"]) == 2
    assert "drop_height_m" in capsys.readouterr().err
    assert truck_study.main(["--end-time-s", "20"]) == 2
    assert "--end-time-s" in capsys.readouterr().err
