"""ORIPA ``.cp`` and ``.opx`` import.

Both formats are line soup; they end in :func:`fold_env.cp.io.soup.cp_from_segments`
(planarize, trace faces, relabel the outline as ``B``).

``.cp`` (text)
    One line per segment: ``type x0 y0 x1 y1`` separated by whitespace. Line types follow
    ORIPA's loader: ``1`` cut/boundary -> ``B``, ``2`` mountain -> ``M``, ``3`` valley ->
    ``V``; every other type is an auxiliary line and is dropped, as ORIPA does (ORIPA's
    exporter never writes aux lines). Note that Flat-Folder reads type ``4`` as ``F``; we
    do not. Blank lines are ignored. A line with the wrong number of fields, a
    non-integer type or a coordinate that is not a finite decimal number (``NaN``,
    ``Infinity``) is a :class:`~fold_env.cp.errors.FormatError` carrying its 1-based line
    number.

``.opx`` (XML)
    A ``java.beans.XMLDecoder`` document whose ``oripa.OriLineProxy`` objects carry the
    bean properties ``type``, ``x0``, ``y0``, ``x1``, ``y1``. A missing property has its
    Java default (``0`` / ``0.0``), as XMLDecoder leaves unwritten default values out.
    Types (ORIPA's ``OriLine.Type``): ``0`` aux (dropped), ``1`` cut/boundary -> ``B``,
    ``2`` -> ``M``, ``3`` -> ``V``, ``4`` unassigned -> ``U``, ``9`` cut-model -> ``B``;
    any other value is dropped. Documents with a ``<!DOCTYPE`` or ``<!ENTITY``
    declaration are refused (XMLDecoder output never has one, and internal entities are
    the vector of "billion laughs" attacks). Malformed XML reports the parser's line.

Coordinates
    ORIPA files are used as given and read as y-up (ORIPA's default sheet is the
    400 x 400 square centred on the origin; Flat-Folder does not flip them either). The
    fold angles are the flat-folded defaults (V +180, M -180).

The byte limit is checked before anything is parsed, then the number of lines against
``limits.max_edges``.
"""

from __future__ import annotations

import codecs
import os
import re
import xml.etree.ElementTree as ET
from typing import Any

from ..errors import FormatError, SizeLimitError
from ..limits import DEFAULT_LIMITS, Limits
from ..pattern import CreasePattern
from .soup import cp_from_segments

__all__ = ["parse_cp_text", "parse_opx_text", "read_cp", "read_opx"]

#: ``.cp`` line types that are kept (all others are auxiliary lines).
CP_TYPES = {1: "B", 2: "M", 3: "V"}
#: ``.opx`` line types that are kept.
OPX_TYPES = {1: "B", 2: "M", 3: "V", 4: "U", 9: "B"}

_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")
_INT = re.compile(r"[+-]?\d+\Z")
_XML_DECL_ENCODING = re.compile(rb"""^<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")
_DOCTYPE_SUBSET = re.compile(r"<!DOCTYPE[^>\[]*\[")


def _metadata(fmt: str) -> dict[str, Any]:
    return {"file_spec": 1.2, "frame_classes": ["creasePattern"], "l2f:source_format": fmt}


def _check_size(text: str | bytes, source: str | None, limits: Limits) -> None:
    size = len(text)
    if size > limits.max_bytes:
        raise SizeLimitError(f"{size} bytes exceed the limit of {limits.max_bytes}", source=source)


def read_file_bytes(path: str | os.PathLike[str], limits: Limits) -> bytes:
    """The bytes of a file, refusing files over ``limits.max_bytes`` before reading them."""
    p = os.fspath(path)
    size = os.path.getsize(p)  # a missing file is an OSError, as for FOLD files
    if size > limits.max_bytes:
        raise SizeLimitError(f"{size} bytes exceed the limit of {limits.max_bytes}", source=p)
    with open(p, "rb") as fh:
        return fh.read(limits.max_bytes + 1)


def decode_text(data: bytes | str) -> str:
    """Decode a plain-text file: UTF-8 (with or without BOM), else Latin-1."""
    if isinstance(data, str):
        return data
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def decode_xml(data: bytes | str, source: str | None = None) -> str:
    """Decode an XML document by its BOM or declared encoding (default UTF-8).

    The result is parsed as ``str``, so the declared encoding no longer matters and the
    declaration checks of :func:`refuse_xml_declarations` see the real characters.
    """
    if isinstance(data, str):
        return data
    for bom, enc in (
        (codecs.BOM_UTF32_LE, "utf-32"),
        (codecs.BOM_UTF32_BE, "utf-32"),
        (codecs.BOM_UTF8, "utf-8-sig"),
        (codecs.BOM_UTF16_LE, "utf-16"),
        (codecs.BOM_UTF16_BE, "utf-16"),
    ):
        if data.startswith(bom):
            encoding = enc
            break
    else:
        m = _XML_DECL_ENCODING.match(data[:512])
        encoding = m.group(1).decode("ascii") if m else "utf-8"
    try:
        return data.decode(encoding)
    except LookupError:
        raise FormatError(f"unknown text encoding {encoding!r}", source=source) from None
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError(f"the file is not valid {encoding}", source=source, line=line) from None


def refuse_xml_declarations(
    text: str, *, source: str | None = None, allow_plain_doctype: bool = False
) -> None:
    """Refuse ``<!ENTITY`` and ``<!DOCTYPE`` declarations before parsing.

    With ``allow_plain_doctype`` a DOCTYPE without an internal subset (``[...]``) is
    accepted (SVG editors write ``<!DOCTYPE svg PUBLIC ...>``).
    """
    pos = text.find("<!ENTITY")
    if pos >= 0:
        raise FormatError(
            "XML entity declarations are not allowed",
            source=source,
            line=text.count("\n", 0, pos) + 1,
        )
    m = _DOCTYPE_SUBSET.search(text)
    if m is None and not allow_plain_doctype:
        pos = text.find("<!DOCTYPE")
        if pos >= 0:
            raise FormatError(
                "XML DOCTYPE declarations are not allowed",
                source=source,
                line=text.count("\n", 0, pos) + 1,
            )
    if m is not None:
        raise FormatError(
            "XML DOCTYPE declarations with an internal subset are not allowed",
            source=source,
            line=text.count("\n", 0, m.start()) + 1,
        )


def _parse_float(tok: str) -> float | None:
    return float(tok) if _FLOAT.match(tok) else None


# ---------------------------------------------------------------------- .cp
def parse_cp_text(
    text: str | bytes, *, source: str | None = None, limits: Limits = DEFAULT_LIMITS
) -> CreasePattern:
    """Parse the text of an ORIPA ``.cp`` file (see the module docstring)."""
    _check_size(text, source, limits)
    text = decode_text(text)
    rows = text.split("\n")
    n_lines = sum(1 for r in rows if r.strip())
    if n_lines == 0:
        raise FormatError("the file is empty (no lines)", source=source)
    if n_lines > limits.max_edges:
        raise SizeLimitError(
            f"{n_lines} lines exceed the limit of {limits.max_edges}", source=source
        )
    segments: list[tuple[tuple[float, float], tuple[float, float]]] = []
    assignments: list[str] = []
    for lineno, row in enumerate(rows, start=1):
        fields = row.split()
        if not fields:
            continue
        if len(fields) != 5:
            raise FormatError(
                f"expected 5 fields 'type x0 y0 x1 y1', found {len(fields)}",
                source=source,
                line=lineno,
            )
        if not _INT.match(fields[0]):
            raise FormatError(
                f"line type {fields[0]!r} is not an integer", source=source, line=lineno
            )
        coords = []
        for tok in fields[1:]:
            val = _parse_float(tok)
            if val is None:
                raise FormatError(
                    f"coordinate {tok!r} is not a finite number", source=source, line=lineno
                )
            coords.append(val)
        kind = CP_TYPES.get(int(fields[0]))
        if kind is None:
            continue  # auxiliary line: dropped, as ORIPA does
        x0, y0, x1, y1 = coords
        segments.append(((x0, y0), (x1, y1)))
        assignments.append(kind)
    if not segments:
        raise FormatError(
            "the file has only auxiliary lines (types other than 1, 2, 3)", source=source
        )
    return cp_from_segments(
        segments, assignments, metadata=_metadata("cp"), source=source, limits=limits
    )


def read_cp(path: str | os.PathLike[str], *, limits: Limits = DEFAULT_LIMITS) -> CreasePattern:
    """Load an ORIPA ``.cp`` file."""
    p = os.fspath(path)
    return parse_cp_text(read_file_bytes(p, limits), source=p, limits=limits)


# ---------------------------------------------------------------------- .opx
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _proxy_values(obj: ET.Element, k: int, source: str | None) -> dict[str, float]:
    values: dict[str, float] = {"type": 0, "x0": 0.0, "y0": 0.0, "x1": 0.0, "y1": 0.0}
    for void in obj:
        if _local(void.tag) != "void":
            continue
        prop = void.get("property")
        if prop not in values:
            continue
        child = next(iter(void), None)
        if child is None:
            raise FormatError(f"line proxy {k}: property {prop!r} has no value", source=source)
        raw = (child.text or "").strip()
        if prop == "type":
            if _local(child.tag) not in ("int", "short", "long", "byte") or not _INT.match(raw):
                raise FormatError(f"line proxy {k}: type {raw!r} is not an integer", source=source)
            values[prop] = int(raw)
        else:
            val = _parse_float(raw)
            if val is None:
                raise FormatError(
                    f"line proxy {k}: {prop} {raw!r} is not a finite number", source=source
                )
            values[prop] = val
    return values


def parse_opx_text(
    text: str | bytes, *, source: str | None = None, limits: Limits = DEFAULT_LIMITS
) -> CreasePattern:
    """Parse the XML of an ORIPA ``.opx`` file (see the module docstring)."""
    _check_size(text, source, limits)
    text = decode_xml(text, source)
    if not text.strip():
        raise FormatError("the file is empty", source=source)
    refuse_xml_declarations(text, source=source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line = exc.position[0] if getattr(exc, "position", None) else None
        msg = str(exc).split(":")[0]
        raise FormatError(f"not valid XML ({msg})", source=source, line=line) from None
    segments: list[tuple[tuple[float, float], tuple[float, float]]] = []
    assignments: list[str] = []
    k = -1
    for obj in root.iter():
        if _local(obj.tag) != "object" or obj.get("class") != "oripa.OriLineProxy":
            continue
        k += 1
        if k >= limits.max_edges:
            raise SizeLimitError(f"more than {limits.max_edges} lines", source=source)
        v = _proxy_values(obj, k, source)
        kind = OPX_TYPES.get(int(v["type"]))
        if kind is None:
            continue
        segments.append(((v["x0"], v["y0"]), (v["x1"], v["y1"])))
        assignments.append(kind)
    if k < 0:
        raise FormatError(
            "no oripa.OriLineProxy lines found (is this an ORIPA .opx file?)", source=source
        )
    if not segments:
        raise FormatError("the file has only auxiliary lines", source=source)
    return cp_from_segments(
        segments, assignments, metadata=_metadata("opx"), source=source, limits=limits
    )


def read_opx(path: str | os.PathLike[str], *, limits: Limits = DEFAULT_LIMITS) -> CreasePattern:
    """Load an ORIPA ``.opx`` file."""
    p = os.fspath(path)
    return parse_opx_text(read_file_bytes(p, limits), source=p, limits=limits)
