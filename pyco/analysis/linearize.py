"""Linearization of a plant FMU at an operating point, through FMI 2.0 Model Exchange.

The plant's right-hand side is evaluated by the FMU itself (the Modelica model is
the one source of truth for the equations): the Jacobians come from
``fmi2GetDirectionalDerivative`` when the FMU provides it, from central finite
differences of ``fmi2GetDerivatives`` otherwise.  The trim input (the thrust that
makes the velocity derivative vanish) is solved from the FMU by Newton's method.

The observation is the optical-flow quantity of the loop, ``theta = v / z``
(``theta_z = vz/z`` for the vertical loop, ``theta_x = vx/z`` for the horizontal
loop of the paper's appendix); it is linearized analytically.

The loop's control is the acceleration command ``u`` with ``thrust = m (g + u)``
(``thrust_x = m u_x``), so the input matrix is ``B = m * d f / d thrust``.

:func:`plant_at` is the analysis's entry point: the paper's model (drag only, no
gusts, no propeller-efficiency model) linearized for one loop at one height.
"""

from __future__ import annotations

from ctypes import c_double as _c_double
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PycoError
from ..fmu import FmuSession

__all__ = [
    "ANALYSIS_PARAMETERS",
    "AXES",
    "LinearPlant",
    "ModelExchange",
    "OperatingPoint",
    "default_fmu",
    "drag_parameters",
    "linearize",
    "plant_at",
]

#: FMU parameters fixed for the stability analysis (the paper's model: drag only).
#: Only those the FMU has are set; ``parameters=`` overrides them.
ANALYSIS_PARAMETERS = {
    "gust_amplitude": 0.0,
    "gust_x_amplitude": 0.0,
    "efficiency_slope": 0.0,
    "efficiency_offset": 0.0,
}


@dataclass(frozen=True)
class _Axis:
    """Which states, inputs and FMU belong to one control loop."""

    model: str  # FMU model name (= modelIdentifier)
    position: str  # state name of the loop's position
    velocity: str  # state name of the loop's velocity
    control_input: str  # FMU input the loop drives [N]
    trim: tuple  # ((input, state whose derivative it zeroes), ...)
    output: str  # observation name


AXES = {
    "z": _Axis("VerticalQuadrotor", "z", "vz", "thrust", (("thrust", "vz"),), "theta_z"),
    "x": _Axis("PlanarQuadrotor", "x", "vx", "thrust_x", (("thrust", "vz"), ("thrust_x", "vx")), "theta_x"),
}


def default_fmu(axis: str = "z", fmi_version: int = 2) -> Path:
    """Path of the project's plant FMU for a loop axis.

    Parameters
    ----------
    axis : {"z", "x"}
        ``"z"``: vertical loop (``VerticalQuadrotor.fmu``); ``"x"``: horizontal loop
        (``PlanarQuadrotor.fmu``).
    fmi_version : int
        Only 2 is supported by the linearizer (Model Exchange through FMPy's FMI 2 API).

    Returns
    -------
    pathlib.Path
        The shipped FMU (:func:`pyco.paths.fmu_path`; the file may not exist yet:
        ``pyco build`` creates it).
    """
    from ..paths import fmu_path

    return fmu_path(_axis(axis).model, fmi_version)


@dataclass(frozen=True)
class OperatingPoint:
    """The point a :class:`LinearPlant` was linearized at.

    Attributes
    ----------
    states : dict
        State values by name (m, m/s).
    inputs : dict
        Trim inputs by name (N): the thrusts that make the velocity derivatives vanish.
    parameters : dict
        FMU parameters that were set (name -> value); the others keep the
        modelDescription start values.
    mass : float
        Mass read back from the FMU (kg); ``B = mass * d f / d thrust``.
    """

    states: dict
    inputs: dict
    parameters: dict
    mass: float


@dataclass(frozen=True)
class LinearPlant:
    """A linear single-input single-output plant ``dx = A x + B u``, ``y = C x + D u``.

    ``x`` is the state deviation (``state_names``), ``u`` the acceleration command of
    the loop (m/s^2), ``y`` the deviation of ``theta`` (1/s).

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes (n, n), (n, 1), (1, n), (1, 1).
    state_names : tuple of str
    input_name, output_name : str
        ``"u_z"``/``"theta_z"`` or ``"u_x"``/``"theta_x"``.
    operating_point : OperatingPoint
    method : str
        ``"directional"`` (FMI directional derivatives), ``"finite-difference"``
        or ``"analytic"`` (built by hand, e.g. in tests).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple
    input_name: str = "u_z"
    output_name: str = "theta_z"
    operating_point: OperatingPoint | None = None
    method: str = "analytic"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.state_names)
        for name, shape in (("A", (n, n)), ("B", (n, 1)), ("C", (1, n)), ("D", (1, 1))):
            value = np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            if name == "B" and value.shape == (1, n) and n != 1:
                value = value.T
            if value.shape != shape:
                raise ValueError(f"LinearPlant.{name}: expected shape {shape}, got {value.shape}")
            object.__setattr__(self, name, value)

    def drag_pole(self) -> float:
        """The linearized drag coefficient ``p = -d(dv/dt)/dv`` of the loop's velocity (1/s)."""
        i = self.state_names.index(self.input_name.replace("u_", "v"))
        return float(-self.A[i, i])


def _axis(axis):
    try:
        return AXES[axis]
    except KeyError:
        raise PycoError(f"axis: expected one of {sorted(AXES)}, got {axis!r}") from None


def _start_values(md):
    """Start values of the real parameters of a model description."""
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.type == "Real" and v.start is not None:
            out[v.name] = float(v.start)
    return out


def drag_parameters(model_description, drag: float, parameters: dict | None = None) -> dict:
    """FMU parameters that realize a drag coefficient per unit mass.

    The paper's ``drag = 1/2 rho C_D A / m`` (1/m) is mapped onto the FMU's air
    density: ``rho = 2 drag m / (C_D A)``, with ``m``, ``C_D`` and ``A`` taken from
    ``parameters`` when given there, from the modelDescription start values (the
    Modelica model's defaults) otherwise.

    Parameters
    ----------
    model_description : fmpy ModelDescription or str or Path
        The FMU's model description (or the FMU's path).
    drag : float
        ``1/2 rho C_D A / m`` in 1/m, >= 0.
    parameters : dict, optional
        Parameters the caller sets anyway (they take precedence over start values).

    Returns
    -------
    dict
        ``{"rho": value}``.
    """
    if not np.isfinite(drag) or drag < 0:
        raise PycoError(f"drag: expected a non-negative number, got {drag!r}")
    md = _model_description(model_description)
    values = {**_start_values(md), **(parameters or {})}
    missing = [n for n in ("m", "C_D", "A") if n not in values]
    if missing:
        raise PycoError(f"{md.modelName}: no start value for parameter(s) {', '.join(missing)}")
    ca = values["C_D"] * values["A"]
    if drag > 0 and ca <= 0:
        raise PycoError(f"{md.modelName}: C_D*A = {ca} cannot realize drag {drag}")
    return {"rho": 2.0 * drag * values["m"] / ca if drag > 0 else 0.0}


def _model_description(md_or_path):
    if isinstance(md_or_path, (str, Path)):
        from fmpy import read_model_description

        return read_model_description(str(_check_fmu(md_or_path)))
    return md_or_path


def _check_fmu(path):
    path = Path(path)
    if not path.is_file():
        raise PycoError(f"plant FMU not found: {path} (build it with `pyco build`)")
    return path


class _ModelExchange:
    """A minimal FMI 2.0 Model Exchange session for evaluating the right-hand side."""

    def __init__(self, fmu_path, parameters):
        from fmpy import read_model_description

        path = _check_fmu(fmu_path)
        md = read_model_description(str(path))
        if md.modelExchange is None:
            raise PycoError(f"{path.name}: the FMU does not support Model Exchange")
        if not md.fmiVersion.startswith("2."):
            raise PycoError(f"{path.name}: FMI {md.fmiVersion}; the linearizer needs FMI 2.0")
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        params = {v.name for v in md.modelVariables if v.causality == "parameter"}
        unknown = sorted(set(parameters) - params)
        if unknown:
            raise PycoError(
                f"{path.name}: unknown parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(params))}"
            )
        self.states = [d.variable.derivative for d in md.derivatives]
        self.state_names = tuple(s.name for s in self.states)
        self.x_refs = [s.valueReference for s in self.states]
        self.dx_refs = [d.variable.valueReference for d in md.derivatives]
        self.n = len(self.states)
        self.provides_dd = bool(md.modelExchange.providesDirectionalDerivative)
        self._session = FmuSession(
            path,
            interface="ModelExchange",
            parameters={self.vars[name].valueReference: float(v) for name, v in parameters.items()},
            instance_name="pyco_linearize",
            md=md,
        )
        self.fmu: Any = self._session.start()
        try:
            self.fmu.enterContinuousTimeMode()
        except BaseException as exc:
            self._session.__exit__(type(exc), exc, exc.__traceback__)
            raise

    def ref(self, name):
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise PycoError(f"{self.md.modelName}: no variable {name!r}") from None

    def get(self, name):
        return float(self.fmu.getReal([self.ref(name)])[0])

    def _set(self, x, inputs):
        self.fmu.setContinuousStates((_c_double * self.n)(*map(float, x)), self.n)
        for name, value in inputs.items():
            self.fmu.setReal([self.ref(name)], [float(value)])

    def derivatives(self, x, inputs):
        self._set(x, inputs)
        dx = (_c_double * self.n)()
        self.fmu.getDerivatives(dx, self.n)
        return np.array(dx[:], dtype=float)

    def directional(self, x, inputs, known):
        """Columns d(der x)/d(known) for each name in ``known``, by directional derivatives."""
        self._set(x, inputs)
        cols = []
        for name in known:
            cols.append(self.fmu.getDirectionalDerivative(self.dx_refs, [self.ref(name)], [1.0]))
        return np.array(cols, dtype=float).T

    def close(self):
        """End the session (terminate, free, remove the unzipped folder); a failure is reported."""
        self.fmu = None
        self._session.close()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc is None:
            self.close()
        else:
            self._session.__exit__(exc_type, exc, tb)
        return False


#: public name of the Model Exchange session (evaluate the plant's right-hand side)
ModelExchange = _ModelExchange


def _jacobian(session, x, inputs, names, method, step):
    """d(der x)/d(names) at (x, inputs); names are state or input names."""
    if method == "directional":
        return session.directional(x, inputs, names)
    cols = []
    for name in names:
        if name in session.state_names:
            i = session.state_names.index(name)
            h = step * max(1.0, abs(x[i]))
            xp, xm = np.array(x, float), np.array(x, float)
            xp[i] += h
            xm[i] -= h
            fp, fm = session.derivatives(xp, inputs), session.derivatives(xm, inputs)
        else:
            h = step * max(1.0, abs(inputs[name]))
            fp = session.derivatives(x, {**inputs, name: inputs[name] + h})
            fm = session.derivatives(x, {**inputs, name: inputs[name] - h})
        cols.append((fp - fm) / (2.0 * h))
    return np.array(cols).T


def _trim(session, x, spec, method, step, tol=1e-11, max_iter=30):
    """Newton on the trim inputs so that the velocity derivatives vanish."""
    # initial guess: hover thrust m g from the FMU's parameters (the vertical thrust
    # passes through max(., 0), whose kink at 0 would stall Newton); Newton does the rest
    guess = session.get("m") * session.get("g") if {"m", "g"} <= set(session.vars) else 1.0
    inputs = {name: (guess if name == "thrust" else 0.0) for name, _ in spec.trim}
    rows = [session.state_names.index(state) for _, state in spec.trim]
    names = [name for name, _ in spec.trim]
    for _ in range(max_iter):
        f = session.derivatives(x, inputs)[rows]
        if np.max(np.abs(f)) <= tol:
            return inputs
        J = _jacobian(session, x, inputs, names, method, step)[rows, :]
        try:
            du = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:
            raise PycoError(
                f"{session.md.modelName}: cannot trim {', '.join(names)} (the thrust has no effect on the velocity)"
            ) from None
        inputs = {n: inputs[n] + d for n, d in zip(names, du, strict=True)}
    f = session.derivatives(x, inputs)[rows]
    if np.max(np.abs(f)) > 1e3 * tol:
        raise PycoError(
            f"{session.md.modelName}: trim did not converge "
            f"(residual {np.max(np.abs(f)):.3g}) at {dict(zip(session.state_names, x, strict=True))}"
        )
    return inputs


def linearize(
    fmu_path, z, vz, wind=0.0, axis="z", parameters=None, *, vx=0.0, wind_x=0.0, method="auto", step=1e-6
) -> LinearPlant:
    """Linearize a plant FMU and the observation ``theta = v / z`` at an operating point.

    The FMU is instantiated for Model Exchange, its parameters set, and the trim
    thrust (``der(vz) = 0``; for the planar plant also ``der(vx) = 0``) solved by
    Newton's method on the FMU's derivatives.  ``A`` and ``B`` are the Jacobians of
    the FMU's state derivatives; ``C`` is the gradient of ``theta``.

    Parameters
    ----------
    fmu_path : str or Path
        FMI 2.0 Model Exchange FMU (``VerticalQuadrotor.fmu`` for ``axis="z"``,
        ``PlanarQuadrotor.fmu`` for ``axis="x"``); ``None`` for :func:`default_fmu`.
    z : float
        Height (m), > 0.
    vz : float
        Vertical velocity (m/s, up positive).
    wind : float
        Mean vertical wind (m/s), mapped onto the FMU parameter ``wind_mean``.
    axis : {"z", "x"}
        Loop: vertical (``theta_z = vz/z``, input ``thrust``) or horizontal
        (``theta_x = vx/z``, input ``thrust_x``, vertical thrust held at trim).
    parameters : dict, optional
        Further FMU parameters (name -> value), e.g. ``{"rho": 0.0}``.  An unknown
        name is an error.  Gusts are not part of an operating point: set
        ``gust_amplitude`` here if you want them (the FMU is evaluated at t = 0).
    vx, wind_x : float
        Horizontal velocity and mean wind (planar plant only).
    method : {"auto", "directional", "finite-difference"}
        ``"auto"`` uses directional derivatives when the FMU provides them.
    step : float
        Relative step of the central finite differences.

    Returns
    -------
    LinearPlant
        ``A`` (n x n), ``B`` (n x 1, per m/s^2 of acceleration command), ``C``
        (1 x n), ``D = 0``, the FMU's state names and the operating point.

    Examples
    --------
    >>> plant = linearize(default_fmu("z"), z=10.0, vz=-0.1)        # doctest: +SKIP
    >>> plant.A, plant.B.ravel(), plant.C.ravel()                   # doctest: +SKIP
    """
    spec = _axis(axis)
    if not (np.isfinite(z) and z > 0):
        raise PycoError(f"z: expected a positive height, got {z!r}")
    if method not in ("auto", "directional", "finite-difference"):
        raise PycoError(f"method: expected auto, directional or finite-difference, got {method!r}")
    fmu_path = default_fmu(axis) if fmu_path is None else fmu_path
    state_values = {"z": float(z), "vz": float(vz), "x": 0.0, "vx": float(vx)}
    params = {"wind_mean": float(wind), "z0": float(z), "vz0": float(vz)}
    if axis == "x":
        params.update({"wind_x_mean": float(wind_x), "x0": 0.0, "vx0": float(vx)})
    params.update(parameters or {})
    with _ModelExchange(fmu_path, params) as session:
        if method == "auto":
            method = "directional" if session.provides_dd else "finite-difference"
        elif method == "directional" and not session.provides_dd:
            raise PycoError(f"{Path(fmu_path).name}: the FMU does not provide directional derivatives")
        missing = [n for n in (spec.position, spec.velocity, "z") if n not in session.state_names]
        if missing:
            raise PycoError(
                f"{Path(fmu_path).name}: states {session.state_names} lack "
                f"{', '.join(missing)} (wrong FMU for axis {axis!r}?)"
            )
        x = np.array([state_values.get(n, session.get(n)) for n in session.state_names])
        inputs = _trim(session, x, spec, method, step)
        A = _jacobian(session, x, inputs, list(session.state_names), method, step)
        b_thrust = _jacobian(session, x, inputs, [spec.control_input], method, step)
        mass = session.get("m")

    names = session.state_names
    C = np.zeros((1, len(names)))
    v = x[names.index(spec.velocity)]
    C[0, names.index("z")] = -v / z**2
    C[0, names.index(spec.velocity)] += 1.0 / z
    op = OperatingPoint(
        states=dict(zip(names, map(float, x), strict=True)),
        inputs={k: float(v) for k, v in inputs.items()},
        parameters=params,
        mass=float(mass),
    )
    return LinearPlant(
        A=A,
        B=b_thrust * mass,
        C=C,
        D=np.zeros((1, 1)),
        state_names=names,
        input_name="u_" + axis,
        output_name=spec.output,
        operating_point=op,
        method=method,
        meta={"fmu": str(fmu_path), "B_thrust": b_thrust},
    )


def _analysis_parameters(fmu, drag, parameters):
    """FMU parameters for the analysis: drag -> rho, no gusts, no efficiency model."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    names = {v.name for v in md.modelVariables}
    params = {k: v for k, v in ANALYSIS_PARAMETERS.items() if k in names}
    params.update(parameters or {})
    if "rho" not in (parameters or {}):
        params.update(drag_parameters(md, drag, params))
    return params


def plant_at(z, v, drag=0.0, wind=0.0, axis="z", fmu=None, parameters=None, method="auto") -> LinearPlant:
    """Linearize the project's plant FMU for a loop at height ``z`` and loop velocity ``v``.

    ``drag`` (``1/2 rho C_D A / m``, 1/m) sets the FMU's ``rho``; gusts and the
    propeller-efficiency model are switched off (:data:`ANALYSIS_PARAMETERS`)
    unless ``parameters`` says otherwise.

    Parameters
    ----------
    z : float
        Height (m), > 0.
    v : float
        The loop's velocity (m/s): ``vz`` for ``axis="z"``, ``vx`` for ``axis="x"``
        (then ``vz = 0``).
    drag : float
        ``1/2 rho C_D A / m`` (1/m), >= 0.
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    fmu : str or Path, optional
        Plant FMU (default: :func:`default_fmu`).
    parameters : dict, optional
        Further FMU parameters; ``rho`` here overrides ``drag``.
    method : {"auto", "directional", "finite-difference"}
        See :func:`linearize`.

    Returns
    -------
    LinearPlant
    """
    fmu = _check_fmu(default_fmu(axis) if fmu is None else fmu)
    params = _analysis_parameters(fmu, drag, parameters)
    if axis == "x":
        return linearize(fmu, z, 0.0, axis="x", parameters=params, vx=v, wind_x=wind, method=method)
    return linearize(fmu, z, v, wind=wind, axis=axis, parameters=params, method=method)
