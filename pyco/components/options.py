"""The option tables of the parts: every key of ``[observer]`` ... ``[estimators]`` and
``[envelope]`` once.

Each table is a dataclass of :mod:`pyco.spec` keys (type, default, unit, bounds,
meaning).  The components take their defaults from these classes and check
their options with :func:`pyco.spec.check_options`; the scenario schema
(:mod:`pyco.scenario.schema`) collects them with ``[run]`` and ``[plant]``, and
``docs/scenarios.md`` is generated from it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..spec import MAX_END_TIME, REQUIRED, Table, key


def _fmu_keys(prefix: str = "", what: str = "the part", when: str = ""):
    """The three keys of a table whose part can be a user's FMU (pyco/components/fmu_part.py):
    ``<prefix>fmu``, ``<prefix>fmu_variables``, ``<prefix>fmu_parameters``; ``what`` is the
    component they replace (a table of several components names it), ``when`` when the table has it."""
    return (
        key(
            None,
            "path",
            f"take {what}{f' ({when})' if when else ''} from this FMI 2.0 Co-Simulation FMU (path relative "
            "to the scenario file; of a --set, to the current folder): pyco steps it at the part's period, "
            "offset and input delays, its variables "
            f"named as the part's inputs and outputs unless {prefix}fmu_variables maps them; the table's other "
            "keys still give the values of its unconnected inputs and of the events and stops pyco reads from "
            "its outputs (docs/parts.md)",
        ),
        key(
            {},
            "names",
            f'with {prefix}fmu: the FMU variable of an input or output, e.g. {{theta = "e"}} (default: the same '
            'name); "" for a variable the FMU does not have: an unconnected input, an output no part reads, or '
            "stamp (pyco then stamps the sample time)",
        ),
        key(
            {},
            "numbers",
            f"with {prefix}fmu: values of the FMU's own parameters, e.g. {{K = 4.0}} (Boolean: 0 or 1; the FMU "
            "checks its own bounds; a seed or an integer up to 2^53 is exact)",
            hi=2.0**53,
        ),
    )


def _ordered(table, low: str, high: str, strict: bool = True) -> list[tuple[str, str]]:
    """The problem of two keys out of order (``low < high``, or ``<=`` unless ``strict``), none
    while either is unset."""
    a, b = getattr(table, low), getattr(table, high)
    if a is None or b is None or (a < b if strict else a <= b):
        return []
    got, want = (">=", "<") if strict else (">", "<=")
    return [(low, f"got {a} {got} {high} = {b}, expected {low} {want} {high}")]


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
    texture: str | None = key(
        None,
        "path",
        "camera: ground texture image (relative to the scenario file; of a --set, to the current folder; "
        "default: procedural, seeded)",
    )
    texture_extent: float = key(
        10.0, "float", "camera: ground width covered by the texture image", "m", lo=0.0, lo_open=True, hi=1e5
    )
    jump_max: float | None = key(
        None,
        "float",
        "safeguard: a theta sample that differs from the last accepted one by more than this is "
        "rejected (before the low-pass; not set: every sample accepted, the paper's pipeline)",
        "1/s",
        lo=0.0,
        lo_open=True,
        hi=100.0,
    )
    jump_step: float = key(
        0.0,
        "float",
        "safeguard: a rejected sample moves the accepted value this far towards it (0: the previous "
        "value is held; the author's onboard code moves half of jump_max, so that a real change is followed)",
        "1/s",
        lo=0.0,
        hi=100.0,
    )
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys(what="the ideal observer", when='kind = "ideal"')
    filter_fmu: str | None
    filter_fmu_variables: dict
    filter_fmu_parameters: dict
    filter_fmu, filter_fmu_variables, filter_fmu_parameters = _fmu_keys(
        "filter_", "the low-pass filter", "filter_tau > 0"
    )
    jump_fmu: str | None
    jump_fmu_variables: dict
    jump_fmu_parameters: dict
    jump_fmu, jump_fmu_variables, jump_fmu_parameters = _fmu_keys("jump_", "the jump rejection", "jump_max set")

    def problems(self):
        out = _ordered(self, "jump_step", "jump_max") or _ordered(self, "min_corners", "max_corners", strict=False)
        if self.texture is not None and self.kind == "camera":  # read before any run: a refusal, not a failed run
            from ..images import image_problem

            problem = image_problem(self.texture)
            if problem:
                out = [*out, ("texture", problem)]
        return out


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
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()

    def problems(self):
        return _ordered(self, "thrust_min", "thrust_max")


@dataclass(kw_only=True)
class Horizontal(Table):
    NAME = "horizontal"
    DOC = "The horizontal loop of the appendix: u_x = K_x (theta_x_ref - theta_x) (planar plant)."
    kind: str = key("P", "choice", "controller of theta_x", choices=("P", "PI"))
    gain: float = key(REQUIRED, "float", "proportional gain K_x", "m/s", lo=0.0, lo_open=True, hi=_GAIN_MAX)
    integral_gain: float = key(0.0, "float", "I of the PI controller", "m", lo=0.0, hi=_GAIN_MAX)
    theta_ref: float = key(0.0, "float", "set point of theta_x", "1/s", lo=-100.0, hi=100.0)
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()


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
        1,
        "int",
        "aligned: pair each thrust with the theta captured this many periods later (the first that reflects "
        "it; a low-pass on theta adds its lag atan(w tau)/(w T) at the oscillation's frequency w, a camera's "
        "two-frame flow half a frame)",
        lo=0,
        hi=1000,
    )
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()


@dataclass(kw_only=True)
class Detector(Table):
    NAME = "detector"
    DOC = "The oscillation detector: cov > cov_threshold and theta > theta_threshold."
    cov_threshold: float = key(0.01, "float", "covariance threshold", "N/s", lo=-1e4, hi=1e4)
    theta_threshold: float = key(0.01, "float", "theta threshold", "1/s", lo=-100.0, hi=100.0)
    stop: bool = key(True, "bool", "stop the run at the detection")
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()


@dataclass(kw_only=True)
class Adaptive(Table):
    NAME = "adaptive"
    DOC = (
        "The adaptive gain: K = K' (1 + P e_cov), K'(t+T) = K' (1 + I e_cov), e_cov = cov_ref - cov. "
        "Every bound and safeguard is off by default: the paper's law as published."
    )
    cov_ref: float = key(0.05, "float", "covariance set point", "N/s", lo=-1e3, hi=1e3)
    p: float = key(REQUIRED, "float", "P of the outer loop (relative to the gain)", "s/N", lo=0.0, hi=1e4)
    i: float = key(REQUIRED, "float", "I of the outer loop (relative to the gain)", "s/N", lo=0.0, hi=1e4)
    error_clip: float | None = key(
        None, "float", "clip |cov_ref - cov| to this value", "N/s", lo=0.0, lo_open=True, hi=1e3
    )
    error_max: float | None = key(
        None, "float", "upper bound of cov_ref - cov (= cov_ref: a negative cov counts as 0)", "N/s", lo=-1e3, hi=1e3
    )
    error_min: float | None = key(
        None,
        "float",
        "safeguard: lower bound of cov_ref - cov, the side that lowers the gain (= -abs(cov_ref): the author's "
        "onboard clip; K >= K' (1 + P error_min) stays positive while P error_min > -1)",
        "N/s",
        lo=-1e3,
        hi=1e3,
    )
    gain_min: float = key(0.0, "float", "lower bound of the gain state", "m/s", lo=0.0, hi=_GAIN_MAX)
    used_gain_min: float | None = key(
        None,
        "float",
        "safeguard: lower bound of the gain used, K = K' (1 + P e_cov) (not set: none, the paper's law; "
        "a positive floor keeps the loop's sign whatever the covariance error)",
        "m/s",
        lo=0.0,
        hi=_GAIN_MAX,
    )
    gain_max: float | None = key(
        None, "float", "upper bound of the gain state", "m/s", lo=0.0, lo_open=True, hi=_GAIN_MAX
    )
    feedforward: bool = key(
        False,
        "bool",
        "feed-forward of the descent: the gain state is also multiplied by "
        "exp(theta_ref T) each period (the loop's current set point)",
    )
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()

    def problems(self):
        return _ordered(self, "gain_min", "gain_max") or _ordered(self, "error_min", "error_max", strict=False)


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
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()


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
        "(relative to the scenario file; of a --set, to the current folder); a run on another loop than "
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
    thrust_fmu: str | None
    thrust_fmu_variables: dict
    thrust_fmu_parameters: dict
    thrust_fmu, thrust_fmu_variables, thrust_fmu_parameters = _fmu_keys(
        "thrust_", "the thrust-based estimator", "thrust = true"
    )
    gain_fmu: str | None
    gain_fmu_variables: dict
    gain_fmu_parameters: dict
    gain_fmu, gain_fmu_variables, gain_fmu_parameters = _fmu_keys(
        "gain_", "the gain-based estimator", "a calibration, or gain_a and gain_b"
    )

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
                cal = read_calibration(self.calibration)
            except CalibrationError as exc:
                return [("calibration", str(exc))]
            return self._calibration_problems(cal)
        return []

    def _calibration_problems(self, cal) -> list[tuple[str, str]]:
        """The fit's a and b within the bounds of gain_a and gain_b, each named in the calibration file."""
        from ..errors import printable

        specs, out = self.specs(), []
        for name, key_, value in (("a", "gain_a", cal.a), ("b", "gain_b", cal.b)):
            _, problem = specs[key_].check(value)
            if problem:
                where = printable(str(self.calibration))
                out.append(("calibration", f"{where}: {name}: {problem}, expected {specs[key_].expected()}"))
        return out


@dataclass(kw_only=True)
class Envelope(Table):
    NAME = "envelope"
    DOC = (
        "The envelope of the experiment (pyco/components/envelope.py): a run that leaves it stops with "
        'stop_reason = "runaway" and the state that caused it. Always part of the system (its defaults '
        "when absent). The default height limit 2 z0 + 10 m lies beyond every height that a hover or "
        "landing of the shipped scenarios reaches when it does not run away (pyco reproduce reports how "
        "close the hovers come to it) and below the 3 z0 + 10 m that no run may exceed. A negative gain is "
        "a loop whose feedback changed sign: the run stops at that sample, before the plant takes the "
        "flipped command. A gain at or below 0 for 1 s while the vehicle moves at 0.5 m/s or more is a "
        "loop that no longer holds the vehicle."
    )
    enabled: bool = key(True, "bool", "stop a run that leaves the envelope (false: fly on to the end time)")
    height_factor: float = key(
        2.0,
        "float",
        "runaway when z > height_factor z0 + height_margin (z0: the height at the first sample)",
        "1",
        lo=1.0,
        hi=1e3,
    )
    height_margin: float = key(10.0, "float", "see height_factor", "m", lo=0.0, hi=1e5)
    gain_floor: float = key(
        0.0,
        "float",
        "runaway when the gain used stays at or below this for gain_time while abs(v_z) >= drift_speed "
        "(with [adaptive]; in the loop's gain unit)",
        "m/s",
        lo=-_GAIN_MAX,
        hi=_GAIN_MAX,
    )
    gain_time: float = key(1.0, "float", "see gain_floor", "s", lo=0.0, hi=MAX_END_TIME)
    negative_gain: bool = key(
        True,
        "bool",
        "runaway at the first sample where the gain used is negative (the loop's feedback changed sign; "
        "with [adaptive])",
    )
    drift_speed: float = key(0.5, "float", "see gain_floor", "m/s", lo=0.0, hi=1e4)
    fmu: str | None
    fmu_variables: dict
    fmu_parameters: dict
    fmu, fmu_variables, fmu_parameters = _fmu_keys()
