"""Command-line interface: a thin argparse layer over the library, one module per command.

``pyco.cli.run``, ``.sweep``, ``.calibrate``, ``.build`` (build, validate, info), ``.reproduce``,
``.bench``, ``.scenarios`` (and the stability command) hold the handlers; they are
the only code of pyco that prints.

Imports happen inside the commands so that ``pyco --help`` is instant.

Exit codes, the same for every command:

* 0 -- done;
* 1 -- the work ran and found problems (a failed validation, failed sweep points,
  a run that stopped with ``error`` -- such as an FMU binary that cannot be loaded --,
  a failed build), or its environment stopped it: a full disk or a temp folder that
  cannot be written, one line ``pyco: error: ...``;
* 2 -- usage or input error (argparse, a scenario key, an output folder that cannot
  be written): one line ``pyco: error: ...``, never a traceback, nothing run;
* 130 -- interrupted (SIGINT, SIGTERM and SIGHUP alike); what finished is kept.

Any ``OSError`` no command turned into its own message (a read-only file system, a name too
long, not a folder) is one line naming the file: exit 2 for a path given that cannot be used
(``ENAMETOOLONG``, ``ENOTDIR``, ``ENOENT``, ``ELOOP``, ``EISDIR``, ``EEXIST``), else 1.  A
stderr that is a closed pipe or a full device loses the message, never the exit code; a stdout
whose reader left (``| head``) ends the command quietly with exit 1.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

EXIT_OK, EXIT_PROBLEMS, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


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


def _calibrate(args):
    from .calibrate import cmd_calibrate

    return cmd_calibrate(args)


def _scenarios(args):
    from .scenarios import cmd_scenarios

    return cmd_scenarios(args)


def _stability(args):
    if args.out:
        from .output import check_out_dir

        check_out_dir(args.out)
    from .stability import cmd_stability

    return cmd_stability(args)


def _reproduce(args):
    from .reproduce import cmd_reproduce

    return cmd_reproduce(args)


def _bench_master(args):
    from .bench import cmd_bench_master

    return cmd_bench_master(args)


def _bench_recorder(args):
    from .bench import cmd_bench_recorder

    return cmd_bench_recorder(args)


def _bench_vision(args):
    from .bench import cmd_bench_vision

    return cmd_bench_vision(args)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer of at least {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected at least {minimum}, got {value}")
        return value

    return parse


_SCENARIO_HELP = (
    "scenario TOML file, or the name of a shipped scenario such as edge_landing or "
    "paper/detection_p (pyco scenarios lists them)"
)
_SET_HELP = (
    "override a scenario key, e.g. --set controller.gain=30 or --set 'sweep.controller.gain=[10, 20]' "
    "(TOML value; repeatable; default: none)"
)


class _Parser(argparse.ArgumentParser):
    """argparse whose messages never raise: a stderr that is a broken pipe or a full device keeps exit 2."""

    def _print_message(self, message, file=None):
        from ..errors import printable_lines

        try:
            super()._print_message(printable_lines(message) if message else message, file)
        except (OSError, ValueError):
            pass

    def error(self, message):
        """argparse's ``usage`` and one ``pyco: error:`` line; the arguments it quotes escaped (a newline too)."""
        from ..errors import printable

        super().error(printable(message))

    def exit(self, status=0, message=None):
        if message:
            self._print_message(message, sys.stderr)
        _quiet_streams()
        sys.exit(status)


def make_parser() -> argparse.ArgumentParser:
    from .._version import __version__
    from ..export.inspect import FMUSIM_STEP, FMUSIM_STOP_TIME

    p = _Parser(
        prog="pyco",
        description="Modelica/FMU co-simulation of optical-flow landing and stability-based distance estimation.",
        epilog="exit codes: 0 done, 1 the work ran and found problems, 2 usage or input error, 130 interrupted",
    )
    p.add_argument("--version", action="version", version=f"pyco {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    s = sub.add_parser("build", help="export the Modelica plant models as FMUs (FMI 2.0 and 3.0)")
    s.add_argument(
        "--modelica",
        default=None,
        metavar="DIR",
        help="folder holding the Modelica package (default: the checkout's modelica/)",
    )
    s.add_argument(
        "--out", default=None, metavar="DIR", help="output folder, gets fmi2/ and fmi3/ (default: the checkout's fmus/)"
    )
    s.add_argument(
        "--windows",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="Windows x86_64 binaries (MinGW-w64, $PYCO_MINGW_CC or "
        "x86_64-w64-mingw32-gcc): required with --windows, skipped with "
        "--no-windows (default: built if the cross compiler is found)",
    )
    s.add_argument("models", nargs="*", metavar="MODEL", help="models to export (default: every exported model)")
    s.set_defaults(func=_build)

    s = sub.add_parser("validate", help="validate FMUs with FMPy; exit 1 if any has a problem")
    s.add_argument(
        "fmus",
        nargs="*",
        metavar="FMU",
        help="FMU files or shipped model names such as VerticalQuadrotor or fmi3/PlanarQuadrotor "
        "(default: the shipped FMUs)",
    )
    s.add_argument(
        "--fmusim",
        metavar="PATH",
        default=os.environ.get("PYCO_FMUSIM") or None,
        help="also run every interface of each FMU in fmusim, the FMI standard's importer (built from "
        f"modelica/Reference-FMUs), for {FMUSIM_STOP_TIME:g} s at a step of {FMUSIM_STEP:g} s "
        "(default: $PYCO_FMUSIM, else not run)",
    )
    s.set_defaults(func=_validate)

    s = sub.add_parser("info", help="list the variables of an FMU")
    s.add_argument(
        "fmu",
        metavar="FMU",
        help="the .fmu file, or a shipped model name such as VerticalQuadrotor (FMI 2) or fmi3/VerticalQuadrotor",
    )
    s.set_defaults(func=_info)

    s = sub.add_parser("scenarios", help="list the shipped scenarios (--copy: one of them into a folder, to edit)")
    s.add_argument(
        "--copy",
        nargs=2,
        metavar=("NAME", "DIR"),
        help="write the shipped scenario NAME into the folder DIR with every file it references (calibration, "
        "texture, FMUs), rewritten so the copy runs from DIR; a file there with other contents is not overwritten "
        "(default: list the scenarios)",
    )
    s.set_defaults(func=_scenarios)

    s = sub.add_parser("run", help="run a co-simulation scenario")
    s.add_argument("scenario", metavar="SCENARIO", help=_SCENARIO_HELP)
    s.add_argument("--out", metavar="DIR", help="output folder (default: a new folder results/<scenario>-<timestamp>)")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.add_argument("--no-plot", action="store_true", help="do not write plot.png (default: write it)")
    s.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an --out that holds another scenario's run or another result "
        "(default: refuse it; a run of the same scenario is always replaced)",
    )
    s.set_defaults(func=_run)

    from .export import add_parser as _add_export

    _add_export(sub, _SCENARIO_HELP, _SET_HELP)

    s = sub.add_parser("sweep", help="run a scenario's [sweep] grid in parallel, resumable")
    s.add_argument("scenario", metavar="SCENARIO", help=_SCENARIO_HELP + "; it needs a [sweep] table")
    s.add_argument(
        "--out",
        metavar="DIR",
        help="output folder; give an existing one to resume it "
        "(default: a new folder results/<scenario>-sweep-<timestamp>)",
    )
    s.add_argument(
        "--jobs", type=_positive_int, default=None, metavar="N", help="parallel processes (default: number of cores)"
    )
    s.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed cluster, e.g. tcp://127.0.0.1:8786 (default: local processes)",
    )
    s.add_argument(
        "--timeout",
        type=float,
        default=30.0,
        metavar="SECONDS",
        help="Dask only: how long to wait for the scheduler to answer, for a worker to appear and for a silent "
        "worker (no heartbeat: stopped, hung, cut off) before its points move elsewhere or the sweep ends, in s "
        "(default: 30)",
    )
    s.add_argument(
        "--retry-failed",
        action="store_true",
        help="on resume, run again the points that failed (default: keep their error)",
    )
    s.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the sweep of another scenario or grid that --out holds (its sweep.csv, fit.json, "
        "sweep.json and runs/; default: refuse it; the same sweep is always resumed)",
    )
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_sweep)

    s = sub.add_parser("calibrate", help="fit the gain-to-height calibration z = a K + b of a hover sweep")
    s.add_argument(
        "scenario",
        metavar="SCENARIO",
        help=_SCENARIO_HELP + '; its [sweep] needs fit = {x = "converged_gain", '
        'y = "converged_height"}, e.g. paper/hover_adaptive',
    )
    s.add_argument(
        "--out",
        metavar="DIR",
        help="output folder: the sweep and calibration.json; give an existing one to resume it "
        "(default: a new folder results/<scenario>-calibration-<timestamp>)",
    )
    s.add_argument(
        "--jobs", type=_positive_int, default=None, metavar="N", help="parallel processes (default: number of cores)"
    )
    s.add_argument(
        "--retry-failed",
        action="store_true",
        help="on resume, run again the points that failed (default: keep their error)",
    )
    s.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=_SET_HELP + "; a smaller grid: --set 'sweep.plant.parameters.z0=[5.0, 20.0, 40.0]'",
    )
    s.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the sweep of another scenario or grid that --out holds (default: refuse it)",
    )
    s.set_defaults(func=_calibrate)

    s = sub.add_parser(
        "stability",
        help="critical gains of the sampled and delayed loop the runs fly, of the ZOH-only and of the "
        "continuous delayed loop",
    )
    s.add_argument("--z", default="1,10", help="heights in m, comma-separated (default: 1,10)")
    s.add_argument("--period", default="0.03", help="control periods in s, comma-separated (default: 0.03)")
    s.add_argument("--delay", default="0.15", help="delays in s, comma-separated (default: 0.15)")
    s.add_argument("--drag", type=float, default=0.5, help="1/2 rho C_D A per unit mass in 1/m (default: 0.5)")
    s.add_argument(
        "--theta-ref", type=float, default=-0.01, help="operating point vz = theta_ref * z in 1/s (default: -0.01)"
    )
    s.add_argument("--pade-order", type=int, default=2, help="Pade order of the delay, 1 to 10 (default: 2)")
    s.add_argument("--axis", choices=("z", "x"), default="z", help="vertical (z) or horizontal (x) loop (default: z)")
    s.add_argument("--json", action="store_true", help="print the results as one JSON line (default: a table)")
    s.add_argument("--out", metavar="DIR", help="write root-locus plots (PNG) into DIR (default: no plots)")
    s.set_defaults(func=_stability)

    s = sub.add_parser("reproduce", help="reproduce every simulation result of the paper")
    s.add_argument(
        "--out",
        metavar="DIR",
        help="output folder; give an existing one to resume it "
        "(default: a new folder results/reproduce[-quick]-<timestamp>)",
    )
    s.add_argument(
        "--quick",
        action="store_true",
        help="reduced grids (default: the full grids); the report gives each experiment's time",
    )
    s.add_argument(
        "--jobs",
        type=_positive_int,
        default=None,
        metavar="N",
        help="parallel processes of the sweeps (default: number of cores)",
    )
    s.add_argument(
        "--fresh",
        action="store_true",
        help="redo every experiment (default: reuse those --out already finished with the same settings)",
    )
    s.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an --out that is not a reproduction (default: refuse it)",
    )
    s.add_argument(
        "--only",
        metavar="NAMES",
        type=lambda text: [n.strip() for n in text.split(",") if n.strip()],
        default=None,
        help="run only these experiments, comma-separated (default: all); the others --out holds are kept",
    )
    s.set_defaults(func=_reproduce)

    s = sub.add_parser("bench", help="benchmarks: master overhead, recorder memory, optical-flow accuracy and speed")
    bench = s.add_subparsers(dest="what", metavar="{master,recorder,vision}")
    bench.required = True
    b = bench.add_parser("master", help="cost per control step: the master, fmpy.simulate_fmu and a plain FMPy loop")
    b.add_argument(
        "--steps",
        type=_at_least(100),
        default=20000,
        metavar="N",
        help="control steps of 0.03 s per timed run, at least 100 (default: 20000)",
    )
    b.add_argument("--json", action="store_true", help="print one JSON line (default: a table)")
    b.set_defaults(func=_bench_master)
    b = bench.add_parser("vision", help="accuracy and speed of the camera and optical flow")
    b.add_argument(
        "--frames",
        type=_at_least(10),
        default=600,
        metavar="N",
        help="frames rendered and processed per speed measurement, at least 10 (default: 600)",
    )
    b.add_argument("--json", action="store_true", help="print one JSON line (default: a table)")
    b.set_defaults(func=_bench_vision)
    b = bench.add_parser("recorder", help="peak memory of a long streamed run next to a short one")
    b.add_argument(
        "--hours", type=float, default=24.0, metavar="H", help="simulated hours of the long run (default: 24)"
    )
    b.add_argument(
        "--no-compare", action="store_true", help="skip the in-memory run whose files the streamed ones must equal"
    )
    b.add_argument("--json", action="store_true", help="print one JSON line (default: a table)")
    b.set_defaults(func=_bench_recorder)
    return p


_STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


def _exit_now(signum, frame):
    sys.stderr.flush()
    import os

    os._exit(EXIT_INTERRUPTED)


class _Stop(KeyboardInterrupt):
    """SIGTERM or SIGHUP, turned into the same unwinding as Ctrl-C."""


def _signals_as_interrupt():
    """Make SIGTERM and SIGHUP unwind like SIGINT (finally blocks run, temp files go)."""

    def handler(signum, frame):
        raise _Stop(signal.Signals(signum).name)

    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None:
            try:
                previous[sig] = signal.signal(sig, handler)
            except (ValueError, OSError):  # not the main thread
                pass
    return previous


def _say(text: str) -> None:
    """One line on stderr; a stderr that is a closed pipe or a full device loses it, not the exit code."""
    try:
        print(text, file=sys.stderr, flush=True)
    except (OSError, ValueError):  # EPIPE, ENOSPC, a closed stream
        pass


def error_lines(exc: BaseException) -> list[str]:
    """The ``pyco: error: ...`` lines of an error: one per line of its message, each made printable.

    A message separates its problems with newlines only; any other control or line-separator
    character (a key holding CR or U+2028) is escaped, so no problem is ever split in two.
    """
    from ..errors import printable

    text = str(exc) or type(exc).__name__
    return [f"pyco: error: {printable(line)}" for line in text.split("\n") if line] or [
        f"pyco: error: {type(exc).__name__}"
    ]


#: an OSError of a path given by the user (name too long, not a folder, ...): exit 2; any other: exit 1
_PATH_ERRNOS = ("ENAMETOOLONG", "ENOTDIR", "ENOENT", "ELOOP", "EISDIR", "EEXIST")


def os_error_message(exc: OSError) -> tuple[str, int]:
    """The one-line message and exit code of an OSError no command turned into a PycoError."""
    import errno as _errno
    import os

    from ..errors import printable
    from ..faults import errno_text
    from .output import disk_full_message

    message = disk_full_message(exc)
    if message is not None:
        return f"{message} [{errno_text(exc.errno)}]", EXIT_PROBLEMS
    names = [f for f in (exc.filename, exc.filename2) if f is not None]
    where = " -> ".join(printable(os.fsdecode(f) if isinstance(f, bytes) else str(f)) for f in names)
    why = exc.strerror or (os.strerror(exc.errno) if exc.errno else type(exc).__name__)
    code = _errno.errorcode.get(exc.errno or -1, "")
    hint = " (write elsewhere with --out)" if code == "EROFS" else ""
    rc = EXIT_USAGE if code in _PATH_ERRNOS else EXIT_PROBLEMS
    number = f" [{errno_text(exc.errno)}]" if exc.errno else ""
    return f"{where + ': ' if where else ''}{why.lower() if why[:1].isupper() else why}{hint}{number}", rc


def _quiet_streams() -> None:
    """Flush stdout and stderr now; a broken pipe or full device there must not change the exit code."""
    import os

    for stream in (sys.stdout, sys.stderr):
        if stream is None:  # closed when pyco started (pyco run ... >&-): nothing to flush
            continue
        try:
            stream.flush()
        except (OSError, ValueError):
            try:  # the interpreter's own flush at exit would fail again and exit 120
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, stream.fileno())
                os.close(devnull)
            except (OSError, ValueError):
                pass


def main(argv=None) -> int:
    from ..errors import PycoError
    from ..outlock import set_command

    parser = make_parser()
    args = parser.parse_args(argv)
    set_command(sys.argv[1:] if argv is None else argv)  # what a lock file names as its holder
    previous = _signals_as_interrupt()
    try:
        rc = args.func(args)
    except PycoError as exc:
        for line in error_lines(exc):
            _say(line)
        rc = exc.exit_code
    except BrokenPipeError:  # the reader of stdout left (pyco info X | head): nothing more to say to it
        rc = EXIT_PROBLEMS
    except OSError as exc:  # the environment (disk full, read-only, a name too long): one line, not a traceback
        message, rc = os_error_message(exc)
        from ..errors import printable

        _say(f"pyco: error: {printable(message)}")
    except KeyboardInterrupt as exc:
        for sig in _STOP_SIGNALS:  # another interrupt while the process winds down
            # as the program: ignored (Python resets its own handlers while it finalizes, which
            # would let the signal kill the process instead of exit 130); in-process: exit at once
            previous[sig] = signal.SIG_IGN if argv is None else _exit_now
        _say(f"pyco: interrupted{f' ({exc})' if isinstance(exc, _Stop) else ''}")
        rc = EXIT_INTERRUPTED
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
    if argv is None:
        _quiet_streams()
    if rc == EXIT_INTERRUPTED and argv is None:
        # as the program, an interrupted command leaves at once: the interpreter's finalization resets the
        # signal handlers, and a signal arriving then would kill the process instead of exit 130
        import os

        os._exit(EXIT_INTERRUPTED)
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
