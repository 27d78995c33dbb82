"""Ahead-of-time compiled copies of the check's kernels, so a first check needs no numba.

``learn2fold check FILE`` runs six numba kernels (the overlap arrangement's three, the
layer constraints', the solver's two). From a warm cache, numba costs a process about
half a second before the first of them runs (importing numba, setting up its compiler,
loading each cached kernel), fifty times the check of a crane. This module compiles
those six functions once, ahead of time, into an ordinary extension module
(``numba.pycc``), which imports in under a millisecond and needs neither numba nor a
compiler at run time (``docs/design/fast-first-call.md``).

* ``python -m fold_env.sim.aot`` builds it (``scripts/setup.sh`` does, after installing);
  it runs the check on the shipped crane with numba's JIT, takes every signature the six
  kernels were compiled for, and exports each with ``numba.pycc`` (same source, same
  lowering, no fast-math: the same bits as the JIT; ``tests/sim/test_aot.py`` compares);
* :func:`ahead_of_time_copy` hands :mod:`fold_env.sim.kernels` the copy of a kernel inside
  its ``ahead_of_time()`` block. A copy runs only for argument types it was built for
  (dtype, dimensions, layout, read-only flag), else the kernel is JIT-compiled as usual;
  a module built from other sources (the three kernel modules' bytes are hashed), another
  Python, numpy or numba, is ignored.

The module lives in ``fold_env/sim/__pycache__/aot/`` (beside numba's own cache; a
read-only install uses ``$XDG_CACHE_HOME/learn2fold/aot/``).
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CHECK_KERNELS",
    "ahead_of_time_copy",
    "available",
    "build",
    "disabled",
    "status",
]

#: The kernels the check runs, by module and function name.
CHECK_KERNELS: tuple[tuple[str, str], ...] = (
    ("fold_env.sim.arrangement", "_merge_points"),
    ("fold_env.sim.arrangement", "_split_segments"),
    ("fold_env.sim.arrangement", "_cells"),
    ("fold_env.sim.constraints", "_layer_constraints"),
    ("fold_env.sim.layers", "_set_codes"),
    ("fold_env.sim.layers", "_propagate"),
)
BASENAME = "fold_env_check_kernels"
MANIFEST = f"{BASENAME}.json"
_HERE = Path(__file__).resolve().parent

#: loaded copies: (module, name) -> [(argument descriptors, exported function)]
_TABLE: dict[tuple[str, str], list[tuple[tuple[Any, ...], Callable]]] | None = None
_COPIES: dict[Callable, Callable] = {}
_STATUS = "not loaded"


def _dirs() -> list[Path]:
    own = os.environ.get("L2F_AOT_DIR")
    if own:
        return [Path(own)]
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return [_HERE / "__pycache__" / "aot", cache / "learn2fold" / "aot"]


def source_hash() -> str:
    """Hash of the files that hold the kernels and their helpers."""
    h = hashlib.sha256()
    for mod in sorted({m for m, _ in CHECK_KERNELS}):
        path = _HERE / f"{mod.rsplit('.', 1)[1]}.py"
        h.update(mod.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def _numba_version() -> str:
    """numba's version without importing numba (nor importlib.metadata, which costs more
    than a check): the name of its ``.dist-info`` folder."""
    spec = importlib.util.find_spec("numba")
    if spec is None or not spec.submodule_search_locations:
        return "none"
    site = Path(next(iter(spec.submodule_search_locations))).parent
    found = sorted(p.name for p in site.glob("numba-*.dist-info"))
    return found[-1][len("numba-") : -len(".dist-info")] if found else "unknown"


def _versions() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "numpy": np.__version__,
        "numba": _numba_version(),
    }


def disabled() -> bool:
    """``L2F_NO_AOT=1`` turns the copies off (everything is JIT-compiled as before)."""
    return os.environ.get("L2F_NO_AOT", "") not in ("", "0")


def _describe(x: Any) -> Any:
    """What numba's ``typeof`` would say about an argument, in plain terms."""
    if isinstance(x, np.ndarray):
        fl = x.flags
        if not (fl.aligned and x.dtype.isnative):
            return None
        layout = "C" if fl.c_contiguous else "F" if fl.f_contiguous else "A"
        return (x.dtype.name, x.ndim, layout, not fl.writeable)
    if isinstance(x, (bool, np.bool_)):
        return "bool"
    if isinstance(x, int):
        return "int64" if -(2**63) <= x < 2**63 else None
    if isinstance(x, float):
        return "float64"
    if isinstance(x, (np.integer, np.floating)):
        return x.dtype.name
    return None


def _describe_type(t: Any) -> Any:
    from numba import types
    from numba.np.numpy_support import as_dtype

    if isinstance(t, types.Array):
        if not t.aligned:
            return None
        return (as_dtype(t.dtype).name, t.ndim, t.layout, not t.mutable)
    if isinstance(t, types.Boolean):
        return "bool"
    if isinstance(t, (types.Integer, types.Float)):
        return t.name
    return None


class _Copy:
    """A kernel's compiled copies by argument types; other types go to numba's JIT."""

    def __init__(self, fn: Callable, entries: Sequence[tuple[tuple[Any, ...], Callable]]):
        self.fn = fn
        self.by_key = dict(entries)

    def __call__(self, *args: Any) -> Any:
        f = self.by_key.get(tuple(_describe(a) for a in args))
        if f is None:
            from .kernels import jit_compiled

            return jit_compiled(self.fn)(*args)
        return f(*args)


def _load() -> dict[tuple[str, str], list[tuple[tuple[Any, ...], Callable]]]:
    global _STATUS
    if disabled():
        _STATUS = "disabled (L2F_NO_AOT)"
        return {}
    want: dict[str, str] | None = None
    for d in _dirs():
        man = d / MANIFEST
        if not man.is_file():
            continue
        try:
            info = json.loads(man.read_text())
            if info.get("source_hash") != source_hash():
                _STATUS = f"stale ({man}: built from other sources; rebuild it)"
                continue
            want = want or _versions()
            if info.get("versions") != want:
                _STATUS = f"stale ({man}: built for {info.get('versions')}; rebuild it)"
                continue
            path = d / info["file"]
            loader = importlib.machinery.ExtensionFileLoader(BASENAME, str(path))
            spec = importlib.util.spec_from_file_location(BASENAME, path, loader=loader)
            if spec is None:
                continue
            mod = importlib.util.module_from_spec(spec)
            loader.exec_module(mod)
        except (OSError, ValueError, KeyError, ImportError) as exc:
            _STATUS = f"unusable ({man}: {exc})"
            continue
        table: dict[tuple[str, str], list[tuple[tuple[Any, ...], Callable]]] = {}
        for entry in info["exports"]:
            key = (entry["module"], entry["function"])
            desc = tuple(tuple(a) if isinstance(a, list) else a for a in entry["args"])
            table.setdefault(key, []).append((desc, getattr(mod, entry["name"])))
        _STATUS = f"loaded ({path})"
        return table
    if _STATUS == "not loaded":
        _STATUS = "not built (python -m fold_env.sim.aot)"
    return {}


def ahead_of_time_copy(fn: Callable) -> Callable | None:
    """The ahead-of-time copy of kernel ``fn`` (a plain function), or None."""
    global _TABLE
    got = _COPIES.get(fn)
    if got is not None:
        return got
    if _TABLE is None:
        _TABLE = _load()
    entries = _TABLE.get((fn.__module__, fn.__name__))
    if not entries:
        return None
    got = _COPIES[fn] = _Copy(fn, entries)
    return got


def available() -> bool:
    """True when a usable module is built (loads it)."""
    global _TABLE
    if _TABLE is None:
        _TABLE = _load()
    return bool(_TABLE)


def status() -> str:
    """Where the copies come from, or why there are none."""
    available()
    return _STATUS


# ----------------------------------------------------------------------------- build
def _warm_up() -> None:
    """Run the check with numba's JIT so that every signature it needs is compiled."""
    from ..cp import load
    from ..cp.pattern import CreasePattern
    from .check import _check

    crane = load(_HERE.parent / "data" / "crane.fold")
    unassigned = np.where(np.isin(crane.edges_assignment, ("M", "V")), "U", crane.edges_assignment)
    loose = CreasePattern.from_arrays(
        crane.vertices_coords, crane.edges_vertices, unassigned, None, crane.faces_vertices
    )
    for cp in (crane, loose):
        _check(cp, True, 100, None)


def build(out_dir: Path | None = None, *, quiet: bool = False) -> Path:
    """Compile the copies (see the module docstring); returns the manifest's path."""
    import warnings

    from numba.core.errors import NumbaPendingDeprecationWarning

    from . import kernels

    t0 = time.perf_counter()
    _warm_up()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC

        cc = CC(BASENAME)
    exports = []
    for module, name in CHECK_KERNELS:
        mod = sys.modules[module]
        fn = getattr(mod, name)
        fn = getattr(fn, "py_func", fn)
        fn = getattr(fn, "__wrapped__", fn)
        disp = kernels.jit_compiled(fn)
        for sig in disp.nopython_signatures:
            desc = [_describe_type(t) for t in sig.args]
            if any(d is None for d in desc):
                continue
            export = f"k{len(exports)}"
            cc.export(export, sig)(disp.py_func)
            exports.append({"module": module, "function": name, "name": export, "args": desc})
    targets = [Path(out_dir)] if out_dir is not None else _dirs()
    last_error: OSError | None = None
    for target in targets:
        try:
            target.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".aot-", dir=target))
        except OSError as exc:
            last_error = exc
            continue
        try:
            cc.output_dir = str(tmp)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                cc.compile()
            built = next(p for p in tmp.iterdir() if p.name.startswith(BASENAME))
            final = target / built.name
            os.replace(built, final)
            manifest = {
                "file": final.name,
                "source_hash": source_hash(),
                "versions": _versions(),
                "exports": exports,
                "build_seconds": round(time.perf_counter() - t0, 1),
            }
            tmp_man = tmp / MANIFEST
            tmp_man.write_text(json.dumps(manifest, indent=1))
            os.replace(tmp_man, target / MANIFEST)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        if not quiet:
            print(
                f"compiled {len(exports)} kernel signatures ahead of time into {final} "
                f"({time.perf_counter() - t0:.0f} s)"
            )
        global _TABLE
        _TABLE = None
        _COPIES.clear()
        return target / MANIFEST
    raise OSError(f"no writable folder for the compiled kernels ({last_error})")


if __name__ == "__main__":  # pragma: no cover
    build()
