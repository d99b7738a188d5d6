"""Command-line interface: a thin argparse layer over the library, one module per command.

``pyco.cli.run``, ``.sweep``, ``.build`` (build, validate, info), ``.reproduce``, ``.bench``
(and the stability command) hold the handlers; they are the only code of pyco that prints.

Imports happen inside the commands so that ``pyco --help`` is instant.  A user
mistake (:class:`pyco.errors.PycoError`) prints one line ``pyco: error: ...``
and exits with the error's code (2 for bad input), never a traceback.
"""
from __future__ import annotations

import argparse
import sys


def _build(args):
    from .build import cmd_build
    return cmd_build(args)


def _validate(args):
    from .build import cmd_validate
    return cmd_validate(args)


def _info(args):
    from .build import cmd_info
    return cmd_info(args)


def _run(args):
    from .run import cmd_run
    return cmd_run(args)


def _sweep(args):
    from .sweep import cmd_sweep
    return cmd_sweep(args)


def _stability(args):
    from .stability import cmd_stability
    return cmd_stability(args)


def _reproduce(args):
    from .reproduce import cmd_reproduce
    return cmd_reproduce(args)


def _bench(args):
    from .bench import cmd_bench_master, cmd_bench_vision
    return cmd_bench_master(args) if args.what == "master" else cmd_bench_vision(args)


def make_parser() -> argparse.ArgumentParser:
    from .._version import __version__

    p = argparse.ArgumentParser(
        prog="pyco",
        description="Modelica/FMU co-simulation of optical-flow landing and "
        "stability-based distance estimation.",
    )
    p.add_argument("--version", action="version", version=f"pyco {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    s = sub.add_parser("build", help="export the Modelica plant models as FMUs (FMI 2.0 and 3.0)")
    s.add_argument("--modelica", default="modelica", metavar="DIR",
                   help="folder holding the Modelica package (default: modelica)")
    s.add_argument("--out", default="fmus", metavar="DIR", help="output folder (default: fmus)")
    s.add_argument("--windows", action=argparse.BooleanOptionalAction, default=None,
                   help="Windows x86_64 binaries (MinGW-w64, $PYCO_MINGW_CC or "
                   "x86_64-w64-mingw32-gcc): required with --windows, skipped with "
                   "--no-windows (default: built if the cross compiler is found)")
    s.add_argument("models", nargs="*", metavar="MODEL",
                   help="models to export (default: every exported model)")
    s.set_defaults(func=_build)

    s = sub.add_parser("validate", help="validate FMUs with FMPy; exits with the number of problems")
    s.add_argument("fmus", nargs="*", metavar="FMU", help="FMU files (default: every FMU in fmus/)")
    s.set_defaults(func=_validate)

    s = sub.add_parser("info", help="list the variables of an FMU")
    s.add_argument("fmu", metavar="FMU")
    s.set_defaults(func=_info)

    s = sub.add_parser("run", help="run a co-simulation scenario")
    s.add_argument("scenario", metavar="SCENARIO", help="scenario TOML file")
    s.add_argument("--out", metavar="DIR", help="output folder (default: a new folder under results/)")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key, e.g. --set controller.gain=30 (repeatable)")
    s.add_argument("--no-plot", action="store_true", help="do not write plot.png")
    s.set_defaults(func=_run)

    s = sub.add_parser("sweep", help="run a scenario's [sweep] grid in parallel")
    s.add_argument("scenario", metavar="SCENARIO")
    s.add_argument("--out", metavar="DIR", help="output folder (default: a new folder under results/)")
    s.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="parallel processes (default: number of cores)")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask distributed cluster, e.g. tcp://127.0.0.1:8786")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    s.set_defaults(func=_sweep)

    s = sub.add_parser("stability", help="stability of the ZOH-discretized versus the continuous loop")
    s.add_argument("--z", default="1,10", help="heights in m, comma-separated (default: 1,10)")
    s.add_argument("--period", default="0.03", help="control periods in s, comma-separated (default: 0.03)")
    s.add_argument("--delay", default="0.15", help="delays in s, comma-separated (default: 0.15)")
    s.add_argument("--drag", type=float, default=0.5,
                   help="1/2 rho C_D A per unit mass in 1/m (default: 0.5)")
    s.add_argument("--theta-ref", type=float, default=-0.01,
                   help="operating point vz = theta_ref * z in 1/s (default: -0.01)")
    s.add_argument("--pade-order", type=int, default=2, help="Pade order of the delay (default: 2)")
    s.add_argument("--axis", choices=("z", "x"), default="z", help="vertical (z) or horizontal (x) loop")
    s.add_argument("--json", action="store_true", help="print the results as one JSON line")
    s.add_argument("--out", metavar="DIR", help="write root-locus plots (PNG) into DIR")
    s.set_defaults(func=_stability)

    s = sub.add_parser("reproduce", help="reproduce every simulation result of the paper")
    s.add_argument("--out", metavar="DIR", help="output folder (default: results/reproduce)")
    s.add_argument("--quick", action="store_true", help="reduced grids (about 2 minutes)")
    s.add_argument("--jobs", type=int, default=None, metavar="N")
    s.set_defaults(func=_reproduce)

    s = sub.add_parser("bench", help="benchmarks")
    s.add_argument("what", choices=("master", "vision"))
    s.add_argument("--json", action="store_true", help="print one JSON line")
    s.add_argument("--steps", type=int, default=None, help="number of control steps (master)")
    s.set_defaults(func=_bench)
    return p


def main(argv=None) -> int:
    from ..errors import PycoError

    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        rc = args.func(args)
    except PycoError as exc:
        for line in str(exc).splitlines() or [type(exc).__name__]:
            print(f"pyco: error: {line}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("pyco: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
