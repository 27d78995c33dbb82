"""docs/ops.md shows every op of the action vocabulary: its picture is committed and the
page links it (``python scripts/make_ops_figures.py`` draws them)."""

from __future__ import annotations

from pathlib import Path

import pytest

from fold_env.sim.actions import Op

DOCS = Path(__file__).resolve().parents[2] / "docs"


# ``stop`` ends the episode and changes nothing: it has no picture.
@pytest.mark.parametrize("op", [op.value for op in Op if op is not Op.STOP])
def test_every_op_has_its_picture_in_ops_md(op: str) -> None:
    assert (DOCS / "img" / "ops" / f"{op}.png").stat().st_size > 1000
    assert f"](img/ops/{op}.png)" in (DOCS / "ops.md").read_text(encoding="utf-8")
