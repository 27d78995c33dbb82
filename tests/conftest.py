"""Shared test helpers: where the fixtures are and what their INDEX says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"


def flat_folder_published() -> list[tuple[str, int, list[int], bool]]:
    """INDEX.md's table of Flat-Folder's published results: (fixture file, layer-order
    states, components without Flat-Folder's leading propagated group, limited)."""
    table = (FIXTURES / "INDEX.md").read_text().split("## Flat-Folder's published results", 1)[1]
    ff = FIXTURES / "flat-folder"
    rows = []
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 8 or not re.match(r"(grids )?\d{3}$", cells[0]):
            continue
        prefix, title, _faces, states, comps, limited = cells[:6]
        if prefix.startswith("grids"):
            (path,) = ff.glob(f"{prefix.split()[1]}_brown_*.fold")
        else:
            want = title.replace(" ", "_")
            (path,) = [p for p in ff.glob(f"{prefix}_*.fold") if want in p.name]
        comp = [int(c) for c in comps.split("×")][1:]
        rows.append((path.name, int(states), comp, limited != "no limit"))
    return rows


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
