"""Root-locus plots (matplotlib, Agg backend): drawing only.

The data come from :mod:`pyco.analysis.rootlocus`.
"""
from __future__ import annotations

import os

import numpy as np

__all__ = ["plot_root_locus", "write_root_locus_plots"]

_MARKERS = {"unstable": ("x", "red"), "oscillation": ("D", "darkorange")}


def plot_root_locus(loci, title="", ax=None):
    """Draw one or more :class:`pyco.analysis.RootLocus` in one complex plane.

    Discrete loci get the unit circle, continuous loci the imaginary axis.  Each
    marker (critical gain, onset of oscillation) is drawn at its poles and
    labelled with its gain, as in the paper's root-locus figures.

    Parameters
    ----------
    loci : sequence of RootLocus
    title : str
    ax : matplotlib Axes, optional
        Draw into this axes; a new figure is made otherwise.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib
    if ax is None:
        matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure
        fig = Figure(figsize=(7, 6))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    colors = ["tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan"]
    discrete = any(lc.domain == "discrete" for lc in loci)
    if discrete:
        t = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, ls="--")
    else:
        ax.axvline(0.0, color="0.6", lw=0.8, ls="--")
    ax.axhline(0.0, color="0.85", lw=0.6)
    for i, lc in enumerate(loci):
        col = colors[i % len(colors)]
        for j in range(lc.poles.shape[1]):
            ax.plot(lc.poles[:, j].real, lc.poles[:, j].imag, color=col, lw=1.2,
                    label=lc.label if j == 0 else None)
        ax.plot(lc.open_loop_poles.real, lc.open_loop_poles.imag, "x", color=col, ms=8)
        if lc.zeros.size:
            ax.plot(lc.zeros.real, lc.zeros.imag, "o", mfc="none", color=col, ms=8)
        for name, (gain, poles) in lc.markers.items():
            marker, mcol = _MARKERS.get(name, ("s", "black"))
            ax.plot(poles.real, poles.imag, marker, color=mcol, ms=7)
            k = int(np.argmax(poles.imag)) if poles.size else 0
            if poles.size:
                ax.annotate(f"{lc.label}: K={gain:.4g}", (poles[k].real, poles[k].imag),
                            textcoords="offset points", xytext=(6, 6 + 11 * i), fontsize=8,
                            color=col)
    if discrete:
        ax.set_xlabel("Re(w)")
        ax.set_ylabel("Im(w)")
        ax.set_xlim(-1.6, 1.6)
        ax.set_ylim(-1.4, 1.4)
        ax.set_aspect("equal")
    else:
        ax.set_xlabel("Re(s) [1/s]")
        ax.set_ylabel("Im(s) [rad/s]")
        finite = np.concatenate([lc.open_loop_poles for lc in loci] +
                                [lc.zeros for lc in loci if lc.zeros.size])
        r = 1.5 * float(np.max(np.abs(finite))) if finite.size else 10.0
        ax.set_xlim(-r, 0.6 * r)
        ax.set_ylim(-0.8 * r, 0.8 * r)
    ax.set_title(title)
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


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
    from .rootlocus import continuous_root_loci, discrete_root_loci

    os.makedirs(out, exist_ok=True)
    written = []
    for T, loci in discrete_root_loci(discrete).items():
        fig = plot_root_locus(loci, title=f"ZOH loop ({axis}), T = {T:g} s")
        path = os.path.join(out, f"root_locus_discrete_{axis}_T{T:g}.png")
        save_figure(fig, path)
        written.append(path)
    for tau, loci in continuous_root_loci(continuous).items():
        fig = plot_root_locus(loci, title=f"continuous loop ({axis}), delay {tau:g} s "
                              f"(Pade {continuous[0].pade_order})")
        path = os.path.join(out, f"root_locus_continuous_{axis}_tau{tau:g}.png")
        save_figure(fig, path)
        written.append(path)
    return written
