"""Recorded signals, streamed to CSV while the run goes, and read back as a structured array.

The CSV is written row by row to `signals.csv.part` (flushed every `flush_rows` rows, so a
long run holds one row in memory and a crash loses at most those rows) and renamed to
`signals.csv` when closed. Reals are written with repr (shortest round-trip text), so reading
the file back gives the recorded doubles bit for bit; Integers and Booleans as integers.
"""
from __future__ import annotations

import csv
import warnings
from pathlib import Path

import numpy as np

_DTYPES = {"Real": np.float64, "Integer": np.int32, "Enumeration": np.int32, "Boolean": np.bool_}
# Mean bytes of one value in signals.csv, its separator included, measured on full runs of
# conasat-nominal, goliat-case1 and conasat-acquisition (Reals 15.1 to 17.8 bytes, the repr of
# the doubles the models give; Integers and Booleans one digit): for estimate_bytes
BYTES_PER_VALUE = {"Real": 18, "Integer": 2, "Enumeration": 2, "Boolean": 2}


class CsvRecorder:
    def __init__(self, path: Path, columns: list[str], flush_rows: int = 1000):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.columns = columns
        self.rows = 0
        self._flush_rows = flush_rows
        self._f = open(self.part, "w", newline="")
        self._f.write(",".join(["time", *columns]) + "\n")

    def write(self, time: float, texts) -> None:
        self._f.write(repr(time) + "," + ",".join(texts) + "\n")
        self.rows += 1
        if self.rows % self._flush_rows == 0:
            self._f.flush()

    def close(self) -> Path:
        if not self._f.closed:
            self._f.close()
            self.part.replace(self.path)
        return self.path


def estimate_bytes(types: list[str], rows: int) -> int:
    """About how many bytes `rows` rows of columns of the FMI `types` (time included) take."""
    return rows * sum(BYTES_PER_VALUE[t] for t in types)


def read_signals(path: Path, types: dict[str, str] | None = None) -> np.ndarray:
    """The CSV as a structured array: field `time` and one field per column, typed by
    `types` (column -> FMI type; Real when absent). numpy's loadtxt parses in C, in chunks,
    and rounds correctly, so the doubles come back bit for bit and the memory is the array's
    (a 10-orbit run: 32 MB, where lists of strings took over 400 MB)."""
    types = types or {}
    with open(path, newline="") as f:
        header = next(csv.reader(f))
        with warnings.catch_warnings():  # a run stopped before its first row: no data, no warning
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(f, delimiter=",", dtype=np.float64, ndmin=2).reshape(-1, len(header))
    dtype = [(name, _DTYPES[types.get(name, "Real")]) for name in header]
    out = np.empty(len(table), dtype=dtype)
    for k, (name, dt) in enumerate(dtype):
        out[name] = table[:, k] if dt is np.float64 else table[:, k].astype(dt)
    return out
