"""``learn2fold info FILE [--json]``: what a crease-pattern file contains.

Counts of vertices, edges by assignment and faces, whether the outline is one simple
polygon, and the local flat-foldability summary (Kawasaki maximum error in degrees,
Maekawa failures, odd-degree vertices). Always exits 0 for a readable file: it is a
report, not a verdict (``learn2fold check`` gives verdicts).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from fold_env.cp import BoundaryError, CreasePattern, load, local_checks
from fold_env.cp.checks import DEFAULT_KAWASAKI_TOL_DEG

from ._args import non_negative_int, one_line_errors, positive_float


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info",
        help="summarize a crease-pattern file",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("file", help="a .fold, .cp, .opx or .svg file")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument(
        "--frame", type=non_negative_int, default=None, help="FOLD frame to read (default: the CP)"
    )
    p.add_argument(
        "--kawasaki-tol",
        type=positive_float,
        default=DEFAULT_KAWASAKI_TOL_DEG,
        metavar="DEG",
        help="Kawasaki tolerance in degrees for the failure list (default: %(default).2e, "
        "1e-5 rad: exact data; learn2fold check judges imprecise files by their precision)",
    )
    p.set_defaults(run=run)


def describe(
    cp: CreasePattern, *, kawasaki_tol_deg: float = DEFAULT_KAWASAKI_TOL_DEG
) -> dict[str, Any]:
    """The info report of a crease pattern as a JSON-ready dict."""
    try:
        loop = cp.boundary_loop
        boundary = {"valid": True, "vertices": len(loop), "error": None}
    except BoundaryError as exc:
        boundary = {"valid": False, "vertices": None, "error": exc.problem}
    checks = local_checks(cp, kawasaki_tol_deg=kawasaki_tol_deg).summary()
    prov = {}
    for key, value in cp.provenance.items():
        prov[key] = value.__dict__ if hasattr(value, "__dict__") else value
    return {
        "title": cp.metadata.get("file_title") or cp.metadata.get("frame_title"),
        "vertices": cp.n_vertices,
        "edges": cp.n_edges,
        "edges_by_assignment": {k: v for k, v in cp.assignment_counts().items() if v},
        "faces": cp.n_faces,
        # Creases with the same face on both sides end inside a face (they cannot fold).
        "dangling_edges": np.flatnonzero(
            (cp.edges_faces[:, 0] == cp.edges_faces[:, 1]) & (cp.edges_faces[:, 0] >= 0)
        ).tolist(),
        "boundary": boundary,
        "local_checks": checks,
        "loading": prov,
    }


def run(args: argparse.Namespace) -> int:
    cp = load(args.file, frame=args.frame)
    report = {"file": str(Path(args.file)), **describe(cp, kawasaki_tol_deg=args.kawasaki_tol)}
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    lc = report["local_checks"]
    by = ", ".join(f"{k} {v}" for k, v in report["edges_by_assignment"].items())
    b = report["boundary"]
    lines = [
        f"{report['file']}" + (f"  ({report['title']})" if report["title"] else ""),
        f"  vertices {report['vertices']}   edges {report['edges']} ({by})   faces {report['faces']}",
        "  boundary: "
        + (f"simple polygon, {b['vertices']} vertices" if b["valid"] else f"INVALID: {b['error']}"),
        f"  dangling creases (ending inside a face): {len(report['dangling_edges'])}",
        f"  Kawasaki: max error {lc['kawasaki_max_error_deg']:.4g} deg over "
        f"{lc['interior_vertices']} interior vertices; {len(lc['kawasaki_failures'])} over "
        f"{lc['kawasaki_tol_deg']:.2g} deg",
        f"  Maekawa failures: {len(lc['maekawa_failures'])}   odd-degree vertices: "
        f"{len(lc['odd_degree_vertices'])}",
        "  locally flat-foldable: " + ("yes" if lc["ok"] else "no"),
    ]
    for key, value in report["loading"].items():
        lines.append(f"  note: {key}: {value}")
    print("\n".join(lines))
    return 0
