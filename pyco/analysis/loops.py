"""Feedback loops of the optical-flow controller around a linearized plant.

The loop of the paper is ``u = K (theta_ref - theta)`` around a plant linearized
from its FMU (:func:`pyco.analysis.plant_at`).  In deviations from the operating
point this is the rank-one feedback ``u = -K c x``, so the closed-loop matrix is
``M(K) = M0 - K b c`` both for the ZOH-discretized loop (:func:`discrete_loop`:
period ``T``, optional delay of ``d`` samples as a shift register, optional
integral action) and for the continuous loop (:func:`continuous_loop`: optional
delay through a Pade approximant).

Modes that the gain cannot move (uncontrollable from ``u`` or unobservable in
``theta``, e.g. the height in hover, whose deviation does not change ``theta``
when ``vz = 0``) are split off first (:attr:`FeedbackLoop.fixed_poles`); the
stability margins are those of the remaining, minimal loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import PycoError
from .linearize import LinearPlant
from .lti import discretize_zoh, krylov_basis, orthogonal_complement, pade_state_space, positive

__all__ = ["FeedbackLoop", "continuous_loop", "discrete_loop"]

_RANK_TOL = 1e-10  # relative tolerance of the controllable/observable subspaces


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
        fixed: list[np.ndarray] = []
        Qc = krylov_basis(M0, b, _RANK_TOL)
        Qn = orthogonal_complement(Qc)
        if Qn.shape[1]:
            fixed.append(np.linalg.eigvals(Qn.T @ M0 @ Qn))
        Mc, bc, cc = Qc.T @ M0 @ Qc, Qc.T @ b, c @ Qc
        Qo = krylov_basis(Mc.T, cc, _RANK_TOL)
        Qu = orthogonal_complement(Qo)
        if Qu.shape[1]:
            fixed.append(np.linalg.eigvals(Qu.T @ Mc @ Qu))
        M, bm, cm = Qo.T @ Mc @ Qo, Qo.T @ bc, cc @ Qo
        fixed_poles = np.concatenate(fixed) if fixed else np.zeros(0)
        return cls(
            M=M,
            b=bm,
            c=cm,
            domain=domain,
            period=period,
            fixed_poles=np.sort_complex(fixed_poles),
            description=description,
        )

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
    T = positive("period", period)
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
    b = np.zeros(N)  # where the command u[k] enters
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
    desc = f"ZOH T={T:g} s" + (f", delay {d} samples" if d else "") + (f", I={integral_gain:g}" if has_i else "")
    return FeedbackLoop.from_matrices(M0, b, c, "discrete", period=T, description=desc)


def continuous_loop(plant: LinearPlant, delay=0.0, pade_order=2, integral_gain=0.0) -> FeedbackLoop:
    """Continuous loop ``u = K (theta_ref - theta(t - delay))`` (+ integral action).

    The delay is approximated by a Pade approximant of ``pade_order``
    (:func:`pyco.analysis.pade_state_space`) in series with the measurement.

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
        Ap, Bp, Cp, Dp = pade_state_space(tau, pade_order)
    else:
        Ap, Bp, Cp, Dp = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), 1.0
    q = Ap.shape[0]
    has_i = integral_gain != 0.0
    N = n + q + int(has_i)
    M0 = np.zeros((N, N))
    M0[:n, :n] = A
    M0[n : n + q, :n] = Bp @ C.reshape(1, n)
    M0[n : n + q, n : n + q] = Ap
    b = np.zeros(N)
    b[:n] = B
    c = np.zeros(N)  # delayed measurement y_d = Cp xp + Dp C x
    c[:n] = Dp * C
    c[n : n + q] = Cp.ravel()
    if has_i:
        k = N - 1
        M0[k, :] -= c
        M0[:, k] += float(integral_gain) * b
    desc = (
        "continuous"
        + (f", delay {tau:g} s (Pade {int(pade_order)})" if tau else "")
        + (f", I={integral_gain:g}" if has_i else "")
    )
    return FeedbackLoop.from_matrices(M0, b, c, "continuous", description=desc)
