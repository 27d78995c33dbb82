"""Generated pages: one command rewrites its own marked section and leaves the rest."""

from __future__ import annotations

from pathlib import Path

from fold_env.cp.io.atomic import replace_marked_section


def _sec(name: str, body: str) -> str:
    return f"<!-- begin {name} -->\n{body}\n<!-- end {name} -->\n"


def test_sections_are_replaced_in_place_and_appended_when_new(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    replace_marked_section(page, "A", _sec("A", "one"), header="# Page\n\nhand-written\n")
    replace_marked_section(page, "B", _sec("B", "two"))
    replace_marked_section(page, "A", _sec("A", "three"))
    text = page.read_text()
    assert text.startswith("# Page\n\nhand-written\n")
    assert "three" in text and "one" not in text and text.count("<!-- begin A -->") == 1
    assert text.index("<!-- begin A -->") < text.index("<!-- begin B -->")  # A stays first
