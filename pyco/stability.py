"""Stability of the fixed-gain optical-flow loop: ZOH-discretized versus continuous.

The loop of the paper is ``u = K (theta_ref - theta)`` around a plant linearized
from its FMU (:func:`pyco.linearize.linearize`).  In deviations from the operating
point this is the rank-one feedback ``u = -K c x``, so the closed-loop matrix is
``M(K) = M0 - K b c`` both for the ZOH-discretized loop (period ``T``, optional
delay of ``d`` samples as a shift register, optional integral action) and for the
continuous loop (optional delay through a Pade approximant).

Modes that the gain cannot move (uncontrollable from ``u`` or unobservable in
``theta``, e.g. the height in hover, whose deviation does not change ``theta``
when ``vz = 0``) are split off first (:attr:`FeedbackLoop.fixed_poles`); the
stability margins are those of the remaining, minimal loop.

Results
-------
* ZOH at period ``T``: the loop leaves the unit circle at ``w = -1`` for
  ``K = 2 z / T`` in vacuum (exactly, for every ``vz <= 0``: the ``vz`` term of the
  open-loop numerator carries the factor ``(w + 1)``); with drag at the paper's
  formula with ``p`` (:func:`analytic_critical_gain`).
* Continuous: stable for every gain without delay; with a delay the dominant poles
  leave the real axis at :attr:`ContinuousStability.onset_gain` and cross the
  imaginary axis at :attr:`ContinuousStability.instability_gain`, both about
  proportional to ``z``.
"""
from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass, field
from math import factorial

import numpy as np
from scipy.linalg import expm, matrix_balance

from .errors import PycoError
from .linearize import LinearPlant, default_fmu, drag_parameters, linearize

__all__ = [
    "ContinuousStability",
    "DiscreteStability",
    "FeedbackLoop",
    "RootLocus",
    "analytic_critical_gain",
    "cmd_stability",
    "continuous_gains",
    "continuous_loop",
    "critical_gain_discrete",
    "discrete_loop",
    "discretize_zoh",
    "pade",
    "plant_at",
    "root_locus_map",
]

#: FMU parameters fixed for the stability analysis (the paper's model: drag only).
#: Only those the FMU has are set; ``parameters=`` overrides them.
ANALYSIS_PARAMETERS = {"gust_amplitude": 0.0, "gust_x_amplitude": 0.0,
                       "efficiency_slope": 0.0, "efficiency_offset": 0.0}

_RTOL = 1e-9            # relative tolerance of the gain bisections
_RANK_TOL = 1e-10       # relative tolerance of the controllable/observable subspaces


# --------------------------------------------------------------------------- models

def discretize_zoh(A, B, period):
    """Zero-order-hold discretization ``(Phi, Gamma)`` of ``dx = A x + B u``.

    Computed as the matrix exponential of the augmented matrix
    ``[[A, B], [0, 0]] * period``.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    period : float
        Sample period ``T`` in s, > 0.

    Returns
    -------
    Phi : numpy.ndarray, shape (n, n)
    Gamma : numpy.ndarray, shape (n, m)

    Examples
    --------
    >>> Phi, Gamma = discretize_zoh([[0, 1], [0, 0]], [[0], [1]], 0.1)
    >>> Gamma.ravel().round(6).tolist()
    [0.005, 0.1]
    """
    A = np.atleast_2d(np.asarray(A, float))
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * float(period))
    return E[:n, :n], E[:n, n:]


def pade(delay, order=2):
    """Pade approximant of ``exp(-s delay)`` as polynomials ``(num, den)``.

    Standard closed form: ``c_k = (2n-k)! n! / ((2n)! k! (n-k)!)``,
    ``den(s) = sum c_k (s delay)^k``, ``num(s) = den(-s)``.

    Parameters
    ----------
    delay : float
        Delay in s, >= 0 (0 gives ``1/1``).
    order : int
        Order ``n`` of numerator and denominator, >= 1.

    Returns
    -------
    num, den : numpy.ndarray
        Coefficients, highest power first, normalized so that ``den`` is monic.
    """
    n = int(order)
    if n < 1:
        raise PycoError(f"pade order: expected a positive integer, got {order!r}")
    if delay == 0:
        return np.array([1.0]), np.array([1.0])
    c = [factorial(2 * n - k) * factorial(n) / (factorial(2 * n) * factorial(k) * factorial(n - k))
         for k in range(n + 1)]
    den = np.array([c[k] * delay**k for k in range(n, -1, -1)])
    num = np.array([(-1) ** k * c[k] * delay**k for k in range(n, -1, -1)])
    return num / den[0], den / den[0]


def _companion(num, den):
    """Controllable canonical state space of a proper SISO transfer function."""
    den = np.asarray(den, float)
    num = np.concatenate([np.zeros(len(den) - len(num)), np.asarray(num, float)])
    n = len(den) - 1
    d = num[0] / den[0]
    r = num - d * den                      # strictly proper remainder, r[0] == 0
    A = np.zeros((n, n))
    A[0, :] = -den[1:] / den[0]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = (r[1:] / den[0]).reshape(1, n)
    return A, B, C, d


def _orth_krylov(M, v, tol):
    """Orthonormal basis of the Krylov subspace span{v, M v, M^2 v, ...}."""
    n = M.shape[0]
    scale = max(1.0, np.linalg.norm(M, 2))
    nv = np.linalg.norm(v)
    if nv == 0:
        return np.zeros((n, 0))
    Q = [v / nv]
    while len(Q) < n:
        w = M @ Q[-1]
        for _ in range(2):                  # re-orthogonalize for accuracy
            for q in Q:
                w = w - (q @ w) * q
        if np.linalg.norm(w) <= tol * scale:
            break
        Q.append(w / np.linalg.norm(w))
    return np.array(Q).T


def _complement(Q):
    n, k = Q.shape
    if k == n:
        return np.zeros((n, 0))
    u, _, _ = np.linalg.svd(Q, full_matrices=True)
    return u[:, k:]


# ----------------------------------------------------------------------------- loop

@dataclass(frozen=True)
class FeedbackLoop:
    """A single-input single-output loop ``u = -K c x`` around ``x+ = M0 x + b u``.

    ``M(K) = M0 - K b c`` is the closed-loop matrix (a transition matrix for
    ``domain="discrete"``, a system matrix for ``domain="continuous"``).  ``M``,
    ``b``, ``c`` hold the minimal (controllable and observable) part; the modes
    the gain cannot move are in :attr:`fixed_poles`.

    Attributes
    ----------
    M, b, c : numpy.ndarray
        Minimal loop, shapes (r, r), (r,), (r,).
    domain : {"discrete", "continuous"}
    period : float or None
        Sample period (discrete loops).
    fixed_poles : numpy.ndarray
        Open-loop poles that no gain moves.
    description : str
    """

    M: np.ndarray
    b: np.ndarray
    c: np.ndarray
    domain: str
    period: float | None = None
    fixed_poles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    description: str = ""

    @classmethod
    def from_matrices(cls, M0, b, c, domain, period=None, description=""):
        """Build a loop and split off its uncontrollable and unobservable modes."""
        M0 = np.atleast_2d(np.asarray(M0, float))
        b = np.asarray(b, float).ravel()
        c = np.asarray(c, float).ravel()
        fixed = []
        Qc = _orth_krylov(M0, b, _RANK_TOL)
        Qn = _complement(Qc)
        if Qn.shape[1]:
            fixed.append(np.linalg.eigvals(Qn.T @ M0 @ Qn))
        Mc, bc, cc = Qc.T @ M0 @ Qc, Qc.T @ b, c @ Qc
        Qo = _orth_krylov(Mc.T, cc, _RANK_TOL)
        Qu = _complement(Qo)
        if Qu.shape[1]:
            fixed.append(np.linalg.eigvals(Qu.T @ Mc @ Qu))
        M, bm, cm = Qo.T @ Mc @ Qo, Qo.T @ bc, cc @ Qo
        fixed = np.concatenate(fixed) if fixed else np.zeros(0)
        return cls(M=M, b=bm, c=cm, domain=domain, period=period,
                   fixed_poles=np.sort_complex(fixed), description=description)

    @property
    def order(self) -> int:
        """Number of modes the gain moves."""
        return self.M.shape[0]

    def matrix(self, gain):
        """Closed-loop matrix ``M - gain b c`` of the minimal loop."""
        return self.M - float(gain) * np.outer(self.b, self.c)

    def poles(self, gain):
        """Closed-loop poles at ``gain`` (minimal loop; the fixed poles never move)."""
        return np.linalg.eigvals(self.matrix(gain))

    def margin(self, gain):
        """Distance of the least stable pole from the stability boundary (> 0: unstable).

        ``max |w| - 1`` for a discrete loop, ``max Re(s)`` for a continuous loop.
        """
        p = self.poles(gain)
        if p.size == 0:
            return -math.inf
        return float(np.max(np.abs(p)) - 1.0) if self.domain == "discrete" else float(np.max(p.real))

    def is_stable(self, gain) -> bool:
        """Strict stability of the minimal loop at ``gain``."""
        return self.margin(gain) < 0.0

    def open_loop(self, s):
        """Open-loop transfer function ``L(s) = c (s I - M)^-1 b`` at a (complex) point."""
        n = self.order
        return complex(self.c @ np.linalg.solve(s * np.eye(n) - self.M, self.b.astype(complex)))

    def gain_at(self, s):
        """The gain that puts a closed-loop pole at ``s``: ``-1 / L(s)`` (real on the locus)."""
        return -1.0 / self.open_loop(s)

    def polynomials(self):
        """``(den, num)`` with closed-loop characteristic polynomial ``den + K num``."""
        den = np.poly(self.M)
        num = np.poly(self.M - np.outer(self.b, self.c)) - den
        return den, np.trim_zeros(num[1:], "f") if num.size > 1 else num

    def zeros(self):
        """Finite open-loop zeros (where the closed-loop poles go as ``K`` grows)."""
        _, num = self.polynomials()
        return np.roots(num) if num.size > 1 else np.zeros(0)

    def scale(self):
        """A natural gain scale ``1 / |c M^k b|``, the first non-zero Markov parameter
        (``z / T`` for the ZOH loop, ``z`` per unit time for the continuous loop)."""
        v = self.b
        for _ in range(max(self.order, 1)):
            cb = abs(float(self.c @ v))
            if cb > 1e-9 * np.linalg.norm(self.c) * np.linalg.norm(v):
                return 1.0 / cb
            v = self.M @ v
        return 1.0


def discrete_loop(plant: LinearPlant, period, delay_samples=0, integral_gain=0.0) -> FeedbackLoop:
    """ZOH-discretized loop ``u[k] = K (theta_ref - theta[k]) + I * sum``.

    Parameters
    ----------
    plant : LinearPlant
    period : float
        Control period ``T`` (s), > 0.
    delay_samples : int
        Whole samples between measurement and actuation (``u[k]`` acts from ``k + d``):
        a shift register of ``d`` states.
    integral_gain : float
        Fixed integral gain ``I`` (``xi[k+1] = xi[k] + T e[k]``, ``e = theta_ref - theta``);
        the swept gain is the proportional one.

    Returns
    -------
    FeedbackLoop
    """
    T = _positive("period", period)
    d = int(delay_samples)
    if d < 0 or d != delay_samples:
        raise PycoError(f"delay_samples: expected a non-negative integer, got {delay_samples!r}")
    Phi, Gamma = discretize_zoh(plant.A, plant.B, T)
    n = Phi.shape[0]
    C = plant.C.ravel()
    has_i = integral_gain != 0.0
    N = n + d + int(has_i)
    M0 = np.zeros((N, N))
    M0[:n, :n] = Phi
    b = np.zeros(N)                       # where the command u[k] enters
    if d == 0:
        b[:n] = Gamma.ravel()
    else:
        M0[:n, n + d - 1] = Gamma.ravel()  # the oldest register acts on the plant
        b[n] = 1.0
        for i in range(1, d):
            M0[n + i, n + i - 1] = 1.0
    c = np.zeros(N)
    c[:n] = C
    if has_i:
        k = N - 1
        M0[k, :n] = -T * C
        M0[k, k] = 1.0
        M0[:, k] += float(integral_gain) * b
    desc = f"ZOH T={T:g} s" + (f", delay {d} samples" if d else "") + \
        (f", I={integral_gain:g}" if has_i else "")
    return FeedbackLoop.from_matrices(M0, b, c, "discrete", period=T, description=desc)


def continuous_loop(plant: LinearPlant, delay=0.0, pade_order=2, integral_gain=0.0) -> FeedbackLoop:
    """Continuous loop ``u = K (theta_ref - theta(t - delay))`` (+ integral action).

    The delay is approximated by a Pade approximant of ``pade_order`` (:func:`pade`)
    in series with the measurement.

    Parameters
    ----------
    plant : LinearPlant
    delay : float
        Delay ``tau`` (s), >= 0.
    pade_order : int
    integral_gain : float
        Fixed integral gain (``d xi/dt = e``).

    Returns
    -------
    FeedbackLoop
    """
    tau = float(delay)
    if not (math.isfinite(tau) and tau >= 0):
        raise PycoError(f"delay: expected a non-negative number, got {delay!r}")
    A, B, C = plant.A, plant.B.ravel(), plant.C.ravel()
    n = A.shape[0]
    if tau > 0:
        Ap, Bp, Cp, Dp = _companion(*pade(tau, pade_order))
        _, (scale, _) = matrix_balance(Ap, permute=False, separate=True)
        Ap = Ap * (1.0 / scale)[:, None] * scale[None, :]      # D^-1 A D: well scaled
        Bp, Cp = Bp / scale[:, None], Cp * scale[None, :]
    else:
        Ap, Bp, Cp, Dp = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), 1.0
    q = Ap.shape[0]
    has_i = integral_gain != 0.0
    N = n + q + int(has_i)
    M0 = np.zeros((N, N))
    M0[:n, :n] = A
    M0[n:n + q, :n] = Bp @ C.reshape(1, n)
    M0[n:n + q, n:n + q] = Ap
    b = np.zeros(N)
    b[:n] = B
    c = np.zeros(N)                        # delayed measurement y_d = Cp xp + Dp C x
    c[:n] = Dp * C
    c[n:n + q] = Cp.ravel()
    if has_i:
        k = N - 1
        M0[k, :] -= c
        M0[:, k] += float(integral_gain) * b
    desc = "continuous" + (f", delay {tau:g} s (Pade {int(pade_order)})" if tau else "") + \
        (f", I={integral_gain:g}" if has_i else "")
    return FeedbackLoop.from_matrices(M0, b, c, "continuous", description=desc)


# ----------------------------------------------------------------------- the gains

def _first_instability(loop, k_lo, k_max, rtol=_RTOL):
    """Smallest gain in (k_lo, k_max] at which ``loop`` becomes unstable.

    Geometric scan (factor 1.25) from ``k_lo`` for a bracket, then bisection to
    ``rtol``.  Returns ``(gain, bracketed)``; ``gain`` is None when the loop stays
    stable up to ``k_max``.
    """
    lo = k_lo
    hi = k_lo
    while True:
        hi = min(hi * 1.25, k_max)
        if not loop.is_stable(hi):
            break
        if hi >= k_max:
            return None
        lo = hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if loop.is_stable(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def analytic_critical_gain(z, period, vz=0.0, p=0.0, approximate=False):
    """The paper's critical gain of the ZOH loop (pole at ``w = -1``).

    Vacuum (``p = 0``): ``K = 2 z / T``.  With drag (linearized coefficient
    ``p > 0``, ``dv/dt = u - p v``)::

        K = (2p^2 + 2p^2 e^{pT}) z^2 / ((2e^{pT} - 2 - Tp - Tp e^{pT}) vz + (2p e^{pT} - 2p) z)

    and, dropping the ``vz`` term, ``K = p z (e^{pT} + 1) / (e^{pT} - 1) = p z coth(pT/2)``.

    Parameters
    ----------
    z, period : float
        Height (m) and period ``T`` (s).
    vz : float
        Velocity of the operating point (m/s).
    p : float
        Linearized drag coefficient (1/s), ``p = rho C_D A |v_air| / m``.
    approximate : bool
        Drop the ``vz`` term of the denominator.

    Returns
    -------
    float
    """
    T = float(period)
    if p == 0:
        return 2.0 * z / T
    x = p * T
    em1 = math.expm1(x)                       # e^{pT} - 1
    num = 2.0 * p * p * (2.0 + em1) * z * z
    den = 2.0 * p * em1 * z
    if not approximate:
        den += (2.0 * em1 - x * (2.0 + em1)) * vz
    return num / den


def _flip_gain(loop):
    """Gain with a closed-loop pole exactly at ``w = -1`` (``-1/L(-1)``), or None."""
    try:
        k = loop.gain_at(-1.0)
    except np.linalg.LinAlgError:
        return None
    return float(k.real) if k.real > 0 and abs(k.imag) <= 1e-9 * abs(k) else None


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


def plant_at(z, v, drag=0.0, wind=0.0, axis="z", fmu=None, parameters=None, method="auto"):
    """Linearize the project's plant FMU for a loop at height ``z`` and loop velocity ``v``.

    ``v`` is ``vz`` for ``axis="z"``, ``vx`` for ``axis="x"`` (then ``vz = 0``).
    ``drag`` (``1/2 rho C_D A / m``, 1/m) sets the FMU's ``rho``; gusts and the
    propeller-efficiency model are switched off unless ``parameters`` says otherwise.

    Returns
    -------
    LinearPlant
    """
    fmu = default_fmu(axis) if fmu is None else fmu
    if not os.path.isfile(fmu):
        raise PycoError(f"plant FMU not found: {fmu} (build it with `pyco build`)")
    params = _analysis_parameters(fmu, drag, parameters)
    if axis == "x":
        return linearize(fmu, z, 0.0, axis="x", parameters=params, vx=v, wind_x=wind,
                         method=method)
    return linearize(fmu, z, v, wind=wind, axis=axis, parameters=params, method=method)


@dataclass(frozen=True)
class DiscreteStability:
    """Critical gain of the ZOH-discretized loop.

    Attributes
    ----------
    z, period, vz, vx, drag, wind : float
        Operating point and parameters (m, s, m/s, m/s, 1/m, m/s).
    axis : str
    delay_samples : int
    integral_gain : float
    critical_gain : float or None
        Smallest gain at which the spectral radius of the loop reaches 1 (relative
        accuracy 1e-9); 0.0 when the loop is unstable at every gain > 0 (e.g. a
        climbing operating point, ``v > 0``: a real pole > 1), None when it stays
        stable up to ``k_max``.
    flip_gain : float or None
        Gain putting a pole at ``w = -1`` exactly (``-1/L(-1)``).
    analytic_gain : float or None
        The paper's value (:func:`analytic_critical_gain`) when it applies (P loop,
        no delay); ``2 z / T`` in vacuum.
    analytic_approx : float or None
        The drag formula without its ``vz`` term.
    p : float
        Linearized drag coefficient of the loop's velocity, from the paper's
        ``p = 2 drag |v_air|`` (1/s).
    p_fmu : float
        The same coefficient read from the FMU's Jacobian.
    loop : FeedbackLoop
    plant : LinearPlant
    """

    z: float
    period: float
    vz: float
    vx: float
    drag: float
    wind: float
    axis: str
    delay_samples: int
    integral_gain: float
    critical_gain: float | None
    flip_gain: float | None
    analytic_gain: float | None
    analytic_approx: float | None
    p: float
    p_fmu: float
    loop: FeedbackLoop = field(repr=False)
    plant: LinearPlant = field(repr=False)

    @property
    def relative_difference(self):
        """``critical_gain / analytic_gain - 1`` (None if either is missing)."""
        if self.critical_gain is None or not self.analytic_gain:
            return None
        return self.critical_gain / self.analytic_gain - 1.0

    def as_dict(self):
        """The JSON record of ``pyco stability --json``."""
        d = {"z": self.z, "period": self.period, "vz": self.vz, "drag": self.drag,
             "critical_gain": self.critical_gain, "analytic_gain": self.analytic_gain}
        if self.axis == "x":
            d["vx"] = self.vx
        return d


def critical_gain_discrete(z, period, vz=0.0, drag=0.0, delay_samples=0, *, vx=0.0, wind=0.0,
                           axis="z", integral_gain=0.0, plant=None, fmu=None, parameters=None,
                           method="auto", k_max=1e9) -> DiscreteStability:
    """Critical gain of the ZOH-discretized fixed-gain loop, numeric and analytic.

    The plant is linearized from its FMU at ``(z, vz)`` (``axis="z"``) or
    ``(z, vx)`` with ``vz = 0`` (``axis="x"``), discretized with ZOH at ``period``
    and closed with ``u = -K * delta_theta``; the gain at which the spectral radius
    reaches 1 is bracketed by a geometric scan from a small gain and bisected to
    1e-9 relative.

    Parameters
    ----------
    z : float
        Height (m).
    period : float
        Control period ``T`` (s).
    vz : float
        Vertical velocity of the operating point (m/s); the vertical loop's velocity.
    drag : float
        ``1/2 rho C_D A / m`` (1/m).
    delay_samples : int
        Delay of the command in whole samples.
    vx : float
        Horizontal velocity (``axis="x"``).
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    integral_gain : float
        Fixed integral gain (the proportional gain is swept).
    plant : LinearPlant, optional
        Use this plant instead of linearizing the FMU (then ``drag``, ``wind``,
        ``fmu`` and ``parameters`` only enter the analytic reference).
    fmu : path, optional
        Plant FMU (default: :func:`pyco.linearize.default_fmu`).
    parameters : dict, optional
        Further FMU parameters.
    method : str
        Linearization method (:func:`pyco.linearize.linearize`).
    k_max : float
        Largest gain searched.

    Returns
    -------
    DiscreteStability

    Examples
    --------
    >>> r = critical_gain_discrete(10.0, 0.03, vz=-0.1)      # doctest: +SKIP
    >>> r.critical_gain, r.analytic_gain                     # doctest: +SKIP
    (666.666..., 666.666...)
    """
    z = _positive("z", z)
    T = _positive("period", period)
    if plant is None:
        plant = plant_at(z, vx if axis == "x" else vz, drag, wind, axis, fmu, parameters, method)
    loop = discrete_loop(plant, T, delay_samples, integral_gain)
    k_lo = 1e-6 * loop.scale()
    crit = _first_instability(loop, k_lo, k_max) if loop.is_stable(k_lo) else 0.0
    v = vx if axis == "x" else vz
    p = 2.0 * drag * abs(wind - v)
    analytic = approx = None
    if delay_samples == 0 and integral_gain == 0:
        if axis == "x":     # the height is not driven by u_x: no vz term (exact)
            analytic = approx = analytic_critical_gain(z, T, 0.0, p)
        else:
            analytic = analytic_critical_gain(z, T, v, p)
            approx = analytic_critical_gain(z, T, v, p, approximate=True)
    return DiscreteStability(z=z, period=T, vz=float(vz) if axis == "z" else 0.0, vx=float(vx),
                             drag=float(drag), wind=float(wind), axis=axis,
                             delay_samples=int(delay_samples), integral_gain=float(integral_gain),
                             critical_gain=crit, flip_gain=_flip_gain(loop),
                             analytic_gain=analytic, analytic_approx=approx, p=p,
                             p_fmu=plant.drag_pole(), loop=loop, plant=plant)


def _breakaways(loop):
    """Real breakaway points ``(sigma, K)`` of the root locus: two real poles meet and
    leave the real axis (local maxima of ``K(sigma) = -1/L(sigma)`` with ``K > 0``)."""
    den, num = loop.polynomials()
    if num.size == 0 or not np.any(num):
        return []
    cand = np.roots(np.polysub(np.polymul(np.polyder(den), num), np.polymul(den, np.polyder(num))))
    scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(loop.M)))) if loop.order else 1.0)
    out = []
    for r in cand:
        if abs(r.imag) > 1e-7 * max(abs(r), 1.0):
            continue
        s = float(r.real)

        def k_of(x):
            try:
                return loop.gain_at(x).real
            except np.linalg.LinAlgError:
                return math.nan
        s = _polish_maximum(k_of, s, 1e-4 * max(abs(s), 1e-3 * scale))
        k = k_of(s)
        h = 1e-3 * max(abs(s), 1e-3 * scale)
        if k > 0 and k_of(s - h) < k and k_of(s + h) < k:
            out.append((s, k))
    return sorted(out, key=lambda t: t[1])


def _polish_maximum(f, x, h, iterations=60):
    """Golden-section refinement of a local maximum of ``f`` inside [x - h, x + h]."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = x - h, x + h
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


@dataclass(frozen=True)
class ContinuousStability:
    """Gains of the continuous loop with a Pade-approximated delay.

    Attributes
    ----------
    z, delay, pade_order, drag, theta_ref, wind : float
        Height (m), delay (s), Pade order, ``1/2 rho C_D A / m`` (1/m),
        set point (1/s, operating point ``v = theta_ref z``), wind (m/s).
    axis : str
    onset_gain : float or None
        Gain at which the dominant pole pair leaves the real axis (start of
        oscillation): the last breakaway point of the root locus below the
        instability gain (the first one if there is no instability gain).
        None if the poles never become complex.
    onset_pole : float or None
        The breakaway point (1/s).
    instability_gain : float or None
        Gain at which a pole pair crosses the imaginary axis (1e-9 relative);
        None if stable up to ``k_max``; 0.0 if unstable at every gain > 0
        (climbing operating point, ``theta_ref > 0``).
    crossing_frequency : float or None
        Angular frequency of the crossing (rad/s).
    loop : FeedbackLoop
    plant : LinearPlant
    """

    z: float
    delay: float
    pade_order: int
    drag: float
    theta_ref: float
    wind: float
    axis: str
    onset_gain: float | None
    onset_pole: float | None
    instability_gain: float | None
    crossing_frequency: float | None
    loop: FeedbackLoop = field(repr=False)
    plant: LinearPlant = field(repr=False)

    def as_dict(self):
        """The JSON record of ``pyco stability --json``."""
        return {"z": self.z, "delay": self.delay, "pade_order": self.pade_order,
                "drag": self.drag, "onset_gain": self.onset_gain,
                "instability_gain": self.instability_gain}


def continuous_gains(z, delay, pade_order=2, drag=0.5, theta_ref=-0.01, *, wind=0.0, axis="z",
                     integral_gain=0.0, plant=None, fmu=None, parameters=None, method="auto",
                     k_max=1e6) -> ContinuousStability:
    """Onset-of-oscillation and instability gains of the continuous loop with delay.

    The plant is linearized from its FMU at ``v = theta_ref * z`` (``vz`` for the
    vertical loop, ``vx`` with ``vz = 0`` for the horizontal loop), the delay is
    put in series with the measurement as a Pade approximant and the loop closed
    with ``u = -K * delta_theta``.

    Parameters
    ----------
    z : float
        Height (m).
    delay : float
        Delay ``tau`` (s), >= 0; 0 gives the delay-free loop (stable for every gain
        when ``theta_ref <= 0``).
    pade_order : int
        Order of the Pade approximant.
    drag : float
        ``1/2 rho C_D A / m`` (1/m).
    theta_ref : float
        Set point (1/s) defining the operating point.
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    integral_gain : float
        Fixed integral gain.
    plant : LinearPlant, optional
        Use this plant instead of linearizing the FMU.
    fmu, parameters, method
        See :func:`critical_gain_discrete`.
    k_max : float
        Largest gain searched for the instability.

    Returns
    -------
    ContinuousStability

    Examples
    --------
    >>> r = continuous_gains(10.0, 0.15, 2, drag=0.5, theta_ref=-0.01)   # doctest: +SKIP
    >>> round(r.onset_gain, 1), round(r.instability_gain, 1)              # doctest: +SKIP
    """
    z = _positive("z", z)
    if plant is None:
        plant = plant_at(z, theta_ref * z, drag, wind, axis, fmu, parameters, method)
    loop = continuous_loop(plant, delay, pade_order, integral_gain)
    k_lo = 1e-6 * loop.scale() / max(float(delay), 1e-3)
    k_u = _first_instability(loop, k_lo, k_max) if loop.is_stable(k_lo) else 0.0
    freq = None
    if k_u:
        p = loop.poles(k_u)
        freq = float(abs(p[np.argmax(p.real)].imag))
    breaks = _breakaways(loop)
    onset = None
    if breaks:
        below = [b for b in breaks if not k_u or b[1] < k_u]
        if below:
            onset = below[-1] if k_u else below[0]
    return ContinuousStability(z=z, delay=float(delay), pade_order=int(pade_order),
                               drag=float(drag), theta_ref=float(theta_ref), wind=float(wind),
                               axis=axis, onset_gain=onset[1] if onset else None,
                               onset_pole=onset[0] if onset else None, instability_gain=k_u,
                               crossing_frequency=freq, loop=loop, plant=plant)


# ---------------------------------------------------------------------- root locus

@dataclass(frozen=True)
class RootLocus:
    """Closed-loop poles over a gain sweep (compute here, draw with
    :func:`pyco.plots_stability.plot_root_locus`).

    Attributes
    ----------
    gains : numpy.ndarray, shape (k,)
    poles : numpy.ndarray, shape (k, r)
        Poles per gain, columns matched to continuous branches.
    open_loop_poles, zeros : numpy.ndarray
    fixed_poles : numpy.ndarray
    domain : str
    label : str
    markers : dict
        ``name -> (gain, poles)`` for annotated gains (critical, onset, instability).
    """

    gains: np.ndarray
    poles: np.ndarray
    open_loop_poles: np.ndarray
    zeros: np.ndarray
    fixed_poles: np.ndarray
    domain: str
    label: str
    markers: dict


def root_locus_map(loop: FeedbackLoop, gains, label="", markers=None) -> RootLocus:
    """Closed-loop poles of ``loop`` for each gain in ``gains``.

    Parameters
    ----------
    loop : FeedbackLoop
    gains : array_like
        Increasing, non-negative gains.
    label : str
    markers : dict, optional
        ``name -> gain``; the poles at these gains are stored for annotation.

    Returns
    -------
    RootLocus
    """
    from scipy.optimize import linear_sum_assignment

    gains = np.asarray(gains, float)
    rows = []
    for k in gains:
        p = loop.poles(k)
        if rows:        # keep branches continuous: match to the previous poles
            cost = np.abs(rows[-1][:, None] - p[None, :])
            _, j = linear_sum_assignment(cost)
            p = p[j]
        rows.append(p)
    poles = np.array(rows) if rows else np.zeros((0, loop.order), complex)
    marks = {name: (float(k), _marked_poles(loop, name, k))
             for name, k in (markers or {}).items() if k}
    return RootLocus(gains=gains, poles=poles, open_loop_poles=loop.poles(0.0), zeros=loop.zeros(),
                     fixed_poles=loop.fixed_poles, domain=loop.domain, label=label, markers=marks)


def _marked_poles(loop, name, gain):
    """The poles a marker is about: the least stable ones for "unstable", the
    coalescing pair for "oscillation", all of them otherwise."""
    p = loop.poles(gain)
    if p.size < 2:
        return p
    if name == "unstable":
        m = np.abs(p) - 1.0 if loop.domain == "discrete" else p.real
        return p[m >= m.max() - 1e-6 * max(1.0, float(np.max(np.abs(p))))]
    if name == "oscillation":
        d = np.abs(p[:, None] - p[None, :]) + np.diag(np.full(p.size, np.inf))
        i, j = np.unravel_index(np.argmin(d), d.shape)
        return p[[i, j]]
    return p


# ----------------------------------------------------------------------------- CLI

def _positive(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise PycoError(f"{name}: expected a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise PycoError(f"{name}: expected a positive number, got {value!r}")
    return v


def _number_list(flag, text, allow_zero=False):
    kind = "non-negative" if allow_zero else "positive"
    msg = f"{flag}: expected comma-separated {kind} numbers, got {text!r}"
    items = [t.strip() for t in str(text).split(",")]
    if not items or any(not t for t in items):
        raise PycoError(msg)
    out = []
    for t in items:
        try:
            v = float(t)
        except ValueError:
            raise PycoError(msg) from None
        if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
            raise PycoError(msg)
        out.append(v)
    return out


def _fmt(v, spec=".6g"):
    if v is None:
        width = "".join(ch for ch in spec.split(".")[0] if ch.isdigit())
        return "-".rjust(int(width) if width else 1)
    return format(v, spec)


def write_root_locus_plots(out, axis, discrete, continuous):
    from .plots import save_figure as _write_atomic_png
    from .plots_stability import plot_root_locus

    os.makedirs(out, exist_ok=True)
    written = []
    for T in sorted({r.period for r in discrete}):
        loci = []
        for r in (r for r in discrete if r.period == T):
            kc = r.critical_gain or r.flip_gain or r.loop.scale() / T
            gains = np.concatenate([[0.0], np.geomspace(1e-4 * kc, 2.0 * kc, 400)])
            loci.append(root_locus_map(r.loop, gains, label=f"z = {r.z:g} m",
                                       markers={"unstable": r.critical_gain}))
        fig = plot_root_locus(loci, title=f"ZOH loop ({axis}), T = {T:g} s")
        path = os.path.join(out, f"root_locus_discrete_{axis}_T{T:g}.png")
        _write_atomic_png(fig, path)
        written.append(path)
    for tau in sorted({r.delay for r in continuous}):
        loci = []
        for r in (r for r in continuous if r.delay == tau):
            top = r.instability_gain or (r.onset_gain or 1.0) * 10 or 1e3
            gains = np.concatenate([[0.0], np.geomspace(1e-4 * top, 3.0 * top, 600)])
            loci.append(root_locus_map(r.loop, gains, label=f"z = {r.z:g} m",
                                       markers={"oscillation": r.onset_gain,
                                                "unstable": r.instability_gain}))
        fig = plot_root_locus(loci, title=f"continuous loop ({axis}), delay {tau:g} s "
                              f"(Pade {continuous[0].pade_order})")
        path = os.path.join(out, f"root_locus_continuous_{axis}_tau{tau:g}.png")
        _write_atomic_png(fig, path)
        written.append(path)
    return written


def cmd_stability(args) -> int:
    """``pyco stability``: critical gains of the ZOH loop and gains of the continuous
    loop with delay, as a table (or JSON) and root-locus plots."""
    zs = _number_list("--z", args.z)
    periods = _number_list("--period", args.period)
    delays = _number_list("--delay", args.delay, allow_zero=True)
    drag = float(args.drag)
    if not (math.isfinite(drag) and drag >= 0):
        raise PycoError(f"--drag: expected a non-negative number, got {args.drag!r}")
    theta_ref = float(args.theta_ref)
    if not math.isfinite(theta_ref):
        raise PycoError(f"--theta-ref: expected a number, got {args.theta_ref!r}")
    order = int(args.pade_order)
    if not 1 <= order <= 10:
        raise PycoError(f"--pade-order: expected an integer from 1 to 10, got {args.pade_order!r}")
    axis = args.axis
    fmu = default_fmu(axis)
    if not fmu.is_file():
        raise PycoError(f"plant FMU not found: {fmu} (build it with `pyco build`)")

    discrete, continuous = [], []
    for z in zs:
        v = theta_ref * z
        plant = plant_at(z, v, drag, 0.0, axis, fmu)
        for T in periods:
            discrete.append(critical_gain_discrete(z, T, vz=v if axis == "z" else 0.0,
                                                   vx=v if axis == "x" else 0.0, drag=drag,
                                                   axis=axis, plant=plant))
        for tau in delays:
            continuous.append(continuous_gains(z, tau, order, drag=drag, theta_ref=theta_ref,
                                               axis=axis, plant=plant))
    written = write_root_locus_plots(args.out, axis, discrete, continuous) if args.out else []

    if args.json:
        print(json.dumps({"axis": axis, "theta_ref": theta_ref,
                          "discrete": [r.as_dict() for r in discrete],
                          "continuous": [r.as_dict() for r in continuous]}))
        return 0
    w = sys.stdout.write
    vname = "vz" if axis == "z" else "vx"
    w(f"ZOH-discretized loop (axis {axis}, drag {drag:g} 1/m, theta_ref {theta_ref:g} 1/s, "
      f"plant linearized from {fmu.name})\n")
    w(f"{'z [m]':>8} {'T [s]':>7} {vname + ' [m/s]':>10} {'p [1/s]':>9} {'K analytic':>12} "
      f"{'K numeric':>12} {'rel. diff':>10} {'2z/T':>10}\n")
    for r in discrete:
        rd = r.relative_difference
        w(f"{r.z:8.4g} {r.period:7.4g} {r.vz if axis == 'z' else r.vx:10.4g} {r.p:9.4g} "
          f"{_fmt(r.analytic_gain, '12.6g')} {_fmt(r.critical_gain, '12.6g')} "
          f"{_fmt(rd, '10.2e')} {2 * r.z / r.period:10.6g}\n")
    if any(r.critical_gain == 0 for r in discrete) or any(r.instability_gain == 0 for r in continuous):
        w("  0 : unstable at every gain > 0 (climbing operating point: the height drifts)\n")
    w(f"\nContinuous loop with delay (Pade order {order})\n")
    w(f"{'z [m]':>8} {'delay [s]':>9} {'K onset':>12} {'K unstable':>12} {'w [rad/s]':>10} "
      f"{'z/(e tau)':>10} {'z pi/(2tau)':>11}\n")
    for r in continuous:
        ref1 = r.z / (math.e * r.delay) if r.delay else None
        ref2 = r.z * math.pi / (2 * r.delay) if r.delay else None
        w(f"{r.z:8.4g} {r.delay:9.4g} {_fmt(r.onset_gain, '12.6g')} "
          f"{_fmt(r.instability_gain, '12.6g')} {_fmt(r.crossing_frequency, '10.4g')} "
          f"{_fmt(ref1, '10.4g')} {_fmt(ref2, '11.4g')}\n")
    w("  (last two columns: exact delay, no drag, hover -- for comparison)\n")
    for path in written:
        w(f"wrote {path}\n")
    return 0
