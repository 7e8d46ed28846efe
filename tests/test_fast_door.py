"""The fast tier's placement door (``door_model: placement``, configs/fast/placement.yaml): the
full env's rule for where and when a lump leaves the door, on the fast tier's lumps in
flight. Each lump leaves clear of every lump in flight, no lump leaves before the door has
let its mass through, the door draws are splitmix64 (the kernel's and numpy's the same), the
compiled door gives its numpy reference's floats, and a stream that clears the opening
slowly (a low rate: slow exit) holds the door back. The env contract, determinism and the
batch: tests/test_fast_tier.py, with ``fast="placement"``."""

import numpy as np
import pytest

from hislo_env.config import loader
from hislo_env.simulation import _kernels
from hislo_env.simulation import fast as fast_sim
from hislo_env.simulation.loading import DOOR_CANDIDATES, LUMP_GAP_M


def _sim(n: int = 1, config: str = "placement") -> fast_sim.FastLoadingSim:
    sim = fast_sim.FastLoadingSim(loader.env_config(None, {}), loader.load("fast", config), n)
    sim.reset_envs(np.arange(n), [np.random.default_rng(40 + k) for k in range(n)])
    return sim


def test_door_uniforms_are_splitmix64():
    # splitmix64's published first outputs for seed 0 (Vigna's reference splitmix64.c)
    first = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    u = fast_sim.door_uniforms(0, 1, 3)  # stream n = 1, 2, 3 is the reference's first three
    np.testing.assert_array_equal(u, [(x >> 11) * (2.0 / 2**53) - 1.0 for x in first])
    assert np.all((u >= -1.0) & (u < 1.0))
    v = fast_sim.door_uniforms(12345, 0, 200_000)
    assert abs(v.mean()) < 0.01 and v.var() == pytest.approx(1.0 / 3.0, rel=0.01)


def _launches(sim, steps: int, rate_fraction: float, height_m: float):
    """Play ``steps`` control periods of env 0 with the numpy door, and return each launch
    (time, x, y, z, radius) with the lumps in flight at that moment."""
    out = []
    orig = sim._launch_placement_numpy

    def spy(idx, plan):
        on0 = sim.f_on[0].copy()
        t0_before = sim.f_t0[0].copy()
        orig(idx, plan)
        new = np.flatnonzero(sim.f_on[0] & (~on0 | (sim.f_t0[0] != t0_before)))
        for f in new:
            out.append(
                (
                    f,
                    {
                        k: getattr(sim, k)[0].copy()
                        for k in ("f_on", "f_x", "f_y", "f_z0", "f_vz0", "f_t0", "f_r", "spot_m")
                    },
                )
            )

    sim._launch_placement_numpy = spy
    rate = np.array([rate_fraction * sim.shovel.max_release_rate_kg_per_s])
    for _ in range(steps):
        if sim.phase[0] == fast_sim.DONE:
            break
        sim.step(np.array([0]), rate, np.array([height_m]))
    return out


def test_every_lump_leaves_clear_of_the_lumps_in_flight(monkeypatch):
    monkeypatch.setattr(_kernels, "launch", None)
    sim = _sim()
    launches = _launches(sim, 40, 1.0, 5.0)
    assert len(launches) > 60
    g = sim.g
    for f, st in launches:
        t = st["f_t0"][f]
        others = np.flatnonzero(st["f_on"])
        others = others[(others != f) & (st["f_t0"][others] <= t)]
        tau = t - st["f_t0"][others]
        z = st["f_z0"][others] + st["f_vz0"][others] * tau - 0.5 * g * tau**2
        d = np.sqrt(
            (st["f_x"][f] - st["f_x"][others]) ** 2
            + (st["f_y"][f] - st["f_y"][others]) ** 2
            + (st["f_z0"][f] - z) ** 2
        )
        assert np.all(d > st["f_r"][f] + st["f_r"][others] + LUMP_GAP_M)
        # inside the opening
        half = sim.door_half - st["f_r"][f]
        assert np.all(np.abs(np.array([st["f_x"][f], st["f_y"][f]]) - st["spot_m"]) <= half + 1e-12)


def test_no_lump_leaves_before_the_door_has_let_its_mass_through(monkeypatch):
    monkeypatch.setattr(_kernels, "launch", None)
    sim = _sim()
    rate = np.array([0.3 * sim.shovel.max_release_rate_kg_per_s])
    for _ in range(30):
        sim.step(np.array([0]), rate, np.array([5.0]))
        launched = sim.lump_m[0, : sim.next_lump[0]].sum()
        assert launched <= sim.door_kg[0] * (1 + 1e-12) + 1e-9
        if sim.phase[0] == fast_sim.DUMPING:  # the dipper holds what has not left as lumps
            assert sim.dipper_kg[0] == pytest.approx(sim.shovel.pass_mass_kg - launched, rel=1e-12, abs=1e-6)


@pytest.mark.parametrize("config", ["placement", "slope_placement"])
def test_compiled_placement_door_equals_its_numpy_reference(monkeypatch, config):
    if _kernels.launch is None:
        pytest.skip("numba is not installed (the numpy form is then the only one)")
    a, b = _sim(4, config), _sim(4, config)
    idx = np.array([3, 0, 2])
    rng = np.random.default_rng(5)
    for _ in range(60):
        rate = rng.uniform(0.2, 1.0, idx.size) * a.shovel.max_release_rate_kg_per_s
        height = rng.uniform(1.8, 6.0, idx.size)
        a.step(idx, rate, height)
        with monkeypatch.context() as m:
            m.setattr(_kernels, "launch", None)
            b.step(idx, rate, height)
        for f in (
            "f_on",
            "f_x",
            "f_y",
            "f_z0",
            "f_t0",
            "f_r",
            "next_lump",
            "door_attempts",
            "door_kg",
            "dipper_kg",
        ):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
        # the exit speed's power: 1 ulp apart on some CPUs (as the throughput door's)
        np.testing.assert_allclose(a.f_vz0, b.f_vz0, rtol=1e-14, atol=0)
    assert a.door_attempts[idx].min() > DOOR_CANDIDATES


def test_a_door_commanded_past_what_the_stream_clears_holds_lumps_back():
    """At 40 % of the maximum rate a lump is due every 50 ms or so and the one before it has
    mostly left its place; at the maximum every 20 ms, into an opening still full of the
    lumps before it: most attempts fail and the door lets out less than it is commanded
    (its backlog, mass through the door not yet gone as lumps, grows to tonnes)."""

    def door(rate_fraction):
        sim = _sim()
        rate = np.array([rate_fraction * sim.shovel.max_release_rate_kg_per_s])
        backlog = 0.0
        for _ in range(25):
            sim.step(np.array([0]), rate, np.array([5.0]))
            if sim.phase[0] == fast_sim.DUMPING:
                backlog = max(backlog, sim.door_kg[0] - sim.lump_m[0, : sim.next_lump[0]].sum())
        return (sim.door_attempts[0] - sim.next_lump[0]) / sim.next_lump[0], backlog

    fails_low, backlog_low = door(0.4)
    fails_high, backlog_high = door(1.0)
    assert fails_high > 5 * fails_low
    assert backlog_high > 5e3 > backlog_low


def test_fit_fast_refuses_to_fit_a_throughput_the_placement_door_does_not_use(capsys):
    from hislo_env.cli import fit_fast

    with pytest.raises(SystemExit):
        fit_fast.main(
            ["--start", "placement", "--seeds", "100", "--loss-only", "--fit", "door_throughput_kg_per_s"]
        )
    assert "door_throughput_kg_per_s" in capsys.readouterr().err
    # the default --fit leaves it out with a placement door
    assert fit_fast.main(["--start", "placement", "--seeds", "100", "--loss-only", "--no-progress"]) == 0
    assert "loss of placement on seeds 100" in capsys.readouterr().out
