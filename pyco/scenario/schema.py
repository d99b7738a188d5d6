"""The scenario schema: every table, key, type, default, unit, constraint and meaning, once.

Each table of a scenario file is a dataclass below; each key is a field whose
metadata is a :class:`Spec` (type, unit, bounds, description).  The loader
(:mod:`pyco.scenario.load`) checks a file against these classes and collects
every problem; the components (:mod:`pyco.components`) take their defaults
from these classes and check their options with :func:`check_options`, so a
default or a constraint has one definition.  ``docs/scenarios.md`` is generated
from this module (:func:`markdown`).

Why dataclasses and a small validator rather than pydantic or msgspec: the
tables are flat, the checks are a handful of bounds and cross-key rules, and
the messages must follow the project's one-line format
(``FILE: [table] key: what was wrong, what is expected``); a hand-written
validator of 200 lines does that without a dependency that would itself need
its errors rewritten.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

#: marks a key that has no default
REQUIRED: Any = dataclasses.MISSING

#: every number in a scenario is at most this large in magnitude unless its key says otherwise
MAX_MAGNITUDE = 1e6
#: strings (names, paths) are at most this long
MAX_STRING = 1000
#: the finest tick a system may use (integer ticks of 1/N s)
MAX_TICKS_PER_SECOND = 10**7
#: the longest simulation: end_time * MAX_TICKS_PER_SECOND stays far below 2**53 (exact float ticks)
MAX_END_TIME = 1e6
#: integers such as a covariance window are at most this large
MAX_INT = 10**6


@dataclass(frozen=True)
class Spec:
    """Type and constraint of one key.

    ``kind``: ``float``, ``int``, ``bool``, ``choice``, ``str``, ``path``,
    ``numbers`` (a table name -> number) or ``resolution`` ([width, height]).
    Bounds: ``lo``/``hi`` (inclusive unless ``lo_open``/``hi_open``).
    ``optional``: the key may be absent (default ``None``: "not set").
    """

    kind: str
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    optional: bool = False

    def expected(self) -> str:
        """What a value must be, in words."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(f'"{c}"' for c in self.choices)
        if self.kind == "str":
            return f"a string of at most {MAX_STRING} characters"
        if self.kind == "path":
            return "the path of an existing file"
        if self.kind == "numbers":
            return "a table of numbers, e.g. {z0 = 10.0}"
        if self.kind == "resolution":
            return "[width, height] in pixels, each 16 to 4096"
        what = "an integer" if self.kind == "int" else "a number"
        lo, hi = self.lo, self.hi
        if hi is None:
            hi = MAX_INT if self.kind == "int" else MAX_MAGNITUDE
        if lo is None:
            lo = -hi
        left = f"> {_fmt(lo)}" if self.lo_open else f">= {_fmt(lo)}"
        right = f"< {_fmt(hi)}" if self.hi_open else f"<= {_fmt(hi)}"
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{what} {left} and {right}{unit}"

    def check(self, value: Any) -> tuple[Any, str | None]:
        """``(converted value, None)`` or ``(None, problem)``."""
        if self.kind == "bool":
            return (value, None) if isinstance(value, bool) else (None, _got(value))
        if self.kind == "choice":
            if isinstance(value, int) and not isinstance(value, bool):
                value = str(value)
            return (value, None) if isinstance(value, str) and value in self.choices else (None, _got(value))
        if self.kind in ("str", "path"):
            if not isinstance(value, str):
                return None, _got(value)
            if len(value) > MAX_STRING:
                return None, f"got a string of {len(value)} characters"
            if any(ord(ch) < 32 for ch in value):
                return None, "got a string with control characters"
            return value, None
        if self.kind == "numbers":
            if not isinstance(value, dict):
                return None, _got(value)
            out = {}
            for k, v in value.items():
                number = Spec("float", "")
                conv, problem = number.check(v)
                if problem:
                    return None, f"{k}: {problem}"
                out[str(k)] = conv
            return out, None
        if self.kind == "resolution":
            ok = (
                isinstance(value, list)
                and len(value) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= 4096 for v in value)
            )
            return (list(value), None) if ok else (None, _got(value))
        if self.kind == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                return None, _got(value)
            conv = value
        else:
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                return None, _got(value)
            try:
                conv = float(value)
            except OverflowError:
                return None, "got an integer too large for a number"
            if not math.isfinite(conv):
                return None, f"got {value!r}"
        hi = self.hi if self.hi is not None else (MAX_INT if self.kind == "int" else MAX_MAGNITUDE)
        lo = self.lo if self.lo is not None else -hi
        if conv < lo or (self.lo_open and conv == lo) or conv > hi or (self.hi_open and conv == hi):
            return None, f"got {_short(value)}"
        return conv, None


def _fmt(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:20] + "..." + f" ({len(text)} characters)"


def _got(value) -> str:
    kind = {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "an array",
        dict: "a table",
    }.get(type(value), type(value).__name__)
    if isinstance(value, (bool, int, float)) or (isinstance(value, str) and len(value) <= 40):
        return f"got {_short(value)}"
    return f"got {kind}"


def key(default, kind, doc, unit="", **spec):
    """A dataclass field with its :class:`Spec`; ``default=None`` makes the key optional."""
    s = Spec(kind, doc, unit, optional=default is None, **spec)
    if isinstance(default, (dict, list)):
        return field(default_factory=lambda: type(default)(default), metadata={"spec": s})
    return field(default=default, metadata={"spec": s})


class Table:
    """Base of the table classes: their specs, defaults and cross-key checks."""

    NAME: ClassVar[str] = ""
    DOC: ClassVar[str] = ""

    @classmethod
    def specs(cls) -> dict[str, Spec]:
        return {f.name: f.metadata["spec"] for f in dataclasses.fields(cls)}  # type: ignore[arg-type]

    @classmethod
    def default(cls, name: str):
        """The default of key ``name`` (``REQUIRED`` when it has none)."""
        f = {f.name: f for f in dataclasses.fields(cls)}[name]  # type: ignore[arg-type]
        if f.default is not dataclasses.MISSING:
            return f.default
        if f.default_factory is not dataclasses.MISSING:
            return f.default_factory()
        return REQUIRED

    def problems(self) -> list[tuple[str, str]]:
        """Cross-key problems as ``(key, message)``; each table adds its rules."""
        return []


# --- the tables ----------------------------------------------------------------------


@dataclass(kw_only=True)
class Run(Table):
    NAME = "run"
    DOC = "The run: end time, seed, stops."
    end_time: float = key(REQUIRED, "float", "simulated time", "s", lo=0.0, lo_open=True, hi=MAX_END_TIME)
    seed: int = key(0, "int", "seed of every random choice of the run", lo=0, hi=2**32 - 1)
    name: str = key("", "str", "a short description (default: the file name)")
    ticks_per_second: int | None = key(
        None, "int", "the tick of the master (default: the coarsest exact one)", "1/s", lo=1, hi=MAX_TICKS_PER_SECOND
    )
    stop_on_touchdown: bool = key(True, "bool", "stop when the height z reaches 0")
    exchange: str = key(
        "pyco",
        "choice",
        "exchange semantics of the master: pyco (event-driven; a zero-delay link delivers within the "
        "instant, in dependency order) or jacobi (libcosim's fixed step of one tick: every part steps from "
        "the same communication point; a zero-delay link from a part arrives one tick late)",
        choices=("pyco", "jacobi"),
    )


@dataclass(kw_only=True)
class Plant(Table):
    NAME = "plant"
    DOC = "The plant FMU and its parameter values."
    fmu: str = key(
        "VerticalQuadrotor", "str", "a shipped model (VerticalQuadrotor, PlanarQuadrotor) or the path of an .fmu"
    )
    fmi_version: str = key("2", "choice", "FMI version of a shipped model", choices=("2", "3"))
    parameters: dict = key(
        {},
        "numbers",
        "FMU parameter values, e.g. {z0 = 10, vz0 = -2}; checked against the FMU's parameters and their min/max",
    )


@dataclass(kw_only=True)
class Observer(Table):
    NAME = "observer"
    DOC = "The optical-flow observer: ideal (true theta plus noise) or the rendered camera."
    kind: str = key(
        "ideal",
        "choice",
        "ideal: theta = v/z plus noise; camera: rendered images and OpenCV flow",
        choices=("ideal", "camera"),
    )
    period: float = key(REQUIRED, "float", "sample period (camera: 1/frame rate)", "s", lo=1e-4, hi=10.0)
    delay: float = key(0.0, "float", "transport delay from capture to the controller", "s", lo=0.0, hi=100.0)
    noise_std: float = key(0.0, "float", "ideal: std of the Gaussian noise on theta", "1/s", lo=0.0, hi=100.0)
    filter_tau: float = key(
        0.0, "float", "time constant of a first-order low-pass on theta (0: none)", "s", lo=0.0, hi=100.0
    )
    resolution: list = key([160, 120], "resolution", "camera: [width, height] in pixels")
    fov_deg: float = key(60.0, "float", "camera: horizontal field of view", "deg", lo=1.0, hi=170.0)
    max_corners: int = key(40, "int", "camera: at most this many Shi-Tomasi corners", lo=1, hi=10000)
    min_corners: int = key(6, "int", "camera: fewer tracked corners give no estimate", lo=3, hi=10000)
    pixel_noise_std: float = key(0.0, "float", "camera: std of the pixel noise in grey levels", "1", lo=0.0, hi=255.0)
    exposure: float = key(0.0, "float", "camera: motion-blur window", "s", lo=0.0, hi=1.0)
    texture: str | None = key(None, "path", "camera: ground texture image (default: procedural, seeded)")
    texture_extent: float = key(
        10.0, "float", "camera: ground width covered by the texture image", "m", lo=0.0, lo_open=True, hi=1e5
    )

    def problems(self):
        if self.min_corners > self.max_corners:
            return [
                (
                    "min_corners",
                    f"got {self.min_corners} > max_corners = {self.max_corners}, expected min_corners <= max_corners",
                )
            ]
        return []


_GAIN_MAX = 1e4


@dataclass(kw_only=True)
class Controller(Table):
    NAME = "controller"
    DOC = "The divergence controller u_z = K (theta_ref - theta), thrust = m (g + u_z) (the efference copy)."
    kind: str = key("P", "choice", "proportional or proportional-integral", choices=("P", "PI"))
    gain: float = key(
        REQUIRED,
        "float",
        "proportional gain K (the initial gain with [adaptive])",
        "m/s",
        lo=0.0,
        lo_open=True,
        hi=_GAIN_MAX,
    )
    integral_gain: float = key(0.0, "float", "I of the PI controller", "m", lo=0.0, hi=_GAIN_MAX)
    theta_ref: float = key(0.0, "float", "set point of theta_z (-c^2 for a landing)", "1/s", lo=-100.0, hi=100.0)
    period: float | None = key(None, "float", "control period (default: the observer's period)", "s", lo=1e-4, hi=10.0)
    mass: float | None = key(
        None, "float", "mass in the efference copy (default: the plant's m)", "kg", lo=0.0, lo_open=True, hi=1e4
    )
    thrust_min: float | None = key(None, "float", "lower saturation of the thrust", "N", lo=-1e5, hi=1e5)
    thrust_max: float | None = key(None, "float", "upper saturation of the thrust", "N", lo=-1e5, hi=1e5)
    actuator_delay: float = key(0.0, "float", "delay from the thrust command to the plant", "s", lo=0.0, hi=100.0)

    def problems(self):
        if self.thrust_min is not None and self.thrust_max is not None and self.thrust_min >= self.thrust_max:
            return [
                (
                    "thrust_min",
                    f"got {self.thrust_min} >= thrust_max = {self.thrust_max}, expected thrust_min < thrust_max",
                )
            ]
        return []


@dataclass(kw_only=True)
class Horizontal(Table):
    NAME = "horizontal"
    DOC = "The horizontal loop of the appendix: u_x = K_x (theta_x_ref - theta_x) (planar plant)."
    kind: str = key("P", "choice", "controller of theta_x", choices=("P", "PI"))
    gain: float = key(REQUIRED, "float", "proportional gain K_x", "m/s", lo=0.0, lo_open=True, hi=_GAIN_MAX)
    integral_gain: float = key(0.0, "float", "I of the PI controller", "m", lo=0.0, hi=_GAIN_MAX)
    theta_ref: float = key(0.0, "float", "set point of theta_x", "1/s", lo=-100.0, hi=100.0)


@dataclass(kw_only=True)
class Covariance(Table):
    NAME = "covariance"
    DOC = "The covariance monitor cov(thrust, theta) over the last N samples."
    window: int = key(20, "int", "number of samples N", lo=2, hi=100000)
    method: str = key(
        "aligned",
        "choice",
        "pairing of thrust and theta (see pyco/components/covariance.py)",
        choices=("aligned", "current", "theta_past"),
    )
    lag: int = key(1, "int", "theta_past: lag in samples", lo=1, hi=100000)
    axis: str = key(
        "z", "choice", "loop monitored: z (theta_z, thrust) or x (theta_x, thrust_x; planar plant)", choices=("z", "x")
    )
    pairing_offset: int = key(
        1, "int", "aligned: pair each thrust with the theta captured this many periods later", lo=0, hi=1000
    )


@dataclass(kw_only=True)
class Detector(Table):
    NAME = "detector"
    DOC = "The oscillation detector: cov > cov_threshold and theta > theta_threshold."
    cov_threshold: float = key(0.01, "float", "covariance threshold", "N/s", lo=-1e4, hi=1e4)
    theta_threshold: float = key(0.01, "float", "theta threshold", "1/s", lo=-100.0, hi=100.0)
    stop: bool = key(True, "bool", "stop the run at the detection")


@dataclass(kw_only=True)
class Adaptive(Table):
    NAME = "adaptive"
    DOC = "The adaptive gain: K = K' (1 + P e_cov), K'(t+T) = K' (1 + I e_cov), e_cov = cov_ref - cov."
    cov_ref: float = key(0.05, "float", "covariance set point", "N/s", lo=-1e3, hi=1e3)
    p: float = key(REQUIRED, "float", "P of the outer loop (relative to the gain)", "s/N", lo=0.0, hi=1e4)
    i: float = key(REQUIRED, "float", "I of the outer loop (relative to the gain)", "s/N", lo=0.0, hi=1e4)
    error_clip: float | None = key(
        None, "float", "clip |cov_ref - cov| to this value", "N/s", lo=0.0, lo_open=True, hi=1e3
    )
    error_max: float | None = key(
        None, "float", "upper bound of cov_ref - cov (= cov_ref: a negative cov counts as 0)", "N/s", lo=-1e3, hi=1e3
    )
    gain_min: float = key(0.0, "float", "lower bound of the gain state", "m/s", lo=0.0, hi=_GAIN_MAX)
    gain_max: float | None = key(
        None, "float", "upper bound of the gain state", "m/s", lo=0.0, lo_open=True, hi=_GAIN_MAX
    )
    feedforward: bool = key(
        False,
        "bool",
        "feed-forward of the descent: the gain state is also multiplied by "
        "exp(theta_ref T) each period (the loop's current set point)",
    )

    def problems(self):
        if self.gain_max is not None and self.gain_min >= self.gain_max:
            return [("gain_min", f"got {self.gain_min} >= gain_max = {self.gain_max}, expected gain_min < gain_max")]
        return []


@dataclass(kw_only=True)
class Supervisor(Table):
    NAME = "supervisor"
    DOC = "The supervisor of the landing on the edge of oscillation: hover, landing, final landing."
    landing: bool = key(True, "bool", "land after the hover (false: stop when the hover converges)")
    landing_method: str = key(
        "adaptive",
        "choice",
        "adaptive: the covariance loop keeps the gain on the edge "
        "during the descent; exponential: the gain is scheduled "
        "K_h exp(theta_ref t) from the edge gain K_h of the hover, "
        "the covariance loop off (Ho, de Croon et al.)",
        choices=("adaptive", "exponential"),
    )
    epsilon: float = key(
        0.005, "float", "hover converged when |cov_ref - cov| < epsilon", "N/s", lo=0.0, lo_open=True, hi=1e3
    )
    start_cov: float | None = key(
        None, "float", "start the landing when cov >= start_cov instead", "N/s", lo=-1e3, hi=1e3
    )
    min_hover_time: float = key(0.0, "float", "do not leave the hover before this time", "s", lo=0.0, hi=MAX_END_TIME)
    landing_theta_ref: float = key(-0.05, "float", "theta_ref of the landing (-c^2)", "1/s", lo=-100.0, hi=100.0)
    landing_cov_ref: float | None = key(
        None, "float", "cov_ref of the landing (default: [adaptive] cov_ref)", "N/s", lo=-1e3, hi=1e3
    )
    ramp_time: float = key(0.0, "float", "ramp of the set-point change", "s", lo=0.0, hi=1e4)
    gain_min: float = key(0.0, "float", "final landing when the gain drops to this value", "m/s", lo=0.0, hi=_GAIN_MAX)
    landing_i: float | None = key(
        None, "float", "I of the outer loop during the landing (default: [adaptive] i)", "s/N", lo=0.0, hi=1e4
    )
    hold_time: float = key(
        0.0,
        "float",
        "converged only if the mean cov_ref - cov over this time and over "
        "each of its halves is within epsilon (0: the first sample with "
        "|cov_ref - cov| < epsilon, the paper's criterion; take two "
        "oscillation periods)",
        "s",
        lo=0.0,
        hi=1e4,
    )
    gain_tolerance: float = key(
        1e6,
        "float",
        "converged only if the gain's range over the hold time is within this fraction of its mean",
        "1",
        lo=0.0,
    )
    theta_tolerance: float = key(
        1e6, "float", "converged only if the mean measured theta over the hold time is within this of 0", "1/s", lo=0.0
    )


@dataclass(kw_only=True)
class Estimators(Table):
    NAME = "estimators"
    DOC = (
        "Height estimators: thrust-based (van Breugel) and gain-based z = a K + b (with [adaptive]; "
        "only when a calibration or a, b are given)."
    )
    thrust: bool = key(True, "bool", "thrust-based height z = u_z / c^4")
    calibration: str | None = key(
        None,
        "path",
        "gain-based height from a calibration file of `pyco calibrate` "
        "(relative to the scenario file); a run on another loop than "
        "the calibration's warns and draws no gain-based height",
    )
    gain_a: float | None = key(
        None,
        "float",
        "gain-based height z = a K + b typed in by hand (uncalibrated; with gain_b, instead of calibration): a",
        "s",
        lo=-1e3,
        hi=1e3,
    )
    gain_b: float | None = key(None, "float", "gain-based height z = a K + b typed in by hand: b", "m", lo=-1e4, hi=1e4)

    def problems(self):
        by_hand = [k for k in ("gain_a", "gain_b") if getattr(self, k) is not None]
        if self.calibration is not None and by_hand:
            return [
                (
                    "calibration",
                    f"got both calibration and {' and '.join(by_hand)}, expected one of them "
                    "(a calibration file, or gain_a and gain_b by hand)",
                )
            ]
        if len(by_hand) == 1:
            other = "gain_b" if by_hand[0] == "gain_a" else "gain_a"
            return [(by_hand[0], f"got {by_hand[0]} without {other}, expected both (z = gain_a K + gain_b)")]
        if self.calibration is not None:
            from ..calibration import CalibrationError, read_calibration

            try:
                read_calibration(self.calibration)
            except CalibrationError as exc:
                return [("calibration", str(exc))]
        return []


#: every table, in the order of a system's data flow
TABLES: dict[str, type[Table]] = {
    t.NAME: t
    for t in (Run, Plant, Observer, Controller, Horizontal, Covariance, Detector, Adaptive, Supervisor, Estimators)
}
#: tables a scenario must have
REQUIRED_TABLES = ("run", "observer", "controller")
#: tables that are always part of the system (their defaults when absent)
ALWAYS_TABLES = ("plant",)
#: table -> a table it needs
NEEDS = {"adaptive": "covariance", "detector": "covariance", "supervisor": "adaptive"}
#: tables read by other parts of pyco (sweeps), not by the system
EXTRA_TABLES = ("sweep",)


def check_options(table: type[Table], owner: str, **values) -> None:
    """Check component options against a table's specs; raise ``ValueError`` naming every problem.

    ``None`` is accepted for optional keys.  Keys that are not in the table are not checked.
    """
    specs = table.specs()
    problems = []
    for name, value in values.items():
        spec = specs.get(name)
        if spec is None or (value is None and spec.optional):
            continue
        _, problem = spec.check(value)
        if problem:
            problems.append(f"{name}: {problem}, expected {spec.expected()}")
    if problems:
        raise ValueError(f"{owner}: " + "; ".join(problems))


def markdown() -> str:
    """The schema as Markdown (``docs/scenarios.md`` is this text; a test keeps it in sync)."""
    lines = [
        "<!-- generated from pyco/scenario/schema.py by `python -m pyco.scenario.schema`; do not edit -->",
        "# Scenario files",
        "",
        "A scenario is a TOML file with one table per part of the system; a part whose table is absent",
        "is not in the system. Required tables: " + ", ".join(f"`[{t}]`" for t in REQUIRED_TABLES) + ".",
        "Dependencies: " + ", ".join(f"`[{a}]` needs `[{b}]`" for a, b in NEEDS.items()) + ".",
        "Unknown tables and keys are errors. Every problem of a file is reported at once, one line each:",
        "`pyco: error: FILE: [table] key: what was wrong, expected what` (exit code 2, nothing written).",
        f"Numbers are finite and at most {MAX_MAGNITUDE:g} in magnitude unless a key says otherwise;",
        f"strings are at most {MAX_STRING} characters. A `[sweep]` table is read by `pyco sweep`",
        "(see `pyco/sweep.py`); `pyco run` runs the base point only and says so.",
        "",
    ]
    for name, table in TABLES.items():
        lines += [
            f"## `[{name}]`",
            "",
            table.DOC,
            "",
            "| key | default | unit | expected | meaning |",
            "|---|---|---|---|---|",
        ]
        for k, spec in table.specs().items():
            d = table.default(k)
            if d is REQUIRED:
                dtext = "**required**"
            elif d is None:
                dtext = "not set"
            else:
                dtext = f"`{_toml(d)}`"
            unit = spec.unit if spec.unit and spec.unit != "1" else ""
            lines.append(f"| `{k}` | {dtext} | {unit} | {spec.expected()} | {spec.doc} |")
        lines.append("")
    lines += [
        "## Outputs",
        "",
        "`pyco run` writes into its output folder:",
        "",
        "* `timeseries.csv`: one header row (`time` and the signal names), then one row per event of the",
        "  master; every value is a float. The main signals come first (`z, vz, theta_z, theta_measured,",
        "  thrust, ...`), then every other signal by its full name (`component.output`); units are in",
        "  `summary.json` (`units`).",
        "* `summary.json`: stop reason, end time, detection, convergence, phases, final values, warnings,",
        "  the overrides given with `--set`, the effective values of the main settings, units and metadata.",
        "* `plot.png`: the main signals over time.",
        "",
    ]
    return "\n".join(lines)


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, dict):
        return "{}" if not v else "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


if __name__ == "__main__":  # pragma: no cover
    print(markdown(), end="")
