"""The gain-to-height relation on the edge of oscillation, predicted from the loop.

The stability-based distance estimate reads the height from the gain that keeps
the loop on the edge of oscillation.  For the ZOH loop that gain is the critical
gain ``K*(z)`` (:func:`pyco.analysis.critical_gain_discrete`); over a range of
heights it is nearly proportional to ``z``, and the least-squares line
``z = a K* + b`` is what the paper fits to its simulated and flown ``(K, z)``
pairs.  In vacuum without delay ``K* = 2 z / T`` exactly, so ``a = T / 2`` and
``b = 0``; with a delay of ``d`` samples in hover ``K* = (z / T) 2 sin(pi / (2 (2d + 1)))``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import PycoError
from .critical import critical_gain_discrete
from .lti import positive

__all__ = ["GainHeightLine", "edge_of_oscillation_line"]


@dataclass(frozen=True)
class GainHeightLine:
    """Critical gains of the ZOH loop over heights and the line ``z = a K* + b``.

    Attributes
    ----------
    heights : numpy.ndarray
        Heights ``z`` (m).
    critical_gains : numpy.ndarray
        ``K*(z)`` at each height (the loop's gain unit: m/s^2 of acceleration
        command per 1/s of ``theta``).
    slope : float
        ``a`` in ``z = a K* + b`` (m per unit gain), least squares over ``heights``.
    intercept : float
        ``b`` (m).
    max_residual : float
        Largest ``|z - (a K* + b)|`` over the heights (m): how straight the relation is.
    period : float
        Control period ``T`` (s).
    delay_samples : int
    drag, theta_ref, wind : float
        ``1/2 rho C_D A / m`` (1/m), set point (1/s; the operating point is
        ``v = theta_ref z``) and mean wind (m/s).
    axis : str
    results : tuple of DiscreteStability
        The per-height results (loops, analytic references).
    """

    heights: np.ndarray
    critical_gains: np.ndarray
    slope: float
    intercept: float
    max_residual: float
    period: float
    delay_samples: int
    drag: float
    theta_ref: float
    wind: float
    axis: str
    results: tuple = field(repr=False, default=())

    def height(self, gain):
        """The height the line gives for a gain on the edge of oscillation: ``a K + b`` (m)."""
        return self.slope * np.asarray(gain, float) + self.intercept

    def as_dict(self):
        """A JSON-ready record (lists and floats)."""
        return {
            "heights": self.heights.tolist(),
            "critical_gains": self.critical_gains.tolist(),
            "slope": self.slope,
            "intercept": self.intercept,
            "max_residual": self.max_residual,
            "period": self.period,
            "delay_samples": self.delay_samples,
            "drag": self.drag,
            "theta_ref": self.theta_ref,
            "wind": self.wind,
            "axis": self.axis,
        }


def edge_of_oscillation_line(
    heights,
    period,
    delay_samples=0,
    *,
    drag=0.0,
    theta_ref=0.0,
    wind=0.0,
    axis="z",
    integral_gain=0.0,
    plant=None,
    fmu=None,
    parameters=None,
    method="auto",
) -> GainHeightLine:
    """Predict the slope of the gain-to-height relation on the edge of oscillation.

    At each height the plant is linearized at ``v = theta_ref * z`` (the FMU's,
    thrust-controlled: ``thrust = m (g + u)``; or ``plant(z)``), discretized with
    ZOH at ``period`` with ``delay_samples`` of delay, and its critical gain ``K*``
    found; then ``z = a K* + b`` is fitted by least squares over the heights.

    Parameters
    ----------
    heights : array_like
        At least two distinct positive heights (m), e.g. the paper's hover
        experiment ``5, 10, ..., 50``.
    period : float
        Control period ``T`` (s).
    delay_samples : int
        Delay between measurement and actuation in whole periods (the paper's
        simulations: 0.15 s at T = 0.03 s, i.e. 5).
    drag : float
        ``1/2 rho C_D A / m`` (1/m); in hover without wind it does not enter
        (``p = 2 drag |wind - v| = 0``).
    theta_ref : float
        Set point defining the operating point (1/s): 0 in hover, ``-c^2`` while
        landing.
    wind : float
        Mean wind along the loop's axis (m/s).
    axis : {"z", "x"}
    integral_gain : float
        Fixed integral gain.
    plant : callable, optional
        ``plant(z) -> LinearPlant`` instead of linearizing the FMU at each height.
    fmu, parameters, method
        See :func:`pyco.analysis.critical_gain_discrete`.

    Returns
    -------
    GainHeightLine

    Examples
    --------
    >>> from pyco.analysis import LinearPlant
    >>> def hover(z):
    ...     return LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]], C=[[0, 1 / z]], D=[[0]],
    ...                        state_names=("z", "vz"))
    >>> line = edge_of_oscillation_line([5, 10, 20], 0.03, plant=hover)
    >>> round(line.slope, 12), abs(round(line.intercept, 9))    # T / 2 and 0
    (0.015, 0.0)
    """
    try:
        z = np.asarray(heights, float).ravel()
    except (TypeError, ValueError):
        raise PycoError(f"heights: expected positive numbers, got {heights!r}") from None
    if z.size < 2 or np.unique(z).size < 2:
        raise PycoError(f"heights: expected at least two distinct heights, got {heights!r}")
    for v in z:
        positive("heights", float(v))
    T = positive("period", period)
    rows = []
    for zi in z:
        v = float(theta_ref) * zi
        lin = plant(zi) if plant is not None else None
        rows.append(
            critical_gain_discrete(
                zi,
                T,
                vz=v if axis == "z" else 0.0,
                vx=v if axis == "x" else 0.0,
                drag=drag,
                delay_samples=delay_samples,
                wind=wind,
                axis=axis,
                integral_gain=integral_gain,
                plant=lin,
                fmu=fmu,
                parameters=parameters,
                method=method,
            )
        )
    bad = [f"{r.z:g} m" for r in rows if not r.critical_gain]
    if bad:
        raise PycoError(
            f"no critical gain at {', '.join(bad)} (the loop is unstable at every "
            "gain, or stable up to the largest gain searched)"
        )
    k = np.array([r.critical_gain for r in rows])
    a, b = np.polyfit(k, z, 1)
    resid = z - (a * k + b)
    return GainHeightLine(
        heights=z,
        critical_gains=k,
        slope=float(a),
        intercept=float(b),
        max_residual=float(np.max(np.abs(resid))),
        period=T,
        delay_samples=int(delay_samples),
        drag=float(drag),
        theta_ref=float(theta_ref),
        wind=float(wind),
        axis=axis,
        results=tuple(rows),
    )
