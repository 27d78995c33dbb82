"""Write a benchmark's tables into its own section of docs/benchmarks.md (atomically)."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

from fold_env.cp.io.atomic import replace_marked_section

DOC = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"
HEADER = """# Benchmarks

Figures are medians of repeated runs on one core, produced by the committed scripts under
`benchmarks/`; each section says the command that regenerates it and the machine it ran on.
Targets come from the issues and are quoted next to the figures, met or not.
"""


def write_section(
    name: str,
    body: str,
    *,
    command: str,
    notes: str = "",
    doc: Path = DOC,
    header: str = HEADER,
) -> None:
    """Section ``name`` of ``doc`` (docs/benchmarks.md unless given; created with
    ``header``): the command, the date and the machine, ``notes``, then ``body``."""
    machine = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    section = (
        f"<!-- begin {name} -->\n## {name}\n\n"
        f"`{command}` — {time.strftime('%Y-%m-%d')}, {machine}\n\n"
        + (notes.strip() + "\n\n" if notes else "")
        + body.strip()
        + f"\n<!-- end {name} -->\n"
    )
    replace_marked_section(doc, name, section, header=header)
