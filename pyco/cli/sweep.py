"""``pyco sweep``: a scenario's [sweep] grid in parallel or on a Dask cluster, resumable."""

from __future__ import annotations

from pathlib import Path

from ..errors import PycoError, printable
from ..paths import scenario_path
from .output import echo, output_dir
from .output import warn as _warn
from .progress import RunsMeter

#: how many failed runs are shown with their reason
SHOW_FAILED = 3


def cmd_sweep(args) -> int:
    from ..sweep import plan_sweep, run_sweep

    path = scenario_path(args.scenario)
    plan = plan_sweep(path, args.overrides)  # every grid point, before the output folder is made
    made = None if args.out else Path("results")
    made_base = made is not None and not made.exists()
    out = output_dir(args.out, path.stem + "-sweep")

    def warn(text):
        _warn(printable(str(text)))

    meter = RunsMeter("sweep")
    try:
        with meter:
            res = run_sweep(
                path,
                out,
                plan=plan,
                jobs=args.jobs,
                scheduler=args.scheduler,
                progress=meter,
                retry_failed=args.retry_failed,
                warn=warn,
                timeout=args.timeout,
                overwrite=getattr(args, "overwrite", False),
            )
    except PycoError:
        if made is not None:  # a refused start (an unreachable --scheduler) leaves no new folder
            for p in (out, made) if made_base else (out,):
                try:
                    p.rmdir()
                except OSError:
                    break
        raise
    except KeyboardInterrupt:
        shown = printable(str(out))
        kept = f"the finished runs are in {shown}/sweep.csv" if (out / "sweep.csv").is_file() else "no run had finished"
        echo(f"pyco: {kept}; pyco sweep {printable(str(args.scenario))} --out {shown} resumes", err=True)
        raise
    n = len(res["rows"])
    failed = res["failed"]
    shown = printable(str(out))
    echo(f"{n} runs ({res['skipped']} already done, {len(failed)} failed) -> {shown}/sweep.csv")
    if failed:
        echo(
            f"{len(failed)} of {n} runs failed{'; the first ' + str(SHOW_FAILED) if len(failed) > SHOW_FAILED else ''}:"
        )
        for r in failed[:SHOW_FAILED]:
            values = printable(", ".join(f"{k}={r[k]!r}" for k in plan.keys))
            echo(f"  {printable(str(r['run_id']))} ({values}): {printable(str(r['error']))}")
        echo(f"(every reason is in the error column of sweep.csv; --retry-failed --out {shown} runs them again)")
    f = res["fit"]
    if f and f["a"] is not None:
        mae = f"mae {f['mae']:.3f}, " if f["mae"] is not None else ""
        echo(f"fit {printable(f['y'])} = {f['a']:.4f} {printable(f['x'])} + {f['b']:.4f}  ({mae}n = {f['n']})")
    if f and f.get("note"):
        warn(f"fit {f['y']} over {f['x']}: {f['note']}")
    return 1 if failed else 0
