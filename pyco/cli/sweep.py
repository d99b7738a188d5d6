"""``pyco sweep``: a scenario's [sweep] grid in parallel or on a Dask cluster, resumable."""
from __future__ import annotations

from pathlib import Path

from ..errors import PycoError
from ..sweep import run_sweep
from .run import default_out_dir


def cmd_sweep(args) -> int:

    out = Path(args.out) if args.out else default_out_dir(Path(args.scenario).stem + "-sweep")
    if args.jobs is not None and args.jobs < 1:
        raise PycoError(f"--jobs: expected a positive integer, got {args.jobs}")
    res = run_sweep(args.scenario, out, jobs=args.jobs, scheduler=args.scheduler, overrides=args.overrides)
    n = len(res["rows"])
    failed = sum(1 for r in res["rows"] if r["stop_reason"] == "error")
    print(f"{n} runs ({res['skipped']} already done, {failed} failed) -> {out}/sweep.csv")
    if res["fit"] and res["fit"]["a"] is not None:
        f = res["fit"]
        print(f"fit {f['y']} = {f['a']:.4f} {f['x']} + {f['b']:.4f}  (mae {f['mae']:.3f}, n = {f['n']})")
    return 1 if failed else 0
