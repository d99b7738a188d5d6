"""Recording a run: every signal at every row, in float64 blocks, in memory or streamed to a file.

The master hands the recorder the list of current signal values at each row
(:meth:`Recorder.record`, the observer hook ``sampled``).  Rows are copied into
a C buffer of doubles (``array("d").extend``: no Python float is kept) and
every ``block_rows`` rows packed into a ``float64`` block.  In memory (the default) the
blocks are kept and joined at the end (8 bytes per value).  With ``path`` (or
``stream=True``: a temporary file removed with the store) each block is
written to the file as it fills -- one row is the tick then every value, as
little-endian float64 -- so the memory of a run does not grow with its length;
the file's columns are read back block by block (:meth:`FileStore.blocks`).

:meth:`Recorder.store` gives what a :class:`~pyco.results.Result` reads: a
:class:`ColumnStore` (arrays in memory) or a :class:`FileStore`, which offer the
same small interface: ``names``, ``len``, ``ticks()``, ``column(name)``,
``last(name)``, ``last_tick()`` and ``blocks(names, rows)``.
"""

from __future__ import annotations

import os
import tempfile
import weakref
from array import array
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO

import numpy as np

from .errors import ResourceError
from .leftovers import recording_temp_prefix

_F8 = np.dtype("<f8")


class ColumnStore:
    """The signals of a run as in-memory arrays (ticks and one array per name)."""

    def __init__(self, ticks, columns: Mapping[str, np.ndarray]):
        self._ticks = np.asarray(ticks, dtype=np.int64)
        self._columns = dict(columns)
        self.names = list(self._columns)

    def __len__(self) -> int:
        return len(self._ticks)

    def ticks(self) -> np.ndarray:
        return self._ticks

    def column(self, name: str) -> np.ndarray:
        return self._columns[name]

    def last(self, name: str):
        return self._columns[name][-1]

    def last_tick(self) -> int:
        return int(self._ticks[-1])

    def blocks(self, names: Sequence[str], rows: int) -> Iterator[tuple[np.ndarray, list[np.ndarray]]]:
        """``(ticks, [column, ...])`` of ``rows`` rows at a time."""
        for lo in range(0, len(self), rows):
            yield self._ticks[lo : lo + rows], [self._columns[n][lo : lo + rows] for n in names]


class FileStore:
    """The signals of a run in a file of float64 rows ``[tick, value, ...]``, read block by block."""

    def __init__(self, path, names: Sequence[str], rows: int, *, remove: bool = False):
        self.path = Path(path)
        self.names = list(names)
        self._index = {n: i + 1 for i, n in enumerate(self.names)}
        self._width = len(self.names) + 1
        self._rows = rows
        self._finalizer = weakref.finalize(self, _unlink, str(self.path)) if remove else None

    def __len__(self) -> int:
        return self._rows

    def _read(self, lo: int, rows: int) -> np.ndarray:
        with open(self.path, "rb") as f:
            f.seek(lo * self._width * 8)
            block = np.fromfile(f, dtype=_F8, count=rows * self._width)
        return block.reshape(-1, self._width)

    def ticks(self) -> np.ndarray:
        return np.concatenate([b[:, 0] for b in self._raw_blocks(65536)] or [np.zeros(0)]).astype(np.int64)

    def column(self, name: str) -> np.ndarray:
        i = self._index[name]
        return np.concatenate([b[:, i] for b in self._raw_blocks(65536)] or [np.zeros(0)])

    def last(self, name: str):
        return self._read(self._rows - 1, 1)[0, self._index[name]]

    def last_tick(self) -> int:
        return int(self._read(self._rows - 1, 1)[0, 0])

    def _raw_blocks(self, rows: int) -> Iterator[np.ndarray]:
        for lo in range(0, self._rows, rows):
            yield self._read(lo, min(rows, self._rows - lo))

    def blocks(self, names: Sequence[str], rows: int) -> Iterator[tuple[np.ndarray, list[np.ndarray]]]:
        """``(ticks, [column, ...])`` of ``rows`` rows at a time."""
        idx = [self._index[n] for n in names]
        for b in self._raw_blocks(rows):
            yield b[:, 0].astype(np.int64), [b[:, i] for i in idx]

    def remove(self) -> None:
        """Remove the file now (a temporary store also removes it when collected)."""
        if self._finalizer is not None:
            self._finalizer()
        else:
            _unlink(str(self.path))


def _unlink(path: str) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


class Recorder:
    """Records ``(tick, values)`` rows of a fixed set of signals; an observer of the master.

    Parameters
    ----------
    block_rows : int
        Rows per numeric block (default 4096).
    path : path-like, optional
        Stream every block to this file as it fills (see the module docstring).
    stream : bool
        Stream to a temporary file (in the temp folder), removed with the store.
    """

    __slots__ = ("block_rows", "names", "_blocks", "_tick_blocks", "_rows", "_ticks", "_path", "_file", "_n", "_temp")

    def __init__(self, block_rows: int = 4096, *, path=None, stream: bool = False):
        if not (isinstance(block_rows, int) and block_rows > 0):
            raise ValueError(f"block_rows must be a positive integer, got {block_rows!r}")
        self.block_rows = block_rows
        self.names: list[str] = []
        self._blocks: list[np.ndarray] = []
        self._tick_blocks: list[np.ndarray] = []
        self._rows = array("d")
        self._ticks = array("q")
        self._path = None if path is None else Path(path)
        self._temp = stream and path is None
        self._file: IO[bytes] | None = None
        self._n = 0

    def start(self, names, ticks_per_second: int | None = None) -> None:
        """Begin a recording of the signals ``names`` (called by the master)."""
        self.names = list(names)
        self._blocks, self._tick_blocks, self._n = [], [], 0
        self._rows, self._ticks = array("d"), array("q")
        self._close()
        if self._temp:
            self._path = None

    @property
    def streaming(self) -> bool:
        return self._temp or self._path is not None

    def _open(self) -> None:
        """Open the file at the first block (so nothing is made before the run has rows)."""
        if self._temp:
            folder = tempfile.gettempdir()
            try:
                # the pid in the name: a later run removes the file if this process is killed (pyco.leftovers)
                fd, name = tempfile.mkstemp(prefix=recording_temp_prefix(), suffix=".f64")
            except OSError as exc:
                reason = os.strerror(exc.errno).lower() if exc.errno else str(exc)
                raise ResourceError(
                    f"cannot write the recording into the temp folder {folder}: {reason} "
                    "(free some space there or set TMPDIR to a writable folder)"
                ) from None
            self._path = Path(name)
            self._file = os.fdopen(fd, "wb")
        else:
            assert self._path is not None
            self._file = open(self._path, "wb")  # noqa: SIM115 (kept open across the run, closed by store())

    def record(self, tick: int, values: list) -> None:
        """Store the values of every signal at ``tick`` (a copy is taken)."""
        self._rows.extend(values)
        self._ticks.append(tick)
        if len(self._ticks) >= self.block_rows:
            self._pack()

    @property
    def sampled(self):
        """The observer hook (:mod:`pyco.master.observers`): :meth:`record` with its buffers bound
        (read after :meth:`start`; the buffers are emptied in place, never replaced, during a recording)."""
        rows, ticks, block_rows, pack = self._rows, self._ticks, self.block_rows, self._pack

        def sampled(tick: int, values: list) -> None:
            rows.extend(values)
            ticks.append(tick)
            if len(ticks) >= block_rows:
                pack()

        return sampled

    def finish(self) -> None:
        """Pack the last rows (and flush them to the file when streaming)."""
        self._pack()
        if self._file is not None:
            try:
                self._file.flush()
            except OSError as exc:
                if exc.filename is None and self._path is not None:
                    exc.filename = str(self._path)
                raise

    def _pack(self) -> None:
        if not self._ticks:
            return
        ticks = np.array(self._ticks, dtype=np.int64)
        block = np.array(self._rows, dtype=np.float64).reshape(len(ticks), len(self.names))
        del self._rows[:], self._ticks[:]
        self._n += len(ticks)
        if not self.streaming:
            self._blocks.append(block)
            self._tick_blocks.append(ticks)
            return
        if self._file is None:
            self._open()
        assert self._file is not None
        width = block.shape[1] + 1
        out = np.empty((len(ticks), width), dtype=_F8)
        out[:, 0] = ticks
        out[:, 1:] = block
        try:
            self._file.write(out.data)  # not tofile: its OSError has no errno (a file size limit: "oserror")
        except OSError as exc:
            if exc.filename is None and self._path is not None:
                exc.filename = str(self._path)
            raise

    def abort(self) -> None:
        """The run failed: close and remove a streamed file (nothing half-written is left)."""
        self._close()
        if self.streaming and self._path is not None:
            _unlink(str(self._path))
        if self._temp:
            self._path = None
        self._rows, self._ticks = array("d"), array("q")

    def _close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __len__(self) -> int:
        return self._n + len(self._ticks)

    @property
    def nbytes(self) -> int:
        """Bytes held in numeric blocks in memory."""
        return sum(b.nbytes for b in self._blocks) + sum(b.nbytes for b in self._tick_blocks)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ticks, data)``: int64 ticks and a float64 array of shape (rows, signals) (in memory)."""
        if self.streaming:
            self.finish()
            st = self.store()
            return st.ticks(), np.column_stack([st.column(n) for n in self.names]) if self.names else np.zeros((0, 0))
        self._pack()
        n = len(self.names)
        if not self._blocks:
            return np.zeros(0, np.int64), np.zeros((0, n))
        if len(self._blocks) > 1:
            self._blocks = [np.concatenate(self._blocks)]
            self._tick_blocks = [np.concatenate(self._tick_blocks)]
        return self._tick_blocks[0], self._blocks[0]

    def store(self) -> ColumnStore | FileStore:
        """What a :class:`~pyco.results.Result` reads (the recording is finished first)."""
        self.finish()
        if self.streaming:
            if self._file is None:  # no block yet: an empty file
                self._open()
            self._close()
            assert self._path is not None
            return FileStore(self._path, self.names, self._n, remove=self._temp)
        ticks, data = self.arrays()
        return ColumnStore(ticks, {n: data[:, i] for i, n in enumerate(self.names)})
