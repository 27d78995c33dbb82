"""The data engine's shard format: its version and its columns (SPEC §6).

Kept apart from :mod:`.engine` (which imports the task suite) so that the torch loader
can check a dataset's format without importing the suite.

A shard ``shard-NNNNN.npz`` holds one row per labelled transition (N rows) and, once
per instance of the shard, its crease pattern G*. Variable-length fields are in CSR form:
``X`` (all rows' values, concatenated) and ``X_offsets`` (N + 1), row i's values being
``X[X_offsets[i]:X_offsets[i + 1]]``. Per-edge fields have one value per CP edge of the
row's instance, in CP edge order.

Per row:

==================  ============  ========================================================
column              dtype         meaning
==================  ============  ========================================================
``instance``        int32         index into ``instance_ids`` (and the ``cp_*`` fields)
``step``            int32         the expert step k the row perturbs (or is)
``kind``            int32         index into the manifest's ``kinds`` (0 = expert)
``action``          int32 (N, 5)  ``[op, edge, side, scope, angle]`` indices
``prefix``          int32 (N, 5)  the action applied at s_k to reach the row's state
                                  (``swap``, ``after_partial``); ``-1`` everywhere when
                                  the row's state is s_k itself
``valid``           bool          Level-0's verdict
``noop``            bool          valid, and the next state equals the state (canonical
                                  key, the step counter aside): the step changes nothing
``reason``          int32         index into the manifest's ``reasons``
``psi``             int32         the state's frame rotation ψ (eighth turns, 0 … 7)
``flipped``         bool          the state's turn-over flag b
``t``               int32         the state's step counter
``next_psi``        int32         ψ, b and t of the next state (t + 1 on a valid row,
``next_flipped``    bool          the state's own on an invalid one)
``next_t``          int32
``alpha, rho``      float32 CSR   per edge: fold angle (degrees), crease memory
``next_alpha/rho``  float32 CSR   the same after the step (equal to before when invalid)
``mask``            bool CSR      per edge: Level-0's affected-edge mask; every edge
                                  whose α or ρ changes on a valid row, **all false on an
                                  invalid row** (an invalid step changes nothing)
``violation``       bool CSR      per edge: the violation target of an invalid row, where
                                  Level-0 localizes the failure: the attributed edges,
                                  every edge of an attributed face and every edge at an
                                  attributed vertex; all false on a valid row
``attr_vertices``   int32 CSR     the attribution's vertex ids (empty on valid rows)
``attr_edges``      int32 CSR     the attribution's edge ids
``attr_faces``      int32 CSR     the attribution's face ids
==================  ============  ========================================================

Per instance: ``instance_ids`` (str), ``cp_coords`` (float64, V × 2 flattened),
``cp_edges`` (int32, E × 2 flattened), ``cp_assign`` (uint8 ASCII labels),
``cp_faces`` (int32: the face count F, F face lengths, then the faces' vertex ids), each
with its ``_offsets``.

Version history: 1, the first release; 2, ``violation``, ``noop``, ``prefix``,
``next_t`` and the kinds ``outline_edge`` and ``after_partial``.
"""

from __future__ import annotations

__all__ = ["FORMAT_VERSION"]

#: The shard format's version, stored in the manifest; the loader refuses another one.
FORMAT_VERSION = 2
