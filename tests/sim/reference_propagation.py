"""The layer solver's propagation rounds in numpy: the reference of the compiled rounds
(:func:`fold_env.sim.layers._propagate`, compared in ``test_propagation.py``).

This is the numpy code :class:`~fold_env.sim.layers.LayerSolver` ran until December 2026,
unchanged, as a subclass that puts it back.
"""

from __future__ import annotations

import numpy as np
from reference_numpy_helpers import csr_index

from fold_env.sim.layers import LayerSolver, _ConflictError


class NumpyPropagationSolver(LayerSolver):
    def _set(self, var: np.ndarray, value: np.ndarray) -> np.ndarray:
        """Assign (vectorized) and update the codes; returns the touched constraints."""
        self.vals[var] = value
        idx, owner = csr_index(self._vc_off, var)
        if len(idx) == 0:
            return idx
        cons = self._vc_idx[idx]
        np.add.at(self.code, cons, np.where(value[owner] > 0, self._occ_wp[idx], self._occ_wm[idx]))
        mark = np.zeros(len(self.code), dtype=bool)
        mark[cons] = True
        return np.flatnonzero(mark)

    def propagate(self, touched: np.ndarray) -> np.ndarray:
        """Propagate from the constraints ``touched`` by the latest assignments; returns
        every variable assigned on the way. Raises :class:`_ConflictError` (state left as is)."""
        tab = self._tab
        reason = self.reason
        out: list[np.ndarray] = []
        cons = touched
        while len(cons):
            code = self.code[cons]
            bad = tab.conflict[code]
            if bad.any():
                raise _ConflictError(cons[bad].tolist())
            imp = tab.implied[code]
            r, c = np.nonzero(imp)
            if len(r) == 0:
                break
            v = self._lit_var[cons[r], c]
            val = imp[r, c] * self._lit_sign[cons[r], c]
            uv, first = np.unique(v, return_index=True)
            uval = val[first]
            if len(uv) < len(v):
                clash = val != uval[np.searchsorted(uv, v)]
                if clash.any():
                    k = int(np.flatnonzero(clash)[0])
                    other = int(first[np.searchsorted(uv, v[k])])
                    raise _ConflictError([int(cons[r[k]]), int(cons[r[other]])], var=int(v[k]))
            reason[uv] = cons[r[first]]
            out.append(uv)
            cons = self._set(uv, uval)
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int64)
