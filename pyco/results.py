"""Results of a co-simulation: named, unit-tagged arrays with their metadata.

A :class:`Result` holds the time of every event and the value of every signal
at that event (``result["plant.z"]``), the discrete events reported by the
components (detections, phase changes), why the run stopped, and metadata
(scenario, seed, FMU instantiation token, package version).  Short names
(``result["z"]``) are available through :attr:`Result.aliases`.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from ._version import __version__


def write_atomic(path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"newline": "", "encoding": "utf-8"})) as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def jsonable(v):
    """``v`` with numpy scalars made Python numbers, non-finite floats ``None`` and keys strings."""
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    return v


class Result:
    """The recording of one run.

    Attributes
    ----------
    time : numpy.ndarray
        Event times in seconds (exact: ``ticks / ticks_per_second``).
    ticks : numpy.ndarray
        Event times in integer ticks.
    signals : dict[str, numpy.ndarray]
        Value of every signal at every event, by full name (``"plant.z"``).
    units : dict[str, str]
    events : list of (time, component, kind, details)
    stop_reason : str
        ``end_time``, ``touchdown``, ``detector``, ``final_landing``, ``converged`` or ``error``.
    error : dict or None
        ``message, time, component, signal`` when ``stop_reason == "error"``.
    metadata : dict
    aliases : dict[str, str]
        Short name -> full signal name, e.g. ``{"z": "plant.z"}``.
    """

    def __init__(self, ticks, ticks_per_second, signals, units, *, events=(), stop_reason=None,
                 error=None, metadata=None, aliases=None):
        self.ticks = np.asarray(ticks, dtype=np.int64)
        self.ticks_per_second = int(ticks_per_second)
        self.time = self.ticks / self.ticks_per_second
        self.signals = dict(signals)
        self.units = dict(units)
        self.events = list(events)
        self.stop_reason = stop_reason
        self.error = error
        self.metadata = {"package_version": __version__, **(metadata or {})}
        self.aliases = dict(aliases or {})

    @classmethod
    def from_rows(cls, ticks, ticks_per_second, rows, names, units, **kw):
        data = np.array(rows, dtype=float).reshape(len(rows), len(names))
        signals = {n: data[:, i] for i, n in enumerate(names)}
        return cls(ticks, ticks_per_second, signals, units, **kw)

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        if name in self.signals:
            return self.signals[name]
        if name in self.aliases:
            return self.signals[self.aliases[name]]
        raise KeyError(f"no signal {name!r}; known: {', '.join(self.columns())}")

    def __contains__(self, name):
        return name == "time" or name in self.signals or name in self.aliases

    def __len__(self):
        return len(self.time)

    def columns(self) -> list[str]:
        """Column names of :meth:`to_csv`: aliases first, then every other signal."""
        aliased = set(self.aliases.values())
        return list(self.aliases) + [n for n in self.signals if n not in aliased]

    def unit(self, name: str) -> str:
        return self.units.get(self.aliases.get(name, name), "")

    def at_samples(self, name: str, period: float, offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Times and values of ``name`` at the instants ``offset + k period``."""
        step = round(period * self.ticks_per_second)
        first = round(offset * self.ticks_per_second)
        mask = (self.ticks >= first) & ((self.ticks - first) % step == 0)
        # the first row of a tick is the one recorded when the components fired
        t = self.ticks[mask]
        keep = np.concatenate(([True], np.diff(t) > 0)) if len(t) else np.zeros(0, bool)
        return self.time[mask][keep], self[name][mask][keep]

    # -- export ---------------------------------------------------------------------
    def to_csv(self, path=None) -> str:
        """Write (atomically) or return the time series: ``time`` first, then :meth:`columns`."""
        cols = self.columns()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["time"] + cols)
        w.writerow(["s"] + [self.unit(c) for c in cols])
        arrays = [self.time] + [self[c] for c in cols]
        for row in zip(*arrays):
            w.writerow([repr(float(v)) for v in row])
        text = buf.getvalue()
        if path is not None:
            write_atomic(path, text)
        return text

    def event_times(self, kind: str) -> list:
        return [e for e in self.events if e[2] == kind]

    def summary(self) -> dict:
        """Stop reason, end time, detection (time, height, gain) and final values."""
        s = {"stop_reason": self.stop_reason, "end_time": float(self.time[-1]) if len(self) else 0.0}
        if self.error:
            s["error"] = self.error
        det = self.event_times("detection")
        if det:
            t, comp, kind, d = det[0]
            s["detection_time"] = t
            s["detection_height"] = d.get("height")
            s["detection_gain"] = d.get("gain")
        for key in ("z", "vz", "gain", "cov", "thrust", "theta_z", "x", "vx"):
            if key in self:
                s[f"final_{'height' if key == 'z' else key}"] = float(self[key][-1])
        phases = [{"time": e[0], **e[3]} for e in self.events if e[2] == "phase"]
        if phases:
            s["phases"] = phases
        conv = self.event_times("converged")
        if conv:
            s["converged_time"] = conv[0][0]
            s.update({f"converged_{k}": v for k, v in conv[0][3].items()})
        s["events"] = len(self.events)
        s["samples"] = len(self)
        s["metadata"] = self.metadata
        return jsonable(s)

    def write_summary(self, path) -> dict:
        s = self.summary()
        write_atomic(path, json.dumps(s, indent=2, sort_keys=False) + "\n")
        return s

    def plot(self, path=None, **kw):
        """Height, theta (true and measured), thrust, covariance and gain over time."""
        from .plots import plot_result

        return plot_result(self, path, **kw)
