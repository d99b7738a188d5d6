"""Root-locus plots (matplotlib's object API, no backend change): drawing only.

The data come from :mod:`pyco.analysis.rootlocus`.  Loci of the same loop at
different heights have the same shape (the paper's figures: only the gain along
the curve differs), so they lie on top of each other; every locus is drawn with
its own line style and width, the first ones wider and translucent under the
later, narrower ones, so that every curve stays visible.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_root_locus"]

_MARKERS = {
    "unstable": ("x", "red", "unstable (critical gain)"),
    "oscillation": ("D", "darkorange", "onset of oscillation"),
}
_COLORS = ["tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan"]
_STYLES = ["-", "--", ":", "-."]

#: axis labels per plane: which plane, which variable, which unit
AXIS_LABELS = {
    "discrete": ("Re(w), z-plane (w: Z-transform variable, w = exp(sT))", "Im(w), z-plane"),
    "continuous": ("Re(s), s-plane [1/s]", "Im(s), s-plane [rad/s]"),
}


def plot_root_locus(loci, title="", ax=None):
    """Draw one or more :class:`pyco.analysis.RootLocus` in one complex plane.

    Discrete loci are drawn in the ``w``-plane (the Z-transform variable, the
    paper's name since ``z`` is the height) with the unit circle, continuous loci
    in the ``s``-plane with the imaginary axis.  Each marker (critical gain, onset
    of oscillation) is drawn at its poles and labelled with its gain, as in the
    paper's root-locus figures.  Locus ``i`` of ``n`` is drawn wider and more
    transparent the earlier it comes, with its own line style, so that loci of
    the same shape (the same loop at two heights) all stay visible.

    Parameters
    ----------
    loci : sequence of RootLocus
        All of the same domain.
    title : str
    ax : matplotlib Axes, optional
        Draw into this axes; a new figure is made otherwise.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.lines import Line2D

    if ax is None:
        from ..plots import new_figure

        fig = new_figure((7.5, 6.5))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    domains = {lc.domain for lc in loci}
    if len(domains) > 1:
        raise ValueError(f"plot_root_locus: loci of one domain expected, got {sorted(domains)}")
    discrete = domains == {"discrete"}
    if discrete:
        t = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, ls="--", zorder=1, label="|w| = 1 (stability boundary)")
    else:
        ax.axvline(0.0, color="0.6", lw=0.8, ls="--", zorder=1, label="Re(s) = 0 (stability boundary)")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    n = len(loci)
    for i, lc in enumerate(loci):
        col = _COLORS[i % len(_COLORS)]
        under = n - 1 - i  # how many loci are drawn on top of this one
        lw = 1.4 + 2.2 * under
        alpha = 1.0 if under == 0 else 0.45
        z = 2 + i
        for j in range(lc.poles.shape[1]):
            ax.plot(
                lc.poles[:, j].real,
                lc.poles[:, j].imag,
                color=col,
                lw=lw,
                alpha=alpha,
                ls=_STYLES[i % len(_STYLES)],
                zorder=z,
                solid_capstyle="butt",
                label=lc.label if j == 0 else None,
            )
        ms = 8 + 4 * under
        ax.plot(
            lc.open_loop_poles.real,
            lc.open_loop_poles.imag,
            "x",
            color=col,
            ms=ms,
            mew=1.5,
            alpha=max(alpha, 0.7),
            zorder=z + 0.5,
        )
        if lc.zeros.size:
            ax.plot(
                lc.zeros.real,
                lc.zeros.imag,
                "o",
                mfc="none",
                color=col,
                ms=ms,
                mew=1.5,
                alpha=max(alpha, 0.7),
                zorder=z + 0.5,
            )
        for name, (gain, poles) in lc.markers.items():
            marker, mcol, _ = _MARKERS.get(name, ("s", "black", name))
            ax.plot(poles.real, poles.imag, marker, color=mcol, ms=7, mew=1.5, zorder=n + 5)
            if poles.size:
                k = int(np.argmax(poles.imag))
                ax.annotate(
                    f"{lc.label}: K={gain:.4g}",
                    (poles[k].real, poles[k].imag),
                    textcoords="offset points",
                    xytext=(6, 6 + 11 * i),
                    fontsize=8,
                    color=col,
                    zorder=n + 6,
                )
    # legend entries for the symbols (once, in black)
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], ls="none", marker="x", color="0.2", ms=8, mew=1.5))
    labels.append("open-loop pole (K = 0)")
    if any(lc.zeros.size for lc in loci):
        handles.append(Line2D([], [], ls="none", marker="o", mfc="none", color="0.2", ms=8))
        labels.append("open-loop zero")
    for name in dict.fromkeys(m for lc in loci for m in lc.markers):
        marker, mcol, text = _MARKERS.get(name, ("s", "black", name))
        handles.append(Line2D([], [], ls="none", marker=marker, color=mcol, ms=7, mew=1.5))
        labels.append(text)
    xlabel, ylabel = AXIS_LABELS["discrete" if discrete else "continuous"]
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if discrete:
        ax.set_xlim(-1.6, 1.6)
        ax.set_ylim(-1.4, 1.4)
        ax.set_aspect("equal")
    else:
        finite = np.concatenate([lc.open_loop_poles for lc in loci] + [lc.zeros for lc in loci if lc.zeros.size])
        r = 1.5 * float(np.max(np.abs(finite))) if finite.size else 10.0
        ax.set_xlim(-r, 0.6 * r)
        ax.set_ylim(-0.8 * r, 0.8 * r)
    ax.set_title(title)
    ax.grid(True, lw=0.3)
    ax.legend(handles, labels, loc="best", fontsize=8)
    return fig
