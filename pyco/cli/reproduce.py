"""``pyco reproduce``: every simulation result of the paper -> report.md, results.json."""
from __future__ import annotations

import time
from pathlib import Path

from ..errors import PycoError
from ..reproduce import reproduce


def cmd_reproduce(args) -> int:
    out = Path(args.out) if args.out else Path("results") / ("reproduce-quick" if args.quick else "reproduce")
    if args.jobs is not None and args.jobs < 1:
        raise PycoError(f"--jobs: expected a positive integer, got {args.jobs}")
    t0 = time.perf_counter()
    reproduce(out, quick=args.quick, jobs=args.jobs)
    print(f"report: {out / 'report.md'} ({time.perf_counter() - t0:.1f} s)")
    return 0
