"""The discrete parts as FMI 2.0 Co-Simulation FMUs: definitions, sources, build.

Each part of a scenario with the ideal observer (:mod:`pyco.components`) has a C
twin in ``pyco/export/c/part/<part>.c`` -- the same algorithm, in the same order
of operations, and no FMI call -- wrapped by the part glue
(``pyco/export/c/part/part_fmi2.c``): the FMI 2 state machine, the hardened API
of the plant FMUs, and the schedule of a self-timed part (it fires at
``offset + k period`` whatever communication step divides its period, holds its
outputs in between, and delays each input by its own ``<input>_delay`` exactly
on the grid of communication points).

The inputs and outputs of a part FMU are those of its Python component (names, order,
meanings, units: :class:`PartDef`), with what only the FMU has kept here (the outputs
through which it reports what the Python part reports as events, the units an instance
sets, the values of unconnected inputs).  The FMU parameters are defined here once per part (:data:`PARTS`); where a
parameter is a scenario key, its unit, bounds and description are read from the
scenario schema (:mod:`pyco.scenario.schema`), the one definition.  A key that
a scenario may leave unset (``error_clip``, ``gain_max``, ``thrust_min`` ...)
is a Real parameter and a Boolean ``has_<key>``.  A choice (``method``,
``kind``, ``landing_method``, ``axis``) is an Integer parameter whose
description lists its values.  :func:`part_values` reads the values a pyco
component runs with, so an export uses exactly what ``pyco run`` uses.

``pyco build`` writes the part FMUs into ``fmus/parts/`` (:func:`build_parts`),
with the binaries of this platform and, with a MinGW-w64 cross compiler, of
Windows x86_64, like the plant FMUs.
"""

from __future__ import annotations

import importlib
import math
import os
import shutil
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

from ..components.base import Component
from ..components.envelope import CAUSES
from ..constants import G
from ..errors import BuildError
from ..scenario import schema as S

__all__ = [
    "Param",
    "Signal",
    "PartDef",
    "PARTS",
    "ENVELOPE_CAUSES",
    "PART_DIR",
    "part_for",
    "part_values",
    "part_fmu_path",
    "build_parts",
    "part_content",
]

#: the part glue and algorithms
PART_DIR = Path(__file__).resolve().parent / "c" / "part"
#: the files of the plant glue a part FMU takes too: the standard's headers and the shared logger
_GLUE_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h", "fmi2_log.h")
_DBL_MAX = 1.7976931348623157e308


@dataclass(frozen=True)
class Param:
    """One FMU parameter: ``kind`` is ``Real``, ``Integer`` or ``Boolean``."""

    name: str
    kind: str
    start: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False

    @property
    def declared_lo(self) -> float | None:
        """The ``min`` the model description declares and the FMU accepts (``value >= min``): an
        excluded minimum (``> 0``) as the next double the FMU takes, the smallest normal one above 0
        (FMI 2 has no exclusive minimum)."""
        if self.lo is None or not self.lo_open:
            return self.lo
        return sys.float_info.min if self.lo == 0 else math.nextafter(self.lo, math.inf)


@dataclass(frozen=True)
class Signal:
    """An input or output of a part (Real); ``start`` is an input's value when unconnected."""

    name: str
    doc: str
    unit: str = ""
    start: float = 0.0


@dataclass(frozen=True)
class PartDef:
    """A part FMU: its model name, algorithm file, parameters, and the Python component it twins.

    Its inputs and outputs are the component's (:attr:`inputs`, :attr:`outputs`): their names
    and order, meanings (``docs``) and units (``input_units``, ``units``; a dimensionless ``"1"``
    is a Real without unit in the model description) are read from the class, the one
    declaration.  What is the FMU's own is here: ``fmu_outputs``, the outputs the FMU has beyond
    the component's (what the Python part reports as events or a stop request, an FMU reports
    as outputs); ``units``, the unit the FMU declares for a port whose Python unit is set by the
    instance or follows the loop (``""``: none); ``starts``, the value an unconnected input
    holds in the FMU (0 otherwise).
    """

    model: str
    source: str
    doc: str
    params: tuple[Param, ...]
    #: the Python component class it twins (module path, class name)
    component: tuple[str, str]
    extra_sources: tuple[str, ...] = field(default=())
    fmu_outputs: tuple[Signal, ...] = ()
    units: Mapping[str, str] = field(default_factory=dict)
    starts: Mapping[str, float] = field(default_factory=dict)

    def component_class(self) -> type[Component]:
        """The Python component class it twins."""
        module, name = self.component
        return getattr(importlib.import_module(module), name)

    def _signals(self, names, units: Mapping[str, str]) -> tuple[Signal, ...]:
        cls = self.component_class()
        missing = [n for n in names if n not in cls.docs]
        if missing:
            raise BuildError(f"{self.model}: {cls.__name__}.docs has no meaning of {', '.join(missing)}")
        out = []
        for n in names:
            unit = self.units[n] if n in self.units else units.get(n, "")
            out.append(Signal(n, cls.docs[n], "" if unit == "1" else unit, float(self.starts.get(n, 0.0))))
        return tuple(out)

    @property
    def inputs(self) -> tuple[Signal, ...]:
        """The FMU's inputs: the component's (every one it can have), in its order."""
        cls = self.component_class()
        return self._signals(cls.inputs, cls.input_units)

    @property
    def outputs(self) -> tuple[Signal, ...]:
        """The FMU's outputs: the component's, then :attr:`fmu_outputs`."""
        cls = self.component_class()
        return self._signals(cls.outputs, cls.units) + self.fmu_outputs

    def real_params(self) -> list[Param]:
        common = [
            Param(
                "period", "Real", 0.03, "sample period T: the part fires at startTime + offset + k T", "s", 1e-4, 10.0
            ),
            Param("offset", "Real", 0.0, "time of the first sample after the start time", "s", 0.0, S.MAX_END_TIME),
        ]
        own = [p for p in self.params if p.kind == "Real"]
        delays = [
            Param(
                f"{s.name}_delay",
                "Real",
                0.0,
                f"transport delay of the input {s.name}: the part reads the value {s.name} had this "
                "long before the sample instant (a whole number of communication steps)",
                "s",
                0.0,
                100.0,
            )
            for s in self.inputs
        ]
        return common + own + delays

    def int_params(self) -> list[Param]:
        return [p for p in self.params if p.kind == "Integer"]

    def bool_params(self) -> list[Param]:
        return [p for p in self.params if p.kind == "Boolean"]


def schema_param(
    table: type[S.Table], key: str, *, name: str | None = None, start=None, doc=None, flag: bool = True
) -> list[Param]:
    """The FMU parameter(s) of a scenario key: unit, bounds and meaning from the schema.

    A choice becomes an Integer (its values listed in the description), an int an
    Integer, a bool a Boolean, a float a Real; an optional key also gets ``has_<key>``
    unless ``flag`` is false (pyco resolves its default before the part sees it).
    """
    spec = table.specs()[key]
    name = name or key
    default = table.default(key)
    if start is None:
        start = None if default is S.REQUIRED else default
    text = f"{doc}: {spec.doc}" if doc else spec.doc
    where = f"[{table.NAME}] {key}"
    if spec.kind == "choice":
        values = ", ".join(f"{i}: {c}" for i, c in enumerate(spec.choices))
        value = spec.choices.index(start) if isinstance(start, str) else (start or 0)
        return [Param(name, "Integer", value, f"{text} ({values}; {where})", "", 0, len(spec.choices) - 1)]
    if spec.kind == "bool":
        return [Param(name, "Boolean", bool(start), f"{text} ({where})")]
    if spec.kind == "int":
        hi = spec.hi if spec.hi is not None else S.MAX_INT
        lo = spec.lo if spec.lo is not None else -hi
        return [Param(name, "Integer", int(start if start is not None else lo), f"{text} ({where})", "", lo, hi)]
    hi = spec.hi if spec.hi is not None else S.MAX_MAGNITUDE
    lo = spec.lo if spec.lo is not None else -hi
    if start is None:
        start = lo if not spec.lo_open else (hi if hi < 1.0 else 1.0)
    unit = spec.unit if spec.unit != "1" else ""
    result = [Param(name, "Real", float(start), f"{text} ({where})", unit, lo, hi, spec.lo_open)]
    if spec.optional and flag:
        result.append(Param(f"has_{name}", "Boolean", False, f"{name} is set (false: as a scenario without {where})"))
    return result


def _params(*groups) -> tuple[Param, ...]:
    return tuple(p for g in groups for p in (g if isinstance(g, list) else [g]))


_C, _A, _SU = S.Controller, S.Adaptive, S.Supervisor
#: the signals whose unit is the loop's (a thrust loop: thrust N, gain m/s, cov N/s, i s/N; a velocity
#: loop: vz_cmd m/s, gain m, cov m/s2, i s2/m): declared without a unit by the parts that serve both;
#: an exported SSD's connectors carry the loop's (pyco.export.ssp.LOOP_UNITS)
_LOOP_UNITS = {s: "" for s in ("thrust", "gain", "gain_state", "cov", "cov_ref", "cov_error", "i")}
_FIRST_SAMPLE = (
    "the first sample takes {what} instead of its inputs (pyco export sets the plant's initial outputs: "
    "an importer may leave every input at 0 before its first step, FMPy's simulate_ssp does)"
)
_LOOP = "(thrust loop; a velocity loop: m/s2)"

OBSERVER = PartDef(
    "IdealObserver",
    "observer.c",
    "Ideal optical-flow observer: theta = v / z plus seeded Gaussian noise (numpy's default_rng)",
    _params(
        schema_param(S.Observer, "noise_std"),
        Param(
            "seed",
            "Real",
            0.0,
            "seed of the noise generator, numpy.random.default_rng(seed); pyco passes the run's noise stream",
            "",
            0.0,
            2.0**32 - 1,
        ),
        Param("planar", "Boolean", False, "also observe theta_x = vx / z (planar plant)"),
        Param("z_start", "Real", 1.0, "z at the first sample (with has_start)", "m", -1e6, 1e6),
        Param("vz_start", "Real", 0.0, "vz at the first sample (with has_start)", "m/s", -1e6, 1e6),
        Param("vx_start", "Real", 0.0, "vx at the first sample (with has_start)", "m/s", -1e6, 1e6),
        Param("has_start", "Boolean", False, _FIRST_SAMPLE.format(what="z_start, vz_start, vx_start")),
    ),
    component=("pyco.components.observer", "IdealObserver"),
    extra_sources=("rng.h", "ziggurat.h"),
    units={"z": "m", "vz": "m/s", "vx": "m/s"},
    starts={"z": 1.0},
)

CONTROLLER = PartDef(
    "DivergenceController",
    "controller.c",
    "Divergence controller u_z = K (theta_ref - theta) (+ I integral), thrust = m (g + u_z)",
    _params(
        schema_param(_C, "kind"),
        schema_param(_C, "integral_gain"),
        schema_param(_C, "mass", start=1.0),
        Param(
            "g",
            "Real",
            G,
            "gravity in the efference copy (the plant's g; 0 for the horizontal axis)",
            "m/s2",
            0.0,
            100.0,
        ),
        Param("axis", "Integer", 0, "axis of the loop (0: z, thrust = m (g + u); 1: x, thrust = m u)", "", 0, 1),
        schema_param(_C, "thrust_min", start=-1e5),
        schema_param(_C, "thrust_max", start=1e5),
    ),
    component=("pyco.components.controller", "DivergenceController"),
    starts={"gain": 1.0},
)

VELOCITY = PartDef(
    "VelocityController",
    "velocity.c",
    "Velocity-command controller of the robot: vz_cmd = K (theta_ref - theta), |vz_cmd| <= vz_cmd_max",
    (
        Param(
            "vz_cmd_max", "Real", 0.75, "bound of the command magnitude (the plant's vz_cmd_max)", "m/s", 0.0, 1e3, True
        ),
        Param("has_vz_cmd_max", "Boolean", False, "vz_cmd_max is set (false: the command is not bounded)"),
    ),
    component=("pyco.components.velocity", "VelocityController"),
    starts={"gain": 1.0},
)

COVARIANCE = PartDef(
    "CovarianceMonitor",
    "covariance.c",
    "Covariance monitor cov(thrust, theta) over the last N samples",
    _params(
        schema_param(S.Covariance, "window"),
        schema_param(S.Covariance, "method"),
        schema_param(S.Covariance, "lag"),
        schema_param(S.Covariance, "pairing_offset"),
    ),
    component=("pyco.components.covariance", "CovarianceMonitor"),
    units={"thrust_stamp": "s", "theta": "1/s", "theta_stamp": "s", **_LOOP_UNITS},
)

ADAPTIVE = PartDef(
    "AdaptiveGain",
    "adaptive.c",
    "Adaptive gain on the edge of oscillation: K = K' (1 + P e), K'(t+T) = K' (1 + I e), e = cov_ref - cov",
    _params(
        schema_param(_C, "gain", name="gain0", start=1.0, doc="initial gain state K'(0) of the monitored loop"),
        schema_param(_A, "p"),
        schema_param(_A, "error_clip", start=1.0),
        schema_param(_A, "error_max", start=0.0),
        schema_param(_A, "error_min", start=0.0),
        schema_param(_A, "gain_min"),
        schema_param(_A, "used_gain_min"),
        schema_param(_A, "gain_max", start=1e4),
        schema_param(_A, "feedforward"),
    ),
    component=("pyco.components.adaptive", "AdaptiveGain"),
    units=_LOOP_UNITS,
    starts={"cov_ref": 0.05, "adapt": 1.0},
)

DETECTOR = PartDef(
    "OscillationDetector",
    "detector.c",
    "Oscillation detector: cov > cov_threshold and theta > theta_threshold",
    _params(schema_param(S.Detector, "cov_threshold"), schema_param(S.Detector, "theta_threshold")),
    component=("pyco.components.detector", "OscillationDetector"),
    units=_LOOP_UNITS,
    fmu_outputs=(
        Signal("detection_height", "z at the detection (0 before)", "m"),
        Signal("detection_gain", "gain at the detection (0 before)"),
        Signal("detection_time", "time of the detection (0 before)", "s"),
    ),
)

SUPERVISOR = PartDef(
    "Supervisor",
    "supervisor.c",
    "Supervisor of the landing on the edge of oscillation: hover (0), landing (1), final landing (2)",
    _params(
        schema_param(_A, "cov_ref", name="hover_cov_ref", doc="covariance set point of the hover"),
        schema_param(_SU, "epsilon"),
        schema_param(_SU, "start_cov", start=0.2),
        schema_param(_SU, "landing"),
        schema_param(_SU, "landing_method"),
        schema_param(_SU, "landing_theta_ref"),
        schema_param(_SU, "landing_cov_ref", start=0.05, flag=False),
        schema_param(_SU, "ramp_time"),
        schema_param(_SU, "gain_min"),
        schema_param(_SU, "min_hover_time"),
        schema_param(_A, "i", name="hover_i", doc="I of the outer loop in the hover"),
        schema_param(_SU, "landing_i", start=0.0, flag=False),
        schema_param(_SU, "hold_time"),
        schema_param(_SU, "gain_tolerance"),
        schema_param(_SU, "theta_tolerance"),
    ),
    component=("pyco.components.supervisor", "Supervisor"),
    fmu_outputs=(
        Signal("converged", "1 once the hover converged without a landing (pyco stops the run there)"),
        Signal(
            "final_landing",
            "1 from the sample where the landing ends, phase 2 "
            "(pyco stops the run there with stop reason final_landing)",
        ),
    ),
    units={"theta": "1/s", "z": "m", **_LOOP_UNITS},
)

THRUST_ESTIMATOR = PartDef(
    "ThrustHeightEstimator",
    "thrust_estimator.c",
    "Thrust-based height z = (thrust / m - g) / c^4 (van Breugel), held in hover",
    (
        Param("mass", "Real", 1.0, "mass in the efference copy", "kg", 0.0, 1e4, True),
        Param("g", "Real", G, "gravity in the efference copy", "m/s2", 0.0, 100.0),
        Param("min_c2", "Real", 1e-6, "c^2 = -theta_ref at or below which the estimate is held", "1/s", 0.0, 100.0),
    ),
    component=("pyco.components.estimators", "ThrustHeightEstimator"),
)

GAIN_ESTIMATOR = PartDef(
    "GainHeightEstimator",
    "gain_estimator.c",
    "Stability-based height z = a K + b (a calibration of the loop)",
    _params(
        schema_param(S.Estimators, "gain_a", name="a", start=1.0, flag=False),
        schema_param(S.Estimators, "gain_b", name="b", start=0.0, flag=False),
    ),
    component=("pyco.components.estimators", "GainHeightEstimator"),
    units={"gain": "m/s"},
)

FILTER = PartDef(
    "LowPassFilter",
    "filter.c",
    "First-order low-pass filter y += (1 - exp(-T / tau)) (x - y)",
    tuple(schema_param(S.Observer, "filter_tau", name="tau")),
    component=("pyco.components.filters", "LowPassFilter"),
    units={"x": "1/s", "y": "1/s"},
)

JUMP = PartDef(
    "JumpLimiter",
    "jump.c",
    "Rejection of measurement jumps: a sample beyond jump_max of the last accepted value moves it by jump_step",
    _params(schema_param(S.Observer, "jump_max", start=1.0, flag=False), schema_param(S.Observer, "jump_step")),
    component=("pyco.components.filters", "JumpLimiter"),
    units={"x": "1/s", "y": "1/s"},
)

#: the codes of the envelope's output ``cause`` (0: inside the envelope)
#: the code of each runaway cause in the FMU output ``cause``: 1, 2, ... in the order of
#: :data:`pyco.components.envelope.CAUSES` (0: inside the envelope)
ENVELOPE_CAUSES = {cause: k + 1 for k, cause in enumerate(CAUSES)}

ENVELOPE = PartDef(
    "Envelope",
    "envelope.c",
    "Envelope of the experiment: runaway = 1 (latched) from the sample where the run left it; pyco stops "
    "the run there with stop reason runaway",
    _params(
        schema_param(S.Envelope, "height_factor"),
        schema_param(S.Envelope, "height_margin"),
        schema_param(S.Envelope, "gain_floor"),
        schema_param(S.Envelope, "gain_time"),
        schema_param(S.Envelope, "drift_speed"),
        schema_param(S.Envelope, "negative_gain"),
        Param("watch_gain", "Boolean", True, "check the gain input (pyco: with [adaptive])"),
        Param(
            "z_start_value", "Real", 1.0, "z_start, the height of the first sample (with has_z_start)", "m", -1e6, 1e6
        ),
        Param("has_z_start", "Boolean", False, _FIRST_SAMPLE.format(what="z_start_value as its height z_start")),
    ),
    component=("pyco.components.envelope", "Envelope"),
    fmu_outputs=(
        Signal("runaway", "1 from the sample that left the envelope on (pyco's stop reason runaway), else 0"),
        Signal(
            "cause",
            "why: " + ", ".join(f"{v}: {k}" for k, v in ENVELOPE_CAUSES.items()) + " (0 inside the envelope)",
        ),
        Signal("runaway_time", "time of the sample that left the envelope (0 before)", "s"),
        Signal("z_start", "height at the first sample", "m"),
        Signal("height_limit", "height_factor max(z_start, 0) + height_margin", "m"),
    ),
    units={"z": "m", "vz": "m/s", **_LOOP_UNITS},
    starts={"z": 1.0, "gain": 1.0},
)

#: every part FMU, by model name
PARTS: dict[str, PartDef] = {
    p.model: p
    for p in (
        OBSERVER,
        CONTROLLER,
        VELOCITY,
        COVARIANCE,
        ADAPTIVE,
        DETECTOR,
        SUPERVISOR,
        THRUST_ESTIMATOR,
        GAIN_ESTIMATOR,
        FILTER,
        JUMP,
        ENVELOPE,
    )
}


def part_for(component) -> PartDef:
    """The part FMU of a pyco component (by its class), or ``KeyError``."""
    cls = type(component)
    for part in PARTS.values():
        if part.component == (cls.__module__, cls.__name__):
            return part
    raise KeyError(f"{component.name}: no part FMU for {cls.__name__}")


def _opt(value, none=math.inf):
    """``(value, is set)`` of an optional bound stored as +-inf or None."""
    if value is None or (isinstance(value, float) and math.isinf(value)):
        return None, False
    return float(value), True


def part_values(component) -> dict[str, Any]:
    """The FMU parameter values of a pyco component: what it runs with.

    Only parameters that differ from nothing are returned: every parameter of the part
    (its defaults are not relied on), plus ``period`` and ``offset``.
    """
    c = component
    part = part_for(c)
    v: dict[str, Any] = {"period": c.period, "offset": c.offset}
    if part is OBSERVER:
        v.update(noise_std=c.noise_std, seed=float(c.seed), planar=c.planar)
    elif part is CONTROLLER:
        lo, has_lo = _opt(c.thrust_min)
        hi, has_hi = _opt(c.thrust_max)
        v.update(
            kind=["P", "PI"].index(c.kind),
            integral_gain=c.integral_gain,
            mass=c.mass,
            g=c.g,
            axis=["z", "x"].index(c.axis),
            thrust_min=lo if has_lo else -1e5,
            has_thrust_min=has_lo,
            thrust_max=hi if has_hi else 1e5,
            has_thrust_max=has_hi,
        )
    elif part is VELOCITY:
        vmax, has = _opt(c.vz_cmd_max)
        v.update(vz_cmd_max=vmax if has else 0.75, has_vz_cmd_max=has)
    elif part is COVARIANCE:
        v.update(
            window=c.window,
            method=["aligned", "current", "theta_past"].index(c.method),
            lag=c.lag,
            pairing_offset=c.pairing_offset,
        )
    elif part is ADAPTIVE:
        clip, has_clip = _opt(c.error_clip)
        emax, has_emax = _opt(c.error_max)
        emin, has_emin = _opt(c.error_min)
        ugmin, has_ugmin = _opt(c.used_gain_min)
        gmax, has_gmax = _opt(c.gain_max)
        v.update(
            gain0=c.gain0,
            p=c.p,
            error_clip=clip if has_clip else 1.0,
            has_error_clip=has_clip,
            error_max=emax if has_emax else 0.0,
            has_error_max=has_emax,
            error_min=emin if has_emin else 0.0,
            has_error_min=has_emin,
            gain_min=c.gain_min,
            used_gain_min=ugmin if has_ugmin else 0.0,
            has_used_gain_min=has_ugmin,
            gain_max=gmax if has_gmax else 1e4,
            has_gain_max=has_gmax,
            feedforward=c.feedforward,
        )
    elif part is DETECTOR:
        v.update(cov_threshold=c.cov_threshold, theta_threshold=c.theta_threshold)
    elif part is SUPERVISOR:
        sc, has_sc = _opt(c.start_cov)
        v.update(
            hover_cov_ref=c.hover_cov_ref,
            epsilon=c.epsilon,
            start_cov=sc if has_sc else 0.2,
            has_start_cov=has_sc,
            landing=c.landing,
            landing_method=["adaptive", "exponential"].index(c.landing_method),
            landing_theta_ref=c.landing_theta_ref,
            landing_cov_ref=c.landing_cov_ref,
            ramp_time=c.ramp_time,
            gain_min=c.gain_min,
            min_hover_time=c.min_hover_time,
            hover_i=c.hover_i,
            landing_i=c.landing_i,
            hold_time=c.hold_time,
            gain_tolerance=c.gain_tolerance,
            theta_tolerance=c.theta_tolerance,
        )
    elif part is THRUST_ESTIMATOR:
        v.update(mass=c.mass, g=c.g, min_c2=c.min_c2)
    elif part is GAIN_ESTIMATOR:
        v.update(a=c.a, b=c.b)
    elif part is FILTER:
        v.update(tau=c.tau)
    elif part is JUMP:
        v.update(jump_max=c.jump_max, jump_step=c.jump_step)
    elif part is ENVELOPE:
        v.update(
            height_factor=c.height_factor,
            height_margin=c.height_margin,
            gain_floor=c.gain_floor,
            gain_time=c.gain_time,
            drift_speed=c.drift_speed,
            negative_gain=c.negative_gain,
            watch_gain=c.watch_gain,
        )
    return v


def part_fmu_path(model: str) -> Path:
    """The shipped part FMU ``fmus/parts/<model>.fmu`` (:func:`pyco.paths.part_fmu_dir`)."""
    from ..paths import part_fmu_dir

    return part_fmu_dir() / f"{model}.fmu"


# ------------------------------------------------------------------------------ sources
def _c_name(name: str) -> str:
    return name.upper()


def _c_double(x: float) -> str:
    if math.isinf(x):
        return "-DBL_MAX_" if x < 0 else "DBL_MAX_"
    return repr(float(x))


def _or(x: float | None, default: float) -> float:
    return default if x is None else x


def _c_list(values) -> str:
    return "{" + ", ".join(values) + "}" if values else "{0}"


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def config_header(part: PartDef, token: str) -> str:
    """The generated ``config.h``: sizes, names, defaults, ranges and accessors of a part."""
    reals, ints, bools = part.real_params(), part.int_params(), part.bool_params()
    nr, nu, ny = len(reals), len(part.inputs), len(part.outputs)
    lines = [
        f"/* {part.model}: generated by pyco (pyco/export/parts.py); do not edit. */",
        "#ifndef PYCO_PART_CONFIG_H",
        "#define PYCO_PART_CONFIG_H",
        f"#define PART_NAME {_c_string(part.model)}",
        f"#define PART_SOURCE {_c_string(part.source)}",
        f"#define INSTANTIATION_TOKEN {_c_string(token)}",
        f"#define NR {nr}",
        f"#define NI {len(ints)}",
        f"#define NB {len(bools)}",
        f"#define NU {nu}",
        f"#define NY {ny}",
        "#define R_PERIOD 0",
        "#define R_OFFSET 1",
        f"#define R_DELAY0 {nr - nu}",
        f"#define R_DEFAULTS {_c_list([_c_double(p.start) for p in reals])}",
        f"#define R_MIN {_c_list([_c_double(_or(p.declared_lo, -math.inf)) for p in reals])}",
        f"#define R_MAX {_c_list([_c_double(p.hi if p.hi is not None else math.inf) for p in reals])}",
        "#define R_NAMES "
        + _c_list([_c_string(n) for n in [p.name for p in reals] + [s.name for s in part.inputs + part.outputs]]),
        f"#define U_DEFAULTS {_c_list([_c_double(s.start) for s in part.inputs])}",
        "#define DBL_MAX_ 1.7976931348623157e308",
    ]
    if ints:
        lines += [
            f"#define I_DEFAULTS {_c_list([str(int(p.start)) for p in ints])}",
            f"#define I_MIN {_c_list([str(int(p.lo or 0)) for p in ints])}",
            f"#define I_MAX {_c_list([str(int(p.hi or 0)) for p in ints])}",
            f"#define I_NAMES {_c_list([_c_string(p.name) for p in ints])}",
        ]
    if bools:
        lines += [
            f"#define B_DEFAULTS {_c_list(['1' if p.start else '0' for p in bools])}",
            f"#define B_NAMES {_c_list([_c_string(p.name) for p in bools])}",
        ]
    lines.append("/* accessors: p is the PartParams of the part */")
    lines += [f"#define P_{_c_name(p.name)} (p->r[{k}])" for k, p in enumerate(reals)]
    lines += [f"#define I_{_c_name(p.name)} (p->i[{k}])" for k, p in enumerate(ints)]
    lines += [f"#define B_{_c_name(p.name)} (p->b[{k}])" for k, p in enumerate(bools)]
    lines += [f"#define U_{_c_name(s.name)} {k}" for k, s in enumerate(part.inputs)]
    lines += [f"#define Y_{_c_name(s.name)} {k}" for k, s in enumerate(part.outputs)]
    lines += ["#endif", ""]
    return "\n".join(lines)


def source_files(part: PartDef) -> list[str]:
    """The files under ``sources/`` of a part FMU (the compiled one first)."""
    return ["part_fmi2.c", "part.h", "config.h", part.source, *part.extra_sources, *_GLUE_HEADERS]


# ------------------------------------------------------------------------------ description
def _fmt(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


#: the default experiment of a part FMU: its default period divided by this many steps ...
DEFAULT_STEPS_PER_PERIOD = 3
#: ... for this many periods
DEFAULT_PERIODS = 100


def default_experiment(part: PartDef) -> str:
    """``<DefaultExperiment>`` of a part: a step the part accepts with its default parameters (its
    default period divided by :data:`DEFAULT_STEPS_PER_PERIOD`) over :data:`DEFAULT_PERIODS` periods,
    so that a tool run with its defaults (``fmusim simulate``) steps it."""
    period = part.real_params()[0].start
    step = period / DEFAULT_STEPS_PER_PERIOD
    return f'  <DefaultExperiment startTime="0" stopTime="{_fmt(period * DEFAULT_PERIODS)}" stepSize="{_fmt(step)}"/>'


def model_description(part: PartDef, token: str) -> str:
    """``modelDescription.xml`` (FMI 2.0 Co-Simulation) of a part."""
    from .. import __version__
    from .description import LOG_CATEGORIES, unit_definitions

    reals, ints, bools = part.real_params(), part.int_params(), part.bool_params()
    units = sorted({u for u in [p.unit for p in reals] + [s.unit for s in part.inputs + part.outputs] if u})
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="2.0"',
        f"  modelName={quoteattr(part.model)}",
        f"  guid={quoteattr(token)}",
        f"  description={quoteattr(part.doc)}",
        f"  generationTool={quoteattr('pyco ' + __version__)}",
        '  variableNamingConvention="structured"',
        '  numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier={quoteattr(part.model)} canHandleVariableCommunicationStepSize="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"',
        '    canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">',
        "    <SourceFiles>",
        '      <File name="part_fmi2.c"/>',
        "    </SourceFiles>",
        "  </CoSimulation>",
    ]
    if units:
        out += unit_definitions(units)
    out.append("  <LogCategories>")
    out += [f"    <Category name={quoteattr(n)} description={quoteattr(d)}/>" for n, d in LOG_CATEGORIES]
    out.append("  </LogCategories>")
    out.append(default_experiment(part))
    out.append("  <ModelVariables>")

    def real_attrs(unit, lo=None, hi=None, start=None):
        a = f" unit={quoteattr(unit)}" if unit else ""
        if lo is not None:
            a += f' min="{_fmt(lo)}"'
        if hi is not None:
            a += f' max="{_fmt(hi)}"'
        if start is not None:
            a += f' start="{_fmt(start)}"'
        return a

    def variable(name, vr, kind, doc, element):
        """One ScalarVariable; ``kind``: its causality, variability and initial attributes."""
        out.append(
            f'    <ScalarVariable name={quoteattr(name)} valueReference="{vr}" {kind} description={quoteattr(doc)}>'
        )
        out.append(f"      {element}")
        out.append("    </ScalarVariable>")

    parameter = 'causality="parameter" variability="fixed" initial="exact"'
    n_in = len(reals) + len(part.inputs)  # the Real value references before the first output
    for vr, p in enumerate(reals):
        variable(p.name, vr, parameter, p.doc, f"<Real{real_attrs(p.unit, p.declared_lo, p.hi, p.start)}/>")
    for k, s in enumerate(part.inputs):
        kind = 'causality="input" variability="continuous"'
        variable(s.name, len(reals) + k, kind, s.doc, f"<Real{real_attrs(s.unit, start=s.start)}/>")
    for k, s in enumerate(part.outputs):
        kind = 'causality="output" variability="discrete" initial="calculated"'
        variable(s.name, n_in + k, kind, s.doc, f"<Real{real_attrs(s.unit)}/>")
    for vr, p in enumerate(ints):
        element = f'<Integer min="{int(p.lo or 0)}" max="{int(p.hi or 0)}" start="{int(p.start)}"/>'
        variable(p.name, vr, parameter, p.doc, element)
    for vr, p in enumerate(bools):
        variable(p.name, vr, parameter, p.doc, f'<Boolean start="{_fmt(bool(p.start))}"/>')
    outputs = range(n_in + 1, n_in + len(part.outputs) + 1)  # their indices (1-based, in file order)
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    out.append("    <Outputs>")
    out += [f'      <Unknown index="{i}" dependencies=""/>' for i in outputs]
    out.append("    </Outputs>")
    out.append("    <InitialUnknowns>")
    out += [f'      <Unknown index="{i}" dependencies=""/>' for i in outputs]
    out.append("    </InitialUnknowns>")
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------------------ build
def _stage(part: PartDef, root: Path) -> str:
    """Write the sources and the model description of a part FMU into ``root``; its token."""
    from .build import instantiation_token
    from .codegen import GLUE_DIR, TOKEN_PLACEHOLDER

    sources = root / "sources"
    sources.mkdir(parents=True)
    for name in source_files(part):
        if name == "config.h":
            continue
        origin = GLUE_DIR / name if name in _GLUE_HEADERS else PART_DIR / name
        shutil.copyfile(origin, sources / name)
    (sources / "config.h").write_text(config_header(part, TOKEN_PLACEHOLDER))
    template = model_description(part, TOKEN_PLACEHOLDER)
    contents = {p.name: p.read_bytes() for p in sorted(sources.iterdir())}
    token = instantiation_token(template, contents)
    (sources / "config.h").write_text(config_header(part, token))
    (root / "modelDescription.xml").write_text(template.replace(TOKEN_PLACEHOLDER, token))
    return token


def part_content(model: str) -> dict[str, bytes]:
    """The platform-independent content of a part FMU as ``pyco build`` writes it (no binaries)."""
    with tempfile.TemporaryDirectory(prefix="pyco-part-") as tmp_name:
        root = Path(tmp_name)
        _stage(PARTS[model], root)
        return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def build_parts(out_dir: str | Path, models=None, progress=None, windows: bool | None = None) -> list[Path]:
    """Build the part FMUs into ``out_dir/<Model>.fmu`` (all of :data:`PARTS` by default).

    Linux (or this platform) binaries always; Windows x86_64 with a MinGW-w64 cross
    compiler (``windows``: None builds them if one is found, True requires them).
    Nothing is written to ``out_dir`` unless every part was built.
    """
    from .build import write_fmu
    from .compiler import MINGW_CC, compile_sources, native_target, windows_target

    names = list(models) if models else list(PARTS)
    unknown = [n for n in names if n not in PARTS]
    if unknown:
        raise BuildError(f"unknown part {unknown[0]!r} (parts: {', '.join(PARTS)})")
    targets = [native_target()]
    if windows is not False:
        cross = windows_target()
        if cross is None and windows:
            raise BuildError(f"cannot build the Windows binaries of the parts: no {MINGW_CC} on PATH")
        if cross is not None and cross.folders != targets[0].folders:
            targets.append(cross)
    out_dir = Path(out_dir)
    written = []
    with tempfile.TemporaryDirectory(prefix="pyco-parts-") as tmp_name:
        tmp = Path(tmp_name)
        staged = []
        for name in names:
            part = PARTS[name]
            root = tmp / name
            _stage(part, root)
            for target in targets:
                compile_sources(target, root / "sources", ["part_fmi2.c"], root / target.binary(2, part.model))
            staged.append((part, write_fmu(root, tmp / "out" / f"{part.model}.fmu")))
        out_dir.mkdir(parents=True, exist_ok=True)
        for part, fmu in staged:
            target_path = out_dir / f"{part.model}.fmu"
            partial = target_path.with_name(f".{target_path.name}.partial")
            partial.write_bytes(fmu.read_bytes())
            os.replace(partial, target_path)
            written.append(target_path)
            if progress:
                progress(f"wrote {target_path} ({', '.join(t.folders[2] for t in targets)})")
    return written
