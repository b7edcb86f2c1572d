"""Seeded noise streams indexed by sample number, drawn from numpy in blocks.

Every sensor owns its own numpy Generator (PCG64), spawned from one SeedSequence(seed), so
the sensors' noises are independent and adding a sensor never changes another's stream.
Row k of a stream is the k-th group of `dim` standard normals the generator produces;
numpy fills blocks row-major and a Generator's output does not depend on how it is split
into calls, so row k is the same whatever the block size and whatever the communication
step that asks for it. Blocks are converted to Python lists once (tolist) so that the
per-sample hot path reads plain floats.

The compiled kernel (kernel.py) reads a block's float64 buffer in place instead: `block(k)`
draws exactly what `row(k)` would and keeps the numpy array as the rows. A stream pickles its
rows as the list either way, so a saved state does not depend on who ran it.
"""
from __future__ import annotations

import numpy as np

# Order of the streams spawned from the seed: append new streams at the end only, so that
# existing ones keep their values.
STREAMS = ("gyro_white", "gyro_rrw", "mag", "css", "gnss", "tach", "st")

BLOCK = 1024  # samples per numpy draw: any value gives the same rows (see module docstring)


def spawn_generators(seed: int) -> dict[str, np.random.Generator]:
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.Generator(np.random.PCG64(ss)) for name, ss in zip(STREAMS, children)}


def _rows_as_list(self):
    """The (None, slots) state pickle takes of a slotted object, with the rows as a list."""
    state = {name: getattr(self, name) for name in self.__slots__}
    if isinstance(state["_rows"], np.ndarray):
        state["_rows"] = state["_rows"].tolist()
    return None, state


class GaussianStream:
    """Rows of `dim` independent N(0, 1) values, row k for sample k; k never decreases."""

    __slots__ = ("_gen", "_dim", "_block", "_rows", "_base", "_end")

    def __init__(self, gen: np.random.Generator, dim: int, block: int = BLOCK):
        self._gen, self._dim, self._block = gen, dim, block
        self._rows: list = []
        self._base = self._end = 0  # rows cover samples [_base, _end)

    def row(self, k: int) -> list[float]:
        if k >= self._end:
            self._advance(k)
        return self._rows[k - self._base]

    def _advance(self, k: int):
        self._rows = self._draw(k).tolist()

    def _draw(self, k: int) -> np.ndarray:
        # skip whole blocks without converting them, then draw the block holding k
        while k >= self._end + self._block:
            self._gen.standard_normal((self._block, self._dim))
            self._end += self._block
        rows = self._gen.standard_normal((self._block, self._dim))
        self._base, self._end = self._end, self._end + self._block
        return rows

    def block(self, k: int) -> np.ndarray:
        """The kernel's row(k): the block holding k (k >= the end of the current one) as a
        C-contiguous float64 array of `dim` columns, kept as the rows."""
        self._rows = rows = self._draw(k)
        return rows

    __getstate__ = _rows_as_list


class RandomWalk:
    """x_k = x_0 + sum_{j<k} sigma_step w_j with w_j ~ N(0, I): a discrete Wiener process.

    The partial sums are accumulated sequentially across blocks (numpy's cumsum is a
    sequential add, the carry is prepended), so x_k does not depend on the block size.
    """

    __slots__ = ("_gen", "_sigma", "_block", "_rows", "_base", "_end", "_carry")

    def __init__(self, gen: np.random.Generator, x0, sigma_step: float, block: int = BLOCK):
        self._gen, self._sigma, self._block = gen, sigma_step, block
        self._carry = np.array(x0, dtype=float)  # x at sample _end
        self._rows: list = []
        self._base = self._end = 0

    def row(self, k: int) -> list[float]:
        if k >= self._end:
            self._rows = self._draw(k).tolist()
        return self._rows[k - self._base]

    def _draw(self, k: int) -> np.ndarray:
        while k >= self._end:
            w = self._gen.standard_normal((self._block, self._carry.size)) * self._sigma
            x = np.cumsum(np.vstack([self._carry, w]), axis=0)
            rows = x[:-1]
            self._carry = x[-1]
            self._base, self._end = self._end, self._end + self._block
        return rows

    def block(self, k: int) -> np.ndarray:
        """As GaussianStream.block (x[:-1] of the block's cumsum: a C-contiguous view)."""
        self._rows = rows = self._draw(k)
        return rows

    __getstate__ = _rows_as_list

