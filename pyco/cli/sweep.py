"""``pyco sweep``: a scenario's [sweep] grid in parallel or on a Dask cluster, resumable."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import PycoError
from ..paths import scenario_path
from .output import output_dir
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
        print(f"pyco: warning: {text}", file=sys.stderr)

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
        kept = f"the finished runs are in {out}/sweep.csv" if (out / "sweep.csv").is_file() else "no run had finished"
        print(f"pyco: {kept}; pyco sweep {args.scenario} --out {out} resumes", file=sys.stderr)
        raise
    n = len(res["rows"])
    failed = res["failed"]
    print(f"{n} runs ({res['skipped']} already done, {len(failed)} failed) -> {out}/sweep.csv")
    if failed:
        print(
            f"{len(failed)} of {n} runs failed{'; the first ' + str(SHOW_FAILED) if len(failed) > SHOW_FAILED else ''}:"
        )
        for r in failed[:SHOW_FAILED]:
            values = ", ".join(f"{k}={r[k]!r}" for k in plan.keys)
            print(f"  {r['run_id']} ({values}): {r['error']}")
        print(f"(every reason is in the error column of sweep.csv; --retry-failed --out {out} runs them again)")
    f = res["fit"]
    if f and f["a"] is not None:
        mae = f"mae {f['mae']:.3f}, " if f["mae"] is not None else ""
        print(f"fit {f['y']} = {f['a']:.4f} {f['x']} + {f['b']:.4f}  ({mae}n = {f['n']})")
    if f and f.get("note"):
        warn(f"fit {f['y']} over {f['x']}: {f['note']}")
    return 1 if failed else 0
