"""``pyco sweep``: a scenario's [sweep] grid in parallel or on a Dask cluster, resumable."""
from __future__ import annotations

from ..paths import scenario_path
from ..sweep import run_sweep
from .output import output_dir


def cmd_sweep(args) -> int:
    from .. import scenario as sc
    from ..sweep import parse_sweep

    path = scenario_path(args.scenario)
    raw = sc.apply_overrides(sc.read_toml(path), args.overrides)
    _, runs, _ = parse_sweep(raw, path)
    for spec in (runs[0], runs[-1]):  # the input is checked before the output folder is made
        sc.from_dict(raw, spec.overrides, path=path)
    out = output_dir(args.out, path.stem + "-sweep")
    res = run_sweep(path, out, jobs=args.jobs, scheduler=args.scheduler, raw=raw)
    n = len(res["rows"])
    failed = sum(1 for r in res["rows"] if r["stop_reason"] == "error")
    print(f"{n} runs ({res['skipped']} already done, {failed} failed) -> {out}/sweep.csv")
    if res["fit"] and res["fit"]["a"] is not None:
        f = res["fit"]
        print(f"fit {f['y']} = {f['a']:.4f} {f['x']} + {f['b']:.4f}  (mae {f['mae']:.3f}, n = {f['n']})")
    return 1 if failed else 0
