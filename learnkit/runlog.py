"""Run logs: one CSV row per logged step (always) and TensorBoard scalars (when the
``tensorboard`` package is installed; the ``train`` extra brings it).

The CSV is appended to, so a resumed run continues the same file; its header is the union
of the keys seen first. ``RunLog`` is a context manager that closes both.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from types import TracebackType
from typing import Any

__all__ = ["RunLog"]


class RunLog:
    def __init__(self, out_dir: str | Path, *, tensorboard: bool = True) -> None:
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.csv_path = self.dir / "log.csv"
        self._fields: list[str] | None = None
        if self.csv_path.exists() and self.csv_path.stat().st_size:
            with self.csv_path.open() as fh:
                self._fields = next(csv.reader(fh), None)
        self._tb = None
        if tensorboard:
            try:
                from torch.utils.tensorboard import SummaryWriter
            except ImportError:  # tensorboard not installed: CSV only
                self._tb = None
            else:
                self._tb = SummaryWriter(str(self.dir / "tb"))

    @property
    def has_tensorboard(self) -> bool:
        return self._tb is not None

    def log(self, step: int, **values: Any) -> None:
        row = {"step": step, **values}
        if self._fields is None:
            self._fields = list(row)
            with self.csv_path.open("w", newline="") as fh:
                csv.writer(fh).writerow(self._fields)
        with self.csv_path.open("a", newline="") as fh:
            csv.writer(fh).writerow([row.get(k, "") for k in self._fields])
        if self._tb is not None:
            for k, v in values.items():
                if isinstance(v, (int, float)) and math.isfinite(float(v)):
                    self._tb.add_scalar(k, float(v), step)

    def close(self) -> None:
        if self._tb is not None:
            self._tb.close()
            self._tb = None

    def __enter__(self) -> RunLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
