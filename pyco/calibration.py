"""The project's own gain-to-height calibration: ``z = a K + b`` from a hover sweep.

On the edge of oscillation the gain of the divergence loop is proportional to
the height, but the factor belongs to the loop: the sample period, the delay,
the filter, the covariance window and pairing and the covariance set point all
move the edge (``K = 2z/T`` for the bare ZOH loop; the delay lowers it).  A
calibration is therefore a record of *which loop* it was made for as much as
of its two numbers.  :func:`pyco.calibrate.calibrate` runs a scenario's hover sweep
(:func:`pyco.sweep.run_sweep`), fits ``z = a K + b`` (:func:`fit_converged`) over the runs whose hover
converged (the supervisor's hold-time rule, see
:mod:`pyco.components.supervisor`) and returns a :class:`Calibration` that
carries

* the fit (``a``, ``b``, their units, ``n``, mean, median and largest absolute
  error) and the (K, z) points it was fitted to,
* its source (the scenario, the SHA-256 of its text, the overrides, the pyco
  version, the command that remakes it),
* ``applies_to``: the loop settings it is valid for (:func:`loop_settings`),
* the runs that were left out (failed or not converged) with their parameters.

A scenario refers to a calibration file with ``[estimators] calibration``; the
run compares ``applies_to`` with its own loop (:meth:`Calibration.mismatches`)
and, on a mismatch, warns and keeps the height estimate out of the plot.

What ``applies_to`` leaves out, and why: the initial height and the wind are
what a hover sweep varies; the drag parameters do not move the hover's edge
(the drag's slope is zero at v_air = 0, and the calibration's wind points carry
its effect into the scatter); the outer loop's P and I change how fast the gain
finds the edge, not where the edge is.  This module prints nothing (the command
is :mod:`pyco.cli.calibrate`).  This module is the calibration file and the fit, below the
scenarios that read it; making one (planning and running the sweep) is :mod:`pyco.calibrate`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from .errors import PycoError
from .fitting import linear_fit

#: what a calibration file says it is
FORMAT = "pyco calibration 1"
#: the ``[sweep] fit`` a calibration needs: the converged gain against the converged height
FIT = {"x": "converged_gain", "y": "converged_height"}
#: a fit needs at least this many converged runs
MIN_POINTS = 3
#: the loop settings a calibration is valid for, as scenario keys (effective values)
LOOP_KEYS = (
    "plant.fmu",
    "observer.kind",
    "observer.period",
    "observer.delay",
    "observer.filter_tau",
    "controller.kind",
    "controller.period",
    "controller.mass",
    "covariance.axis",
    "covariance.window",
    "covariance.method",
    "covariance.pairing_offset",
    "adaptive.cov_ref",
)
#: units of the loop settings, for messages
LOOP_UNITS = {
    "observer.period": "s",
    "observer.delay": "s",
    "observer.filter_tau": "s",
    "controller.period": "s",
    "controller.mass": "kg",
}
#: the name of the file :func:`calibrate` writes into its output folder
FILE_NAME = "calibration.json"


class CalibrationError(PycoError):
    """A calibration could not be made (too few converged runs) or a file is not a calibration."""

    exit_code = 1


# --------------------------------------------------------------------------- the loop
def loop_settings(scn, *, plant: str, period: float, mass: float) -> dict:
    """The settings of a scenario's loop that a calibration is valid for (:data:`LOOP_KEYS`).

    ``plant`` (the FMU's model name, not its path or FMI version), ``period``
    and ``mass`` are the effective values, computed once by the scenario
    (:func:`pyco.scenario.load.effective_loop`); the rest is read from ``scn``.
    """
    ob, ct, cov, ad = scn.observer, scn.controller, scn.covariance, scn.adaptive
    return {
        "plant.fmu": plant,
        "observer.kind": ob.kind,
        "observer.period": ob.period,
        "observer.delay": ob.delay,
        "observer.filter_tau": ob.filter_tau,
        "controller.kind": ct.kind,
        "controller.period": period,
        "controller.mass": mass,
        "covariance.axis": cov.axis if cov is not None else None,
        "covariance.window": cov.window if cov is not None else None,
        "covariance.method": cov.method if cov is not None else None,
        "covariance.pairing_offset": cov.pairing_offset if cov is not None else None,
        "adaptive.cov_ref": ad.cov_ref if ad is not None else None,
    }


def _same(x, y) -> bool:
    if (
        isinstance(x, (int, float))
        and isinstance(y, (int, float))
        and not isinstance(x, bool)
        and not isinstance(y, bool)
    ):
        return math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)
    return x == y


def _show(key, value) -> str:
    unit = LOOP_UNITS.get(key)
    if isinstance(value, str):
        return f'"{value}"'
    if value is None:
        return "not set"
    return f"{value:g} {unit}" if unit and isinstance(value, (int, float)) else f"{value!r}"


# --------------------------------------------------------------------------- the record
@dataclass(frozen=True)
class Calibration:
    """A gain-to-height calibration ``z = a K + b`` and the loop it was made for.

    Attributes
    ----------
    a, b : float
        Slope (s: m of height per m/s of gain) and intercept (m).
    n : int
        Converged runs the fit was made from.
    mae, median_ae, max_ae : float
        Mean, median and largest absolute error of the fit over its points, in m.
    source : dict
        ``scenario``, ``sha256`` (of the scenario file's text), ``overrides``,
        ``pyco_version``, ``command``.
    applies_to : dict
        The loop settings it is valid for (:data:`LOOP_KEYS` -> value).
    points : list of dict
        The fitted points: ``{"run_id", "values", "gain", "height"}``.
    excluded : list of dict
        The runs left out: ``{"run_id", "values", "reason", ...}``.
    runs : int
        Runs of the sweep.
    path : Path or None
        The file it was read from.
    """

    a: float
    b: float
    n: int
    mae: float
    median_ae: float
    max_ae: float
    source: dict
    applies_to: dict
    points: list = field(default_factory=list)
    excluded: list = field(default_factory=list)
    runs: int = 0
    path: Path | None = None

    unit_a: ClassVar[str] = "s"
    unit_b: ClassVar[str] = "m"

    def height(self, gain):
        """The height estimate ``a K + b`` in m."""
        return self.a * np.asarray(gain, float) + self.b

    @property
    def failed(self) -> list:
        return [e for e in self.excluded if e["reason"] == "failed"]

    @property
    def not_converged(self) -> list:
        return [e for e in self.excluded if e["reason"] == "not converged"]

    @property
    def fit_text(self) -> str:
        """``z = 0.0712 K + 0.351 m`` with its errors."""
        return (
            f"z = {self.a:.4g} K {'+' if self.b >= 0 else '-'} {abs(self.b):.3g} m "
            f"(n = {self.n}, mae {self.mae:.3g} m, max {self.max_ae:.3g} m)"
        )

    @property
    def label(self) -> str:
        """The calibration's name (its file) and fit, for legends."""
        name = self.path.name if self.path is not None else "calibration"
        return f"{name}: {self.fit_text}"

    def mismatches(self, settings: dict, *, landing_cov_ref: float | None = None) -> list[str]:
        """Where a loop (:func:`loop_settings`) differs from :attr:`applies_to`, one text per setting.

        ``landing_cov_ref``: the covariance set point of a landing phase, if it has one of its
        own; the gain is on the same edge only at the calibration's set point.
        """
        out = []
        for key in LOOP_KEYS:
            if key not in self.applies_to:
                continue
            want, got = self.applies_to[key], settings.get(key)
            if not _same(want, got):
                out.append(f"{key} = {_show(key, got)} (calibrated with {_show(key, want)})")
        want = self.applies_to.get("adaptive.cov_ref")
        if landing_cov_ref is not None and want is not None and not _same(want, landing_cov_ref):
            out.append(
                f"supervisor.landing_cov_ref = {landing_cov_ref:g} (calibrated with adaptive.cov_ref = {want:g})"
            )
        return out

    def to_dict(self) -> dict:
        """The JSON record (see the module docstring)."""
        return {
            "format": FORMAT,
            "relation": "z = a K + b (K: the gain on the edge of oscillation)",
            "a": self.a,
            "b": self.b,
            "unit_a": self.unit_a,
            "unit_b": self.unit_b,
            "n": self.n,
            "mae": self.mae,
            "median_ae": self.median_ae,
            "max_ae": self.max_ae,
            "source": self.source,
            "applies_to": self.applies_to,
            "runs": {
                "total": self.runs,
                "fitted": self.n,
                "not_converged": len(self.not_converged),
                "failed": len(self.failed),
            },
            "excluded": self.excluded,
            "points": self.points,
        }

    def to_json(self) -> str:
        from .atomic import jsonable

        return json.dumps(jsonable(self.to_dict()), indent=2) + "\n"

    def write(self, path) -> Path:
        """Write the record to ``path`` atomically."""
        from .atomic import write_atomic

        write_atomic(path, self.to_json())
        return Path(path)

    def used(self, settings: dict, *, landing_cov_ref: float | None = None) -> dict:
        """What a run records of the calibration it uses (``summary.json`` settings ``calibration``)."""
        mismatch = self.mismatches(settings, landing_cov_ref=landing_cov_ref)
        warning = None
        if mismatch:
            warning = (
                f"the calibration {self.path} does not apply to this loop: {'; '.join(mismatch)}; "
                f"the gain-based height is not drawn"
            )
        return {
            "file": str(self.path) if self.path else None,
            "name": self.path.name if self.path else None,
            "a": self.a,
            "b": self.b,
            "n": self.n,
            "mae": self.mae,
            "max_ae": self.max_ae,
            "source": {k: self.source.get(k) for k in ("scenario", "sha256", "command")},
            "label": self.label,
            "applies": not mismatch,
            "mismatch": mismatch,
            "warning": warning,
        }


def _number(d, key, where):
    v = d.get(key)
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise CalibrationError(f"{where}: not a pyco calibration: {key!r} is {v!r}, expected a finite number")
    return float(v)


def from_dict(d: dict, path=None) -> Calibration:
    """A :class:`Calibration` from its JSON record; a record that is not one is a :class:`CalibrationError`."""
    where = str(path) if path else "<calibration>"
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise CalibrationError(
            f"{where}: not a pyco calibration (format {got!r}, expected {FORMAT!r}; made by pyco calibrate)"
        )
    for key in ("source", "applies_to"):
        if not isinstance(d.get(key), dict):
            raise CalibrationError(f"{where}: not a pyco calibration: {key!r} is missing or not an object")
    n = d.get("n")
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise CalibrationError(f"{where}: not a pyco calibration: 'n' is {n!r}, expected an integer >= 2")
    runs: dict = d["runs"] if isinstance(d.get("runs"), dict) else {}
    return Calibration(
        a=_number(d, "a", where),
        b=_number(d, "b", where),
        n=n,
        mae=_number(d, "mae", where),
        median_ae=_number(d, "median_ae", where),
        max_ae=_number(d, "max_ae", where),
        source=d["source"],
        applies_to=d["applies_to"],
        points=d["points"] if isinstance(d.get("points"), list) else [],
        excluded=d["excluded"] if isinstance(d.get("excluded"), list) else [],
        runs=runs["total"] if isinstance(runs.get("total"), int) and not isinstance(runs["total"], bool) else n,
        path=Path(path) if path else None,
    )


#: a calibration file is a few kB (its points and excluded runs); larger files are refused
MAX_FILE_BYTES = 16 * 1024 * 1024
#: a calibration file nested deeper than this is refused before parsing (pyco writes 4 levels)
MAX_DEPTH = 32


def read_calibration(path) -> Calibration:
    """Read a calibration file written by :func:`calibrate`."""
    from .safeio import UnreadableFile, read_json

    path = Path(path)
    try:  # a regular file of bounded size, JSON of bounded depth (a FIFO, /dev/zero, deep nesting: one line)
        d = read_json(path, limit=MAX_FILE_BYTES, max_depth=MAX_DEPTH, what="calibration file")
    except UnreadableFile as exc:
        raise CalibrationError(str(exc)) from None
    return from_dict(d, path)


# --------------------------------------------------------------------------- the fit
def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _values(row, keys) -> dict:
    return {k: row.get(k) for k in keys}


def fit_converged(rows, keys=()) -> dict:
    """Fit ``z = a K + b`` to the converged rows of a hover sweep.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`pyco.sweep.run_sweep` (``run_id``, the swept values, ``stop_reason``,
        ``converged_gain``, ``converged_height``, ``final_*``, ``error``).
    keys : sequence of str
        The swept keys (recorded with each point and each excluded run).

    Returns
    -------
    dict
        ``a, b, n, mae, median_ae, max_ae, points, excluded``.  A run is fitted when its hover
        converged (``stop_reason == "converged"`` with a finite gain and height); every other run is
        in ``excluded`` with its reason (``failed`` or ``not converged``) and final state.

    Raises
    ------
    CalibrationError
        Fewer than :data:`MIN_POINTS` converged runs, or all at one gain.

    Examples
    --------
    >>> rows = [{"run_id": str(i), "stop_reason": "converged", "converged_gain": k,
    ...          "converged_height": 0.1 * k + 0.2} for i, k in enumerate((10.0, 20.0, 40.0))]
    >>> f = fit_converged(rows)
    >>> round(f["a"], 6), round(f["b"], 6), f["n"]
    (0.1, 0.2, 3)
    """
    points, excluded = [], []
    for r in rows:
        values = _values(r, keys)
        if r.get("stop_reason") == "error":
            excluded.append({"run_id": r.get("run_id"), "values": values, "reason": "failed", "error": r.get("error")})
        elif r.get("stop_reason") == "converged" and _finite(r.get(FIT["x"])) and _finite(r.get(FIT["y"])):
            points.append(
                {"run_id": r.get("run_id"), "values": values, "gain": float(r[FIT["x"]]), "height": float(r[FIT["y"]])}
            )
        else:
            excluded.append(
                {
                    "run_id": r.get("run_id"),
                    "values": values,
                    "reason": "not converged",
                    "stop_reason": r.get("stop_reason"),
                    "end_time": r.get("end_time"),
                    "final_height": r.get("final_height"),
                    "final_gain": r.get("final_gain"),
                    "final_cov": r.get("final_cov"),
                }
            )
    k = np.array([p["gain"] for p in points], float)
    z = np.array([p["height"] for p in points], float)
    if len(points) < MIN_POINTS or np.ptp(k) == 0:
        lines = [
            f"{len(points)} of {len(rows)} runs converged{' at one gain' if len(points) >= MIN_POINTS else ''}; "
            f"a calibration needs at least {MIN_POINTS} converged runs at different gains "
            f"({sum(e['reason'] == 'failed' for e in excluded)} of {len(excluded)} left out failed)"
        ]
        for e in excluded[:3]:
            what = f"failed: {e.get('error')}" if e["reason"] == "failed" else f"stop {e.get('stop_reason')}"
            lines.append(f"  {e['run_id']} ({', '.join(f'{k}={v!r}' for k, v in e['values'].items())}): {what}")
        raise CalibrationError("\n".join(lines))
    line = linear_fit(k, z)  # every point finite and at least MIN_POINTS of them: a, b and both errors
    res = np.abs(z - (line["a"] * k + line["b"]))
    return {
        "a": line["a"],
        "b": line["b"],
        "n": len(points),
        "mae": line["mae"],
        "median_ae": line["median_ae"],
        "max_ae": float(res.max()),
        "points": points,
        "excluded": excluded,
    }
