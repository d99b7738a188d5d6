"""``pyco calibrate``: a hover sweep -> the gain-to-height calibration ``calibration.json``."""

from __future__ import annotations

import time

from ..errors import printable
from ..paths import scenario_path
from .output import echo, output_dir
from .output import warn as _warn
from .progress import RunsMeter

#: how many left-out runs are shown with their parameters
SHOW_EXCLUDED = 5


def _values(entry) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in entry["values"].items())


def _excluded_line(e) -> str:
    if e["reason"] == "failed":
        return f"  {e['run_id']} ({printable(_values(e))}): failed: {printable(str(e.get('error')))}"
    state = []
    for key, fmt in (("final_height", "z = {:.3g} m"), ("final_gain", "K = {:.4g}"), ("final_cov", "cov = {:.3g}")):
        if e.get(key) is not None:
            state.append(fmt.format(e[key]))
    end = f" at t = {e['end_time']:.1f} s" if e.get("end_time") is not None else ""
    return (
        f"  {e['run_id']} ({printable(_values(e))}): not converged, stop {e.get('stop_reason')}{end}"
        f"{': ' + ', '.join(state) if state else ''}"
    )


def format_calibration(cal) -> str:
    """The fit, its errors, the left-out runs and the loop it is for, as printed."""
    lines = [
        f"calibration z = a K + b from {cal.n} converged of {cal.runs} runs:",
        f"  a = {cal.a:.6g} {cal.unit_a}, b = {cal.b:.6g} {cal.unit_b}",
        f"  absolute error: mean {cal.mae:.3g} m, median {cal.median_ae:.3g} m, max {cal.max_ae:.3g} m",
    ]
    for what, group in (("did not converge", cal.not_converged), ("failed", cal.failed)):
        if group:
            more = f"; the first {SHOW_EXCLUDED}" if len(group) > SHOW_EXCLUDED else ""
            lines.append(f"{len(group)} of {cal.runs} runs {what} and are not in the fit{more}:")
            lines += [_excluded_line(e) for e in group[:SHOW_EXCLUDED]]
    loop = ", ".join(f"{k} = {v}" for k, v in cal.applies_to.items())
    lines.append(f"valid for the loop: {loop}")
    lines.append(f"made by: {printable(str(cal.source['command']))}")
    return "\n".join(lines)


def cmd_calibrate(args) -> int:
    from ..calibrate import plan_calibration
    from ..outlock import hold, refuse_if_held

    path = scenario_path(args.scenario)
    if args.out:
        refuse_if_held(args.out)
    name = args.scenario if not str(args.scenario).endswith(".toml") else path.stem
    plan = plan_calibration(args.scenario, args.overrides)  # every grid point, before the folder is made
    out = output_dir(args.out, path.stem + "-calibration")
    with hold(out):  # the sweep and calibration.json: one writer
        return _calibrate(args, plan, out, name)


def _calibrate(args, plan, out, name) -> int:
    from ..calibrate import FILE_NAME, calibrate

    def warn(text):
        _warn(printable(str(text)))

    t0 = time.monotonic()
    meter = RunsMeter("calibrate")
    try:
        with meter:
            cal = calibrate(
                plan,
                out,
                jobs=args.jobs,
                progress=meter,
                warn=warn,
                retry_failed=args.retry_failed,
                overwrite=getattr(args, "overwrite", False),
            )
    except KeyboardInterrupt:
        shown = printable(str(out))
        again = f"pyco calibrate {printable(str(name))} --out {shown}"
        echo(f"pyco: the finished runs are in {shown}/; {again} resumes", err=True)
        raise
    shown = printable(str(out))
    echo(format_calibration(cal))
    echo(f"{plan.runs} runs ({time.monotonic() - t0:.1f} s) -> {shown}/{FILE_NAME} (sweep: {shown}/sweep.csv)")
    if cal.failed:
        echo(f"(--retry-failed --out {shown} runs the failed points again)")
        return 1
    return 0
