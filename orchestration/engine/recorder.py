"""Recorded signals, streamed to CSV while the run goes and kept for the run's result.

The CSV is written block by block to `signals.csv.part` (flushed every `flush_rows` rows, so a
crash loses at most those) and renamed to `signals.csv` when closed. Reals are written as their
shortest round-trip text (orjson's, which is repr's digits 15 times faster: a 5-hour run at 1 s
took 1.2 s with repr), so reading the file back gives the recorded doubles bit for bit; Integers
and Booleans as integers. The recorder also keeps the rows it wrote, so the run's KPIs and
report need not parse the file again (`signals`).
"""
from __future__ import annotations

import csv
import warnings
from pathlib import Path

import numpy as np
import orjson

_DTYPES = {"Real": np.float64, "Integer": np.int32, "Enumeration": np.int32, "Boolean": np.bool_}
# Mean bytes of one value in signals.csv, its separator included, measured on full runs of
# conasat-nominal, goliat-case1 and conasat-acquisition (Reals 15.1 to 17.8 bytes, the repr of
# the doubles the models give; Integers and Booleans one digit): for estimate_bytes
BYTES_PER_VALUE = {"Real": 18, "Integer": 2, "Enumeration": 2, "Boolean": 2}


class CsvRecorder:
    """Columns `columns` (time first, implied) of FMI `types` (Real where not given)."""

    def __init__(self, path: Path, columns: list[str], types: list[str] | None = None, flush_rows: int = 1000):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.columns = columns
        self.types = ["Real", *(types or ["Real"] * len(columns))]
        self._ints = [k for k, t in enumerate(self.types) if t != "Real"]
        self.rows = 0
        self._blocks: list[np.ndarray] = []
        self._flush_rows, self._unflushed = flush_rows, 0
        self._f = open(self.part, "wb")
        self._f.write((",".join(["time", *columns]) + "\n").encode())

    def write(self, times, values) -> None:
        """Rows: `times` (n,) and `values` (n, columns) as doubles, Integers and Booleans too
        (exact: they are 32-bit)."""
        block = np.column_stack((np.asarray(times, np.float64), np.asarray(values, np.float64)))
        self._f.write(_csv_text(block, self._ints))
        self._blocks.append(block)
        self.rows += len(block)
        self._unflushed += len(block)
        if self._unflushed >= self._flush_rows:
            self._f.flush()
            self._unflushed = 0

    def close(self) -> Path:
        if not self._f.closed:
            self._f.close()
            self.part.replace(self.path)
        return self.path

    @property
    def signals(self) -> np.ndarray:
        """The rows written, as read_signals gives them from the file."""
        table = np.concatenate(self._blocks) if self._blocks else np.empty((0, len(self.types)))
        self._blocks = [table]     # one block from now on, so the pieces' memory goes
        return _structured(table, ["time", *self.columns], self.types)


def _csv_text(block: np.ndarray, ints: list[int]) -> bytes:
    if not np.isfinite(block).all():   # orjson writes null for nan and both infinities
        return "".join(",".join(str(int(v)) if k in ints else repr(v) for k, v in enumerate(row)) + "\n"
                       for row in block.tolist()).encode()
    rows = block.tolist()
    if ints:
        for row in rows:
            for k in ints:
                row[k] = int(row[k])
    return orjson.dumps(rows)[2:-2].replace(b"],[", b"\n") + b"\n" if rows else b""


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
    return _structured(table, header, [types.get(name, "Real") for name in header])


def _structured(table: np.ndarray, names: list[str], types: list[str]) -> np.ndarray:
    dtype = [(name, _DTYPES[t]) for name, t in zip(names, types)]
    out = np.empty(len(table), dtype=dtype)
    for k, (name, dt) in enumerate(dtype):
        out[name] = table[:, k] if dt is np.float64 else table[:, k].astype(dt)
    return out
