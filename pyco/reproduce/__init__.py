"""``pyco reproduce``: every simulation result of the paper, with our numbers beside its.

* :mod:`pyco.reproduce.paper` -- the paper's numbers, once (``paper.toml``)
* :mod:`pyco.reproduce.experiments` and :mod:`pyco.reproduce.robot` -- each experiment runs the
  paper's setting (a shipped scenario, most of them sweeps under ``scenarios/paper/``, or the
  stability analysis) and returns a record of numbers and arrays
* :mod:`pyco.reproduce.compare` -- ours beside the paper's, and the sentences made from them
* :mod:`pyco.reproduce.figures` -- the drawing, from the records
* :mod:`pyco.reproduce.report` -- ``report.md``

``report.md`` and ``results.json`` are rewritten (atomically) after every experiment, so an
interrupted reproduction keeps what it finished and says so at the top of the report; the
sweeps inside resume from their finished runs.  ``--quick`` uses reduced grids.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ..results import jsonable, write_atomic
from . import experiments as E
from . import robot as R
from .context import Context
from .figures import draw
from .paper import paper
from .report import write_report

#: the experiments, in the order of the paper
EXPERIMENTS = [
    ("perfect_landing_thrust", E.perfect_landing_thrust),
    ("root_locus", E.root_locus),
    ("fixed_gain_landing", E.fixed_gain_landing),
    ("detection_p", E.detection_p),
    ("detection_pi", E.detection_pi),
    ("detection_gusts", E.detection_gusts),
    ("hover_adaptive", E.hover_adaptive),
    ("edge_landing", E.edge_landing),
    ("horizontal_hover", E.horizontal_hover),
    ("thrust_vs_stability", E.thrust_vs_stability),
    ("camera_hover_adaptive", E.camera_hover_adaptive),
    ("robot_hover", R.robot_hover),
    ("robot_landing", R.robot_landing),
    ("robot_outdoor_hover", R.robot_outdoor_hover),
    ("robot_camera_hover", R.robot_camera_hover),
    ("robot_intercept", R.robot_intercept),
]

__all__ = ["EXPERIMENTS", "Context", "check_reproduction_folder", "paper", "reproduce", "write_report"]


def _reusable(out: Path, quick: bool) -> dict:
    """The finished records of an earlier reproduction in ``out`` made with the same settings."""
    from .._version import __version__
    from ..safeio import UnreadableFile, read_json

    try:
        old = read_json(out / "results.json", what="results file")
    except UnreadableFile:
        return {}
    if not isinstance(old, dict) or old.get("quick") != quick or old.get("pyco_version") != __version__:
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


def reproduce(out, quick=False, jobs=None, only=None, log=print, *, fresh=False, progress=None) -> dict:
    """Run the experiments (all, or those in ``only``) into ``out``; returns their records.

    ``results.json`` and ``report.md`` are rewritten after every experiment; until the
    last one the report says at its top that it is incomplete.  An experiment that
    ``out`` already holds from a reproduction with the same ``quick`` and pyco version is
    reused unless ``fresh``.  On an interrupt (``KeyboardInterrupt``) the report says
    it was interrupted, with the experiments finished and not, and the interrupt is
    raised again.  ``progress`` is a meter factory (see :class:`Context`).
    """
    from .._version import __version__

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out, quick, jobs, progress)
    names = [name for name, _ in EXPERIMENTS if not only or name in only]
    earlier = {} if fresh else _reusable(out, quick)
    records: dict = {}
    t_all = time.perf_counter()

    reused: list = []

    def save(pending, interrupted=False):
        total = time.perf_counter() - t_all
        write_atomic(
            out / "results.json",
            json.dumps(
                {
                    "quick": quick,
                    "pyco_version": __version__,
                    "seconds": total,
                    "complete": not pending,
                    "finished": list(records),
                    "not_finished": list(pending),
                    "reused": reused,
                    "experiments": records,
                },
                indent=2,
            )
            + "\n",
        )
        write_report(out, records, quick, total, pending=pending, interrupted=interrupted, reused=reused)

    pending = list(names)
    try:
        for k, (name, fn) in enumerate(e for e in EXPERIMENTS if e[0] in names):
            if name in earlier:
                records[name] = earlier[name]
                reused.append(name)
                pending.remove(name)
                log(f"{name}: reused from {out / 'results.json'} ({earlier[name]['seconds']:.1f} s when it ran)")
                continue
            save(pending)
            log(f"{name} ({k + 1}/{len(names)}) ...")
            t0 = time.perf_counter()
            rec = fn(ctx)
            rec["figures"] = draw(out, name, rec)
            rec["seconds"] = time.perf_counter() - t0
            records[name] = jsonable({k: v for k, v in rec.items() if not k.startswith("_")})
            pending.remove(name)
            log(f"{name}: {rec['seconds']:.1f} s")
    except KeyboardInterrupt:
        save(pending, interrupted=True)
        raise
    save([])
    return records
