"""``pyco run``: one scenario -> timeseries.csv, summary.json, plot.png."""

from __future__ import annotations

from pathlib import Path

from ..paths import scenario_path
from .output import echo, output_dir, warn
from .progress import Progress


def write_run(result, out: Path, plot: bool = True) -> dict:
    """Write a result's files into ``out`` together (:mod:`pyco.runfolder`) and return the summary."""
    from ..runfolder import write_run as write

    return write(result, out, plot=plot)


def format_summary(s: dict) -> str:
    """The printout of a run: its stop, error, the FMUs its components come from, each part's lines
    (:class:`pyco.parts.Summary`), and the final values declared ``printed`` (:class:`pyco.parts.FinalValue`)."""
    from ..errors import printable
    from ..fmu import identity_text
    from ..parts import all_parts
    from ..results import final_values

    lines = [f"stop: {s['stop_reason']} at t = {s['end_time']:.3f} s"]
    if "error" in s:
        t = s["error"].get("time")
        at = f" (at the step t = {t:.3f} s; the last recorded t = {s['end_time']:.3f} s)" if t is not None else ""
        lines.append(f"error: {printable(str(s['error']['message']))}{at}")
    for name, record in (s.get("settings", {}).get("fmus") or {}).items():
        lines.append(f"fmu: {printable(identity_text(name, record))}")
    hooks = sorted((h for p in all_parts() for h in p.summary if h.lines), key=lambda h: h.rank)
    for h in hooks:
        lines += h.lines(s)  # type: ignore[misc]
    fin = [
        f"{f.name.removeprefix('final_')} = {s[f.name]:.4g}"
        for f in final_values()
        if f.printed and s.get(f.name) is not None
    ]
    if fin:
        lines.append("final: " + ", ".join(fin))
    return "\n".join(lines)


def cmd_run(args) -> int:
    from .. import scenario as sc
    from ..outlock import check_unheld, hold
    from ..runfolder import check_run_folder

    path = scenario_path(args.scenario)
    scn = sc.load(path, args.overrides)
    overwrite = getattr(args, "overwrite", False)
    if args.out:
        # another command writing the folder is named, whatever it holds so far
        check_unheld(args.out, lambda: check_run_folder(args.out, path, overwrite=overwrite))
    out = output_dir(args.out, path.stem)
    with hold(out):  # one writer: a folder that holds another result since the check is refused still
        check_run_folder(out, path, overwrite=overwrite)
        return _run(args, scn, path, out)


def _run(args, scn, path, out) -> int:

    from .. import scenario as sc
    from ..errors import printable
    from ..recorder import Recorder

    if "sweep" in scn.raw:
        shown = printable(str(args.scenario))
        warn(f"{shown} has a [sweep] table; pyco run runs the base point only (pyco sweep runs the grid)", "note")
    with Progress(scn.run.end_time, f"run {printable(path.stem)}", "s simulated") as bar:
        # the rows streamed to a temporary file as they are recorded: memory flat in the run's length
        result = sc.run(scn, progress=bar.update, recorder=Recorder(stream=True))
    summary = write_run(result, out, plot=not args.no_plot)
    echo(format_summary(summary))
    for w in summary.get("warnings", []):
        warn(printable(str(w)))
    echo(f"results in {printable(str(out))}/ ({', '.join(summary['files'])})")
    if result.stop_reason == "error":
        echo(f"pyco: error: {failure_line(summary)}", err=True)
        return 1
    return 0


def failure_line(summary: dict) -> str:
    """What failed, where and at which step: ``the run failed at the step t = 5.010 s (plant): ...``."""
    from ..errors import printable

    err = summary.get("error") or {}
    t = err.get("time")
    step = f" at the step t = {t:.3f} s" if isinstance(t, (int, float)) else ""
    who = f" ({printable(str(err['component']))})" if err.get("component") else ""
    return f"the run failed{step}{who}: {printable(' '.join(str(err.get('message', '')).split()))}"
