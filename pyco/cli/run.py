"""``pyco run``: one scenario -> timeseries.csv, summary.json, plot.png."""

from __future__ import annotations

from pathlib import Path

from ..paths import scenario_path
from .output import output_dir
from .progress import Progress


def write_run(result, out: Path, plot: bool = True) -> dict:
    """Write a result's files into ``out`` together (:mod:`pyco.runfolder`) and return the summary."""
    from ..runfolder import write_run as write

    return write(result, out, plot=plot)


def format_summary(s: dict) -> str:
    lines = [f"stop: {s['stop_reason']} at t = {s['end_time']:.3f} s"]
    if "error" in s:
        lines.append(f"error: {s['error']['message']}")
    if "runaway" in s:
        lines.append(f"runaway: {s['runaway']['message']}")
    if "detection_time" in s:
        lines.append(
            f"oscillation detected at t = {s['detection_time']:.3f} s, "
            f"z = {s['detection_height']:.3f} m, gain = {s['detection_gain']:.3f}"
        )
    if "converged_time" in s:
        lines.append(
            f"converged at t = {s['converged_time']:.3f} s, z = {s['converged_height']:.3f} m, "
            f"gain = {s['converged_gain']:.3f}"
        )
    for ph in s.get("phases", []):
        lines.append(
            f"phase {ph['phase']} at t = {ph['time']:.3f} s, z = {ph['height']:.3f} m, gain = {ph['gain']:.3f}"
        )
    fin = [
        f"{k[6:]} = {s[k]:.4g}"
        for k in ("final_height", "final_vz", "final_gain", "final_cov")
        if k in s and s[k] is not None
    ]
    if fin:
        lines.append("final: " + ", ".join(fin))
    return "\n".join(lines)


def cmd_run(args) -> int:
    import sys

    from .. import scenario as sc
    from ..recorder import Recorder

    path = scenario_path(args.scenario)
    scn = sc.load(path, args.overrides)
    if args.out:
        from ..runfolder import check_run_folder

        check_run_folder(args.out, path, overwrite=getattr(args, "overwrite", False))
    out = output_dir(args.out, path.stem)
    if "sweep" in scn.raw:
        print(
            f"pyco: note: {args.scenario} has a [sweep] table; pyco run runs the base point only "
            f"(pyco sweep runs the grid)",
            file=sys.stderr,
        )
    with Progress(scn.run.end_time, f"run {path.stem}", "s simulated") as bar:
        # the rows streamed to a temporary file as they are recorded: memory flat in the run's length
        result = sc.run(scn, progress=bar.update, recorder=Recorder(stream=True))
    summary = write_run(result, out, plot=not args.no_plot)
    print(format_summary(summary))
    for w in summary.get("warnings", []):
        print(f"pyco: warning: {w}", file=sys.stderr)
    print(f"results in {out}/ ({', '.join(summary['files'])})")
    if result.stop_reason == "error":
        return 1
    return 0
