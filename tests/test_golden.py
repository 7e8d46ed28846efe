"""Behaviour preserved: fixed-seed episodes and CLI outputs match the stored fixtures bit
for bit (tests/golden.py says what is stored and how to rewrite it on purpose)."""

import golden
import pytest


@pytest.mark.parametrize("name", golden.names())
def test_matches_fixture(name):
    record = golden.this_machines(name)
    if record is None:
        record = golden.load(name)
        if record["mujoco"] != golden.mujoco_version():
            pytest.skip(
                f"fixtures recorded on MuJoCo {record['mujoco']}, installed {golden.mujoco_version()}: "
                "the physics is the version's (pyproject pins it); rewrite them with the version change"
            )
        if golden.is_episode(name):
            pytest.skip(
                "no record for this kind of CPU (primary: "
                f"{record.get('machine')}); episodes with lumps round differently on other vector "
                "instructions (tests/golden.py): `python tests/golden.py --add-machine` adds one, checked"
            )
    rtol = 0.0 if record.get("machine") == golden.machine() else golden.CROSS_MACHINE_RTOL
    diff = golden.differences(record["result"], golden.compute(name), rtol=rtol)
    head = f"{name}: {len(diff)} values differ from the fixture (rtol {rtol:g}), e.g.\n"
    assert not diff, head + "\n".join(diff[:10])


def test_records_are_one_per_kind_of_cpu():
    """A fixture never holds two records for one kind of CPU and MuJoCo (which would make
    the comparison depend on their order), and every added record names the commits that
    proved it."""
    for name in golden.names():
        recs = golden.records(name)
        keys = [(str(r.get("machine")), r.get("mujoco")) for r in recs]
        assert len(set(keys)) == len(keys), name
        for r in recs[1:]:
            assert len(r["written_by"]) == 40 and len(r["checked_at"]) == 40, (name, r.keys())
