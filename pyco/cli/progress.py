"""Progress of long commands: a tqdm bar on a terminal, a plain line every few seconds otherwise.

Logs and CI output get no carriage returns: when stderr is not a terminal, a line
``pyco: <what>: <done>/<total> <unit> (<percent>%, <elapsed> s)`` is printed at
most every ``every`` seconds, and once at the end.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """``update(done)`` with an absolute count; ``close()`` at the end (also used as a context manager)."""

    def __init__(self, total: float, desc: str, unit: str, *, every: float = 5.0, stream=None, fmt: str = "g"):
        self.total, self.desc, self.unit, self.every, self.fmt = total, desc, unit, every, fmt
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0.0
        self.t0 = time.monotonic()
        self.last = self.t0
        self.bar = None
        isatty = getattr(self.stream, "isatty", None)
        if isatty is not None and isatty():
            from tqdm import tqdm

            from ..errors import printable

            self.bar = tqdm(
                total=total,
                desc=printable(desc),
                unit=unit,
                leave=False,
                file=self.stream,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} [{elapsed}<{remaining}]",
            )

    def update(self, done: float) -> None:
        if self.bar is not None:
            self.bar.update(done - self.bar.n)
        else:
            now = time.monotonic()
            if now - self.last >= self.every:
                self.last = now
                self._line(done)
        self.done = done

    def _line(self, done) -> None:
        pct = 100.0 * done / self.total if self.total else 100.0
        from ..errors import printable

        try:
            print(
                f"pyco: {printable(self.desc)}: {done:{self.fmt}}/{self.total:{self.fmt}} {self.unit} ({pct:.0f} %, "
                f"{time.monotonic() - self.t0:.0f} s)",
                file=self.stream,
                flush=True,
            )
        except (OSError, ValueError, AttributeError):  # a stderr that is closed, a full device
            pass

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif time.monotonic() - self.t0 >= self.every:  # a short job prints nothing
            self._line(self.done)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class RunsMeter:
    """A ``progress(done, total)`` callback for sweeps: the :class:`Progress` is made on the first call
    (the total is known only then) and closed when the ``with`` block ends."""

    def __init__(self, desc: str):
        self.desc = desc
        self.progress: Progress | None = None

    def __call__(self, done: float, total: float) -> None:
        if self.progress is None:
            self.progress = Progress(total, self.desc, "runs", fmt="d")
        self.progress.update(done)

    def close(self) -> None:
        if self.progress is not None:
            self.progress.close()
            self.progress = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
