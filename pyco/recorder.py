"""Recording a run: every signal at every event, in preallocated numeric blocks.

The master hands the recorder the list of current signal values at each event
(:meth:`Recorder.record`).  Rows are staged in a Python list of at most
``block_rows`` rows and then packed into a ``float64`` block, so a long run
costs 8 bytes per value (a list of Python floats costs about 32) while the hot
path stays a list append.  :meth:`Recorder.arrays` joins the blocks.
"""

from __future__ import annotations

import numpy as np


class Recorder:
    """Stores ``(tick, values)`` rows of a fixed set of signals.

    Parameters
    ----------
    block_rows : int
        Rows per numeric block (default 4096).
    """

    __slots__ = ("block_rows", "names", "_blocks", "_tick_blocks", "_rows", "_ticks")

    def __init__(self, block_rows: int = 4096):
        if not (isinstance(block_rows, int) and block_rows > 0):
            raise ValueError(f"block_rows must be a positive integer, got {block_rows!r}")
        self.block_rows = block_rows
        self.names: list[str] = []
        self._blocks: list[np.ndarray] = []
        self._tick_blocks: list[np.ndarray] = []
        self._rows: list[list[float]] = []
        self._ticks: list[int] = []

    def start(self, names) -> None:
        """Begin a recording of the signals ``names`` (called by the master)."""
        self.names = list(names)
        self._blocks, self._tick_blocks, self._rows, self._ticks = [], [], [], []

    def record(self, tick: int, values: list) -> None:
        """Store the values of every signal at ``tick`` (a copy is taken)."""
        self._rows.append(values[:])
        self._ticks.append(tick)
        if len(self._rows) >= self.block_rows:
            self._pack()

    def _pack(self) -> None:
        if self._rows:
            self._blocks.append(np.array(self._rows, dtype=np.float64))
            self._tick_blocks.append(np.array(self._ticks, dtype=np.int64))
            self._rows, self._ticks = [], []

    def __len__(self) -> int:
        return sum(len(b) for b in self._tick_blocks) + len(self._ticks)

    @property
    def nbytes(self) -> int:
        """Bytes held in numeric blocks."""
        return sum(b.nbytes for b in self._blocks) + sum(b.nbytes for b in self._tick_blocks)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ticks, data)``: int64 ticks and a float64 array of shape (rows, signals)."""
        self._pack()
        n = len(self.names)
        if not self._blocks:
            return np.zeros(0, np.int64), np.zeros((0, n))
        if len(self._blocks) > 1:
            self._blocks = [np.concatenate(self._blocks)]
            self._tick_blocks = [np.concatenate(self._tick_blocks)]
        return self._tick_blocks[0], self._blocks[0]
