"""``pyco reproduce``: every simulation result of the paper -> report.md, results.json."""

from __future__ import annotations

import time

from ..errors import printable
from .output import echo, output_dir
from .progress import Progress


def cmd_reproduce(args) -> int:
    from ..outlock import check_unheld, hold
    from ..reproduce import check_only, check_reproduction_folder

    check_only(getattr(args, "only", None))
    if args.out:
        # another command writing the folder is named, whatever it holds so far
        check_unheld(args.out, lambda: check_reproduction_folder(args.out, overwrite=getattr(args, "overwrite", False)))
    out = output_dir(args.out, "reproduce-quick" if args.quick else "reproduce")
    with hold(out):
        return _reproduce(args, out)


def _reproduce(args, out) -> int:
    from ..reproduce import reproduce

    t0 = time.perf_counter()
    try:
        reproduce(
            out,
            quick=args.quick,
            jobs=args.jobs,
            fresh=args.fresh,
            only=getattr(args, "only", None),
            progress=lambda desc, total, unit: Progress(total, desc, unit),
            log=lambda text: echo(text, flush=True),
        )
    except KeyboardInterrupt:
        shown = printable(str(out))
        quick = " --quick" if args.quick else ""
        only = f" --only {','.join(args.only)}" if getattr(args, "only", None) else ""
        again = f"pyco reproduce{quick}{only} --out {shown}"
        echo(f"pyco: report (incomplete): {shown}/report.md; {again} resumes", err=True)
        raise
    echo(f"report: {printable(str(out))}/report.md ({time.perf_counter() - t0:.1f} s)")
    return 0
