"""The paper's scoring of its robot fits: every instant near the set point, not one point per run.

The paper's real-drone figures (section "Real-world Experiments") mark ``(K_z, z)`` at
**every instant** of a flight at which the covariance is near its set point, and fit a line
through all of them:

* indoor hover and indoor landing: the instants with ``|e_cov| < 0.005``
  (for the landing: the instants of the landing phase);
* outdoor hover: the instants with ``cov`` within ``[0.005, 0.015]``.

The median and mean absolute errors it quotes are those of its own fit over the same
instants (``|z - (a K + b)|``).  A hover that hunts around its set point contributes the
instants at which it passes through it; a hover that settles contributes many.  pyco's
own rule (one converged ``(K, z)`` per run, after a hold criterion) is a different
estimator; :func:`scored_fit` is the paper's.

The instants are the loop's sample instants ``k T`` (a run's time series also holds the
instants at which a delayed value arrives between two samples; those repeat the last
sample's gain and covariance and are not counted twice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fitting import linear_fit
from .compare import enough

__all__ = ["Rule", "sample_mask", "scored_fit", "scored_instants"]

#: how close to a multiple of the period a recorded time must be to be a sample instant (in periods)
_TICK = 1e-6


@dataclass(frozen=True)
class Rule:
    """Which instants the paper scores.

    ``epsilon``: ``|e_cov| < epsilon``; ``cov_band``: ``lo <= cov <= hi``; ``phase``: only
    the instants of this supervisor phase (1: the landing).  At least one of ``epsilon``
    and ``cov_band`` is given.
    """

    epsilon: float | None = None
    cov_band: tuple[float, float] | None = None
    phase: float | None = None

    def __post_init__(self):
        if self.epsilon is None and self.cov_band is None:
            raise ValueError("a scoring rule needs epsilon or cov_band")
        if self.epsilon is not None and not self.epsilon > 0:
            raise ValueError(f"epsilon must be > 0, got {self.epsilon!r}")
        if self.cov_band is not None and not self.cov_band[0] <= self.cov_band[1]:
            raise ValueError(f"cov_band must be (lo, hi) with lo <= hi, got {self.cov_band!r}")

    def describe(self) -> str:
        """The rule in words, for a report."""
        parts = []
        if self.epsilon is not None:
            parts.append(f"|e_cov| < {self.epsilon:g}")
        if self.cov_band is not None:
            parts.append(f"cov within [{self.cov_band[0]:g}, {self.cov_band[1]:g}]")
        where = " of the landing phase" if self.phase == 1 else ""
        return "every sample instant" + where + " with " + " and ".join(parts)


def sample_mask(time, period: float) -> np.ndarray:
    """The rows of a time series recorded at the sample instants ``k period`` (the first row of each)."""
    t = np.asarray(time, float)
    k = t / period
    on = np.abs(k - np.round(k)) < _TICK
    ticks = np.round(k[on]).astype(np.int64)
    first = np.concatenate(([True], np.diff(ticks) > 0)) if len(ticks) else np.zeros(0, bool)
    out = np.zeros(len(t), bool)
    out[np.flatnonzero(on)[first]] = True
    return out


def scored_instants(ts: dict, rule: Rule, period: float, *, gain: str = "gain") -> tuple[np.ndarray, np.ndarray]:
    """``(K, z)`` at the instants of one run that ``rule`` scores.

    ``ts``: a run's time series (``time``, ``z``, ``cov``, ``cov_error``, the ``gain``
    column, and ``phase`` if ``rule.phase`` is set); ``gain``: the gain marked, ``gain``
    (``K_z``, the gain the loop uses, as the paper's markers) or ``gain_state`` (``K_z'``).
    """
    keep = sample_mask(ts["time"], period)
    if rule.epsilon is not None:
        keep &= np.abs(np.asarray(ts["cov_error"], float)) < rule.epsilon
    if rule.cov_band is not None:
        cov = np.asarray(ts["cov"], float)
        keep &= (cov >= rule.cov_band[0]) & (cov <= rule.cov_band[1])
    if rule.phase is not None:
        keep &= np.asarray(ts["phase"], float) == rule.phase
    return np.asarray(ts[gain], float)[keep], np.asarray(ts["z"], float)[keep]


def scored_fit(runs, rule: Rule, period: float, *, gain: str = "gain") -> dict:
    """The paper's fit ``z = a K + b`` over the scored instants of all ``runs`` (time series dicts).

    Returns the fit of :func:`pyco.sweep.linear_fit` (``a``, ``b``, ``n`` the number of
    instants, ``mae`` and ``median_ae`` of the fit over those instants), ``runs`` (how many
    runs), ``scoring_runs`` (how many contribute at least one instant), ``per_run`` (the
    instants each run contributes) and ``_points`` (the ``K`` and ``z`` lists).
    """
    ks, zs, per_run = [], [], []
    for ts in runs:
        k, z = scored_instants(ts, rule, period, gain=gain)
        ks.append(k)
        zs.append(z)
        per_run.append(len(k))
    K = np.concatenate(ks) if ks else np.zeros(0)
    Z = np.concatenate(zs) if zs else np.zeros(0)
    fit = enough(linear_fit(K, Z))
    fit["n"] = len(K)
    fit["runs"] = len(per_run)
    fit["scoring_runs"] = sum(1 for n in per_run if n)
    fit["per_run"] = per_run
    fit["_points"] = (K.tolist(), Z.tolist())
    return fit
