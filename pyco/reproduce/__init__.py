"""``pyco reproduce``: every simulation result of the paper, with our numbers beside its.

Layout:

* ``__init__`` -- :func:`reproduce` and the registry (:data:`REGISTRY`, in the paper's order)
* ``experiments/<name>.py`` -- one module per experiment (shared helpers: ``experiments/common.py``,
  ``detection.py`` for the three detection sweeps, ``robot.py`` for the robot's loop)
* :mod:`~pyco.reproduce.context` -- what a run gets (output folder, ``quick``, sweeps, ``failed``)
* :mod:`~pyco.reproduce.compare` -- the rows (ours beside a reference) and the sentences made from them
* :mod:`~pyco.reproduce.report` -- ``report.md``; :mod:`~pyco.reproduce.figures` -- shared drawing
* :mod:`~pyco.reproduce.paper` -- the paper's numbers, once (``paper.toml``)

Adding an experiment: write ``experiments/<name>.py`` with

* ``run(ctx) -> data`` -- the simulations only (``ctx.sweep(folder, scenario, quick_overrides=...,
  overrides=...)`` runs or resumes a sweep into ``<out>/<folder>/runs``; ``ctx.quick``; ``ctx.out``);
* ``numbers(data) -> record`` -- a dict with ``title``, ``section`` (where the paper states it),
  ``comparisons`` (rows, below), ``failed`` (every run that did not detect, converge or land, from
  :func:`~pyco.reproduce.context.failed`; the report's head counts them all), ``fits``, ``settings``,
  ``notes`` and ``_data`` (the figure's arrays); keys starting with ``_`` stay out of ``results.json``;
* ``prose(record) -> [str]`` -- the findings, every number in them read from the record;
* ``figure(out, name, data, title) -> [png names]`` -- or ``figure = figures.scatter`` for a sweep
  whose ``_data`` has ``rows``, ``x``, ``y`` (and ``colour``, ``fit``, ``paper_fit``, ``predicted``);

then add its name to :data:`REGISTRY` (the only shared line to edit).

A row is :func:`~pyco.reproduce.compare.compare` ``(quantity, ours, reference, unit, what=..., claim=...,
setup=..., reason=..., measure=..., relative=..., tolerance=...)``: ``quantity``, ``unit``, ``ours``,
``paper`` (the reference), ``abs_diff``, ``rel_diff``, ``what`` (``""``: the paper's number;
``"analytic"``; ``"analysis"``: the project's own analysis of the loop; another name: another of our
simulations), ``claim`` (``"smaller"``/``"larger"``: the paper claims a direction), ``setup``
(:data:`~pyco.reproduce.compare.PAPER_SETUP` when pyco ran exactly as the paper states it -- its
parameters, start, law, stop and scoring rule -- else the name of pyco's variant, with its ``reason``:
pass ``**variant(name, reason)``), ``measure`` (what the paper's number is of: the paper's setup and its
variants share it, and a line of the report's first table), ``kind`` (``paper setup``, ``variant``,
``analytic``, ``own analysis``, ``direction``, ``other``), ``tolerance`` (metres, for an intercept:
:data:`~pyco.reproduce.compare.INTERCEPT_TOLERANCE`) and ``holds``.  A fit is two rows,
:func:`~pyco.reproduce.compare.compare_fit`: the slope by its relative difference
(:data:`~pyco.reproduce.compare.CLOSE`), the intercept in metres.

Every run that did not detect, converge or land is in its record's ``failed``: a sweep's folder is
``<experiment>`` or ``<experiment>_<variant>``, and the runs of those folders that missed their goal
(``ctx.sweep(..., ok=)``) and that the record does not list are added to it.

``report.md`` and ``results.json`` are rewritten (atomically) after every experiment, so an
interrupted reproduction keeps what it finished and says so at the top of the report; the
sweeps inside resume from their finished runs.  ``--quick`` uses reduced grids.
"""

from __future__ import annotations

import importlib
import json
import os
import time
from pathlib import Path

from ..results import jsonable, write_atomic
from .context import Context, unlisted_failures
from .experiments import build
from .figures import draw
from .paper import paper
from .report import write_report

#: the experiments, in the order of the paper: each a module of pyco/reproduce/experiments/
REGISTRY = (
    "perfect_landing_thrust",
    "root_locus",
    "fixed_gain_landing",
    "detection_p",
    "detection_pi",
    "detection_gusts",
    "hover_adaptive",
    "edge_landing",
    "horizontal_hover",
    "thrust_vs_stability",
    "camera_hover_adaptive",
    "robot_fixed_gain_landing",
    "robot_zoom",
    "robot_hover",
    "robot_landing",
    "robot_outdoor_hover",
    "robot_outdoor_landing",
    "robot_camera_hover",
    "robot_intercept",
)
#: the records' layout in ``results.json``: records of another layout are not reused (2: rows with setups and kinds)
RECORD_FORMAT = 2
#: ``(name, module)`` of each experiment, in the registry's order
EXPERIMENTS = [(name, importlib.import_module(f"{__name__}.experiments.{name}")) for name in REGISTRY]

__all__ = ["EXPERIMENTS", "Context", "check_reproduction_folder", "paper", "reproduce", "write_report"]


def _reusable(out: Path, quick: bool) -> dict:
    """The finished records of an earlier reproduction in ``out`` made with the same settings."""
    from .._version import __version__
    from ..safeio import UnreadableFile, read_json

    try:
        old = read_json(out / "results.json", what="results file")
    except UnreadableFile:
        return {}
    if not isinstance(old, dict) or (old.get("pyco_version"), old.get("record_format")) != (__version__, RECORD_FORMAT):
        return {}
    if old.get("quick") != quick:
        return {}
    records = old.get("experiments")
    if not isinstance(records, dict):
        return {}
    keep = {}
    for name, rec in records.items():
        figures = rec.get("figures", []) if isinstance(rec, dict) else []
        if isinstance(rec, dict) and "seconds" in rec and all((out / f).is_file() for f in figures):
            keep[name] = rec
    return keep


def check_reproduction_folder(out, *, overwrite: bool = False, option: str = "--out") -> None:
    """Refuse (one line, exit 2, nothing changed) an ``out`` that holds anything but a reproduction.

    A reproduction's folder holds ``results.json`` from its first experiment on (with
    ``pyco_version`` and ``experiments``); a folder without one that is not empty, or whose
    ``results.json`` is not a reproduction's, is another result (a sweep, a run, anything):
    refused unless ``overwrite``.
    """
    from ..errors import PycoError, printable
    from ..safeio import UnreadableFile, kind_of, read_json

    out = Path(out)
    if overwrite or kind_of(out) != "folder":
        return

    def refuse(what):
        return PycoError(
            f"{option} {printable(str(out))}: {what}, not a reproduction; nothing was changed "
            f"(give another {option}, or add --overwrite to write into it)"
        )

    try:
        entries = sorted(e.name for e in os.scandir(out))
    except OSError as exc:
        raise PycoError(f"{option} {printable(str(out))}: cannot list the folder ({exc.strerror or exc})") from None
    if not entries:
        return
    if "results.json" not in entries:
        shown = ", ".join(printable(e) for e in entries[:3]) + (", ..." if len(entries) > 3 else "")
        raise refuse(f"holds {shown}")
    try:
        old = read_json(out / "results.json", what="results file")
    except UnreadableFile as exc:
        raise refuse(f"its results.json {exc.why}") from None
    if not (isinstance(old, dict) and "pyco_version" in old and isinstance(old.get("experiments"), dict)):
        raise refuse("its results.json is not a reproduction's")


def _save(
    out: Path, quick: bool, records: dict, pending, reused, seconds: float, interrupted=False, ended=False
) -> None:
    """Write ``results.json`` and ``report.md`` (atomically) as they stand, in the order of the paper."""
    from .._version import __version__

    records = {name: records[name] for name, _ in EXPERIMENTS if name in records}

    state = {
        "quick": quick,
        "pyco_version": __version__,
        "record_format": RECORD_FORMAT,
        "seconds": seconds,
        "complete": not pending,
        "finished": list(records),
        "not_finished": list(pending),
        "reused": reused,
        "experiments": records,
    }
    write_atomic(out / "results.json", json.dumps(state, indent=2) + "\n")
    write_report(out, records, quick, seconds, pending=pending, interrupted=interrupted, reused=reused, ended=ended)


def _record(ctx: Context, name: str, module) -> dict:
    """Run one experiment and draw its figures: its record as ``results.json`` keeps it."""
    t0 = time.perf_counter()
    rec = build(module, ctx)
    rec["failed"] += unlisted_failures(name, ctx.sweeps, rec["failed"])
    rec["figures"] = draw(ctx.out, name, rec, getattr(module, "figure", None))
    rec["seconds"] = time.perf_counter() - t0
    return jsonable({k: v for k, v in rec.items() if not k.startswith("_")})


def check_only(only) -> None:
    """Refuse (one line) a name of ``only`` that is not an experiment."""
    from ..errors import PycoError, printable

    names = [name for name, _ in EXPERIMENTS]
    unknown = [n for n in (only or ()) if n not in names]
    if unknown:
        raise PycoError(
            f"--only: {', '.join(printable(str(n)) for n in unknown)} is not an experiment, expected some of "
            + ", ".join(names)
        )


def _kept_apart(kept: dict, only) -> tuple[dict, list]:
    """With ``only``: the records of the other experiments this folder holds (kept as they are), and
    the experiments still to finish (those asked for, and the others the folder does not hold)."""
    if not only:
        return {}, [name for name, _ in EXPERIMENTS]
    records = {name: kept[name] for name, _ in EXPERIMENTS if name not in only and name in kept}
    return records, [name for name, _ in EXPERIMENTS if name not in records]


def reproduce(out, quick=False, jobs=None, only=None, log=print, *, fresh=False, progress=None) -> dict:
    """Run the experiments (all, or those in ``only``) into ``out``; returns their records.

    ``results.json`` and ``report.md`` are rewritten after every experiment; until the
    last one the report says at its top that it is incomplete.  An experiment that
    ``out`` already holds from a reproduction with the same ``quick`` and pyco version is
    reused unless ``fresh``.  On an interrupt (``KeyboardInterrupt``) the report says
    it was interrupted, with the experiments finished and not, and the interrupt is
    raised again.  ``progress`` is a meter factory (see :class:`Context`).
    """
    out = Path(out)
    check_only(only)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out, quick, jobs, progress)
    chosen = [(name, m) for name, m in EXPERIMENTS if not only or name in only]
    kept = _reusable(out, quick)
    earlier = {} if fresh else kept
    records, pending = _kept_apart(kept, only)
    reused: list = list(records)
    t_all = time.perf_counter()
    try:
        for k, (name, module) in enumerate(chosen):
            if name in earlier:
                records[name] = earlier[name]
                reused.append(name)
                pending.remove(name)
                log(f"{name}: reused from {out / 'results.json'} ({earlier[name]['seconds']:.1f} s when it ran)")
                continue
            _save(out, quick, records, pending, reused, time.perf_counter() - t_all)
            log(f"{name} ({k + 1}/{len(chosen)}) ...")
            records[name] = _record(ctx, name, module)
            pending.remove(name)
            log(f"{name}: {records[name]['seconds']:.1f} s")
    except KeyboardInterrupt:
        _save(out, quick, records, pending, reused, time.perf_counter() - t_all, interrupted=True)
        raise
    _save(out, quick, records, pending, reused, time.perf_counter() - t_all, ended=True)
    return records
