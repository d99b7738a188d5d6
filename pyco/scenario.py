"""Scenario files (TOML): load, validate, override, and build the co-simulation system.

A scenario is declarative: one table per part of the system, and a part whose
table is absent is not in the system.  :data:`SCHEMA` is the single definition
of every key, its type, default and meaning; ``docs/scenarios.md`` documents it
with a commented example.  Every problem is a :class:`~pyco.errors.ScenarioError`
whose one-line message names the file and the key.
"""
from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .errors import PycoError, ScenarioError, SystemBuildError

# --- schema --------------------------------------------------------------------------
# key: (type, default, description).  Types: "number", "positive", "nonneg", "int",
# "posint", "bool", "str", a tuple of allowed strings, "table" (name -> number),
# "resolution" ([width, height]), "path".  REQUIRED marks a key without default.
REQUIRED = object()
_OPTIONAL = None

SCHEMA: dict[str, dict[str, tuple]] = {
    "run": {
        "end_time": ("positive", REQUIRED, "simulated time in s"),
        "seed": ("int", 0, "seed of every random choice"),
        "name": ("str", "", "a short description"),
        "ticks_per_second": ("posint", _OPTIONAL, "the tick (default: chosen from the periods)"),
        "stop_on_touchdown": ("bool", True, "stop when z <= 0"),
    },
    "plant": {
        "fmu": ("str", "VerticalQuadrotor",
                "a model name (VerticalQuadrotor, PlanarQuadrotor: the FMU in fmus/) or a path to an .fmu"),
        "fmi_version": (("2", "3"), "2", "FMI version of a packaged FMU"),
        "parameters": ("table", {}, "FMU parameter values, e.g. {z0 = 10, vz0 = -2}"),
    },
    "observer": {
        "kind": (("ideal", "camera"), "ideal", "ideal theta = v/z plus noise, or the rendered camera"),
        "period": ("positive", REQUIRED, "sample period in s (camera: 1/frame rate)"),
        "delay": ("nonneg", 0.0, "transport delay from capture to the controller in s"),
        "noise_std": ("nonneg", 0.0, "ideal: std of the Gaussian noise on theta in 1/s"),
        "filter_tau": ("nonneg", 0.0, "time constant of a first-order low-pass on theta in s (0: none)"),
        "resolution": ("resolution", [160, 120], "camera: [width, height] in pixels"),
        "fov_deg": ("positive", 60.0, "camera: horizontal field of view in degrees"),
        "max_corners": ("posint", 40, "camera: at most this many Shi-Tomasi corners"),
        "min_corners": ("posint", 6, "camera: fewer tracked corners give no estimate"),
        "pixel_noise_std": ("nonneg", 0.0, "camera: std of the pixel noise in grey levels"),
        "exposure": ("nonneg", 0.0, "camera: motion-blur window in s"),
        "texture": ("path", _OPTIONAL, "camera: ground texture image (default: procedural, seeded)"),
        "texture_extent": ("positive", 10.0, "camera: ground width covered by the texture image in m"),
    },
    "controller": {
        "kind": (("P", "PI"), "P", "proportional or proportional-integral"),
        "gain": ("positive", REQUIRED, "proportional gain K (initial gain with [adaptive])"),
        "integral_gain": ("nonneg", 0.0, "I of the PI controller"),
        "theta_ref": ("number", 0.0, "set point of theta_z in 1/s (-c^2 for a landing)"),
        "period": ("positive", _OPTIONAL, "control period in s (default: the observer's period)"),
        "mass": ("positive", _OPTIONAL, "mass in the efference copy in kg (default: the plant's m)"),
        "thrust_min": ("number", _OPTIONAL, "thrust saturation in N"),
        "thrust_max": ("number", _OPTIONAL, "thrust saturation in N"),
        "actuator_delay": ("nonneg", 0.0, "delay from thrust command to the plant in s"),
    },
    "horizontal": {
        "kind": (("P", "PI"), "P", "controller of theta_x (planar plant)"),
        "gain": ("positive", REQUIRED, "proportional gain K_x"),
        "integral_gain": ("nonneg", 0.0, "I of the PI controller"),
        "theta_ref": ("number", 0.0, "set point of theta_x in 1/s"),
    },
    "covariance": {
        "window": ("posint", 20, "number of samples N"),
        "method": (("aligned", "current", "theta_past"), "aligned", "pairing of thrust and theta"),
        "lag": ("posint", 1, "theta_past: lag in samples"),
        "axis": (("z", "x"), "z", "loop monitored: z (theta_z, thrust) or x (theta_x, thrust_x; planar plant)"),
        "pairing_offset": ("int", 1, "aligned: pair each thrust with the theta captured this many periods later"),
    },
    "detector": {
        "cov_threshold": ("number", 0.01, "covariance threshold"),
        "theta_threshold": ("number", 0.01, "theta threshold in 1/s"),
        "stop": ("bool", True, "stop the run at the detection"),
    },
    "adaptive": {
        "cov_ref": ("number", 0.05, "covariance set point"),
        "p": ("nonneg", REQUIRED, "P of the outer loop (relative to the gain)"),
        "i": ("nonneg", REQUIRED, "I of the outer loop (relative to the gain)"),
        "error_clip": ("positive", _OPTIONAL, "clip |cov_ref - cov| to this value"),
        "error_max": ("number", _OPTIONAL, "upper bound of cov_ref - cov (= cov_ref: a negative cov counts as 0)"),
        "gain_min": ("nonneg", 0.0, "lower bound of the gain state"),
        "gain_max": ("positive", _OPTIONAL, "upper bound of the gain state"),
    },
    "supervisor": {
        "landing": ("bool", True, "land after hover (false: stop when hover converges)"),
        "epsilon": ("positive", 0.005, "hover converged when |cov_ref - cov| < epsilon"),
        "start_cov": ("number", _OPTIONAL, "start the landing when cov >= start_cov instead"),
        "min_hover_time": ("nonneg", 0.0, "do not leave hover before this time in s"),
        "landing_theta_ref": ("number", -0.05, "theta_ref of the landing (-c^2) in 1/s"),
        "landing_cov_ref": ("number", _OPTIONAL, "cov_ref of the landing (default: [adaptive] cov_ref)"),
        "ramp_time": ("nonneg", 0.0, "ramp of the set point change in s"),
        "gain_min": ("nonneg", 0.0, "final landing when the gain drops to this value"),
        "landing_i": ("nonneg", _OPTIONAL, "I of the outer loop during the landing (default: [adaptive] i)"),
    },
    "estimators": {
        "thrust": ("bool", True, "thrust-based height z = u_z / c^4"),
        "gain_a": ("number", 0.1, "gain-based height z = a K + b: a"),
        "gain_b": ("number", 0.1, "gain-based height z = a K + b: b"),
    },
}
#: tables that are handled elsewhere (sweeps)
EXTRA_TABLES = ("sweep",)


@dataclass
class Scenario:
    """A validated scenario: ``data[table][key]`` with every default filled in."""

    data: dict
    path: Path | None = None
    raw: dict = field(default_factory=dict)

    def __getitem__(self, table):
        return self.data[table]

    def has(self, table: str) -> bool:
        return table in self.data

    @property
    def name(self) -> str:
        return self.data["run"]["name"] or (self.path.stem if self.path else "scenario")

    @property
    def seed(self) -> int:
        return self.data["run"]["seed"]


def _where(path, table, key=None):
    src = str(path) if path else "<scenario>"
    return f"{src}: [{table}] {key}" if key else f"{src}: [{table}]"


def _check_value(kind, value, where, base_dir):
    def bad(expected):
        return ScenarioError(f"{where}: expected {expected}, got {value!r}")

    is_num = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind in ("number", "positive", "nonneg"):
        expected = {"number": "a number", "positive": "a positive number", "nonneg": "a number >= 0"}[kind]
        if not is_num or not math.isfinite(value):
            raise bad(expected)
        if (kind == "positive" and not value > 0) or (kind == "nonneg" and not value >= 0):
            raise bad(expected)
        return float(value)
    if kind in ("int", "posint"):
        if not isinstance(value, int) or isinstance(value, bool):
            raise bad("an integer")
        if kind == "posint" and value <= 0:
            raise bad("a positive integer")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise bad("a string")
        return value
    if isinstance(kind, tuple):
        if isinstance(value, int) and not isinstance(value, bool):
            value = str(value)
        if value not in kind:
            raise bad("one of " + ", ".join(repr(k) for k in kind))
        return value
    if kind == "table":
        if not isinstance(value, dict):
            raise bad("a table of numbers")
        out = {}
        for k, v in value.items():
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                raise ScenarioError(f"{where}.{k}: expected a number, got {v!r}")
            out[k] = float(v)
        return out
    if kind == "resolution":
        if not (isinstance(value, list) and len(value) == 2
                and all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value)):
            raise bad("[width, height] in positive integers")
        return list(value)
    if kind == "path":
        if not isinstance(value, str):
            raise bad("a file path")
        p = Path(value)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise ScenarioError(f"{where}: file not found: {p}")
        return str(p)
    raise AssertionError(kind)


def validate(raw: dict, path=None) -> Scenario:
    """Check every table and key of ``raw`` against :data:`SCHEMA`, fill in defaults."""
    base_dir = Path(path).resolve().parent if path else None
    data = {}
    for table, content in raw.items():
        if table in EXTRA_TABLES:
            continue
        if table not in SCHEMA:
            raise ScenarioError(f"{_where(path, table)}: unknown table (known: "
                                f"{', '.join(list(SCHEMA) + list(EXTRA_TABLES))})")
        if not isinstance(content, dict):
            raise ScenarioError(f"{_where(path, table)}: expected a table, got {content!r}")
        schema = SCHEMA[table]
        out = {}
        for key, value in content.items():
            if key not in schema:
                raise ScenarioError(f"{_where(path, table, key)}: unknown key (known: {', '.join(schema)})")
            out[key] = _check_value(schema[key][0], value, _where(path, table, key), base_dir)
        for key, (kind, default, _) in schema.items():
            if key not in out:
                if default is REQUIRED:
                    raise ScenarioError(f"{_where(path, table, key)}: missing (expected {kind})")
                out[key] = copy.deepcopy(default)
        data[table] = out
    for table in ("run", "plant", "observer", "controller"):
        if table not in data:
            raise ScenarioError(f"{_where(path, table)}: missing table")
    for dependent, needs in (("adaptive", "covariance"), ("detector", "covariance"),
                             ("supervisor", "adaptive")):
        if dependent in data and needs not in data:
            raise ScenarioError(f"{_where(path, dependent)}: needs a [{needs}] table")
    if "sweep" in raw and not isinstance(raw["sweep"], dict):
        raise ScenarioError(f"{_where(path, 'sweep')}: expected a table")
    return Scenario(data=data, path=Path(path) if path else None, raw=raw)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"controller.gain=30"`` -> (["controller", "gain"], 30); values are TOML."""
    if "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected KEY=VALUE, e.g. controller.gain=30")
    key, value = text.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ScenarioError(f"--set {text!r}: expected a key TABLE.KEY, e.g. controller.gain")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()  # a bare word is a string
    return parts, parsed


def apply_overrides(raw: dict, overrides) -> dict:
    """A deep copy of ``raw`` with each ``(keys, value)`` (or ``"a.b=v"`` string) set."""
    raw = copy.deepcopy(raw)
    for ov in overrides:
        keys, value = parse_override(ov) if isinstance(ov, str) else ov
        if keys[0] == "sweep" and len(keys) > 2 and keys[1] not in ("fit",):
            keys = ["sweep", ".".join(keys[1:])]  # sweep axes are dotted scenario keys
        node = raw
        for k in keys[:-1]:
            nxt = node.setdefault(k, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(f"--set {'.'.join(keys)}: {k} is not a table")
            node = nxt
        node[keys[-1]] = value
    return raw


def read_toml(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: scenario file not found")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: invalid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a text file: {exc}") from None


def load(path, overrides=()) -> Scenario:
    """Read, override and validate a scenario file."""
    raw = apply_overrides(read_toml(path), overrides)
    scn = validate(raw, path)
    resolve_fmu(scn)  # a missing FMU is a scenario error, found before anything runs
    return scn


def from_dict(raw: dict, overrides=(), path=None) -> Scenario:
    """Validate a scenario given as a dict (tests, sweeps)."""
    scn = validate(apply_overrides(raw, overrides), path)
    resolve_fmu(scn)
    return scn


def resolve_fmu(scn: Scenario) -> Path:
    """The plant FMU file of a scenario (a packaged model name or a path)."""
    from .fmu import repo_root

    spec = scn["plant"]["fmu"]
    if spec.endswith(".fmu") or "/" in spec or "\\" in spec:
        p = Path(spec)
        if not p.is_absolute():
            p = (scn.path.resolve().parent if scn.path else Path.cwd()) / p
    else:
        p = repo_root() / "fmus" / f"fmi{scn['plant']['fmi_version']}" / f"{spec}.fmu"
    if not p.is_file():
        raise ScenarioError(f"{_where(scn.path, 'plant', 'fmu')}: FMU not found: {p}")
    return p


def _seed(seed: int, stream: int) -> int:
    """An independent, reproducible seed per random stream of a run."""
    import numpy as np

    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


def build(scn: Scenario):
    """Build the :class:`~pyco.master.System` of a scenario.

    Returns
    -------
    system : System
    aliases : dict
        Short names of the main signals (``z``, ``theta_measured``, ``thrust``,
        ``gain``, ``cov``, ``phase``, ...) for the CSV and the plots.
    """
    from .components.adaptive import AdaptiveGain
    from .components.controller import DivergenceController
    from .components.covariance import CovarianceMonitor
    from .components.detector import OscillationDetector
    from .components.estimators import GainHeightEstimator, ThrustHeightEstimator
    from .components.filters import LowPassFilter
    from .components.observer import IdealObserver
    from .components.sources import Clock, Constant
    from .fmu import FmuPlant
    from .master import Connection, System

    d = scn.data
    fmu_path = resolve_fmu(scn)
    ob, ct = d["observer"], d["controller"]
    planar = "horizontal" in d
    try:
        plant = FmuPlant(fmu_path, parameters=d["plant"]["parameters"])
    except PycoError as exc:
        raise ScenarioError(f"{_where(scn.path, 'plant')}: {exc}") from None
    if planar and "thrust_x" not in plant.inputs:
        raise ScenarioError(f"{_where(scn.path, 'horizontal')}: needs a planar plant "
                            f"(PlanarQuadrotor), {fmu_path.name} has no input thrust_x")
    mass = ct["mass"] if ct["mass"] is not None else plant.parameter("m")
    g = plant.parameter("g")
    T = ct["period"] if ct["period"] is not None else ob["period"]
    delay = ob["delay"]
    seed = scn.seed
    comps, cons = [], []
    C = Connection

    # observer (and the optional low-pass on its output)
    if ob["kind"] == "ideal":
        obs = IdealObserver("observer", ob["period"], noise_std=ob["noise_std"], seed=_seed(seed, 1),
                            planar=planar)
        cons += [C("observer.z", "plant.z"), C("observer.vz", "plant.vz")]
        if planar:
            cons.append(C("observer.vx", "plant.vx"))
        obs_tx = "observer.theta_x"
    else:
        from .vision.component import CameraObserver

        try:
            obs = CameraObserver("observer", ob["period"], resolution=tuple(ob["resolution"]),
                                 fov_deg=ob["fov_deg"], max_corners=ob["max_corners"],
                                 min_corners=ob["min_corners"], pixel_noise_std=ob["pixel_noise_std"],
                                 exposure=ob["exposure"], texture=ob["texture"],
                                 texture_extent=ob["texture_extent"],
                                 texture_seed=_seed(seed, 2), seed=_seed(seed, 3))
        except ValueError as exc:
            raise ScenarioError(f"{_where(scn.path, 'observer')}: {exc}") from None
        cons += [C("observer.z", "plant.z"), C("observer.vz", "plant.vz")]
        if "x" in plant.outputs:
            cons += [C("observer.x", "plant.x"), C("observer.vx", "plant.vx")]
        else:  # a vertical plant: the camera stays above x = 0
            comps.append(Constant("ground", ob["period"], {"x": 0.0, "vx": 0.0}, units={"x": "m", "vx": "m/s"}))
            cons += [C("observer.x", "ground.x"), C("observer.vx", "ground.vx")]
        # the camera does not stamp its frames: a clock at the frame rate does
        comps.append(Clock("frame_clock", ob["period"]))
        obs_tx = "observer.theta_x"
    comps.append(obs)
    meas = "observer.theta_z"
    if ob["filter_tau"] > 0:
        comps.append(LowPassFilter("filter", ob["period"], tau=ob["filter_tau"], unit="1/s"))
        cons.append(C("filter.x", "observer.theta_z"))
        meas = "filter.y"
    stamp = "observer.stamp" if ob["kind"] == "ideal" else "frame_clock.stamp"

    # controller; the covariance, adaptive gain and supervisor act on the loop of `axis`
    adaptive = "adaptive" in d
    sup = "supervisor" in d
    axis = d["covariance"]["axis"] if "covariance" in d else "z"
    if axis == "x" and not planar:
        raise ScenarioError(f"{_where(scn.path, 'covariance', 'axis')}: \"x\" needs a [horizontal] table "
                            f"and the planar plant")
    ctrl = DivergenceController("controller", T, kind=ct["kind"], gain=ct["gain"],
                                integral_gain=ct["integral_gain"], theta_ref=ct["theta_ref"],
                                mass=mass, g=g, thrust_min=ct["thrust_min"], thrust_max=ct["thrust_max"],
                                gain_input=adaptive and axis == "z", theta_ref_input=sup and axis == "z")
    comps.append(ctrl)
    cons += [C("controller.theta", meas, delay), C("plant.thrust", "controller.thrust", ct["actuator_delay"])]
    gain_sig = "adaptive.gain" if adaptive else None
    aliases = {"z": "plant.z", "vz": "plant.vz", "theta_measured": "controller.theta",
               "thrust": "controller.thrust", "thrust_effective": "plant.thrust_effective"}

    if planar:
        hz = d["horizontal"]
        hctrl = DivergenceController("horizontal", T, kind=hz["kind"], gain=hz["gain"],
                                     integral_gain=hz["integral_gain"], theta_ref=hz["theta_ref"],
                                     mass=mass, g=g, axis="x", gain_input=adaptive and axis == "x",
                                     theta_ref_input=sup and axis == "x")
        comps.append(hctrl)
        cons += [C("horizontal.theta", obs_tx, delay), C("plant.thrust_x", "horizontal.thrust")]
        aliases.update({"x": "plant.x", "vx": "plant.vx", "theta_x_measured": "horizontal.theta",
                        "thrust_x": "horizontal.thrust"})

    loop = "controller" if axis == "z" else "horizontal"
    loop_meas = meas if axis == "z" else obs_tx
    loop_gain = ct["gain"] if axis == "z" else d["horizontal"]["gain"]
    if "covariance" in d:
        cv = d["covariance"]
        cov = CovarianceMonitor("cov", T, window=cv["window"], method=cv["method"], lag=cv["lag"],
                                pairing_offset=cv["pairing_offset"])
        comps.append(cov)
        if cv["method"] == "theta_past":
            cons.append(C("cov.theta", loop_meas, delay))
        else:
            cons += [C("cov.thrust", f"{loop}.thrust", T), C("cov.thrust_stamp", f"{loop}.stamp", T),
                     C("cov.theta", loop_meas, delay)]
            if cv["method"] == "aligned":
                cons.append(C("cov.theta_stamp", stamp, delay))
        aliases["cov"] = "cov.cov"
    if adaptive:
        ad = d["adaptive"]
        comps.append(AdaptiveGain("adaptive", T, gain0=loop_gain, p=ad["p"], i=ad["i"], cov_ref=ad["cov_ref"],
                                  cov_ref_input=sup, error_clip=ad["error_clip"], error_max=ad["error_max"],
                                  gain_min=ad["gain_min"],
                                  gain_max=ad["gain_max"] if ad["gain_max"] is not None else math.inf,
                                  i_input=sup))
        cons += [C("adaptive.cov", "cov.cov"), C(f"{loop}.gain", "adaptive.gain")]
        # (the supervisor sees the gain one period late: it decides from the previous sample)
        aliases.update({"gain": "adaptive.gain", "gain_state": "adaptive.gain_state",
                        "cov_error": "adaptive.cov_error"})
    if "detector" in d:
        de = d["detector"]
        comps.append(OscillationDetector("detector", T, cov_threshold=de["cov_threshold"],
                                         theta_threshold=de["theta_threshold"], stop=de["stop"],
                                         gain_input=adaptive, gain=loop_gain))
        cons += [C("detector.cov", "cov.cov"), C("detector.theta", loop_meas, delay), C("detector.z", "plant.z")]
        if adaptive:
            cons.append(C("detector.gain", gain_sig))
        aliases["detected"] = "detector.detected"
    if sup:
        from .components.supervisor import Supervisor

        su, ad = d["supervisor"], d["adaptive"]
        comps.append(Supervisor("supervisor", T, hover_cov_ref=ad["cov_ref"], epsilon=su["epsilon"],
                                start_cov=su["start_cov"], landing=su["landing"],
                                landing_theta_ref=su["landing_theta_ref"],
                                landing_cov_ref=su["landing_cov_ref"] if su["landing_cov_ref"] is not None
                                else ad["cov_ref"],
                                ramp_time=su["ramp_time"], gain_min=su["gain_min"],
                                min_hover_time=su["min_hover_time"], detected_input="detector" in d,
                                hover_i=ad["i"], landing_i=su["landing_i"]))
        cons += [C("supervisor.cov", "cov.cov"), C("supervisor.gain", gain_sig, T), C("supervisor.z", "plant.z"),
                 C(f"{loop}.theta_ref", "supervisor.theta_ref"), C("adaptive.cov_ref", "supervisor.cov_ref"), C("adaptive.i", "supervisor.i")]
        if "detector" in d:
            cons.append(C("supervisor.detected", "detector.detected"))
        aliases.update({"theta_ref": "supervisor.theta_ref", "phase": "supervisor.phase"})
    if "estimators" in d:
        es = d["estimators"]
        if es["thrust"]:
            comps.append(ThrustHeightEstimator("thrust_estimator", T, mass=mass, g=g))
            cons += [C("thrust_estimator.thrust", "controller.thrust"),
                     C("thrust_estimator.theta_ref", "supervisor.theta_ref" if sup else "const.theta_ref")]
            if not sup:
                comps.append(Constant("const", T, {"theta_ref": ct["theta_ref"]}, units={"theta_ref": "1/s"}))
            aliases["z_hat_thrust"] = "thrust_estimator.z_hat"
        if adaptive:
            comps.append(GainHeightEstimator("gain_estimator", T, a=es["gain_a"], b=es["gain_b"]))
            cons.append(C("gain_estimator.gain", gain_sig))
            aliases["z_hat_gain"] = "gain_estimator.z_hat"
    if ob["kind"] == "camera":
        aliases.update({"tracked": "observer.tracked", "inlier_ratio": "observer.inlier_ratio",
                        "flow_residual": "observer.residual", "flow_valid": "observer.valid"})
    try:
        system = System(plant, comps, cons, ticks_per_second=d["run"]["ticks_per_second"])
    except SystemBuildError as exc:
        raise ScenarioError(f"{scn.path or '<scenario>'}: {exc}") from None
    constants = {"gain": ct["gain"], "phase": 0.0, "theta_ref": ct["theta_ref"]}
    return system, aliases, constants


def run(scn: Scenario, progress=None):
    """Build and run a scenario; return its :class:`~pyco.results.Result`."""
    import numpy as np

    from .master import Master

    system, aliases, constants = build(scn)
    meta = {"scenario": scn.name, "scenario_file": str(scn.path) if scn.path else None, "seed": scn.seed,
            "parameters": scn["plant"]["parameters"]}
    result = Master(system).run(scn["run"]["end_time"], stop_on_touchdown=scn["run"]["stop_on_touchdown"],
                                metadata=meta, progress=progress)
    # derived and constant columns, so every run has the same main columns
    with np.errstate(divide="ignore", invalid="ignore"):
        result.signals["theta_z_true"] = result.signals["plant.vz"] / result.signals["plant.z"]
        result.units["theta_z_true"] = "1/s"
        if "plant.vx" in result.signals:
            result.signals["theta_x_true"] = result.signals["plant.vx"] / result.signals["plant.z"]
            result.units["theta_x_true"] = "1/s"
    n = len(result)
    for key, value in constants.items():
        if key not in aliases and not (key == "theta_ref" and "supervisor.theta_ref" in result.signals):
            result.signals[f"const.{key}"] = np.full(n, float(value))
            aliases[key] = f"const.{key}"
    if "cov" not in aliases:
        result.signals["const.cov"] = np.full(n, np.nan)
        aliases["cov"] = "const.cov"
    ordered = {"z": aliases.pop("z"), "vz": aliases.pop("vz"), "theta_z": "theta_z_true"}
    ordered.update(aliases)
    result.aliases = ordered
    result.units.setdefault("const.gain", "m/s")
    result.units.setdefault("const.theta_ref", "1/s")
    return result
