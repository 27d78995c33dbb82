"""Shared test helpers: where the fixtures are and what their INDEX says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"


def fixture_rows() -> dict[str, dict[str, str]]:
    """INDEX.md table rows keyed by 'folder/file': stats and flat-foldability claim."""
    rows: dict[str, dict[str, str]] = {}
    folder = None
    for line in (FIXTURES / "INDEX.md").read_text().splitlines():
        m = re.match(r"## (\S+)/ ", line)
        if m:
            folder = m.group(1)
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if folder and len(cells) == 6 and cells[0].endswith((".fold", ".svg", ".cp", ".opx")):
            rows[f"{folder}/{cells[0]}"] = {
                "model": cells[3],
                "stats": cells[4],
                "claim": cells[5],
            }
    return rows


def parse_stats(stats: str) -> dict[str, object]:
    """'V=19 E=36 F=18 [B16,M9,V11]' -> {'V': 19, 'E': 36, 'F': 18, 'assign': {...}}."""
    m = re.match(r"V=(\d+) E=(\d+) F=(\d+) \[([^\]]*)\]", stats)
    assert m, stats
    assign = {}
    for tok in m.group(4).split(","):
        if tok:
            assign[tok[0]] = int(tok[1:])
    return {"V": int(m.group(1)), "E": int(m.group(2)), "F": int(m.group(3)), "assign": assign}


@pytest.fixture(scope="session")
def index_rows() -> dict[str, dict[str, str]]:
    return fixture_rows()
