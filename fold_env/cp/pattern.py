"""`CreasePattern`: the FOLD data model of a flat sheet with creases.

A crease pattern is an immutable value. Its primary data are exactly FOLD's
``vertices_coords``, ``edges_vertices``, ``edges_assignment``, ``edges_foldAngle``
and ``faces_vertices`` (counter-clockwise); everything else FOLD knows how to derive
(``vertices_vertices``, ``vertices_edges``, ``edges_faces``, ``faces_edges``,
``faces_faces``, lengths, the boundary loop) is computed once, on first use, and cached
as read-only numpy arrays. See ``docs/design/cp-data-model.md`` for the conventions.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .components import component_labels
from .embedding import Rotation, polygon_area, rotation_system, trace_half_edge_cycles
from .errors import (
    BoundaryError,
    DanglingIndexError,
    FormatError,
    GeometryError,
    PlanarityError,
    SizeLimitError,
)
from .limits import DEFAULT_LIMITS, Limits
from .planarize import find_defects

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx

__all__ = ["ASSIGNMENTS", "CREASE_ASSIGNMENTS", "CreasePattern", "default_fold_angle"]

#: FOLD 1.2 edge assignments.
ASSIGNMENTS = ("B", "M", "V", "F", "U", "C", "J")
#: Assignments of edges that can fold (take part in Kawasaki/Maekawa).
CREASE_ASSIGNMENTS = ("M", "V", "U")
#: Relative tolerance (times the sheet's diameter) under which two vertices coincide.
COINCIDENT_RTOL = 1e-12
#: Largest accepted coordinate magnitude: squared lengths and areas stay finite.
MAX_ABS_COORD = 1e150


def default_fold_angle(assignment: str) -> float:
    """The fold angle FOLD implies for a flat-folded assignment (valley +180, mountain -180)."""
    return {"V": 180.0, "M": -180.0}.get(assignment, 0.0)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class CreasePattern:
    """A planar crease pattern in FOLD conventions.

    Build one with :meth:`CreasePattern.from_arrays` (validates, derives faces if they
    are missing) or load one with :func:`fold_env.cp.load`. Direct construction skips
    validation and is for code that already holds valid data.

    Attributes:
        vertices_coords: ``(V, 2)`` float64, paper coordinates, y up.
        edges_vertices: ``(E, 2)`` int64, ``[u, v]`` (the orientation ``u -> v`` is
            what "left"/"right" refer to).
        edges_assignment: ``(E,)`` one-character strings from :data:`ASSIGNMENTS`.
        edges_foldAngle: ``(E,)`` float64 degrees, valley > 0, mountain < 0.
        faces_vertices: tuple of CCW vertex cycles.
        metadata: every other FOLD key of the source frame, verbatim (``file_*``,
            ``frame_*``, namespaced custom keys), re-emitted on export.
        given: which optional primary keys the source had (so export reproduces it).
        provenance: what loading did to the data (planarization report, reoriented
            faces, the source format); never exported.
    """

    vertices_coords: np.ndarray
    edges_vertices: np.ndarray
    edges_assignment: np.ndarray
    edges_foldAngle: np.ndarray
    faces_vertices: tuple[tuple[int, ...], ...]
    metadata: Mapping[str, Any] = field(default_factory=dict)
    given: frozenset[str] = frozenset({"edges_assignment", "edges_foldAngle", "faces_vertices"})
    provenance: Mapping[str, Any] = field(default_factory=dict, compare=False)

    # ------------------------------------------------------------------ building
    @classmethod
    def from_arrays(
        cls,
        vertices_coords: Any,
        edges_vertices: Any,
        edges_assignment: Sequence[str] | None = None,
        edges_foldAngle: Any | None = None,
        faces_vertices: Sequence[Sequence[int]] | None = None,
        *,
        metadata: Mapping[str, Any] | None = None,
        provenance: Mapping[str, Any] | None = None,
        limits: Limits = DEFAULT_LIMITS,
        reorient_faces: bool = True,
    ) -> CreasePattern:
        """Validate primary data and build a crease pattern.

        Missing faces are traced from the planar embedding; missing assignments default
        to ``U`` (``B`` for edges on the outer boundary); missing fold angles follow
        the assignment (V +180, M -180, others 0). Raises a
        :class:`~fold_env.cp.errors.CreasePatternError` subclass naming the element.

        ``reorient_faces``: a file whose faces are *all* clockwise (a winding error some
        tools make) is accepted and its faces reversed; mixed winding is an error.
        """
        given = set()
        prov = dict(provenance or {})
        coords = _as_coords(vertices_coords, limits)
        edges = _as_edges(edges_vertices, len(coords), limits)
        _check_edge_geometry(coords, edges)
        n_e = len(edges)

        if edges_assignment is not None:
            given.add("edges_assignment")
            assignment = _as_assignment(edges_assignment, n_e)
        else:
            assignment = None
        if edges_foldAngle is not None:
            given.add("edges_foldAngle")
            angles = _as_angles(edges_foldAngle, n_e)
        else:
            angles = None

        if faces_vertices is not None:
            given.add("faces_vertices")
            faces, reversed_ = _as_faces(faces_vertices, coords, edges, limits, reorient_faces)
            if reversed_:
                prov["faces_reoriented"] = "all faces were clockwise; reversed to CCW"
            # Faces claim a planar embedding: crossing or touching edges contradict it.
            _check_planar(coords, edges, limits)
        else:
            _check_planar(coords, edges, limits)
            faces = _faces_from_embedding(coords, edges)

        if assignment is None:
            assignment = np.full(n_e, "U", dtype="<U1")
            if faces:
                on_boundary = _edge_face_counts(faces, edges) == 1
                assignment[on_boundary] = "B"
        if angles is None:
            angles = np.array([default_fold_angle(a) for a in assignment], dtype=np.float64)
        cp = cls(
            vertices_coords=_readonly(coords),
            edges_vertices=_readonly(edges),
            edges_assignment=_readonly(assignment),
            edges_foldAngle=_readonly(angles),
            faces_vertices=faces,
            metadata=dict(metadata or {}),
            given=frozenset(given),
            provenance=prov,
        )
        if faces:
            cp._check_sheet()
        return cp

    def replace(self, **changes: Any) -> CreasePattern:
        """A copy with some primary fields replaced and re-validated."""
        data = {
            "vertices_coords": self.vertices_coords,
            "edges_vertices": self.edges_vertices,
            "edges_assignment": self.edges_assignment,
            "edges_foldAngle": self.edges_foldAngle,
            "faces_vertices": self.faces_vertices,
            "metadata": self.metadata,
            "provenance": self.provenance,
        }
        data.update(changes)
        return CreasePattern.from_arrays(**data)

    # ------------------------------------------------------------------ sizes
    @property
    def n_vertices(self) -> int:
        return len(self.vertices_coords)

    @property
    def n_edges(self) -> int:
        return len(self.edges_vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces_vertices)

    @property
    def is_sheet(self) -> bool:
        """True when the pattern has faces (a piece of paper, not a bare graph)."""
        return self.n_faces > 0

    def __repr__(self) -> str:
        counts = self.assignment_counts()
        tally = ",".join(f"{k}{v}" for k, v in counts.items() if v)
        return f"CreasePattern(V={self.n_vertices}, E={self.n_edges}, F={self.n_faces}, [{tally}])"

    def assignment_counts(self) -> dict[str, int]:
        """Number of edges per FOLD assignment (all seven keys, in FOLD order)."""
        return {a: int(np.count_nonzero(self.edges_assignment == a)) for a in ASSIGNMENTS}

    # ------------------------------------------------------------------ derived geometry
    @cached_property
    def edges_vector(self) -> np.ndarray:
        """``(E, 2)`` vector from ``u`` to ``v``."""
        e = self.edges_vertices
        return _readonly(self.vertices_coords[e[:, 1]] - self.vertices_coords[e[:, 0]])

    @cached_property
    def edges_length(self) -> np.ndarray:
        return _readonly(np.hypot(self.edges_vector[:, 0], self.edges_vector[:, 1]))

    @cached_property
    def scale(self) -> float:
        """Diameter of the vertex set's bounding box (the unit for tolerances)."""
        if self.n_vertices == 0:
            return 1.0
        span = self.vertices_coords.max(axis=0) - self.vertices_coords.min(axis=0)
        return float(max(np.hypot(*span), 1e-300))

    @cached_property
    def rotation(self) -> Rotation:
        """CCW rotation system (see :mod:`fold_env.cp.embedding`)."""
        return rotation_system(self.vertices_coords, self.edges_vertices)

    @cached_property
    def vertices_edges(self) -> tuple[np.ndarray, ...]:
        """Per vertex, its incident edges in CCW order (FOLD ``vertices_edges``)."""
        rot = self.rotation
        he = rot.order // 2
        return tuple(
            _readonly(he[rot.offsets[v] : rot.offsets[v + 1]].copy())
            for v in range(self.n_vertices)
        )

    @cached_property
    def vertices_vertices(self) -> tuple[np.ndarray, ...]:
        """Per vertex, its neighbours in CCW order, aligned with :attr:`vertices_edges`."""
        rot = self.rotation
        e = self.edges_vertices
        heads = np.where(rot.order % 2 == 0, e[rot.order // 2, 1], e[rot.order // 2, 0])
        return tuple(
            _readonly(heads[rot.offsets[v] : rot.offsets[v + 1]].copy())
            for v in range(self.n_vertices)
        )

    @cached_property
    def _face_half_edges(self) -> tuple[np.ndarray, np.ndarray]:
        """CSR ``(offsets, half_edges)``: the half-edges of each face in cycle order."""
        lookup = {}
        for e, (u, v) in enumerate(self.edges_vertices.tolist()):
            lookup[(u, v)] = 2 * e
            lookup[(v, u)] = 2 * e + 1
        offsets = np.zeros(self.n_faces + 1, dtype=np.int64)
        flat: list[int] = []
        for f, cyc in enumerate(self.faces_vertices):
            k = len(cyc)
            flat.extend(lookup[(cyc[i], cyc[(i + 1) % k])] for i in range(k))
            offsets[f + 1] = len(flat)
        return _readonly(offsets), _readonly(np.asarray(flat, dtype=np.int64))

    @cached_property
    def faces_edges(self) -> tuple[np.ndarray, ...]:
        """FOLD ``faces_edges``: edge ``i`` joins ``faces_vertices[f][i]`` and the next."""
        off, he = self._face_half_edges
        return tuple(_readonly(he[off[f] : off[f + 1]] // 2) for f in range(self.n_faces))

    @cached_property
    def edges_faces(self) -> np.ndarray:
        """``(E, 2)`` int64: ``[left, right]`` face of ``u -> v``; ``-1`` where none."""
        off, he = self._face_half_edges
        out = np.full((self.n_edges, 2), -1, dtype=np.int64)
        face_of = np.repeat(np.arange(self.n_faces), np.diff(off))
        # Half-edge 2e (u->v) has its face on the left; 2e+1 (v->u) on the right of u->v.
        out[he // 2, he % 2] = face_of
        return _readonly(out)

    @cached_property
    def faces_faces(self) -> tuple[np.ndarray, ...]:
        """Neighbour across each of the face's edges (aligned with faces_edges), -1 if none."""
        ef = self.edges_faces
        result = []
        for f, fe in enumerate(self.faces_edges):
            pair = ef[fe]
            result.append(_readonly(np.where(pair[:, 0] == f, pair[:, 1], pair[:, 0])))
        return tuple(result)

    @cached_property
    def faces_area(self) -> np.ndarray:
        return _readonly(
            np.array([polygon_area(self.vertices_coords[list(c)]) for c in self.faces_vertices])
        )

    @cached_property
    def faces_centroid(self) -> np.ndarray:
        """Each face's area centroid on the paper, ``(F, 2)`` (shoelace; a face of zero
        area gives its vertex mean)."""
        out = np.zeros((self.n_faces, 2))
        for f, cyc in enumerate(self.faces_vertices):
            p = self.vertices_coords[list(cyc)]
            q = np.roll(p, -1, axis=0)
            cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
            a = cross.sum() / 2
            out[f] = ((p + q) * cross[:, None]).sum(axis=0) / (6 * a) if a else p.mean(axis=0)
        return _readonly(out)

    @cached_property
    def edges_is_boundary(self) -> np.ndarray:
        """Edges with a face on exactly one side (the paper's outline), by topology."""
        return _readonly((self.edges_faces >= 0).sum(axis=1) == 1)

    @cached_property
    def vertices_is_boundary(self) -> np.ndarray:
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.edges_vertices[self.edges_is_boundary].ravel()] = True
        return _readonly(mask)

    @cached_property
    def boundary_loops(self) -> tuple[np.ndarray, ...]:
        """Every outline loop, CCW with the paper on its left (one per separate sheet).

        Raises BoundaryError where the outline touches itself, is open, encloses a hole or
        is not simple.
        """
        self._check_sheet()
        return self._outline_loops

    @property
    def n_sheets(self) -> int:
        """Number of separate pieces of paper (1 for a normal crease pattern)."""
        return len(self.boundary_loops) if self.is_sheet else 0

    @cached_property
    def boundary_loop(self) -> np.ndarray:
        """The outline as a CCW vertex cycle. Raises BoundaryError unless it is one
        simple polygon (one sheet without holes)."""
        loops = self.boundary_loops
        if len(loops) != 1:
            raise BoundaryError(f"the pattern has {len(loops)} separate sheets, not one")
        return loops[0]

    @cached_property
    def _outline_loops(self) -> tuple[np.ndarray, ...]:
        e = self.edges_vertices
        ef = self.edges_faces
        nxt: dict[int, int] = {}
        for i in np.flatnonzero(self.edges_is_boundary):
            u, v = e[i]
            # Walk with the paper on the left: if the face is left of u->v, go u->v.
            a, b = (u, v) if ef[i, 0] >= 0 else (v, u)
            if a in nxt:
                raise BoundaryError(
                    "the boundary touches itself (more than one outline edge leaves here)",
                    element=("vertex", int(a)),
                )
            nxt[int(a)] = int(b)
        if not nxt:
            raise BoundaryError("the pattern has no boundary")
        loops = []
        left = set(nxt)
        while left:
            start = min(left)
            loop = [start]
            left.discard(start)
            cur = nxt[start]
            while cur != start:
                if cur not in left:
                    raise BoundaryError(
                        "the boundary is not a closed loop", element=("vertex", cur)
                    )
                loop.append(cur)
                left.discard(cur)
                cur = nxt[cur]
            loops.append(_readonly(np.asarray(loop, dtype=np.int64)))
        return tuple(loops)

    def _check_islands(self) -> None:
        """Raise BoundaryError where the faces of one piece of the edge graph lie inside a
        face of another: a loop of creases not connected to the outline, whose
        surrounding face would have a hole (FOLD faces are simple cycles). Separate
        sheets side by side are left to the outline checks."""
        if self.n_faces < 2:
            return
        ev = self.edges_vertices
        label = component_labels(self.n_vertices, ev[:, 0], ev[:, 1])
        piece = label[[f[0] for f in self.faces_vertices]]
        if (piece == piece[0]).all():
            return  # the common case: one piece
        from shapely.geometry import Polygon

        polys = []
        for f in self.faces_vertices:
            poly = Polygon(self.vertices_coords[list(f)])
            polys.append(poly if poly.is_valid else poly.buffer(0))
        for p in np.unique(piece).tolist():
            first = int(np.flatnonzero(piece == p)[0])
            inside = polys[first].representative_point()
            if any(polys[g].contains(inside) for g in np.flatnonzero(piece != p).tolist()):
                raise BoundaryError(
                    "edges inside the paper form a closed loop that is not connected to "
                    "its outline: the face around the loop would have a hole, which "
                    "crease-pattern faces cannot have (connect the loop to the rest or "
                    "remove it)",
                    element=("vertex", int(self.faces_vertices[first][0])),
                )

    def _check_sheet(self) -> None:
        from shapely.geometry import Polygon
        from shapely.validation import explain_validity

        self._check_islands()
        polys = []
        for loop in self._outline_loops:
            pts = self.vertices_coords[loop]
            if polygon_area(pts) <= 0:
                raise BoundaryError(
                    "the paper has a hole (an outline loop runs clockwise)",
                    element=("vertex", int(loop[0])),
                )
            poly = Polygon(pts)
            if not poly.is_valid:
                raise BoundaryError(
                    f"the boundary is not a simple polygon ({explain_validity(poly)})",
                    element=("vertex", int(loop[0])),
                )
            polys.append(poly)
        for i in range(len(polys)):
            for j in range(i + 1, len(polys)):
                if polys[i].intersection(polys[j]).area > 1e-12 * self.scale**2:
                    raise BoundaryError(
                        "two outline loops overlap (a hole or overlapping sheets)",
                        element=("vertex", int(self._outline_loops[j][0])),
                    )
        outline = float(sum(p.area for p in polys))
        total = float(self.faces_area.sum())
        if not np.isclose(total, outline, rtol=1e-9, atol=1e-12 * self.scale**2):
            raise BoundaryError(
                f"the faces cover area {total:.6g} but the outline encloses {outline:.6g} "
                "(overlapping faces or a face outside the paper)"
            )

    # ------------------------------------------------------------------ views
    @property
    def folded_edges(self) -> np.ndarray:
        """Mask of edges that fold in this pattern's assignment (M, V, or U)."""
        return np.isin(self.edges_assignment, CREASE_ASSIGNMENTS)

    def to_networkx(self) -> nx.Graph:
        """An undirected ``networkx.Graph``: nodes carry ``pos``, edges ``index``,
        ``assignment``, ``fold_angle`` and ``length``."""
        import networkx as nx

        g = nx.Graph()
        for i, (x, y) in enumerate(self.vertices_coords.tolist()):
            g.add_node(i, pos=(x, y))
        for i, (u, v) in enumerate(self.edges_vertices.tolist()):
            g.add_edge(
                u,
                v,
                index=i,
                assignment=str(self.edges_assignment[i]),
                fold_angle=float(self.edges_foldAngle[i]),
                length=float(self.edges_length[i]),
            )
        return g

    def face_dual_graph(self) -> nx.Graph:
        """Faces as nodes, joined across every shared edge (attribute ``edge``)."""
        import networkx as nx

        g = nx.Graph()
        g.add_nodes_from(range(self.n_faces))
        ef = self.edges_faces
        both = np.flatnonzero((ef >= 0).all(axis=1))
        for e in both.tolist():
            g.add_edge(int(ef[e, 0]), int(ef[e, 1]), edge=e)
        return g

    # ------------------------------------------------------------------ FOLD
    def to_fold(self, *, derived: bool = False, full: bool = False) -> dict[str, Any]:
        """The FOLD frame as a JSON-ready dict.

        By default it writes the primary keys the source had (so a round trip reproduces
        the file) plus the passthrough metadata. ``full=True`` writes all primary keys;
        ``derived=True`` also writes ``vertices_vertices``, ``vertices_edges``,
        ``edges_faces``, ``faces_edges`` and ``faces_faces`` (``null`` for none).
        """
        out: dict[str, Any] = {}
        meta = dict(self.metadata)
        for key in ("file_spec", "file_creator", "file_author", "file_title", "file_classes"):
            if key in meta:
                out[key] = meta.pop(key)
        out["vertices_coords"] = self.vertices_coords.tolist()
        out["edges_vertices"] = self.edges_vertices.tolist()
        if full or "edges_assignment" in self.given:
            out["edges_assignment"] = self.edges_assignment.tolist()
        if full or "edges_foldAngle" in self.given:
            out["edges_foldAngle"] = [_json_number(a) for a in self.edges_foldAngle.tolist()]
        if full or "faces_vertices" in self.given:
            out["faces_vertices"] = [list(f) for f in self.faces_vertices]
        if derived:
            out["vertices_vertices"] = [a.tolist() for a in self.vertices_vertices]
            out["vertices_edges"] = [a.tolist() for a in self.vertices_edges]
            out["edges_faces"] = [[_none(f) for f in pair] for pair in self.edges_faces.tolist()]
            out["faces_edges"] = [a.tolist() for a in self.faces_edges]
            out["faces_faces"] = [[_none(f) for f in a.tolist()] for a in self.faces_faces]
            for key in list(meta):
                if key in out:
                    meta.pop(key)
        out.update(meta)
        return out


# ---------------------------------------------------------------------- helpers
def _none(i: int) -> int | None:
    return None if i < 0 else i


def _json_number(x: float) -> float | int:
    return int(x) if float(x).is_integer() else x


def _sized_list(data: Any, key: str, what: str, noun: str, limit: int) -> int:
    """Length of a FOLD array that must be a list, checked against its size limit."""
    if isinstance(data, (str, bytes, Mapping)):
        raise FormatError(f"{key} must be a list of {what}")
    try:
        n = len(data)
    except TypeError as exc:
        raise FormatError(f"{key} must be a list of {what}") from exc
    if n > limit:
        raise SizeLimitError(f"{n} {noun} exceed the limit of {limit}")
    return n


def _as_coords(data: Any, limits: Limits) -> np.ndarray:
    n = _sized_list(data, "vertices_coords", "[x, y] pairs", "vertices", limits.max_vertices)
    if n == 0:
        return np.zeros((0, 2), dtype=np.float64)
    rows = []
    for i, row in enumerate(data):
        if not isinstance(row, (list, tuple, np.ndarray)) or not 2 <= len(row) <= 3:
            raise FormatError("coordinates must be [x, y]", element=("vertex", i))
        if not all(
            isinstance(c, (int, float, np.integer, np.floating)) and not isinstance(c, bool)
            for c in row
        ):
            raise FormatError("coordinates must be numbers", element=("vertex", i))
        try:
            vals = [float(c) for c in row]
        except OverflowError as exc:  # a JSON integer beyond float range
            raise GeometryError("coordinate is too large", element=("vertex", i)) from exc
        if len(vals) == 3 and vals[2] != 0.0:
            raise GeometryError(
                "3-D coordinates in a crease pattern (is this a folded form?)",
                element=("vertex", i),
            )
        rows.append(vals[:2])
    coords = np.asarray(rows, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(coords).all(axis=1))
    if len(bad):
        raise GeometryError("coordinates are NaN or infinite", element=("vertex", int(bad[0])))
    huge = np.flatnonzero((np.abs(coords) > MAX_ABS_COORD).any(axis=1))
    if len(huge):
        raise GeometryError(
            f"coordinates exceed {MAX_ABS_COORD:g} in magnitude (lengths would overflow)",
            element=("vertex", int(huge[0])),
        )
    return coords


def _as_edges(data: Any, n_v: int, limits: Limits) -> np.ndarray:
    n = _sized_list(data, "edges_vertices", "[u, v] pairs", "edges", limits.max_edges)
    if n == 0:
        return np.zeros((0, 2), dtype=np.int64)
    try:
        arr = np.asarray(data)
    except (ValueError, TypeError):
        arr = None  # ragged: find the bad row below
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2:
        for i, row in enumerate(data):
            if not isinstance(row, (list, tuple, np.ndarray)) or len(row) != 2:
                raise FormatError("an edge must be [u, v]", element=("edge", i))
            if not all(isinstance(x, (int, float, np.number)) for x in row):
                raise FormatError("edge endpoints must be integers", element=("edge", i))
        raise FormatError("edges_vertices must be a list of [u, v] pairs")
    if not isinstance(data, np.ndarray) and arr.dtype.kind != "b":
        # numpy silently turns a boolean among integers into 0/1
        bad = next((i for i, row in enumerate(data) if any(isinstance(x, bool) for x in row)), None)
        if bad is not None:
            raise FormatError("edge endpoints must be integers", element=("edge", bad))
    if arr.dtype.kind not in "iu":
        if (
            arr.dtype.kind == "f"
            and np.all(np.isfinite(arr))
            and np.all(arr == np.round(arr))
            and np.all(np.abs(arr) < 2**53)
        ):
            arr = arr.astype(np.int64)
        else:
            bad = next(
                (
                    i
                    for i, row in enumerate(data)
                    if not all(
                        isinstance(x, (int, np.integer)) and not isinstance(x, bool) for x in row
                    )
                ),
                None,
            )
            if bad is not None:
                raise FormatError("edge endpoints must be integers", element=("edge", bad))
            # All integers (an object array): those beyond int64 cannot be vertex indices.
            bad = next(
                (i for i, row in enumerate(data) if any(not 0 <= x < n_v for x in row)), None
            )
            if bad is not None:
                raise DanglingIndexError(
                    f"refers to vertex {next(x for x in data[bad] if not 0 <= x < n_v)}, "
                    f"but there are only {n_v} vertices",
                    element=("edge", bad),
                )
            arr = arr.astype(np.int64)
    elif arr.dtype.kind == "u" and len(arr) and int(arr.max()) >= n_v:
        i = int(np.flatnonzero((arr >= n_v).any(axis=1))[0])
        raise DanglingIndexError(
            f"refers to vertex {int(arr[i].max())}, but there are only {n_v} vertices",
            element=("edge", i),
        )
    edges = arr.astype(np.int64)
    out = np.flatnonzero(((edges < 0) | (edges >= n_v)).any(axis=1))
    if len(out):
        i = int(out[0])
        raise DanglingIndexError(
            f"refers to vertex {int(edges[i][(edges[i] < 0) | (edges[i] >= n_v)][0])}, "
            f"but there are only {n_v} vertices",
            element=("edge", i),
        )
    loops = np.flatnonzero(edges[:, 0] == edges[:, 1])
    if len(loops):
        raise GeometryError("joins a vertex to itself", element=("edge", int(loops[0])))
    key = np.sort(edges, axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    if (counts > 1).any():
        dup_key = key[first[counts > 1][0]]
        dups = np.flatnonzero((key == dup_key).all(axis=1))
        raise GeometryError(
            f"duplicates edge {int(dups[0])} (both join vertices {dup_key[0]} and {dup_key[1]})",
            element=("edge", int(dups[1])),
        )
    return edges


def _check_planar(coords: np.ndarray, edges: np.ndarray, limits: Limits = DEFAULT_LIMITS) -> None:
    defects = find_defects(coords, edges, max_pairs=limits.max_candidate_pairs)
    if defects:
        kind, i, j = defects[0]
        what = {
            "cross": "crosses edge",
            "touch": "ends on the interior of edge",
            "near": "nearly coincides with vertex",
        }[kind]
        raise PlanarityError(
            f"{what} {j} ({len(defects)} defect(s) in all); planarize the file first",
            element=("vertex" if kind == "near" else "edge", i),
        )


def _check_edge_geometry(coords: np.ndarray, edges: np.ndarray) -> None:
    if len(edges) == 0:
        return
    span = coords.max(axis=0) - coords.min(axis=0)
    tol = COINCIDENT_RTOL * max(float(np.hypot(*span)), 1e-300)
    length = np.hypot(*(coords[edges[:, 1]] - coords[edges[:, 0]]).T)
    zero = np.flatnonzero(length <= tol)
    if len(zero):
        i = int(zero[0])
        raise GeometryError(
            f"has zero length (vertices {edges[i, 0]} and {edges[i, 1]} coincide)",
            element=("edge", i),
        )


def _as_list(data: Any, key: str) -> list[Any]:
    if isinstance(data, (str, bytes, Mapping)) or not isinstance(data, Iterable):
        raise FormatError(f"{key} must be a list")
    return list(data)


def _as_assignment(data: Iterable[Any], n_e: int) -> np.ndarray:
    vals = _as_list(data, "edges_assignment")
    if len(vals) != n_e:
        raise FormatError(f"edges_assignment has {len(vals)} entries for {n_e} edges")
    for i, a in enumerate(vals):
        if not isinstance(a, str) or a.upper() not in ASSIGNMENTS:
            raise FormatError(
                f"unknown assignment {a!r} (expected one of {', '.join(ASSIGNMENTS)})",
                element=("edge", i),
            )
    return np.asarray([a.upper() for a in vals], dtype="<U1")


def _as_angles(data: Iterable[Any], n_e: int) -> np.ndarray:
    vals = _as_list(data, "edges_foldAngle")
    if len(vals) != n_e:
        raise FormatError(f"edges_foldAngle has {len(vals)} entries for {n_e} edges")
    out = np.empty(n_e, dtype=np.float64)
    for i, a in enumerate(vals):
        if a is None:  # FOLD allows null (unknown / free hinge): treated as flat
            out[i] = 0.0
            continue
        if isinstance(a, bool) or not isinstance(a, (int, float, np.number)):
            raise FormatError("fold angle must be a number", element=("edge", i))
        if not np.isfinite(a) or abs(a) > 180.0 + 1e-9:
            raise GeometryError(f"fold angle {a} is outside [-180, 180]", element=("edge", i))
        out[i] = float(a)
    return out


def _edge_face_counts(faces: Sequence[Sequence[int]], edges: np.ndarray) -> np.ndarray:
    index = {(int(u), int(v)): i for i, (u, v) in enumerate(edges.tolist())}
    counts = np.zeros(len(edges), dtype=np.int64)
    for cyc in faces:
        for i in range(len(cyc)):
            a, b = cyc[i], cyc[(i + 1) % len(cyc)]
            e = index.get((a, b), index.get((b, a)))
            if e is not None:
                counts[e] += 1
    return counts


def _as_faces(
    data: Sequence[Sequence[int]],
    coords: np.ndarray,
    edges: np.ndarray,
    limits: Limits,
    reorient: bool,
) -> tuple[tuple[tuple[int, ...], ...], bool]:
    if not isinstance(data, (list, tuple)):
        raise FormatError("faces_vertices must be a list of vertex lists")
    if len(data) > limits.max_faces:
        raise SizeLimitError(f"{len(data)} faces exceed the limit of {limits.max_faces}")
    n_v = len(coords)
    edge_set = {(int(u), int(v)) for u, v in edges.tolist()}
    faces: list[tuple[int, ...]] = []
    areas = []
    for f, cyc in enumerate(data):
        if not isinstance(cyc, (list, tuple)) or len(cyc) < 3:
            raise GeometryError("a face needs at least 3 vertices", element=("face", f))
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in cyc):
            raise FormatError("face vertices must be integers", element=("face", f))
        bad = [v for v in cyc if not 0 <= v < n_v]
        if bad:
            raise DanglingIndexError(
                f"refers to vertex {bad[0]}, but there are only {n_v} vertices",
                element=("face", f),
            )
        if len(set(cyc)) != len(cyc):
            # A traced face may walk out along a dangling crease and back (u, v, u): each
            # side then appears once in each direction. The same side twice in the same
            # direction is not a face boundary.
            sides = [(cyc[i], cyc[(i + 1) % len(cyc)]) for i in range(len(cyc))]
            if len(set(sides)) != len(sides):
                a, b = next(x for x in sides if sides.count(x) > 1)
                raise GeometryError(
                    f"visits a vertex twice (side {a}-{b} twice in the same direction)",
                    element=("face", f),
                )
        for i in range(len(cyc)):
            a, b = cyc[i], cyc[(i + 1) % len(cyc)]
            if (a, b) not in edge_set and (b, a) not in edge_set:
                raise GeometryError(
                    f"side {a}-{b} is not an edge of the pattern", element=("face", f)
                )
        faces.append(tuple(int(v) for v in cyc))
        areas.append(polygon_area(coords[list(cyc)]))
    areas_arr = np.asarray(areas)
    scale = float(np.hypot(*(coords.max(axis=0) - coords.min(axis=0)))) if n_v else 1.0
    tiny = 1e-14 * scale**2
    degenerate = np.flatnonzero(np.abs(areas_arr) <= tiny)
    if len(degenerate):
        raise GeometryError("has zero area", element=("face", int(degenerate[0])))
    cw = areas_arr < 0
    reversed_ = bool(len(faces)) and bool(cw.all()) and reorient
    if reversed_:
        faces = [tuple(reversed(c)) for c in faces]
    elif cw.any():
        raise GeometryError(
            "is clockwise while others are counter-clockwise (FOLD faces are CCW)",
            element=("face", int(np.flatnonzero(cw)[0] if cw.sum() <= (~cw).sum() else 0)),
        )
    counts = _edge_face_counts(faces, edges)
    over = np.flatnonzero(counts > 2)
    if len(over):
        raise GeometryError("is a side of more than two faces", element=("edge", int(over[0])))
    return tuple(faces), reversed_


def _faces_from_embedding(coords: np.ndarray, edges: np.ndarray) -> tuple[tuple[int, ...], ...]:
    """Faces of a planar straight-line graph (caller guarantees planarity)."""
    if len(edges) == 0:
        return ()
    bounded, _outer = trace_half_edge_cycles(coords, edges)
    tails = np.empty(2 * len(edges), dtype=np.int64)
    tails[0::2], tails[1::2] = edges[:, 0], edges[:, 1]
    faces = []
    for cyc in bounded:
        verts = tails[cyc].tolist()
        if len(set(verts)) != len(verts):
            # A face whose boundary visits a vertex twice encloses a dangling edge or a
            # hole: keep it, the sheet check reports the problem with its location.
            pass
        faces.append(tuple(verts))
    return tuple(faces)
