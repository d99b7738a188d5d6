"""Results of a co-simulation: named, unit-tagged arrays with their metadata.

A :class:`Result` holds the time of every event and the value of every signal
at that event (``result["plant.z"]``), the discrete events reported by the
components (detections, phase changes, convergence), why the run stopped, the
system's main signals under short names (``result["z"]``,
``result["thrust"]``), the main settings, and metadata (scenario, seed,
overrides, FMU instantiation token, package version).  What a result contains
is declared by the system that produced it, so :meth:`Result.summary` and
:meth:`Result.plot` work for any system and show what it has.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import IO, Any

import numpy as np

from ._version import __version__


def _name_the_file(exc: BaseException, path: Path) -> None:
    """An OSError of a write (``ENOSPC`` from ``write``/``close``) names no file: name the one written."""
    if isinstance(exc, OSError) and exc.filename is None:
        exc.filename = str(path)


def write_atomic(path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace`` (mode 0644)."""
    write_chunks_atomic(path, [data])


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


#: derived main signals: name -> (numerator, denominator, unit); the paper's observables
DERIVED = {"theta_z": ("vz", "z", "1/s"), "theta_x": ("vx", "z", "1/s")}
#: main signals whose final value the summary reports, and the key it uses
FINAL = {
    "z": "final_height",
    "vz": "final_vz",
    "gain": "final_gain",
    "cov": "final_cov",
    "thrust": "final_thrust",
    "theta_z": "final_theta_z",
    "x": "final_x",
    "vx": "final_vx",
}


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
        ``end_time``, ``touchdown``, ``detector``, ``final_landing``, ``converged``, ``runaway``
        (the run left its experiment's envelope: :mod:`pyco.components.envelope`) or ``error``.
    error : dict or None
        ``message, time, component, signal`` when ``stop_reason == "error"``.
    main : dict[str, str]
        The main signals: short name -> full signal name (``{"z": "plant.z"}``).
    aliases : dict[str, str]
        Other names of signals (a zero-delay connection target -> its source).
    parameters : dict
        The main settings of the system (effective values).
    metadata : dict
    """

    def __init__(
        self,
        ticks,
        ticks_per_second,
        signals,
        units,
        *,
        events=(),
        stop_reason=None,
        error=None,
        metadata=None,
        main=None,
        aliases=None,
        parameters=None,
    ):
        self.ticks = np.asarray(ticks, dtype=np.int64)
        self.ticks_per_second = int(ticks_per_second)
        self.time = self.ticks / self.ticks_per_second
        self.signals = dict(signals)
        self.units: dict[str, str] = dict(units)
        self.events = list(events)
        self.stop_reason = stop_reason
        self.error = error
        self.metadata = {"package_version": __version__, **(metadata or {})}
        self.aliases = dict(aliases or {})
        self.parameters = dict(parameters or {})
        main = dict(main) if main is not None else {}
        ordered: dict[str, str] = {}
        for alias, sig in main.items():
            ordered[alias] = sig
            for name, (num, den, unit) in DERIVED.items():
                if num == alias and den in main and name not in main:
                    derived = f"derived.{name}"
                    with np.errstate(divide="ignore", invalid="ignore"):
                        self.signals[derived] = self._full(main[num]) / self._full(main[den])
                    self.units[derived] = unit
                    ordered[name] = derived
        self.main = ordered

    def _full(self, name: str) -> np.ndarray:
        name = self.aliases.get(name, name)
        return self.signals[name]

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.time
        if name in self.main:
            return self._full(self.main[name])
        if name in self.signals:
            return self.signals[name]
        if name in self.aliases:
            return self.signals[self.aliases[name]]
        raise KeyError(f"no signal {name!r}; known: {', '.join(self.columns())}")

    def __contains__(self, name) -> bool:
        return name == "time" or name in self.main or name in self.signals or name in self.aliases

    def __len__(self) -> int:
        return len(self.time)

    def columns(self) -> list[str]:
        """Column names of :meth:`to_csv`: the main signals, then every other signal."""
        shown = {self.aliases.get(s, s) for s in self.main.values()}
        return list(self.main) + [n for n in self.signals if n not in shown]

    def unit(self, name: str) -> str:
        full = self.main.get(name, name)
        return self.units.get(self.aliases.get(full, full), self.units.get(full, ""))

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
    def to_csv(self, path=None, *, chunk_rows: int = 4096) -> str | None:
        """The time series as CSV: one header row (``time`` and :meth:`columns`), then floats.

        With ``path``, the file is written atomically in chunks (the text is never
        held whole) and None is returned; without, the text is returned.
        Units are in :attr:`units` and the summary, not in the file.
        """
        cols = self.columns()
        arrays = [self.time] + [self[c] for c in cols]
        header = ",".join(["time"] + [_csv_name(c) for c in cols]) + "\n"

        def chunks():
            yield header
            n = len(self)
            for lo in range(0, n, chunk_rows):
                block = [a[lo : lo + chunk_rows].tolist() for a in arrays]
                yield "".join(",".join(map(repr, row)) + "\n" for row in zip(*block, strict=True))

        if path is None:
            return "".join(chunks())
        write_chunks_atomic(path, chunks())
        return None

    def event_times(self, kind: str) -> list:
        return [e for e in self.events if e[2] == kind]

    def warnings(self) -> list[str]:
        """Conditions that make the result meaningless or suspect, in words."""
        out = []
        n = len(self)
        if n == 0:
            return ["the run recorded no sample"]
        for name in self.main:
            if name.endswith("valid") and not np.any(self[name] > 0.5):
                what = {
                    "flow_valid": "no camera frame gave a valid flow estimate: the controller never "
                    "received a measurement",
                    "z_hat_thrust_valid": "the thrust-based height estimate never became valid",
                }.get(name, f"{name} was never valid")
                out.append(what)
        if "gain" in self.main:
            gain = self["gain"]
            lo = self.parameters.get("gain_min")
            hi = self.parameters.get("gain_max")
            bad = gain <= 0
            if np.any(bad):
                out.append(f"the gain was <= 0 at {int(bad.sum())} of {n} samples (min {float(gain.min()):.4g})")
            if hi is not None and np.any(gain > hi * (1 + 1e-12)):
                out.append(f"the gain exceeded gain_max = {hi:g} (max {float(gain.max()):.4g})")
            if lo is not None and lo > 0 and np.any(gain < lo * (1 - 1e-12)):
                out.append(f"the gain fell below gain_min = {lo:g} (min {float(gain.min()):.4g})")
        cal = self.parameters.get("calibration")  # a calibration made for another loop (pyco.calibration)
        if isinstance(cal, dict) and cal.get("warning"):
            out.append(cal["warning"])
        return out

    def summary(self) -> dict:
        """Stop reason, end time, detection, convergence, runaway, phases, final values, warnings, settings."""
        n = len(self)
        s: dict = {"stop_reason": self.stop_reason, "end_time": float(self.time[-1]) if n else 0.0}
        if self.error:
            s["error"] = self.error
        det = self.event_times("detection")
        if det:
            t, _comp, _kind, d = det[0]
            s["detection_time"] = t
            s["detection_height"] = d.get("height")
            s["detection_gain"] = d.get("gain")
        if n:
            for key, name in FINAL.items():
                if key in self.main:
                    s[name] = float(self[key][-1])
        phases = [{"time": e[0], **e[3]} for e in self.events if e[2] == "phase"]
        if phases:
            s["phases"] = phases
        conv = self.event_times("converged")
        if conv:
            s["converged_time"] = conv[0][0]
            s.update({f"converged_{k}": v for k, v in conv[0][3].items()})
        away = self.event_times("runaway")
        if away:
            s["runaway"] = {"time": away[0][0], **away[0][3]}
        nconv = self.event_times("not_converged")
        if nconv:
            s["not_converged"] = {"time": nconv[0][0], **nconv[0][3]}
        if "phase" in self.main:  # a supervisor: the hover converged, or the run says it did not
            s["converged"] = bool(conv) or any(p.get("phase") == "landing" for p in phases)
            if not s["converged"] and "not_converged" not in s and n:
                s["not_converged"] = {
                    "time": s["end_time"],
                    **{k: float(self[k][-1]) for k in ("cov_error", "gain", "z", "vz") if k in self.main},
                }
        s["warnings"] = self.warnings()
        s["events"] = len(self.events)
        s["samples"] = n
        s["settings"] = self.parameters
        s["units"] = {"time": "s", **{c: self.unit(c) for c in self.columns()}}
        from .codes import legend  # what the numbers of the coded columns (phase, flags) mean

        s["codes"] = legend(self.columns())
        s["metadata"] = self.metadata
        return jsonable(s)

    def write_summary(self, path) -> dict:
        s = self.summary()
        write_atomic(path, json.dumps(s, indent=2, sort_keys=False) + "\n")
        return s

    def write(self, out, *, plot: bool = True) -> dict:
        """Write ``timeseries.csv``, ``summary.json`` and (with ``plot``) ``plot.png`` into
        the folder ``out``, each atomically; return the summary."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.to_csv(out / "timeseries.csv")
        summary = self.write_summary(out / "summary.json")
        if plot:
            self.plot(out / "plot.png")
        return summary

    def plot(self, path=None, **kw):
        """The main signals over time (see :func:`pyco.plots.plot_result`)."""
        from .plots import plot_result

        return plot_result(self, path, **kw)


def _csv_name(name: str) -> str:
    return name if not any(c in name for c in ',"\n') else '"' + name.replace('"', '""') + '"'


def write_chunks_atomic(path, chunks) -> None:
    """Write ``chunks`` (all text or all bytes) to ``path`` through a temporary file and
    ``os.replace`` (mode 0644); on failure the temporary file is removed and the error names ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    from .leftovers import tmp_prefix  # the writer's pid in the name: a later run removes it if we are killed

    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=tmp_prefix(path.name), suffix=".tmp")
    try:
        it = iter(chunks)
        first = next(it, "")
        binary = isinstance(first, bytes)
        f: IO[Any] = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8")
        with f:
            f.write(first)
            for c in it:
                f.write(c)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        _name_the_file(exc, path)
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
