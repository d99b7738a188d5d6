"""Linear-time-invariant helpers: ZOH discretization, Pade delay, state-space forms.

Thin wrappers over :mod:`scipy.signal` where it does the job
(:func:`scipy.signal.cont2discrete`, :func:`scipy.signal.tf2ss`, imported when
first used: :mod:`scipy.signal` is slow to import), plus the two
pieces it lacks: the Pade approximant of a pure delay as polynomials, and the
controllable (Krylov) subspace used to split off the modes a feedback gain cannot
move (:meth:`pyco.analysis.FeedbackLoop.from_matrices`).
"""

from __future__ import annotations

import math
from math import factorial

import numpy as np
from scipy.linalg import matrix_balance

from ..errors import PycoError

__all__ = ["discretize_zoh", "krylov_basis", "orthogonal_complement", "pade", "pade_state_space"]


def positive(name, value) -> float:
    """``float(value)`` if it is a finite number > 0, else a :class:`PycoError` naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise PycoError(f"{name}: expected a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise PycoError(f"{name}: expected a positive number, got {value!r}")
    return v


def discretize_zoh(A, B, period):
    """Zero-order-hold discretization ``(Phi, Gamma)`` of ``dx = A x + B u``.

    ``Phi = e^{A T}``, ``Gamma = int_0^T e^{A t} dt B``, computed by
    :func:`scipy.signal.cont2discrete` (``method="zoh"``: the matrix exponential of
    the augmented matrix ``[[A, B], [0, 0]] T``).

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
    from scipy.signal import cont2discrete  # lazy: scipy.signal takes ~0.5 s to import

    A = np.atleast_2d(np.asarray(A, float))
    B = np.asarray(B, float).reshape(A.shape[0], -1)
    T = positive("period", period)
    n, m = B.shape
    Phi, Gamma, _, _, _ = cont2discrete((A, B, np.zeros((1, n)), np.zeros((1, m))), T, method="zoh")
    return Phi, Gamma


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

    Examples
    --------
    >>> num, den = pade(0.1, 1)          # (20 - s) / (s + 20)
    >>> num.tolist(), den.tolist()
    ([-1.0, 20.0], [1.0, 20.0])
    """
    n = int(order)
    if n < 1 or n != order:
        raise PycoError(f"pade order: expected a positive integer, got {order!r}")
    if delay == 0:
        return np.array([1.0]), np.array([1.0])
    c = [
        factorial(2 * n - k) * factorial(n) / (factorial(2 * n) * factorial(k) * factorial(n - k)) for k in range(n + 1)
    ]
    den = np.array([c[k] * delay**k for k in range(n, -1, -1)])
    num = np.array([(-1) ** k * c[k] * delay**k for k in range(n, -1, -1)])
    return num / den[0], den / den[0]


def pade_state_space(delay, order=2):
    """Balanced state space ``(A, B, C, D)`` of the Pade approximant of ``exp(-s delay)``.

    :func:`scipy.signal.tf2ss` gives the controllable canonical form of
    :func:`pade`; its coefficients span many decades (``delay^-k``), so it is
    rescaled by the diagonal similarity of :func:`scipy.linalg.matrix_balance`.

    Parameters
    ----------
    delay : float
        Delay in s, > 0.
    order : int

    Returns
    -------
    A : numpy.ndarray, shape (order, order)
    B : numpy.ndarray, shape (order, 1)
    C : numpy.ndarray, shape (1, order)
    D : float
    """
    from scipy.signal import tf2ss

    A, B, C, D = tf2ss(*pade(delay, order))
    _, (scale, _) = matrix_balance(A, permute=False, separate=True)
    A = A * (1.0 / scale)[:, None] * scale[None, :]  # S^-1 A S: well scaled
    return A, B / scale[:, None], C * scale[None, :], float(D[0, 0])


def krylov_basis(M, v, tol):
    """Orthonormal basis of the Krylov subspace ``span{v, M v, M^2 v, ...}``.

    With ``v = b`` this is the controllable subspace of ``(M, b)``; with
    ``(M.T, c)`` the observable one.  Gram-Schmidt with re-orthogonalization; a
    new direction is dropped when its norm is below ``tol * max(1, ||M||)``.

    Returns
    -------
    numpy.ndarray, shape (n, k)
    """
    M = np.asarray(M, float)
    n = M.shape[0]
    scale = max(1.0, np.linalg.norm(M, 2)) if n else 1.0
    nv = np.linalg.norm(v)
    if nv == 0:
        return np.zeros((n, 0))
    Q = [v / nv]
    while len(Q) < n:
        w = M @ Q[-1]
        for _ in range(2):  # re-orthogonalize for accuracy
            for q in Q:
                w = w - (q @ w) * q
        if np.linalg.norm(w) <= tol * scale:
            break
        Q.append(w / np.linalg.norm(w))
    return np.array(Q).T


def orthogonal_complement(Q):
    """Orthonormal basis of the complement of the orthonormal columns ``Q`` (n, k)."""
    n, k = Q.shape
    if k == n:
        return np.zeros((n, 0))
    u, _, _ = np.linalg.svd(Q, full_matrices=True)
    return u[:, k:]
