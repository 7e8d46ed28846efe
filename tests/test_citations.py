"""Every document the configs and docs cite by file name is in the repository, and every
section they cite of the reference sheet exists."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _texts():
    for folder, pattern in (("configs", "*.yaml"), ("docs", "*.md"), ("hislo_env", "*.py")):
        for path in (ROOT / folder).rglob(pattern):
            yield path, path.read_text()


def test_cited_sections_of_the_reference_sheet_exist():
    sheet = (ROOT / "docs" / "hislo-facts.md").read_text()
    sections = {int(n) for n in re.findall(r"^## (\d+)\.", sheet, flags=re.MULTILINE)}
    cited = {}
    for path, text in _texts():
        for n in re.findall(r"hislo-facts\.md,? sections? (\d+)", text):
            cited.setdefault(int(n), path.relative_to(ROOT))
    assert cited, "no citation of the reference sheet found: the pattern is stale"
    missing = {n: str(p) for n, p in cited.items() if n not in sections}
    assert not missing, f"cited sections missing from docs/hislo-facts.md: {missing}"


def test_no_citation_of_files_outside_the_repository():
    pattern = re.compile(r"\.\./shared/|mujoco-gym-notes")
    outside = [str(p.relative_to(ROOT)) for p, text in _texts() if pattern.search(text)]
    assert not outside, f"these cite files that are not in the repository: {outside}"
