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
    diff = golden.differences(fixture["result"], golden.compute(name))
    assert not diff, f"{name}: {len(diff)} values differ from the fixture, e.g.\n" + "\n".join(diff[:10])
