"""``learn2fold check FILE... [--json] [--count-layer-orders] [--limit N] [--png OUT]``.

Is each crease pattern flat-foldable with its M/V assignment (U creases are folded with
their sense left to the layer solver; F creases stay flat)? A thin shell over
``fold_env.check`` (:mod:`fold_env.sim.check`): the checks run in order and the first
one that fails gives the verdict's ``reason``:

* ``not_a_sheet``: the file is a graph without faces (or several separate sheets), not
  a sheet of paper (exit 2);
* ``odd_degree``, ``kawasaki``, ``maekawa``, ``big_little_big``: a vertex cannot fold
  flat on its own (``big_little_big`` covers the generalized rule and the exact crimp
  test);
* ``closure``: folding every M/V/U crease from face 0 does not close up within the file's
  precision (the vertex whose placements disagree most is reported);
* ``no_layer_order``: no stacking of the overlapping faces avoids self-intersection
  (Flat-Folder's taco-taco / taco-tortilla / tortilla-tortilla / transitivity
  constraints); the faces and edges of the contradiction are reported.

Precision: files drawn by hand are imprecise. The file's precision ε is Flat-Folder's
merge distance (the shortest edge over 2^k, k where the pattern's feature counts
settle). A vertex whose Kawasaki error is within what ε allows there (ε / (2 ℓ) radians,
ℓ its longest crease) is reported as a warning and the fold decides; above it the
verdict is ``kawasaki``. The fold must close within ε, and the layer orders are found
with Flat-Folder's merge radius of the folded state. ``--kawasaki-tol DEG`` replaces
the per-vertex tolerance with one value. Exact files pass the exact rules.

``--count-layer-orders`` counts the valid layer orders (each independent component up to
``--limit``; the total is their product, flagged ``layer_orders_limited`` when a
component hit the limit). Face 0 is the root face; "above" is the side its front faces.
Several files are checked one after another; ``--json`` prints one JSON object per line
(per file). Exit status: 0 every file flat-foldable, 1 some file is not, 2 bad input
(the worst over the files).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from ._args import non_negative_int, one_line_errors, positive_float, positive_int

EXIT_OK, EXIT_NEGATIVE, EXIT_BAD_INPUT = 0, 1, 2


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="is a crease pattern flat-foldable? (local checks + layer orders)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    one_line_errors(p)
    p.add_argument("files", nargs="+", metavar="FILE", help="a .fold, .cp, .opx or .svg file")
    p.add_argument("--json", action="store_true", help="print JSON (one object per file)")
    p.add_argument(
        "--count-layer-orders",
        action="store_true",
        help="count the valid layer orders (default: find one)",
    )
    p.add_argument(
        "--limit",
        type=positive_int,
        default=10_000,
        help="stop counting a component at this many orders (default: %(default)s)",
    )
    p.add_argument(
        "--png",
        metavar="OUT",
        default=None,
        help="draw the CP with the violating vertices and edges highlighted (a folder "
        "when checking several files: one FILE-stem.png each)",
    )
    p.add_argument(
        "--frame", type=non_negative_int, default=None, help="FOLD frame to read (default: the CP)"
    )
    p.add_argument(
        "--kawasaki-tol",
        type=positive_float,
        default=None,
        metavar="DEG",
        help="one Kawasaki tolerance in degrees for every vertex (default: the one the "
        "file's precision allows at each vertex)",
    )
    p.set_defaults(run=run)


def check_pattern(cp: Any, **kwargs: Any) -> dict[str, Any]:
    """The report of :func:`fold_env.sim.check.check` as a JSON-ready dict (kept for
    callers of the command's former function)."""
    from fold_env.sim.check import check

    return check(cp, **kwargs).to_dict()


def _highlights(report: dict[str, Any]) -> tuple[list[int], list[int]]:
    vs, es = set(), set()
    for v in report["violations"]:
        if isinstance(v.get("vertex"), int) and v["vertex"] >= 0:
            vs.add(v["vertex"])
        es.update(v.get("edges", []))
    return sorted(vs), sorted(es)


def _png_paths(args: argparse.Namespace) -> list[str | None] | None:
    """Where each file's picture goes; None (after an error line) when --png cannot hold
    them all."""
    if args.png is None:
        return [None] * len(args.files)
    if len(args.files) == 1 and not Path(args.png).is_dir():
        return [args.png]
    out = Path(args.png)
    if out.suffix.lower() == ".png" or (out.exists() and not out.is_dir()):
        print(
            f"learn2fold check: error: --png {args.png}: several files need a folder "
            "(one FILE-stem.png each)",
            file=sys.stderr,
        )
        return None
    return [str(out / f"{Path(f).stem}.png") for f in args.files]


def run(args: argparse.Namespace) -> int:
    from fold_env.cp.errors import CreasePatternError

    pngs = _png_paths(args)
    if pngs is None:
        return EXIT_BAD_INPUT
    worst = EXIT_OK
    for file, png in zip(args.files, pngs, strict=True):
        try:
            code = _check_file(args, file, png)
        except CreasePatternError as exc:
            code = _bad_input(args, file, str(exc))
        except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
            code = _bad_input(args, file, f"{exc.strerror}: {exc.filename}")
        worst = max(worst, code)
    return worst


def _bad_input(args: argparse.Namespace, file: str, message: str) -> int:
    print(f"learn2fold check: error: {message}", file=sys.stderr)
    if args.json:
        print(json.dumps({"file": file, "error": message}), flush=True)
    return EXIT_BAD_INPUT


def _check_file(args: argparse.Namespace, file: str, png: str | None) -> int:
    from fold_env.cp import load
    from fold_env.sim.check import check

    t = time.perf_counter()
    cp = load(file, frame=args.frame)
    t_parse = 1e3 * (time.perf_counter() - t)
    result = check(
        cp,
        count_layer_orders=args.count_layer_orders,
        limit=args.limit,
        kawasaki_tol_deg=args.kawasaki_tol,
    )
    report = {"file": str(Path(file)), **result.to_dict()}
    report["timings_ms"] = {"parse": t_parse, **report["timings_ms"]}
    if png is not None:
        vs, es = _highlights(report)
        title = f"{Path(file).name}: " + (
            "flat-foldable" if report["flat_foldable"] else report["reason"]
        )
        from fold_env.render import save_cp_png

        if Path(png).parent != Path(""):
            Path(png).parent.mkdir(parents=True, exist_ok=True)
        save_cp_png(cp, png, highlight_vertices=vs, highlight_edges=es, title=title)
    if args.json:
        print(json.dumps(report), flush=True)
    else:
        print(_text(report), flush=True)
    if report["reason"] == "not_a_sheet":
        return EXIT_BAD_INPUT
    return EXIT_OK if report["flat_foldable"] else EXIT_NEGATIVE


_DETAIL_KEYS = (
    "error_deg",
    "tol_deg",
    "mountains",
    "valleys",
    "degree",
    "detail",
    "test",
    "error",
    "eps",
    "message",
)


def _text(r: dict[str, Any]) -> str:
    lines = [
        f"{r['file']}: "
        + ("flat-foldable" if r["flat_foldable"] else f"NOT flat-foldable ({r['reason']})")
    ]
    for v in r["violations"][:20]:
        where = ", ".join(
            f"{k} {v[k]}" for k in ("vertex", "faces", "edges") if k in v and v[k] != []
        )
        extra = {k: v[k] for k in _DETAIL_KEYS if k in v}
        lines.append(f"  {v['check']}: {where}" + (f"  {extra}" if extra else ""))
    if len(r["violations"]) > 20:
        lines.append(f"  ... {len(r['violations']) - 20} more")
    kw = [w for w in r["warnings"] if w["check"] == "kawasaki"]
    if kw:
        worst = max(kw, key=lambda w: w["error_deg"])
        lines.append(
            f"  warning: Kawasaki error up to {worst['error_deg']:.3g}° (vertex "
            f"{worst['vertex']}) at {len(kw)} vertices, within what the file's precision "
            f"allows there (vertex {worst['vertex']}: {worst['tol_deg']:.3g}°); the fold decides"
        )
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
    p = r.get("precision")
    if p:
        text = (
            f"  precision: eps {p['eps']:.3g} (shortest edge {p['shortest_edge']:.3g} / "
            f"2^{p['eps_exponent']})"
        )
        if p["closure_error"] is not None:
            text += f", closure error {p['closure_error']:.3g}"
        if p["merge_eps"] is not None:
            how = (
                f"shortest folded edge / 2^{p['merge_exponent']}"
                if p["merge_exponent"] is not None
                else "exact default: the folded counts did not settle"
            )
            text += f", merge radius {p['merge_eps']:.3g} ({how})"
        lines.append(text + (", exact" if p["exact"] else ""))
    tm = r["timings_ms"]
    lines.append("  time ms: " + ", ".join(f"{k} {v:.1f}" for k, v in tm.items()))
    return "\n".join(lines)
