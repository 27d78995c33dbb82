"""``learn2fold check FILE [--json] [--count-layer-orders] [--limit N] [--png OUT]``.

Is the crease pattern flat-foldable with its M/V assignment (U creases are folded with
their sense left to the layer solver; F creases stay flat)? The checks run in order and
the first one that fails gives the verdict's ``reason``:

* ``not_a_sheet``: the file is a graph without faces, not a sheet of paper (exit 2);
* ``odd_degree``, ``kawasaki``, ``maekawa``, ``big_little_big``: a vertex cannot fold
  flat on its own (``big_little_big`` covers the generalized rule and the exact crimp
  test);
* ``closure``: folding every M/V/U crease from face 0 does not close up (the vertex
  whose placements disagree most is reported);
* ``no_layer_order``: no stacking of the overlapping faces avoids self-intersection
  (Flat-Folder's taco-taco / taco-tortilla / tortilla-tortilla / transitivity
  constraints); the faces and edges of the contradiction are reported.

``--count-layer-orders`` counts the valid layer orders (each independent component up to
``--limit``; the total is their product, flagged ``layer_orders_limited`` when a
component hit the limit). Face 0 is the root face; "above" is the side its front faces.
Exit status: 0 flat-foldable, 1 not flat-foldable, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from fold_env.cp import CreasePattern, load, local_checks
from fold_env.cp.checks import DEFAULT_KAWASAKI_TOL_DEG

#: Largest closure error (relative to the sheet's size) accepted as a consistent fold.
DEFAULT_CLOSURE_TOL = 1e-6


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="is a crease pattern flat-foldable? (local checks + layer orders)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", help="a .fold, .cp, .opx or .svg file")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument(
        "--count-layer-orders",
        action="store_true",
        help="count the valid layer orders (default: find one)",
    )
    p.add_argument(
        "--limit",
        type=int,
        default=10_000,
        help="stop counting a component at this many orders (default: %(default)s)",
    )
    p.add_argument(
        "--png",
        metavar="OUT",
        default=None,
        help="draw the CP with the violating vertices and edges highlighted",
    )
    p.add_argument("--frame", type=int, default=None, help="FOLD frame to read (default: the CP)")
    p.add_argument(
        "--kawasaki-tol",
        type=float,
        default=DEFAULT_KAWASAKI_TOL_DEG,
        help="Kawasaki tolerance in degrees (default: %(default).2e)",
    )
    p.set_defaults(run=run)


def _creases_at(cp: CreasePattern, v: int) -> list[int]:
    return [int(e) for e in cp.vertices_edges[v] if cp.edges_assignment[e] in ("M", "V", "U")]


def check_pattern(
    cp: CreasePattern,
    *,
    count_layer_orders: bool = False,
    limit: int = 10_000,
    kawasaki_tol_deg: float = DEFAULT_KAWASAKI_TOL_DEG,
    closure_tol: float = DEFAULT_CLOSURE_TOL,
) -> dict[str, Any]:
    """The ``check`` report of a crease pattern as a JSON-ready dict."""
    from fold_env.sim.flat import flat_geometry
    from fold_env.sim.layers import FOLDED, LayerSolver, build_layer_problem

    timings: dict[str, float] = {}
    report: dict[str, Any] = {
        "flat_foldable": False,
        "reason": "ok",
        "violations": [],
        "layer_orders": None,
        "layer_orders_limited": False,
        "components": None,
        "layer_problem": None,
        "timings_ms": timings,
    }
    violations: list[dict[str, Any]] = report["violations"]
    if not cp.is_sheet:
        report["reason"] = "not_a_sheet"
        violations.append({"check": "not_a_sheet", "message": "the pattern has no faces"})
        return report

    # -- local checks
    t = time.perf_counter()
    lc = local_checks(cp, kawasaki_tol_deg=kawasaki_tol_deg)
    timings["local_checks"] = 1e3 * (time.perf_counter() - t)
    assign = cp.edges_assignment
    for v in lc.odd_degree.tolist():
        violations.append(
            {
                "check": "odd_degree",
                "vertex": v,
                "degree": int(lc.degree[v]),
                "edges": _creases_at(cp, v),
            }
        )
    for v in lc.kawasaki_failures.tolist():
        violations.append(
            {
                "check": "kawasaki",
                "vertex": v,
                "error_deg": float(lc.kawasaki_error_deg[v]),
                "edges": _creases_at(cp, v),
            }
        )
    for v in lc.maekawa_failures.tolist():
        es = _creases_at(cp, v)
        violations.append(
            {
                "check": "maekawa",
                "vertex": v,
                "mountains": int(sum(assign[e] == "M" for e in es)),
                "valleys": int(sum(assign[e] == "V" for e in es)),
                "edges": es,
            }
        )
    earlier = (
        set(lc.odd_degree.tolist())
        | set(lc.kawasaki_failures.tolist())
        | set(lc.maekawa_failures.tolist())
    )
    blb = set(lc.big_little_big_failures.tolist())
    for v in sorted(blb | (set(lc.single_vertex_failures.tolist()) - earlier)):
        violations.append(
            {
                "check": "big_little_big",
                "vertex": v,
                "test": "generalized rule" if v in blb else "crimp reduction",
                "edges": _creases_at(cp, v),
            }
        )
    if violations:
        report["reason"] = violations[0]["check"]
        return report

    # -- global: fold from face 0, then stack
    t = time.perf_counter()
    folded = np.isin(assign, FOLDED)
    geometry = flat_geometry(cp, folded, root_face=0)
    timings["fold"] = 1e3 * (time.perf_counter() - t)
    if geometry.closure_error > closure_tol:
        report["reason"] = "closure"
        violations.append(
            {
                "check": "closure",
                "vertex": int(geometry.worst_vertex),
                "error": float(geometry.closure_error),
            }
        )
        return report
    t = time.perf_counter()
    try:
        problem = build_layer_problem(cp, geometry, assign)
    except ValueError as exc:  # the fold closes within tolerance but is inconsistent
        report["reason"] = "closure"
        violations.append({"check": "closure", "message": str(exc)})
        return report
    timings["layer_setup"] = 1e3 * (time.perf_counter() - t)
    report["layer_problem"] = problem.counts()
    t = time.perf_counter()
    result = LayerSolver(problem).solve(count_limit=limit if count_layer_orders else 1)
    timings["layer_solve"] = 1e3 * (time.perf_counter() - t)
    if not result.satisfiable:
        report["reason"] = "no_layer_order"
        report["layer_orders"] = 0
        violations.append(
            {
                "check": "layer_order",
                "detail": result.reason,
                "faces": result.faces,
                "edges": result.edges,
                "constraint": None if result.conflict is None else result.conflict.__dict__,
            }
        )
        return report
    report["flat_foldable"] = True
    if count_layer_orders:
        report["layer_orders"] = int(result.count)
        report["layer_orders_limited"] = bool(result.limited)
        report["components"] = list(result.components)
    return report


def _highlights(report: dict[str, Any]) -> tuple[list[int], list[int]]:
    vs, es = set(), set()
    for v in report["violations"]:
        if isinstance(v.get("vertex"), int) and v["vertex"] >= 0:
            vs.add(v["vertex"])
        es.update(v.get("edges", []))
    return sorted(vs), sorted(es)


def run(args: argparse.Namespace) -> int:
    t = time.perf_counter()
    cp = load(args.file, frame=args.frame)
    t_parse = 1e3 * (time.perf_counter() - t)
    report = check_pattern(
        cp,
        count_layer_orders=args.count_layer_orders,
        limit=args.limit,
        kawasaki_tol_deg=args.kawasaki_tol,
    )
    report["timings_ms"] = {"parse": t_parse, **report["timings_ms"]}
    report = {"file": str(Path(args.file)), **report}
    if args.png:
        vs, es = _highlights(report)
        title = f"{Path(args.file).name}: " + (
            "flat-foldable" if report["flat_foldable"] else report["reason"]
        )
        from fold_env.render import save_cp_png

        save_cp_png(cp, args.png, highlight_vertices=vs, highlight_edges=es, title=title)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(_text(report))
    if report["reason"] == "not_a_sheet":
        return 2
    return 0 if report["flat_foldable"] else 1


def _text(r: dict[str, Any]) -> str:
    lines = [
        f"{r['file']}: "
        + ("flat-foldable" if r["flat_foldable"] else f"NOT flat-foldable ({r['reason']})")
    ]
    for v in r["violations"][:20]:
        where = ", ".join(
            f"{k} {v[k]}" for k in ("vertex", "faces", "edges") if k in v and v[k] != []
        )
        extra = {
            k: v[k]
            for k in (
                "error_deg",
                "mountains",
                "valleys",
                "degree",
                "detail",
                "test",
                "error",
                "message",
            )
            if k in v
        }
        lines.append(f"  {v['check']}: {where}" + (f"  {extra}" if extra else ""))
    if len(r["violations"]) > 20:
        lines.append(f"  ... {len(r['violations']) - 20} more")
    if r["layer_orders"] is not None:
        lim = " (limited)" if r["layer_orders_limited"] else ""
        lines.append(
            f"  valid layer orders: {r['layer_orders']}{lim}"
            + (f"  components {r['components']}" if r["components"] else "")
        )
    lp = r.get("layer_problem")
    if lp:
        lines.append(
            f"  layer problem: {lp['variables']} variables, {lp['taco_taco']} taco-taco, "
            f"{lp['taco_tortilla']} taco-tortilla, {lp['tortilla_tortilla']} tortilla-tortilla, "
            f"{lp['transitivity']} transitivity ({lp['transitivity_all']} before reduction)"
        )
    tm = r["timings_ms"]
    lines.append("  time ms: " + ", ".join(f"{k} {v:.1f}" for k, v in tm.items()))
    return "\n".join(lines)
