"""Seat exposure: k factors, total value, A(8), caution zone, Directive logic, comfort bands."""

import json
import math

import numpy as np
import pytest

from hislo_env.iso2631 import comfort_reactions, frequency_response, seat_exposure
from hislo_env.iso2631.exposure import (
    COMFORT_BANDS,
    DIRECTIVE_A8_MPS2,
    caution_zone,
    directive_status,
)

FS_HZ = 500.0
DURATION_S = 60.0
# (frequency Hz, weighting, target a_w m/s^2): with kx = ky = 1.4 the x and y axes dominate
# (1.4 * 0.3 = 0.42 > 0.4) although z has the largest unweighted-by-k value.
AXES = ((1.0, "Wd", 0.3), (1.5, "Wd", 0.3), (6.0, "Wk", 0.4))


def seat_records(scale=1.0):
    t_s = np.arange(int(DURATION_S * FS_HZ)) / FS_HZ
    return [
        scale * a_w * np.sqrt(2) / abs(frequency_response(name, f_hz)) * np.sin(2 * np.pi * f_hz * t_s)
        for f_hz, name, a_w in AXES
    ]


def test_axis_values_follow_the_weighting_gain():
    result = seat_exposure(*seat_records(), FS_HZ)
    for axis, (_, name, a_w) in zip(result.axes, AXES, strict=True):
        assert axis.weighting == name
        # The 0.4 Hz high-pass start-up shifts a 60 s record's r.m.s. by well under 1 %.
        assert axis.a_w == pytest.approx(a_w, rel=0.01)
        # A steady sine has crest factor sqrt(2); the start-up overshoot can only raise the peak.
        assert math.sqrt(2) * 0.99 < axis.crest_factor < math.sqrt(2) * 1.15


def test_health_and_comfort_factors():
    health = seat_exposure(*seat_records(), FS_HZ, purpose="health")
    comfort = seat_exposure(*seat_records(), FS_HZ, purpose="comfort")
    a_w = [axis.a_w for axis in health.axes]
    assert [axis.k for axis in health.axes] == [1.4, 1.4, 1.0]
    assert [axis.k for axis in comfort.axes] == [1.0, 1.0, 1.0]
    assert health.a_v == pytest.approx(math.sqrt((1.4 * a_w[0]) ** 2 + (1.4 * a_w[1]) ** 2 + a_w[2] ** 2))
    assert comfort.a_v == pytest.approx(math.sqrt(sum(v**2 for v in a_w)))
    assert comfort.comfort == ("a little uncomfortable", "fairly uncomfortable")
    # The health guidance and the Directive use 1.4, 1.4, 1 whatever the purpose.
    assert comfort.a8 == health.a8


def test_directive_uses_the_highest_weighted_axis_not_the_vector_sum():
    result = seat_exposure(*seat_records(), FS_HZ, exposure_hours=8.0)
    a_w = [axis.a_w for axis in result.axes]
    highest = max(1.4 * a_w[0], 1.4 * a_w[1], a_w[2])
    assert result.a8 == pytest.approx(highest)
    assert result.a8_axis in ("x", "y")
    assert result.a_v > DIRECTIVE_A8_MPS2["action"] > result.a8
    assert result.directive_a8 == "below action value"
    assert result.caution_zone_a8 == "below"


def test_daily_extrapolation():
    eight = seat_exposure(*seat_records(), FS_HZ, exposure_hours=8.0)
    two = seat_exposure(*seat_records(), FS_HZ, exposure_hours=2.0)
    assert two.a8 == pytest.approx(eight.a8 / 2)
    vdv = [axis.vdv for axis in eight.axes]
    highest = max(1.4 * vdv[0], 1.4 * vdv[1], vdv[2])
    assert eight.vdv_daily == pytest.approx(highest * (8 * 3600 / DURATION_S) ** 0.25)
    assert two.vdv_daily == pytest.approx(eight.vdv_daily / 4**0.25)


@pytest.mark.parametrize(
    ("scale", "zone", "directive"),
    [
        (1.0, "below", "below action value"),
        (1.6, "within", "action value exceeded"),
        (3.0, "above", "limit value exceeded"),
    ],
)
def test_caution_zone_and_directive_positions(scale, zone, directive):
    result = seat_exposure(*seat_records(scale), FS_HZ)
    assert result.caution_zone_a8 == zone
    assert result.directive_a8 == directive


def test_zone_and_directive_boundaries():
    assert caution_zone(0.45, (0.45, 0.9)) == "within"
    assert caution_zone(0.9, (0.45, 0.9)) == "within"
    assert caution_zone(0.4499, (0.45, 0.9)) == "below"
    assert caution_zone(0.9001, (0.45, 0.9)) == "above"
    limits = {"action": 9.1, "limit": 21.0}
    assert directive_status(9.1, limits) == "below action value"
    assert directive_status(9.2, limits) == "action value exceeded"
    assert directive_status(21.5, limits) == "limit value exceeded"


def test_comfort_bands_overlap():
    assert comfort_reactions(0.1) == ("not uncomfortable",)
    assert comfort_reactions(0.55) == ("a little uncomfortable", "fairly uncomfortable")
    assert comfort_reactions(0.9) == ("fairly uncomfortable", "uncomfortable")
    assert comfort_reactions(1.4) == ("uncomfortable", "very uncomfortable")
    assert comfort_reactions(2.2) == ("very uncomfortable", "extremely uncomfortable")
    assert comfort_reactions(5.0) == ("extremely uncomfortable",)
    assert comfort_reactions(0.315) == ("not uncomfortable", "a little uncomfortable")
    counts = [len(comfort_reactions(value)) for value in np.linspace(0, 4, 4001)]
    assert min(counts) >= 1 and max(counts) <= 2
    assert [label for label, _, _ in COMFORT_BANDS][-1] == "extremely uncomfortable"
    with pytest.raises(ValueError, match="a_v_mps2"):
        comfort_reactions(-1.0)


def test_to_dict_is_json_safe_and_str_is_a_table():
    ax, ay, az = seat_records()
    result = seat_exposure(ax, np.zeros_like(ay), az, FS_HZ, exposure_hours=4.0)
    data = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert data["axes"][1]["crest_factor"] is None  # zero axis: crest factor undefined
    assert data["axes"][2]["weighting"] == "Wk"
    assert set(data) >= {
        "a_v",
        "a8",
        "vdv_daily",
        "comfort",
        "caution_zone_a8",
        "caution_zone_vdv",
        "directive_a8",
    }
    text = str(result)
    assert "A(8)" in text and "Directive" in text and "comfort" in text
    assert len([line for line in text.splitlines() if line[:1] in ("x", "y", "z")]) == 3


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"az": np.zeros(10)}, "equal lengths"),
        ({"purpose": "sleep"}, "purpose must be one of"),
        ({"exposure_hours": 0.0}, "exposure_hours"),
        ({"ax": np.zeros((2, 5))}, "ax must be 1-D"),
        ({"fs_hz": 100.0}, "fs_hz=100.0 is too low"),
    ],
)
def test_bad_input_is_refused(kwargs, message):
    args = dict(zip(("ax", "ay", "az"), [np.zeros(20)] * 3, strict=True), fs_hz=FS_HZ)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        seat_exposure(**args)
