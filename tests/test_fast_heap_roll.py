"""bench/fast_heap_roll.py: the roll moves momentum in time and adds none; f = 0 is the fast
tier as it is (the study itself is ``python bench/fast_heap_roll.py``)."""

import math
import sys
from pathlib import Path

import pytest

from hislo_env.simulation import _kernels
from hislo_env.simulation import fast as fast_sim

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from fast_heap_roll import HeapRoll, roll_pulses  # noqa: E402
from fidelity_phases import PARTS, episode  # noqa: E402

needs_numba = pytest.mark.skipif(
    _kernels.start_pulses is None, reason="the study wraps the compiled pulse kernel"
)


def test_a_roll_is_a_dip_then_a_stop_of_equal_and_opposite_impulse():
    (t_dip, tau_dip, j_dip), (t_stop, tau_stop, j_stop) = roll_pulses(2.0, 1.4, 300.0, 1.0, 45.0, 0.015)
    assert j_dip + j_stop == 0.0 and j_dip < 0.0  # no momentum added
    s = math.sin(math.radians(45.0))
    a = 5 / 7 * 9.81 * s
    v = math.sqrt(2 * a * 1.4 / s)  # down the whole 1.4 m of heap: 1.98 m of slope
    assert j_stop == pytest.approx(300.0 * v * s)
    assert t_dip == pytest.approx(2.0 + 2 * 0.015)  # after the landing pulse
    assert t_stop - t_dip == pytest.approx(v / a) and tau_dip == pytest.approx(v / a / 2)
    assert tau_stop == 0.015
    half = roll_pulses(2.0, 1.4, 300.0, 0.5, 45.0, 0.015)
    assert half[1][2] == pytest.approx(j_stop / math.sqrt(2))  # half the drop: 1/sqrt(2) the speed


@needs_numba
def test_no_roll_is_the_fast_tier_as_it_is_and_a_roll_changes_it():
    plain = episode(("fast", "impulse", 4))
    with HeapRoll(0.0, 43.9):
        same = episode(("fast", "impulse", 4))
    assert same == plain
    kernel, room = _kernels.start_pulses, fast_sim.FastLoadingSim.MAX_PULSES
    with HeapRoll(1.0, 43.9) as roll:
        rolled = episode(("fast", "impulse", 4))
    assert (_kernels.start_pulses, fast_sim.FastLoadingSim.MAX_PULSES) == (kernel, room)  # restored
    assert roll.added > 100  # two pulses for each of the many landings on material
    assert rolled["vdv_total"] != plain["vdv_total"]
    # more shaking once the landings are over (the wait, the settling), and after the first
    # pass as a whole (within the second pass the dips can also cancel part of a landing)
    assert rolled["wait"] > plain["wait"] and rolled["settling"] > plain["settling"]
    assert sum(rolled[k] for k in PARTS[1:]) > sum(plain[k] for k in PARTS[1:])
    with pytest.raises(ValueError, match="f must be"):
        HeapRoll(-0.1, 43.9)
