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
from collections.abc import Iterator, Mapping, MutableMapping
from pathlib import Path

import numpy as np

from ._version import __version__
from .atomic import jsonable, write_atomic, write_chunks_atomic
from .parts.declare import FinalValue
from .recorder import ColumnStore

#: derived main signals: name -> (numerator, denominator, unit); the paper's observables
DERIVED = {"theta_z": ("vz", "z", "1/s"), "theta_x": ("vx", "z", "1/s")}
#: the final values of the plant's own main signals (and of the derived theta_z); a part declares
#: those of the main signals it provides (:attr:`pyco.parts.PartSpec.finals`)
PLANT_FINALS = (
    FinalValue("z", "final_height", "true height z at the end", rank=10, column=True, printed=True),
    FinalValue("vz", "final_vz", "vertical velocity at the end", rank=20, column=True, printed=True),
    FinalValue("theta_z", "final_theta_z", "theta_z = v_z / z at the end", rank=60),
    FinalValue("x", "final_x", "horizontal position at the end (planar plant)", rank=70),
    FinalValue("vx", "final_vx", "horizontal velocity at the end (planar plant)", rank=80),
)


#: the rank of the final values among the contributions to a summary (:class:`pyco.parts.Summary`)
FINAL_RANK = 30


def final_values() -> tuple[FinalValue, ...]:
    """Every final value a summary can have: the plant's and the parts', by their rank."""
    from .parts import all_parts

    declared = (*PLANT_FINALS, *(f for p in all_parts() for f in p.finals))
    return tuple(sorted(declared, key=lambda f: f.rank))


def _finals(result, s: dict) -> dict:
    """The last value of each main signal with a declared final value that the result has."""
    if not len(result):
        return {}
    return {f.name: result.last(f.signal) for f in final_values() if f.signal in result.main}


def summary_steps() -> list:
    """``(rank, compute)`` of every contribution to a summary: the final values and the parts', by rank."""
    from .parts import all_parts

    steps = [(FINAL_RANK, _finals)] + [(h.rank, h.compute) for p in all_parts() for h in p.summary]
    return sorted(steps, key=lambda step: step[0])


class Result:
    """The recording of one run.

    The first argument is the ticks with ``signals`` a dict of arrays, or a
    store of :mod:`pyco.recorder` (``signals=None``): a run streamed to a file
    is then read block by block (:meth:`to_csv`, :meth:`summary`) and its
    arrays are loaded only when asked for.

    Attributes
    ----------
    time : numpy.ndarray
        Event times in seconds (exact: ``ticks / ticks_per_second``).
    ticks : numpy.ndarray
        Event times in integer ticks.
    signals : dict[str, numpy.ndarray]
        Value of every signal at every event, by full name (``"plant.z"``).
    units : Mapping[str, str]
        The unit of every signal: iterates over full names, looks up full, short (main) and
        alias names alike (``units["z"] == units["plant.z"] == "m"``), and ``"time"`` (``"s"``).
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
    settings : dict
        The main settings of the system (effective values; ``summary["settings"]``).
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
        settings=None,
    ):
        self._store = ticks if signals is None else ColumnStore(ticks, signals)
        self.ticks_per_second = int(ticks_per_second)
        self._time: np.ndarray | None = None
        self.signals = _Signals(self._store)
        self.units = Units(units, self)
        self.events = list(events)
        self.stop_reason = stop_reason
        self.error = error
        self.metadata = {"package_version": __version__, **(metadata or {})}
        self.aliases = dict(aliases or {})
        self.settings = dict(settings or {})
        self.main: dict[str, str] = {}
        main = dict(main) if main is not None else {}
        ordered: dict[str, str] = {}
        for alias, sig in main.items():
            ordered[alias] = sig
            for name, (num, den, unit) in DERIVED.items():
                if num == alias and den in main and name not in main:
                    derived = f"derived.{name}"
                    self.signals.derive(
                        derived, self.aliases.get(main[num], main[num]), self.aliases.get(main[den], main[den])
                    )
                    self.units[derived] = unit
                    ordered[name] = derived
        self.main = ordered

    @property
    def ticks(self) -> np.ndarray:
        """Event times in integer ticks."""
        return self._store.ticks()

    @property
    def time(self) -> np.ndarray:
        """Event times in seconds (``ticks / ticks_per_second``)."""
        if self._time is None or len(self._time) != len(self._store):
            self._time = self._store.ticks() / self.ticks_per_second
        return self._time

    def _resolve(self, name: str) -> str:
        """The full signal name of a main, full or alias name."""
        if name in self.main:
            name = self.main[name]
        return self.aliases.get(name, name)

    def _last(self, name: str) -> float:
        return float(self.signals.last(self._resolve(name)))

    def last(self, name: str) -> float:
        """The last recorded value of a signal (main, full or alias name)."""
        return self._last(name)

    def chunks(self, name: str, rows: int = 4096) -> Iterator[np.ndarray]:
        """The values of ``name`` (main, full or alias name) in blocks of ``rows`` (memory flat for a streamed run)."""
        for _, (col,) in self.signals.blocks([self._resolve(name)], rows):
            yield col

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
        return len(self._store)

    def columns(self) -> list[str]:
        """Column names of :meth:`to_csv`: the main signals, then every other signal."""
        shown = {self.aliases.get(s, s) for s in self.main.values()}
        return list(self.main) + [n for n in self.signals if n not in shown]

    def unit(self, name: str) -> str:
        """The unit of a signal by its short, full or alias name (``""``: unknown or none)."""
        return self.units.get(name, "")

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
    def to_pandas(self):
        """The time series as a :class:`pandas.DataFrame`: the columns of :meth:`to_csv`.

        Column ``time`` (seconds), then one column per signal (:meth:`columns`: the main
        signals by short name, every other by full name), one row per recorded event.
        ``df.attrs["units"]`` maps every column to its unit, as ``summary()["units"]`` does;
        pandas hands a frame's ``attrs`` to its columns, so ``df["z"].attrs["units"]["z"]``
        is there too.  Needs pandas (``pip install pyco[pandas]``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas needs pandas: pip install 'pyco[pandas]'") from None
        cols = self.columns()
        data = {"time": self.time, **{c: np.asarray(self[c], dtype=float) for c in cols}}
        df = pd.DataFrame(data, columns=["time", *cols])
        df.attrs["units"] = {c: self.unit(c) for c in df.columns}
        return df

    def to_csv(self, path=None, *, chunk_rows: int = 4096) -> str | None:
        """The time series as CSV: one header row (``time`` and :meth:`columns`), then floats.

        With ``path``, the file is written atomically in chunks (the text is never
        held whole) and None is returned; without, the text is returned.
        Units are in :attr:`units` and the summary, not in the file.
        """
        cols = self.columns()
        full = [self._resolve(c) for c in cols]
        header = ",".join(["time"] + [_csv_name(c) for c in cols]) + "\n"
        N = self.ticks_per_second

        def chunks():
            yield header
            for ticks, arrays in self.signals.blocks(full, chunk_rows):
                block = [(ticks / N).tolist()] + [a.tolist() for a in arrays]
                yield "".join(",".join(map(repr, row)) + "\n" for row in zip(*block, strict=True))

        if path is None:
            return "".join(chunks())
        write_chunks_atomic(path, chunks())
        return None

    def event_times(self, kind: str) -> list:
        return [e for e in self.events if e[2] == kind]

    def warnings(self) -> list[str]:
        """Conditions that make the result meaningless or suspect, in words: each part's
        (:attr:`pyco.parts.PartSpec.warnings`), in the order of the parts."""
        from .parts import all_parts

        if len(self) == 0:
            return ["the run recorded no sample"]
        return [w for p in all_parts() for warn in p.warnings for w in warn(self)]

    def summary(self) -> dict:
        """Stop reason, end time, error, the final values and each part's fields (detection, phases,
        convergence, runaway, ...: :class:`pyco.parts.Summary`), warnings, settings, units, metadata."""
        n = len(self)
        end = self._store.last_tick() / self.ticks_per_second if n else 0.0
        s: dict = {"stop_reason": self.stop_reason, "end_time": end}
        if self.error:
            s["error"] = self.error
        for _rank, compute in summary_steps():  # pyco's final values and each part's fields, by rank
            s.update(compute(self, s))
        s["warnings"] = self.warnings()
        s["events"] = len(self.events)
        s["samples"] = n
        s["settings"] = self.settings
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
            self.plot(path=out / "plot.png")
        return summary

    def plot(self, ax=None, *, path=None, title=None, panels=None):
        """The main signals over time, one panel per quantity; returns the artists.

        Draws into ``ax`` (one Axes per panel drawn, top to bottom) or into a new figure,
        through matplotlib's object API (the backend and pyplot are left as they were);
        ``path`` also writes it as PNG, atomically; ``panels`` picks the panels by name.
        Returns a :class:`pyco.plots.ResultPlot` (``.figure``, ``.axes``, ``.lines``,
        ``.legends``, ``.panels``).  See :func:`pyco.plots.plot_result`.
        """
        from .plots import plot_result

        return plot_result(self, ax, path=path, title=title, panels=panels)


class Units(MutableMapping):
    """The units of a result's signals: stored by full name, found by any name the result knows.

    A name is looked up as given, then as the full name it stands for (a main signal's short
    name, a zero-delay connection's target: its source's unit first), and ``"time"`` is in
    seconds.  Iterating gives the stored (full) names.
    """

    def __init__(self, units, result):
        self._units: dict[str, str] = dict(units)
        self._result = result

    def _key(self, name: str) -> str | None:
        r = self._result
        full = r.main.get(name, name)
        for key in (r.aliases.get(full, full), full, name):
            if key in self._units:
                return key
        return None

    def __getitem__(self, name: str) -> str:
        key = self._key(name)
        if key is not None:
            return self._units[key]
        if name == "time":
            return "s"
        raise KeyError(name)

    def __setitem__(self, name: str, unit: str) -> None:
        self._units[self._key(name) or name] = unit

    def __delitem__(self, name: str) -> None:
        key = self._key(name)
        if key is None:
            raise KeyError(name)
        del self._units[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._units)

    def __len__(self) -> int:
        return len(self._units)

    def __repr__(self) -> str:
        return f"Units({self._units!r})"


class _Signals(Mapping):
    """The signals of a result by full name: the store's columns and the derived ratios (``derived.theta_z``)."""

    def __init__(self, store):
        self._store = store
        self._derived: dict[str, tuple[str, str]] = {}
        self._cache: dict[str, np.ndarray] = {}

    def derive(self, name: str, num: str, den: str) -> None:
        self._derived[name] = (num, den)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self._derived:
            if name not in self._cache:
                num, den = self._derived[name]
                with np.errstate(divide="ignore", invalid="ignore"):
                    value = self[num] / self[den]
                if not isinstance(self._store, ColumnStore):
                    return value
                self._cache[name] = value
            return self._cache[name]
        if name in self._store.names:
            return self._store.column(name)
        raise KeyError(name)

    def __iter__(self):
        return iter(list(self._store.names) + list(self._derived))

    def __len__(self) -> int:
        return len(self._store.names) + len(self._derived)

    def __contains__(self, name) -> bool:
        return name in self._derived or name in self._store.names

    def last(self, name: str):
        if name in self._derived:
            num, den = self._derived[name]
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.float64(self.last(num)) / np.float64(self.last(den))
        return self._store.last(name)

    def blocks(self, names, rows: int):
        """``(ticks, [column, ...])`` blocks of ``rows`` rows; derived columns computed per block."""
        base: list[str] = []
        for n in names:
            base.extend(self._derived.get(n, (n,)))
        base = list(dict.fromkeys(base))
        where = {n: i for i, n in enumerate(base)}
        for ticks, cols in self._store.blocks(base, rows):
            out = []
            for n in names:
                if n in self._derived:
                    num, den = self._derived[n]
                    with np.errstate(divide="ignore", invalid="ignore"):
                        out.append(cols[where[num]] / cols[where[den]])
                else:
                    out.append(cols[where[n]])
            yield ticks, out


def _csv_name(name: str) -> str:
    return name if not any(c in name for c in ',"\n') else '"' + name.replace('"', '""') + '"'
