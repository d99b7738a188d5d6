"""Root loci: the closed-loop poles of a :class:`~pyco.analysis.FeedbackLoop` over a
gain sweep, as data (:func:`root_locus_map`) with a :meth:`RootLocus.plot`.

Discrete loops are in the ``w``-plane (the paper's name for the Z-transform
variable, since ``z`` is the height; stable inside the unit circle), continuous
loops in the ``s``-plane (stable left of the imaginary axis).  The gain grids of
the paper's two root-locus figures are :func:`discrete_root_loci` and
:func:`continuous_root_loci`; :func:`write_root_locus_plots` draws them (with
:mod:`pyco.analysis.plots`, which imports nothing from here) into PNGs.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .loops import FeedbackLoop

__all__ = ["RootLocus", "continuous_root_loci", "discrete_root_loci", "root_locus_map", "write_root_locus_plots"]


@dataclass(frozen=True)
class RootLocus:
    """Closed-loop poles over a gain sweep.

    Attributes
    ----------
    gains : numpy.ndarray, shape (k,)
    poles : numpy.ndarray, shape (k, r)
        Poles per gain, columns matched to continuous branches.
    open_loop_poles, zeros : numpy.ndarray
    fixed_poles : numpy.ndarray
        Poles no gain moves (not part of :attr:`poles`).
    domain : {"discrete", "continuous"}
        ``w``-plane (Z-transform) or ``s``-plane (Laplace).
    label : str
    markers : dict
        ``name -> (gain, poles)`` for annotated gains (``"unstable"``,
        ``"oscillation"``).
    """

    gains: np.ndarray
    poles: np.ndarray
    open_loop_poles: np.ndarray
    zeros: np.ndarray
    fixed_poles: np.ndarray
    domain: str
    label: str
    markers: dict

    @property
    def plane(self) -> str:
        """``"w"`` (z-plane of the Z-transform) for discrete loci, ``"s"`` otherwise."""
        return "w" if self.domain == "discrete" else "s"

    def plot(self, title="", ax=None):
        """Draw this locus (:func:`pyco.analysis.plots.plot_root_locus`); returns the figure."""
        from .plots import plot_root_locus

        return plot_root_locus([self], title=title, ax=ax)


def root_locus_map(loop: FeedbackLoop, gains, label="", markers=None) -> RootLocus:
    """Closed-loop poles of ``loop`` for each gain in ``gains``.

    Parameters
    ----------
    loop : FeedbackLoop
    gains : array_like
        Increasing, non-negative gains.
    label : str
    markers : dict, optional
        ``name -> gain``; the poles at these gains are stored for annotation
        (a gain of None or 0 is left out).

    Returns
    -------
    RootLocus

    Examples
    --------
    >>> from pyco.analysis import LinearPlant, discrete_loop
    >>> plant = LinearPlant(A=[[0, 1], [0, 0]], B=[[0], [1]], C=[[0.001, 0.1]], D=[[0]],
    ...                     state_names=("z", "vz"))
    >>> rl = root_locus_map(discrete_loop(plant, 0.03), [0.0, 10.0, 100.0], label="z = 10 m")
    >>> rl.poles.shape
    (3, 2)
    """
    from scipy.optimize import linear_sum_assignment

    gains = np.asarray(gains, float)
    rows: list[np.ndarray] = []
    for k in gains:
        p = loop.poles(k)
        if rows:  # keep branches continuous: match to the previous poles
            cost = np.abs(rows[-1][:, None] - p[None, :])
            _, j = linear_sum_assignment(cost)
            p = p[j]
        rows.append(p)
    poles = np.array(rows) if rows else np.zeros((0, loop.order), complex)
    marks = {name: (float(k), _marked_poles(loop, name, k)) for name, k in (markers or {}).items() if k}
    return RootLocus(
        gains=gains,
        poles=poles,
        open_loop_poles=loop.poles(0.0),
        zeros=loop.zeros(),
        fixed_poles=loop.fixed_poles,
        domain=loop.domain,
        label=label,
        markers=marks,
    )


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


def discrete_root_loci(results):
    """Root loci of ZOH critical-gain results, grouped by period.

    Parameters
    ----------
    results : sequence of DiscreteStability

    Returns
    -------
    dict
        ``period -> [RootLocus, ...]`` (sorted by period, in the order given):
        gains from 0 to twice the critical gain, the critical gain marked.
    """
    out = {}
    for T in sorted({r.period for r in results}):
        loci = []
        for r in (r for r in results if r.period == T):
            kc = r.critical_gain or r.flip_gain or r.loop.scale() / T
            gains = np.concatenate([[0.0], np.geomspace(1e-4 * kc, 2.0 * kc, 400)])
            loci.append(root_locus_map(r.loop, gains, label=f"z = {r.z:g} m", markers={"unstable": r.critical_gain}))
        out[T] = loci
    return out


def continuous_root_loci(results):
    """Root loci of continuous-loop results, grouped by delay.

    Parameters
    ----------
    results : sequence of ContinuousStability

    Returns
    -------
    dict
        ``delay -> [RootLocus, ...]``: gains from 0 to three times the instability
        gain (ten times the onset gain without one), onset and instability marked.
    """
    out = {}
    for tau in sorted({r.delay for r in results}):
        loci = []
        for r in (r for r in results if r.delay == tau):
            top = r.instability_gain or (r.onset_gain or 1.0) * 10 or 1e3
            gains = np.concatenate([[0.0], np.geomspace(1e-4 * top, 3.0 * top, 600)])
            loci.append(
                root_locus_map(
                    r.loop,
                    gains,
                    label=f"z = {r.z:g} m",
                    markers={"oscillation": r.onset_gain, "unstable": r.instability_gain},
                )
            )
        out[tau] = loci
    return out


def write_root_locus_plots(out, axis, discrete, continuous):
    """Root-locus PNGs of ``pyco stability`` results, one per period and one per delay.

    Parameters
    ----------
    out : str or Path
        Folder (created if missing).
    axis : {"z", "x"}
        The loop, for titles and file names.
    discrete : sequence of DiscreteStability
        ``root_locus_discrete_<axis>_T<period>.png`` per period.
    continuous : sequence of ContinuousStability
        ``root_locus_continuous_<axis>_tau<delay>.png`` per delay.

    Returns
    -------
    list of str
        The paths written.
    """
    from ..plots import save_figure
    from .plots import plot_root_locus

    os.makedirs(out, exist_ok=True)
    written = []
    for T, loci in discrete_root_loci(discrete).items():
        fig = plot_root_locus(loci, title=f"ZOH loop ({axis}), T = {T:g} s: poles in the z-plane")
        path = os.path.join(out, f"root_locus_discrete_{axis}_T{T:g}.png")
        save_figure(fig, path)
        written.append(path)
    for tau, loci in continuous_root_loci(continuous).items():
        fig = plot_root_locus(
            loci,
            title=f"continuous loop ({axis}), delay {tau:g} s (Pade {continuous[0].pade_order}): poles in the s-plane",
        )
        path = os.path.join(out, f"root_locus_continuous_{axis}_tau{tau:g}.png")
        save_figure(fig, path)
        written.append(path)
    return written
