"""Drawing for the robot experiments: lines that would hide each other are drawn apart and named.

Two fitted or predicted lines ``z = a K + b`` can lie on top of each other over the plotted
gains (the linear analysis and the describing function below the saturation; two hypotheses
that move nothing).  :func:`draw_lines` gives each line its own dash pattern and width, and a
line within :data:`COINCIDE` metres of an earlier one over the plotted range says so in the
legend, with the largest difference.
"""

from __future__ import annotations

import numpy as np

#: two lines closer than this over the plotted gains (m) are said to coincide
COINCIDE = 0.05
#: dash patterns, drawn thinner each time so that a line over another leaves it visible
STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (1, 2)))


def coincide(lines, xs, tol: float = COINCIDE) -> list[tuple[int, float] | None]:
    """For each ``(a, b)`` of ``lines``: ``(j, d)``, the first earlier line within ``tol`` over ``xs`` and the
    largest difference ``d`` (m), or None."""
    xs = np.asarray(xs, float)
    out: list[tuple[int, float] | None] = []
    for k, (a, b) in enumerate(lines):
        hit = None
        for j in range(k):
            a2, b2 = lines[j]
            d = float(np.max(np.abs((a - a2) * xs + (b - b2))))
            if d <= tol:
                hit = (j, d)
                break
        out.append(hit)
    return out


def draw_lines(ax, xs, series) -> None:
    """Draw ``series`` = ``[(label, a, b, colour)]`` over ``xs``, each in its own style; a line within
    :data:`COINCIDE` of an earlier one says so, and one that is exactly an earlier one is not drawn again:
    the earlier one carries both labels."""
    xs = np.asarray(xs, float)
    same = coincide([(a, b) for _, a, b, _ in series], xs)
    texts = [f"{label}: z = {a:.3f} K {b:+.2f}" for label, a, b, _ in series]
    drawn = []
    for k, ((label, a, b, colour), hit) in enumerate(zip(series, same, strict=True)):
        if hit is not None and hit[1] == 0.0:  # the very same line: named with the one it repeats
            texts[hit[0]] += f"; the same line: {label}"
            continue
        if hit is not None:
            texts[k] += f" (on the line of {series[hit[0]][0]}: at most {hit[1]:.3f} m apart)"
        drawn.append((k, a, b, colour))
    for k, a, b, colour in drawn:
        ax.plot(xs, a * xs + b, linestyle=STYLES[k % len(STYLES)], color=colour, lw=2.2 - 0.3 * (k % 5), label=texts[k])


def scored_figure(path, points, lines, title: str, xlabel: str = "gain K [m]") -> list[str]:
    """Every scored instant ``points = (K, z)`` and the lines ``[(label, a, b, colour)]``, into ``path``."""
    from ...plots import figure_rows, save_figure

    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    K, Z = (np.asarray(v, float) for v in points)
    ax.scatter(K, Z, s=3, alpha=0.35, color="tab:blue", label=f"scored instants ({len(K)})")
    top = float(np.max(K)) * 1.1 if len(K) else 1.0
    draw_lines(ax, np.linspace(0.0, top, 50), lines)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    return [path.name]


def margin_figure(path, curves: dict, p_paper: float, simulated, title: str) -> list[str]:
    """The outer loop's phase margin against P for each window (``curves`` of
    :func:`~pyco.reproduce.experiments.robot_published.margin_curves`), the paper's P, and the simulated
    settings ``[(window, P, margin, converged, runs)]`` marked with how many hovers converged."""
    from ...plots import figure_rows, save_figure

    fig, axes = figure_rows(1, height=3.8)
    ax = axes[0]
    for k, (w, c) in enumerate(curves.items()):
        ax.plot(
            c["p"], c["margin"], linestyle=STYLES[k], color=f"C{k}", label=f"window {w} samples ({c['seconds']:.2f} s)"
        )
        ax.plot([c["best_p"]], [c["best"]], "^", color=f"C{k}", ms=6)
    for w, p, m, ok, n in simulated:
        if m is None:
            continue
        k = list(curves).index(w)
        ax.plot([p], [m], "o", color=f"C{k}", ms=7, mfc="none")
        ax.annotate(f"{ok}/{n} converge", (p, m), textcoords="offset points", xytext=(5, 5), fontsize=6)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.axvline(p_paper, color="0.5", ls=":", lw=0.8, label=f"the paper's P = {p_paper:g}")
    ax.set_xlabel("P of the outer loop (triangles: the best P; circles: simulated, how many hovers converged)")
    ax.set_ylabel("phase margin [deg]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    return [path.name]
