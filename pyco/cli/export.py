"""``pyco export``: a scenario's closed loop as an SSP 1.0 archive (``DIR/<scenario>.ssp``)."""

from __future__ import annotations

from ..paths import scenario_path
from .output import check_out_dir, echo

__all__ = ["add_parser", "cmd_export"]


def add_parser(sub, scenario_help: str, set_help: str) -> None:
    """Register ``pyco export`` on the sub-command parser ``sub``."""
    from ..export.ssp import PYCO_TIMING_MAX_STEP

    s = sub.add_parser(
        "export",
        help="write a scenario's closed loop as an SSP 1.0 archive (plant and part FMUs) for libcosim, FMPy, ...",
    )
    s.add_argument("scenario", metavar="SCENARIO", help=scenario_help)
    s.add_argument(
        "--out", required=True, metavar="DIR", help="output folder; gets <scenario>.ssp (required: no default)"
    )
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=set_help)
    s.add_argument(
        "--timing",
        choices=("pyco", "jacobi"),
        default="pyco",
        help="pyco (default): each delay shortened by the one base step a Jacobi importer adds, so the "
        "loop keeps pyco's timing; jacobi: the scenario's delays as they are (pyco's [run] exchange = "
        '"jacobi" semantics). See docs/ssp.md',
    )
    s.add_argument(
        "--base-step",
        type=_seconds,
        default=None,
        metavar="SECONDS",
        help="the SSD's base step: the scenario's tick divided by a whole number (default: with --timing "
        f"jacobi the tick; with --timing pyco the tick divided until it is at most {PYCO_TIMING_MAX_STEP:g} s, so "
        "the one base step a Jacobi importer adds to each link without delay stays small; either in whole "
        "nanoseconds, as libcosim's clock counts; docs/ssp.md)",
    )
    s.set_defaults(func=_export)


def _seconds(text: str) -> float:
    import argparse
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _export(args) -> int:
    return cmd_export(args)


def cmd_export(args) -> int:
    from .. import scenario as sc
    from ..errors import PycoError, printable
    from ..export.ssp import BaseStepError, system_description, write_ssp
    from ..outlock import hold, refuse_if_held

    path = scenario_path(args.scenario)
    scn = sc.load(path, args.overrides)
    mapped = [k for k in ("fmu_variables", "fmu_parameters") if getattr(scn.plant, k)]
    if mapped:  # the SSD would name the plant's connectors and parameters by pyco's names, not the FMU's
        raise PycoError(
            f"{scn.where}: [plant] {mapped[0]}: pyco export does not map a plant FMU's names yet, expected a plant "
            "FMU that names its variables as pyco does (pyco run takes this one)"
        )
    try:  # every refusal before the output folder is touched
        description = system_description(scn, args.timing, args.base_step)
    except BaseStepError as exc:
        raise PycoError(f"--base-step: {exc.detail}") from None
    refuse_if_held(args.out)
    out = check_out_dir(args.out)
    with hold(out):
        done = write_ssp(scn, out, description)
    echo(
        f"wrote {printable(str(done.path))}: {len(done.components)} components "
        f"({printable(', '.join(done.components))}), "
        f"base step {done.base_step:g} s, {len(done.fmus)} FMUs"
    )
    print(
        "timing: each part acts within "
        + ", ".join(f"{err:.2g} s of its ticks in {tool}" for tool, err in done.timing_error.items())
        + f" over the {scn.run.end_time:g} s run (the communication point nearest each tick; docs/ssp.md)"
    )
    return 0
