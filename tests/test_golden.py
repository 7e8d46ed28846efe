"""Behaviour preserved: fixed-seed episodes and CLI outputs match the stored fixtures bit
for bit (tests/golden.py says what is stored and how to rewrite it on purpose)."""

import golden
import pytest


@pytest.mark.parametrize("name", golden.names())
def test_matches_fixture(name):
    fixture = golden.load(name)
    if fixture["mujoco"] != golden.mujoco_version():
        pytest.skip(
            f"fixtures recorded on MuJoCo {fixture['mujoco']}, installed {golden.mujoco_version()}: "
            "the physics is the version's (pyproject pins it); rewrite them with the version change"
        )
    same_machine = fixture.get("machine") == golden.machine()
    if not same_machine and golden.is_episode(name):
        pytest.skip(
            f"fixture recorded on another kind of CPU ({fixture.get('machine')}); episodes with lumps "
            "round differently there (tests/golden.py): compare on the machine that wrote the fixtures"
        )
    rtol = 0.0 if same_machine else golden.CROSS_MACHINE_RTOL
    diff = golden.differences(fixture["result"], golden.compute(name), rtol=rtol)
    head = f"{name}: {len(diff)} values differ from the fixture (rtol {rtol:g}), e.g.\n"
    assert not diff, head + "\n".join(diff[:10])
