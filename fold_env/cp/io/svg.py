"""SVG crease patterns: import (line soup -> crease pattern) and export.

Import
------
Geometry comes from ``<line>``, ``<polyline>``, ``<polygon>``, ``<rect>`` and ``<path>``
(commands ``M m L l H h V v Z z``; a curve command ``C S Q T A`` (either case) is a
:class:`~fold_env.cp.errors.FormatError` naming the element and its line, as is a rect
with rounded corners). ``<svg>``, ``<g>``, ``<a>`` and ``<switch>`` are containers; their
``transform`` attributes (``matrix``, ``translate``, ``scale``, ``rotate`` with optional
centre, ``skewX``, ``skewY``) compose down the tree, and a nested ``<svg>`` also maps its
``x``/``y``/``viewBox`` (``preserveAspectRatio`` ``none`` or the default ``xMidYMid
meet``). Nothing inside ``defs``, ``clipPath``, ``mask``, ``symbol``, ``marker``,
``pattern``, ``metadata``, ``foreignObject``, ``title``/``desc`` or ``style`` is drawn,
and neither are elements outside the SVG namespace (Inkscape's ``sodipodi:*``),
``display:none`` subtrees, hidden elements, ``<circle>``/``<ellipse>``/``<text>``/
``<image>``/``<use>``.

Style: ``stroke``, ``stroke-opacity``, ``color`` and ``visibility`` are inherited from
ancestors; ``opacity`` multiplies down the tree. Each element's own value comes from,
in increasing priority, its presentation attribute, simple ``<style>`` sheet rules
(selectors ``*``, ``tag``, ``.class``, ``tag.class``, ``#id``, by specificity then order;
other selectors are ignored) and its ``style`` attribute. An element without a stroke
(``none``, or none inherited) is not a line and is skipped.

Colours (``#rgb``, ``#rgba``, ``#rrggbb``, ``#rrggbbaa``, ``rgb()``/``rgba()`` with
numbers or percentages, CSS named colours, ``currentColor``; an unknown name or a paint
server without fallback counts as an unclassifiable colour -> ``U``) map to assignments
by the ``convention`` argument:

* ``"auto"`` (default) -- tolerant, by HSV: value <= 0.2 (near black) -> ``B``;
  greys (chroma <= 0.12): value <= 0.3 -> ``B``, value >= 0.95 (white) -> ``U``, else
  ``F``; washed-out colours (saturation < 0.5) -> ``U``; otherwise by hue: red
  (330-20 deg, e.g. crimson) -> ``M``, blue (195-260 deg, e.g. royalblue) -> ``V``, yellow
  (45-70 deg, Origami Simulator's facet colour; also gold) -> ``F``, green (75-165 deg)
  -> ``U``, magenta (Origami Simulator's undriven hinge) and all other hues -> ``U``.
  Green is ``U`` because Flat-Folder's examples draw unassigned creases green; cuts
  are rare in our data.
* ``"origami-simulator"`` -- as ``"auto"`` but green -> ``C`` (cut).
* ``"flat-folder"`` -- exact colours only: red ``#ff0000`` -> ``M``, blue ``#0000ff`` ->
  ``V``, gray ``#808080`` -> ``F``, black ``#000000`` -> ``B``, anything else -> ``U``.

Fold angles (Origami Simulator's rule): ``180 * stroke-opacity * opacity`` degrees,
negative for ``M``, positive for ``V`` (opacity 1 or absent -> +-180); ``B``, ``F``,
``U`` and ``C`` edges get 0.

Coordinates: the user units of the root ``<svg>`` (its ``width``/``height``/``viewBox``
are ignored, no scaling). SVG is y-down; the pattern is flipped about its bounding box,
``y' = (ymin + ymax) - y``, so it occupies the same box in y-up FOLD coordinates.

Metadata: ``file_spec``, ``frame_classes`` and ``l2f:source_format`` ``"svg"``, plus
``frame_title`` from a ``<title>`` child of the root.

Safety: documents with an ``<!ENTITY`` declaration or a DOCTYPE internal subset are
refused (a plain ``<!DOCTYPE svg PUBLIC ...>`` is fine); the byte size, the number of
elements and the number of segments are limited (``limits.max_bytes``,
``limits.max_edges``).

Export
------
:func:`svg_from_cp` writes one ``<line>`` per edge with the y axis flipped back, scaled
so the larger side of the pattern is ``size`` user units (aspect kept) inside a small
margin. Colours: ``B`` #000000, ``M`` #ff0000, ``V`` #0000ff, ``F`` #808080, ``U``
#ff00ff, ``C`` #00ff00, ``J`` #ffff00, each line also carrying ``class`` (``boundary``,
``mountain``, ...) and ``data-assignment``. A mountain/valley whose fold angle is not
+-180 gets ``stroke-opacity = |angle| / 180``. Importing an export gives back the
pattern up to that similarity (scale and translation) for ``B``/``M``/``V``/``F``/``U``;
``C`` comes back as ``U`` (``C`` with ``convention="origami-simulator"``) and ``J`` as
``F``; fold angles of non-M/V edges are not kept.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Iterator
from typing import Any
from xml.parsers import expat

import numpy as np

from ..errors import CreasePatternError, FormatError, SizeLimitError
from ..limits import DEFAULT_LIMITS, Limits
from ..pattern import CreasePattern
from .atomic import atomic_write_text
from .oripa import decode_xml, read_file_bytes, refuse_xml_declarations
from .soup import cp_from_segments

__all__ = ["CONVENTIONS", "EXPORT_COLORS", "parse_svg_text", "read_svg", "svg_from_cp", "write_svg"]

CONVENTIONS = ("auto", "origami-simulator", "flat-folder")
SVG_NS = "http://www.w3.org/2000/svg"

#: Stroke colour and class name written for each assignment.
EXPORT_COLORS = {
    "B": ("#000000", "boundary"),
    "M": ("#ff0000", "mountain"),
    "V": ("#0000ff", "valley"),
    "F": ("#808080", "flat"),
    "U": ("#ff00ff", "unassigned"),
    "C": ("#00ff00", "cut"),
    "J": ("#ffff00", "join"),
}

_NAMED_COLORS: dict[str, tuple[int, int, int]] = {
    "black": (0, 0, 0),
    "white": (255, 255, 255),
    "red": (255, 0, 0),
    "darkred": (139, 0, 0),
    "crimson": (220, 20, 60),
    "firebrick": (178, 34, 34),
    "maroon": (128, 0, 0),
    "tomato": (255, 99, 71),
    "orangered": (255, 69, 0),
    "blue": (0, 0, 255),
    "navy": (0, 0, 128),
    "darkblue": (0, 0, 139),
    "mediumblue": (0, 0, 205),
    "royalblue": (65, 105, 225),
    "dodgerblue": (30, 144, 255),
    "steelblue": (70, 130, 180),
    "cornflowerblue": (100, 149, 237),
    "deepskyblue": (0, 191, 255),
    "skyblue": (135, 206, 235),
    "lightblue": (173, 216, 230),
    "green": (0, 128, 0),
    "lime": (0, 255, 0),
    "limegreen": (50, 205, 50),
    "darkgreen": (0, 100, 0),
    "forestgreen": (34, 139, 34),
    "yellow": (255, 255, 0),
    "gold": (255, 215, 0),
    "orange": (255, 165, 0),
    "magenta": (255, 0, 255),
    "fuchsia": (255, 0, 255),
    "orchid": (218, 112, 214),
    "purple": (128, 0, 128),
    "violet": (238, 130, 238),
    "cyan": (0, 255, 255),
    "aqua": (0, 255, 255),
    "teal": (0, 128, 128),
    "pink": (255, 192, 203),
    "brown": (165, 42, 42),
    "gray": (128, 128, 128),
    "grey": (128, 128, 128),
    "darkgray": (169, 169, 169),
    "darkgrey": (169, 169, 169),
    "lightgray": (211, 211, 211),
    "lightgrey": (211, 211, 211),
    "silver": (192, 192, 192),
    "dimgray": (105, 105, 105),
    "dimgrey": (105, 105, 105),
    "gainsboro": (220, 220, 220),
    "slategray": (112, 128, 144),
    "slategrey": (112, 128, 144),
}
#: A stroked element whose colour cannot be read (unknown name, gradient).
_UNKNOWN = (-1.0, -1.0, -1.0)

_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_NUM_RE = re.compile(_NUM)
_LENGTH_RE = re.compile(rf"\s*({_NUM})\s*([a-zA-Z%]*)\s*\Z")
_UNITS = {
    "": 1.0,
    "px": 1.0,
    "in": 96.0,
    "cm": 96.0 / 2.54,
    "mm": 96.0 / 25.4,
    "q": 96.0 / 101.6,
    "pt": 96.0 / 72.0,
    "pc": 16.0,
}
_PATH_TOKEN = re.compile(rf"\s*(?:([MmLlHhVvZzCcSsQqTtAa])|({_NUM}))\s*,?")
_TRANSFORM_RE = re.compile(r"\s*,?\s*([A-Za-z]+)\s*\(([^)]*)\)")
_PATH_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "Z": 0}
_CURVES = set("CSQTA")

_SKIP = {
    "defs",
    "clipPath",
    "mask",
    "symbol",
    "metadata",
    "marker",
    "pattern",
    "foreignObject",
    "title",
    "desc",
    "style",
    "script",
    "linearGradient",
    "radialGradient",
    "filter",
}
_CONTAINERS = {"svg", "g", "a", "switch"}
_SHAPES = {"line", "polyline", "polygon", "rect", "path"}
_INHERITED = ("stroke", "stroke-opacity", "color", "visibility")
_STYLED = ("stroke", "stroke-opacity", "opacity", "color", "display", "visibility")

Affine = tuple[float, float, float, float, float, float]
_IDENTITY: Affine = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)


class _Node:
    __slots__ = ("attrs", "children", "index", "line", "ns", "tag", "text")

    def __init__(self, ns: str, tag: str, attrs: dict[str, str], line: int, index: int) -> None:
        self.ns = ns
        self.tag = tag
        self.attrs = attrs
        self.line = line
        self.index = index
        self.children: list[_Node] = []
        self.text: list[str] = []

    def describe(self) -> str:
        ident = self.attrs.get("id")
        return f"<{self.tag}>" + (f" id={ident!r}" if ident else "") + f" (element {self.index})"


# ---------------------------------------------------------------------- XML
def _parse_tree(text: str, source: str | None, limits: Limits) -> _Node:
    parser = expat.ParserCreate(namespace_separator=" ")
    stack: list[_Node] = []
    root: list[_Node] = []
    count = [0]

    def start(name: str, attrs: dict[str, str]) -> None:
        ns, _, local = name.rpartition(" ")
        plain = {k: v for k, v in attrs.items() if " " not in k}
        count[0] += 1
        if count[0] > limits.max_edges:
            raise SizeLimitError(
                f"more than {limits.max_edges} XML elements",
                source=source,
                line=parser.CurrentLineNumber,
            )
        node = _Node(ns, local, plain, parser.CurrentLineNumber, count[0] - 1)
        if stack:
            stack[-1].children.append(node)
        else:
            root.append(node)
        stack.append(node)

    def end(name: str) -> None:
        stack.pop()

    def chars(data: str) -> None:
        if stack and stack[-1].tag in ("title", "style"):
            stack[-1].text.append(data)

    def doctype(name: str, sysid: Any, pubid: Any, has_internal_subset: int) -> None:
        if has_internal_subset:
            raise FormatError(
                "XML DOCTYPE declarations with an internal subset are not allowed",
                source=source,
                line=parser.CurrentLineNumber,
            )

    def entity(*args: Any) -> None:
        raise FormatError(
            "XML entity declarations are not allowed", source=source, line=parser.CurrentLineNumber
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        raise FormatError(
            f"not valid XML ({expat.ErrorString(exc.code)})", source=source, line=exc.lineno
        ) from None
    if not root:
        raise FormatError("the document has no root element", source=source)
    node = root[0]
    if node.tag != "svg" or node.ns not in ("", SVG_NS):
        raise FormatError(
            f"the root element is <{node.tag}>, not <svg>", source=source, line=node.line
        )
    return node


# ---------------------------------------------------------------------- numbers & styles
def _number(value: str, what: str, node: _Node) -> float:
    value = value.strip()
    m = _NUM_RE.fullmatch(value)
    if m is None:
        raise FormatError(f"{node.describe()}: {what} {value!r} is not a number", line=node.line)
    return float(value)


def _length(node: _Node, name: str, default: float = 0.0) -> float:
    raw = node.attrs.get(name)
    if raw is None or not raw.strip():
        return default
    m = _LENGTH_RE.match(raw)
    if m is None:
        raise FormatError(f"{node.describe()}: {name}={raw!r} is not a length", line=node.line)
    unit = m.group(2).lower()
    if unit not in _UNITS:
        raise FormatError(
            f"{node.describe()}: {name}={raw!r}: unit {m.group(2)!r} is not "
            "supported (use absolute units)",
            line=node.line,
        )
    return float(m.group(1)) * _UNITS[unit]


def _numbers(raw: str, what: str, node: _Node) -> list[float]:
    vals = []
    pos = 0
    for m in re.finditer(rf"\s*({_NUM})\s*,?", raw):
        if m.start() != pos:
            break
        vals.append(float(m.group(1)))
        pos = m.end()
    if raw[pos:].strip():
        raise FormatError(
            f"{node.describe()}: cannot read {what} at {raw[pos : pos + 20]!r}", line=node.line
        )
    return vals


def _declarations(text: str) -> dict[str, str]:
    out = {}
    for decl in text.split(";"):
        name, sep, value = decl.partition(":")
        if not sep:
            continue
        value = value.replace("!important", "").strip()
        out[name.strip().lower()] = value
    return out


def _stylesheet(root: _Node) -> list[tuple[int, int, str, str, dict[str, str]]]:
    """Simple rules ``(specificity, order, tag, selector kind/value, declarations)``."""
    rules = []
    order = 0
    todo = [root]
    while todo:
        node = todo.pop()
        if node.tag == "style":
            css = re.sub(r"/\*.*?\*/", "", "".join(node.text), flags=re.S)
            for m in re.finditer(r"([^{}]+)\{([^{}]*)\}", css):
                decls = _declarations(m.group(2))
                for sel in m.group(1).split(","):
                    sel = sel.strip()
                    sm = re.fullmatch(r"([A-Za-z][\w-]*|\*)?(?:([.#])([\w-]+))?", sel)
                    if not sel or sm is None:
                        continue
                    tag, kind, name = sm.group(1) or "*", sm.group(2) or "", sm.group(3) or ""
                    spec = (1 if tag != "*" else 0) + {"": 0, ".": 10, "#": 100}[kind]
                    rules.append((spec, order, tag, kind + name, decls))
                    order += 1
        todo.extend(node.children)
    rules.sort(key=lambda r: (r[0], r[1]))
    return rules


def _own_style(
    node: _Node, rules: list[tuple[int, int, str, str, dict[str, str]]]
) -> dict[str, str]:
    props = {k: node.attrs[k].strip() for k in _STYLED if k in node.attrs}
    if rules:
        classes = set(node.attrs.get("class", "").split())
        ident = node.attrs.get("id")
        for _spec, _order, tag, sel, decls in rules:
            if tag not in ("*", node.tag):
                continue
            if sel and not (
                (sel[0] == "." and sel[1:] in classes) or (sel[0] == "#" and sel[1:] == ident)
            ):
                continue
            props.update({k: v for k, v in decls.items() if k in _STYLED})
    if "style" in node.attrs:
        props.update({k: v for k, v in _declarations(node.attrs["style"]).items() if k in _STYLED})
    return props


def _opacity(value: str, node: _Node) -> float:
    v = value.strip()
    pct = v.endswith("%")
    num = _number(v[:-1] if pct else v, "opacity", node)
    return min(max(num / 100.0 if pct else num, 0.0), 1.0)


def _channel(tok: str) -> float | None:
    tok = tok.strip()
    try:
        if tok.endswith("%"):
            return min(max(float(tok[:-1]) * 2.55, 0.0), 255.0)
        return min(max(float(tok), 0.0), 255.0)
    except ValueError:
        return None


def parse_color(
    value: str, current: str | None = None
) -> tuple[tuple[float, float, float], float] | None:
    """``((r, g, b) in 0..255, alpha)`` of a CSS paint, or ``None`` for no paint.

    An unreadable colour gives ``((-1, -1, -1), 1)``.
    """
    v = value.strip().lower()
    if v in ("none", "transparent", ""):
        return None
    if v == "currentcolor":
        # ``color`` defaults to black; a ``color`` that is itself currentColor is unreadable.
        if current is None:
            return (0.0, 0.0, 0.0), 1.0
        if current.strip().lower() == "currentcolor":
            return _UNKNOWN, 1.0
        return parse_color(current)
    if v.startswith("url("):
        rest = v[v.find(")") + 1 :].strip()
        return parse_color(rest, current) if rest else (_UNKNOWN, 1.0)
    if v.startswith("#"):
        h = v[1:]
        if re.fullmatch(r"[0-9a-f]+", h) and len(h) in (3, 4, 6, 8):
            if len(h) in (3, 4):
                h = "".join(c * 2 for c in h)
            rgb = (float(int(h[0:2], 16)), float(int(h[2:4], 16)), float(int(h[4:6], 16)))
            alpha = int(h[6:8], 16) / 255.0 if len(h) == 8 else 1.0
            return rgb, alpha
        return _UNKNOWN, 1.0
    m = re.fullmatch(r"rgba?\(([^)]*)\)", v)
    if m:
        parts = [p for p in re.split(r"[\s,/]+", m.group(1).strip()) if p]
        chans = [_channel(p) for p in parts[:3]]
        if len(parts) in (3, 4) and all(c is not None for c in chans):
            alpha = 1.0
            if len(parts) == 4:
                a = parts[3]
                try:
                    alpha = float(a[:-1]) / 100.0 if a.endswith("%") else float(a)
                except ValueError:
                    return _UNKNOWN, 1.0
            return (chans[0], chans[1], chans[2]), min(max(alpha, 0.0), 1.0)  # type: ignore[return-value]
        return _UNKNOWN, 1.0
    if v in _NAMED_COLORS:
        r, g, b = _NAMED_COLORS[v]
        return (float(r), float(g), float(b)), 1.0
    return _UNKNOWN, 1.0


def classify_color(rgb: tuple[float, float, float], convention: str = "auto") -> str:
    """The assignment of a stroke colour (see the module docstring for the rules)."""
    if rgb == _UNKNOWN:
        return "U"
    r, g, b = (round(c) for c in rgb)
    if convention == "flat-folder":
        return {(255, 0, 0): "M", (0, 0, 255): "V", (128, 128, 128): "F", (0, 0, 0): "B"}.get(
            (r, g, b), "U"
        )
    rf, gf, bf = (c / 255.0 for c in rgb)
    mx, mn = max(rf, gf, bf), min(rf, gf, bf)
    chroma = mx - mn
    if mx <= 0.2:
        return "B"
    if chroma <= 0.12:
        return "B" if mx <= 0.3 else "U" if mx >= 0.95 else "F"
    if chroma / mx < 0.5:
        return "U"
    if mx == rf:
        hue = 60.0 * (((gf - bf) / chroma) % 6.0)
    elif mx == gf:
        hue = 60.0 * ((bf - rf) / chroma + 2.0)
    else:
        hue = 60.0 * ((rf - gf) / chroma + 4.0)
    if hue >= 330.0 or hue < 20.0:
        return "M"
    if 195.0 <= hue < 260.0:
        return "V"
    if 45.0 <= hue < 70.0:
        return "F"
    if 75.0 <= hue < 165.0:
        return "C" if convention == "origami-simulator" else "U"
    return "U"


# ---------------------------------------------------------------------- transforms
def _compose(m: Affine, n: Affine) -> Affine:
    """``m`` after ``n`` (apply ``n`` first)."""
    a, b, c, d, e, f = m
    a2, b2, c2, d2, e2, f2 = n
    return (
        a * a2 + c * b2,
        b * a2 + d * b2,
        a * c2 + c * d2,
        b * c2 + d * d2,
        a * e2 + c * f2 + e,
        b * e2 + d * f2 + f,
    )


def _parse_transform(raw: str, node: _Node) -> Affine:
    out = _IDENTITY
    pos = 0
    for m in _TRANSFORM_RE.finditer(raw):
        if raw[pos : m.start()].strip(" \t\r\n,"):
            break
        pos = m.end()
        name = m.group(1)
        args = _numbers(m.group(2), f"transform {name}()", node)
        n = len(args)
        t: Affine | None = None
        if name == "matrix" and n == 6:
            t = (args[0], args[1], args[2], args[3], args[4], args[5])
        elif name == "translate" and n in (1, 2):
            t = (1.0, 0.0, 0.0, 1.0, args[0], args[1] if n == 2 else 0.0)
        elif name == "scale" and n in (1, 2):
            t = (args[0], 0.0, 0.0, args[1] if n == 2 else args[0], 0.0, 0.0)
        elif name == "rotate" and n in (1, 3):
            ang = math.radians(args[0])
            co, si = math.cos(ang), math.sin(ang)
            t = (co, si, -si, co, 0.0, 0.0)
            if n == 3:
                cx, cy = args[1], args[2]
                t = _compose(
                    _compose((1.0, 0.0, 0.0, 1.0, cx, cy), t), (1.0, 0.0, 0.0, 1.0, -cx, -cy)
                )
        elif name == "skewX" and n == 1:
            t = (1.0, 0.0, math.tan(math.radians(args[0])), 1.0, 0.0, 0.0)
        elif name == "skewY" and n == 1:
            t = (1.0, math.tan(math.radians(args[0])), 0.0, 1.0, 0.0, 0.0)
        if t is None:
            raise FormatError(
                f"{node.describe()}: bad transform {m.group(0).strip()!r}", line=node.line
            )
        out = _compose(out, t)
    if raw[pos:].strip(" \t\r\n,"):
        raise FormatError(f"{node.describe()}: cannot read transform {raw!r}", line=node.line)
    if not all(math.isfinite(x) for x in out):
        raise FormatError(f"{node.describe()}: transform {raw!r} is not finite", line=node.line)
    return out


def _viewport(node: _Node) -> Affine:
    """The user-space mapping a nested ``<svg>`` establishes."""
    x, y = _length(node, "x"), _length(node, "y")
    t: Affine = (1.0, 0.0, 0.0, 1.0, x, y)
    vb = node.attrs.get("viewBox")
    if not vb or "width" not in node.attrs or "height" not in node.attrs:
        return t
    vals = _numbers(vb, "viewBox", node)
    if len(vals) != 4 or vals[2] <= 0 or vals[3] <= 0:
        raise FormatError(f"{node.describe()}: bad viewBox {vb!r}", line=node.line)
    vx, vy, vw, vh = vals
    w, h = _length(node, "width"), _length(node, "height")
    sx, sy = w / vw, h / vh
    par = node.attrs.get("preserveAspectRatio", "xMidYMid meet").split()
    if par and par[0] == "none":
        return _compose(t, (sx, 0.0, 0.0, sy, -vx * sx, -vy * sy))
    s = max(sx, sy) if len(par) > 1 and par[1] == "slice" else min(sx, sy)
    align = par[0] if par else "xMidYMid"
    fx = 0.0 if "xMin" in align else 1.0 if "xMax" in align else 0.5
    fy = 0.0 if "YMin" in align else 1.0 if "YMax" in align else 0.5
    tx = (w - vw * s) * fx - vx * s
    ty = (h - vh * s) * fy - vy * s
    return _compose(t, (s, 0.0, 0.0, s, tx, ty))


# ---------------------------------------------------------------------- shapes
def _path_segments(d: str, node: _Node) -> Iterator[tuple[float, float, float, float]]:
    tokens: list[str | float] = []
    pos = 0
    d = d.strip()
    while pos < len(d):
        m = _PATH_TOKEN.match(d, pos)
        if m is None or m.end() == pos:
            raise FormatError(
                f"{node.describe()}: cannot read path data at {d[pos : pos + 20]!r}", line=node.line
            )
        tokens.append(m.group(1) if m.group(1) else float(m.group(2)))
        pos = m.end()
    cx = cy = sx = sy = 0.0
    i = 0
    cmd = ""
    while i < len(tokens):
        tok = tokens[i]
        if isinstance(tok, str):
            if not cmd and tok not in "Mm":
                raise FormatError(
                    f"{node.describe()}: path data must start with a moveto", line=node.line
                )
            cmd = tok
            i += 1
            up = cmd.upper()
            if up in _CURVES:
                raise FormatError(
                    f"{node.describe()}: curved path segments ({cmd!r}) are not supported",
                    line=node.line,
                )
            if up not in _PATH_ARGS:
                raise FormatError(
                    f"{node.describe()}: unknown path command {cmd!r}", line=node.line
                )
            if up == "Z":
                if (cx, cy) != (sx, sy):
                    yield cx, cy, sx, sy
                cx, cy = sx, sy
                continue
        elif not cmd:
            raise FormatError(
                f"{node.describe()}: path data must start with a moveto", line=node.line
            )
        elif cmd.upper() == "Z":
            raise FormatError(f"{node.describe()}: numbers after a closepath", line=node.line)
        up = cmd.upper()
        k = _PATH_ARGS[up]
        args = tokens[i : i + k]
        if len(args) < k or not all(isinstance(a, float) for a in args):
            raise FormatError(
                f"{node.describe()}: path command {cmd!r} needs {k} numbers", line=node.line
            )
        i += k
        rel = cmd.islower()
        if up == "M":
            nx, ny = float(args[0]), float(args[1])
            if rel:
                nx, ny = cx + nx, cy + ny
            cx, cy, sx, sy = nx, ny, nx, ny
            cmd = "l" if rel else "L"  # further pairs are implicit linetos
            continue
        if up == "L":
            nx, ny = float(args[0]), float(args[1])
            if rel:
                nx, ny = cx + nx, cy + ny
        elif up == "H":
            nx, ny = (cx + float(args[0]) if rel else float(args[0])), cy
        else:  # V
            nx, ny = cx, (cy + float(args[0]) if rel else float(args[0]))
        yield cx, cy, nx, ny
        cx, cy = nx, ny


def _points(node: _Node) -> list[tuple[float, float]]:
    vals = _numbers(node.attrs.get("points", ""), "points", node)
    if len(vals) % 2:
        raise FormatError(
            f"{node.describe()}: points has an odd number of coordinates", line=node.line
        )
    return list(zip(vals[0::2], vals[1::2], strict=True))


def _shape_segments(node: _Node) -> list[tuple[float, float, float, float]]:
    tag = node.tag
    if tag == "line":
        return [
            (_length(node, "x1"), _length(node, "y1"), _length(node, "x2"), _length(node, "y2"))
        ]
    if tag in ("polyline", "polygon"):
        pts = _points(node)
        segs = [(*p, *q) for p, q in itertools.pairwise(pts)]
        if tag == "polygon" and len(pts) > 2:
            segs.append((*pts[-1], *pts[0]))
        return segs
    if tag == "rect":
        x, y = _length(node, "x"), _length(node, "y")
        w, h = _length(node, "width"), _length(node, "height")
        if w < 0 or h < 0:
            raise FormatError(f"{node.describe()}: negative width or height", line=node.line)
        if w == 0 or h == 0:
            return []
        if _length(node, "rx") > 0 or _length(node, "ry") > 0:
            raise FormatError(
                f"{node.describe()}: rounded rect corners are curves and are not supported",
                line=node.line,
            )
        return [
            (x, y, x + w, y),
            (x + w, y, x + w, y + h),
            (x + w, y + h, x, y + h),
            (x, y + h, x, y),
        ]
    return list(_path_segments(node.attrs.get("d", ""), node))


# ---------------------------------------------------------------------- import
def parse_svg_text(
    text: str | bytes,
    *,
    source: str | None = None,
    limits: Limits = DEFAULT_LIMITS,
    convention: str = "auto",
    eps: float | None = None,
) -> CreasePattern:
    """Parse an SVG document into a crease pattern (see the module docstring).

    ``eps`` overrides planarization's merge radius (default: shortest line / 300).
    """
    if convention not in CONVENTIONS:
        raise ValueError(
            f"unknown convention {convention!r}; expected one of {', '.join(CONVENTIONS)}"
        )
    size = len(text)
    if size > limits.max_bytes:
        raise SizeLimitError(f"{size} bytes exceed the limit of {limits.max_bytes}", source=source)
    try:
        doc = decode_xml(text, source)
        if not doc.strip():
            raise FormatError("the file is empty")
        refuse_xml_declarations(doc, source=source, allow_plain_doctype=True)
        root = _parse_tree(doc, source, limits)
        segs, assign, angles = _collect(root, convention, limits)
    except CreasePatternError as exc:
        raise (exc.with_source(source) if source else exc) from None
    if not segs:
        raise FormatError("the SVG has no stroked lines", source=source)
    arr = np.asarray(segs, dtype=np.float64).reshape(-1, 2, 2)
    if not np.isfinite(arr).all():
        raise FormatError("coordinates overflow to infinity", source=source)
    ys = arr[:, :, 1]
    arr[:, :, 1] = (ys.min() + ys.max()) - ys
    meta: dict[str, Any] = {
        "file_spec": 1.2,
        "frame_classes": ["creasePattern"],
        "l2f:source_format": "svg",
    }
    title = next((c for c in root.children if c.tag == "title" and c.ns in ("", SVG_NS)), None)
    if title is not None and "".join(title.text).strip():
        meta["frame_title"] = " ".join("".join(title.text).split())
    return cp_from_segments(
        arr, assign, angles, metadata=meta, source=source, limits=limits, eps=eps
    )


def _collect(
    root: _Node, convention: str, limits: Limits
) -> tuple[list[tuple[float, float, float, float]], list[str], list[float]]:
    rules = _stylesheet(root)
    segs: list[tuple[float, float, float, float]] = []
    assign: list[str] = []
    angles: list[float] = []
    paints: dict[tuple[str, str | None], tuple[str, float] | None] = {}
    base = {"stroke": None, "stroke-opacity": "1", "color": None, "visibility": "visible"}
    # Iterative walk: (node, inherited properties, opacity product, CTM).
    todo: list[tuple[_Node, dict[str, Any], float, Affine]] = [(root, base, 1.0, _IDENTITY)]
    while todo:
        node, inherited, opacity, ctm = todo.pop()
        if node.ns not in ("", SVG_NS) or node.tag in _SKIP:
            continue
        own = _own_style(node, rules)
        if own.get("display", "").lower() == "none":
            continue
        props = dict(inherited)
        for key in _INHERITED:
            if key in own and own[key].lower() != "inherit":
                props[key] = own[key]
        if "opacity" in own and own["opacity"].lower() != "inherit":
            opacity *= _opacity(own["opacity"], node)
        if "transform" in node.attrs:
            ctm = _compose(ctm, _parse_transform(node.attrs["transform"], node))
        if node.tag in _CONTAINERS:
            if node.tag == "svg" and node is not root:
                ctm = _compose(ctm, _viewport(node))
            for child in reversed(node.children):
                todo.append((child, props, opacity, ctm))
            continue
        if node.tag not in _SHAPES:
            continue
        if props["visibility"].lower() in ("hidden", "collapse") or props["stroke"] is None:
            continue
        key = (props["stroke"], props["color"])
        if key not in paints:
            paint = parse_color(props["stroke"], props["color"])
            paints[key] = (
                None if paint is None else (classify_color(paint[0], convention), paint[1])
            )
        cached = paints[key]
        if cached is None:
            continue
        kind, alpha = cached
        angle = 0.0
        if kind in ("M", "V"):
            level = _opacity(props["stroke-opacity"], node) * opacity * alpha
            angle = 180.0 * level * (-1.0 if kind == "M" else 1.0)
        a, b, c, d, e, f = ctm
        for x0, y0, x1, y1 in _shape_segments(node):
            if len(segs) >= limits.max_edges:
                raise SizeLimitError(f"more than {limits.max_edges} segments", line=node.line)
            segs.append(
                (a * x0 + c * y0 + e, b * x0 + d * y0 + f, a * x1 + c * y1 + e, b * x1 + d * y1 + f)
            )
            assign.append(kind)
            angles.append(angle)
    return segs, assign, angles


def read_svg(
    path: str | os.PathLike[str], *, limits: Limits = DEFAULT_LIMITS, convention: str = "auto"
) -> CreasePattern:
    """Load an SVG crease pattern."""
    p = os.fspath(path)
    return parse_svg_text(
        read_file_bytes(p, limits), source=p, limits=limits, convention=convention
    )


# ---------------------------------------------------------------------- export
def _fmt(v: float) -> str:
    s = format(float(v), ".10g")
    return "0" if s in ("-0", "0") else s


def _escape(text: str) -> str:
    return (
        text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    )


def svg_from_cp(
    cp: CreasePattern, *, size: float = 400.0, stroke_width: float | None = None
) -> str:
    """The crease pattern as an SVG document (see the module docstring)."""
    if not (math.isfinite(size) and size > 0):
        raise ValueError(f"size must be a positive number, not {size!r}")
    coords = np.asarray(cp.vertices_coords, dtype=np.float64)
    if len(coords):
        lo, hi = coords.min(axis=0), coords.max(axis=0)
    else:
        lo = hi = np.zeros(2)
    span = float(max(hi[0] - lo[0], hi[1] - lo[1]))
    scale = size / span if span > 0 else 1.0
    margin = size * 0.025
    sw = size / 200.0 if stroke_width is None else float(stroke_width)
    width = (hi[0] - lo[0]) * scale + 2 * margin
    height = (hi[1] - lo[1]) * scale + 2 * margin
    xs = margin + (coords[:, 0] - lo[0]) * scale
    ys = margin + (hi[1] - coords[:, 1]) * scale
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="{SVG_NS}" version="1.1" width="{_fmt(width)}" height="{_fmt(height)}" '
        f'viewBox="0 0 {_fmt(width)} {_fmt(height)}">',
    ]
    title = cp.metadata.get("frame_title") or cp.metadata.get("file_title")
    if isinstance(title, str) and title.strip():
        out.append(f"  <title>{_escape(title.strip())}</title>")
    out.append(f'  <g fill="none" stroke-linecap="round" stroke-width="{_fmt(sw)}">')
    assignment = cp.edges_assignment
    angle = cp.edges_foldAngle
    for i, (u, v) in enumerate(np.asarray(cp.edges_vertices).tolist()):
        kind = str(assignment[i])
        color, cls = EXPORT_COLORS.get(kind, EXPORT_COLORS["U"])
        style = f"stroke:{color}"
        extra = ""
        if kind in ("M", "V") and abs(abs(float(angle[i])) - 180.0) > 1e-9:
            op = _fmt(min(abs(float(angle[i])) / 180.0, 1.0))
            style += f";stroke-opacity:{op}"
            extra = f' stroke-opacity="{op}"'
        out.append(
            f'    <line class="{cls}" data-assignment="{kind}" '
            f'x1="{_fmt(xs[u])}" y1="{_fmt(ys[u])}" x2="{_fmt(xs[v])}" y2="{_fmt(ys[v])}" '
            f'stroke="{color}"{extra} style="{style}"/>'
        )
    out.append("  </g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_svg(cp: CreasePattern, path: str | os.PathLike[str], **kw: Any) -> None:
    """Write :func:`svg_from_cp` output atomically (temp file + rename)."""
    atomic_write_text(path, svg_from_cp(cp, **kw))
