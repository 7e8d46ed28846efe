"""hislo-wbv: report, JSON schema, figure, and exit status 2 with a clear message for bad files."""

import json

import numpy as np
import pytest

from hislo_env.cli.wbv import main
from hislo_env.iso2631 import acceleration_dose, seat_exposure

FS_HZ = 1000.0


def write_csv(path, header, keys=None, n=5000, fmt="%.6f"):
    """Write a test record; ``keys`` picks the signals (t, ax, ay, az) under the ``header`` names."""
    rng = np.random.default_rng(0)
    t_s = np.arange(n) / FS_HZ
    data = {
        "t": t_s,
        "ax": 0.3 * rng.standard_normal(n),
        "ay": 0.2 * rng.standard_normal(n),
        "az": np.sin(2 * np.pi * 4 * t_s),
    }
    table = np.column_stack([data[key] for key in (keys or header)])
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt=fmt)
    return data


def run_bad(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    return capsys.readouterr().err


def test_report_with_time_column(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["t", "ax", "ay", "az"])
    assert main([str(path), "--exposure-hours", "4"]) == 0
    out = capsys.readouterr().out
    assert "A(8)" in out and "ISO 2631-5" in out and "Wk" in out


def test_json_schema_and_values(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    data = write_csv(path, ["time", "x", "y", "z"], keys=["t", "ax", "ay", "az"])
    assert (
        main(
            [
                str(path),
                "--time-col",
                "time",
                "--x",
                "x",
                "--y",
                "y",
                "--z",
                "z",
                "--purpose",
                "comfort",
                "--json",
            ]
        )
        == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {"file", "fs_hz", "n_samples", "columns", "seat_exposure", "iso2631_5", "warnings"}
    assert report["fs_hz"] == pytest.approx(FS_HZ, rel=1e-9)
    assert report["n_samples"] == 5000
    assert report["columns"] == {"time": "time", "x": "x", "y": "y", "z": "z"}
    assert set(report["iso2631_5"]) == {"method", "dose_mps2", "daily_dose_mps2", "n_peaks"}
    exposure = report["seat_exposure"]
    assert exposure["purpose"] == "comfort"
    assert [axis["axis"] for axis in exposure["axes"]] == ["x", "y", "z"]
    for axis in exposure["axes"]:
        assert set(axis) == {
            "axis",
            "weighting",
            "k",
            "a_w",
            "vdv",
            "mtvv_linear",
            "mtvv_exponential",
            "crest_factor",
        }
        assert all(isinstance(axis[key], float) for key in ("k", "a_w", "vdv", "mtvv_linear", "crest_factor"))
    assert isinstance(exposure["comfort"], list) and isinstance(exposure["directive_a8"], str)
    # The CSV holds 6 decimals; the report must agree with the library on the same numbers.
    expected = seat_exposure(*(np.round(data[k], 6) for k in ("ax", "ay", "az")), FS_HZ, purpose="comfort")
    assert exposure["a_v"] == pytest.approx(expected.a_v, rel=1e-6)
    assert report["iso2631_5"]["dose_mps2"] == pytest.approx(
        acceleration_dose(np.round(data["az"], 6), FS_HZ), rel=1e-6
    )


def test_fs_option_json_file_and_plot(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["ax", "ay", "az"])
    out_json, out_png = tmp_path / "report.json", tmp_path / "report.png"
    assert main([str(path), "--fs", "1000", "--json", str(out_json), "--plot", str(out_png)]) == 0
    assert "A(8)" in capsys.readouterr().out
    assert json.loads(out_json.read_text())["columns"]["time"] is None
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_empty_file(tmp_path, capsys):
    path = tmp_path / "empty.csv"
    path.write_text("")
    assert "is empty" in run_bad([str(path)], capsys)


def test_header_without_data(tmp_path, capsys):
    path = tmp_path / "header.csv"
    path.write_text("t,ax,ay,az\n")
    assert "no data rows" in run_bad([str(path)], capsys)


def test_missing_column_is_named(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["t", "ax", "ay", "az"])
    assert "column 'vertical' not found" in run_bad([str(path), "--z", "vertical"], capsys)


def test_missing_time_column_is_named(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["ax", "ay", "az"])
    assert "column 't' not found" in run_bad([str(path)], capsys)


def test_non_numeric_value_gives_row_and_column(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["t", "ax", "ay", "az"], n=1000)
    lines = path.read_text().splitlines()
    fields = lines[7].split(",")
    fields[2] = "oops"
    lines[7] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    assert "data row 7 (line 8), column 'ay': 'oops' is not a number" in run_bad([str(path)], capsys)


def test_nan_value_gives_row_and_column(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["t", "ax", "ay", "az"], n=1000)
    lines = path.read_text().splitlines()
    fields = lines[3].split(",")
    fields[3] = "nan"
    lines[3] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    assert "data row 3 (line 4), column 'az': 'nan' is not a finite number" in run_bad([str(path)], capsys)


def test_ragged_row(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    path.write_text("t,ax,ay,az\n0,1,2,3\n0.001,1,2\n")
    assert "data row 2 (line 3) has 3 fields" in run_bad([str(path)], capsys)


def test_non_uniform_time_steps_say_how_much(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    write_csv(path, ["t", "ax", "ay", "az"], n=2000)
    lines = path.read_text().splitlines()
    fields = lines[500].split(",")
    fields[0] = f"{float(fields[0]) + 0.0004:.6f}"  # one sample 0.4 ms late: steps of 1.4 and 0.6 ms
    lines[500] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")
    err = run_bad([str(path)], capsys)
    assert "not uniform" in err and "0.0006 s to 0.0014 s" in err and "40.0%" in err


def test_time_going_backwards(tmp_path, capsys):
    path = tmp_path / "ride.csv"
    path.write_text("t,ax,ay,az\n0.0,0,0,0\n0.001,0,0,0\n0.0005,0,0,0\n")
    assert "does not increase at data row 3" in run_bad([str(path)], capsys)


def test_sampling_rate_too_low(tmp_path, capsys):
    path = tmp_path / "slow.csv"
    n = 400
    t_s = np.arange(n) / 200.0
    np.savetxt(
        path,
        np.column_stack([t_s, np.zeros(n), np.zeros(n), np.sin(t_s)]),
        delimiter=",",
        header="t,ax,ay,az",
        comments="",
    )
    err = run_bad([str(path)], capsys)
    assert "sampling rate 200 Hz" in err and "too low" in err


def test_missing_file(tmp_path, capsys):
    assert "cannot read" in run_bad([str(tmp_path / "nowhere.csv")], capsys)
