"""Shared drawing of the reproduction: a fitted line, the scatter of a sweep, saving, and :func:`draw`.

An experiment's own figure lives in its module (``figure(out, name, data, title) -> [file names]``,
drawing from ``record["_data"]``); the sweeps whose figure is the scatter of two columns use
:func:`scatter`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..plots import figure_rows, save_figure


def number(x: float) -> str:
    """``x`` as a person writes it in a title: its shortest decimal of at most 4 significant digits if
    that is exact (0.15, 50, 1.32), else a unit fraction if it is one (1/30), else 2 significant
    digits (0.033)."""
    x = float(x)
    for digits in range(1, 5):
        text = f"{x:.{digits}g}"
        if math.isclose(float(text), x, rel_tol=1e-9, abs_tol=1e-15):
            return np.format_float_positional(float(text), trim="-")
    if x > 0 and math.isclose(1 / x, round(1 / x), rel_tol=1e-9) and round(1 / x) <= 1000:
        return f"1/{round(1 / x)}"
    return f"{x:.2g}"


def _value(v) -> float:
    """A table's value as a float (None and text: nan); 0 is a value."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _merge_identical_lines(fig) -> None:
    """Draw a line that another of the same axes repeats exactly once, with both labels: none hides another."""
    for ax in fig.axes:
        kept: list = []
        merged = False
        for line in list(ax.get_lines()):
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            twin = next((k for k, kx, ky in kept if _same(kx, x) and _same(ky, y)), None)
            if twin is None or len(x) < 2:
                kept.append((line, x, y))
                continue
            if not line.get_label().startswith("_"):
                twin.set_label(f"{twin.get_label()}; the same line: {line.get_label()}")
            line.remove()
            merged = True
        legend = ax.get_legend()
        if merged and legend is not None:
            texts = legend.get_texts()
            ax.legend(fontsize=texts[0].get_fontsize() if texts else 7)


def _same(a, b) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b))


def save_as(fig, path) -> None:
    """Write a figure of the reproduction (atomically), a line repeated exactly drawn once with both labels."""
    _merge_identical_lines(fig)
    save_figure(fig, path)


def fit_line_plot(ax, xs, fit, style, label):
    """Draw ``z = a K + b`` over ``xs`` if ``fit`` has a slope."""
    if fit and fit.get("a") is not None:
        ax.plot(xs, fit["a"] * xs + fit["b"], style, lw=1.1, label=f"{label}: z = {fit['a']:.3f} K {fit['b']:+.2f}")


def save(fig, out: Path, name: str) -> list[str]:
    """Lay the figure out, write ``out/<name>.png`` (atomically) and name it."""
    fig.tight_layout()
    save_as(fig, out / f"{name}.png")
    return [f"{name}.png"]


def scatter(out: Path, name: str, d: dict, title: str) -> list[str]:
    """``d["y"]`` against ``d["x"]`` of ``d["rows"]`` (coloured by ``d["colour"]``), with the fitted lines."""
    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    rows = d["rows"]
    x = np.array([_value(r.get(d["x"])) for r in rows])
    y = np.array([_value(r.get(d["y"])) for r in rows])
    colour = d.get("colour")
    if colour and rows and colour in rows[0]:
        c = np.array([_value(r.get(colour)) for r in rows])
        sc = ax.scatter(x, y, c=c, cmap="coolwarm", s=26, edgecolors="k", linewidths=0.3)
        fig.colorbar(sc, ax=ax, label=d.get("colour_label") or colour.split(".")[-1])
    else:
        ax.scatter(x, y, s=10, color="tab:blue", label="ours")
    top = np.nanmax(x) * 1.1 if np.any(np.isfinite(x)) else 1.0
    xs = np.linspace(0.0, top, 50)
    fit_line_plot(ax, xs, d.get("fit"), "k--", "ours")
    if d.get("paper_fit"):
        fit_line_plot(ax, xs, {"a": d["paper_fit"][0], "b": d["paper_fit"][1]}, "g:", "paper")
    fit_line_plot(ax, xs, d.get("predicted"), "r-.", "analysis of this loop")
    fit_line_plot(ax, xs, d.get("saturated"), "m-", "with the saturation (describing function)")
    ax.set_xlabel(d["xlabel"])
    ax.set_ylabel(d["ylabel"])
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # no fit and colour-coded points: nothing to name
        ax.legend(fontsize=7)
    return save(fig, out, name)


def _finite(values) -> int:
    """How many of ``values`` are finite numbers (None and text count as not)."""
    n = 0
    for v in np.ravel(np.asarray(values, dtype=object)):
        try:
            n += bool(np.isfinite(float(v)))
        except (TypeError, ValueError):
            pass
    return n


def empty_reason(d: dict) -> str | None:
    """Why the figure of a record's data would have no points (None: it has some)."""
    if "rows" in d and not any(_finite([r.get(d["x"]), r.get(d["y"])]) == 2 for r in d["rows"]):
        return f"no run gave a point ({d['y'].replace('_', ' ')} against {d['x'].replace('_', ' ')})"
    if "laws" in d and all(_finite(L["K"]) == 0 for L in d["laws"].values()):
        return "no law gave a landing marker (|e_cov| < epsilon in the landing phase)"
    if "samples" in d and all(_finite(v[0]) == 0 for v in d["samples"].values()):
        return "no run gave a sample in the height window"
    cam = d.get("camera")
    if cam is not None and not any(_finite([r.get("converged_gain"), r.get("converged_height")]) == 2 for r in cam):
        return "no camera hover converged (converged gain against converged height)"
    return None


def draw(out: Path, name: str, record: dict, figure=None) -> list[str]:
    """Draw experiment ``name``'s figure (``figure``, its module's; by default a sweep's :func:`scatter`)
    into ``out``; return the file names.

    A figure whose data has no points is not drawn: ``record["no_figure"]`` then says why
    (the report prints it above the table of the failed runs and their final states).
    Extra figures an experiment asks for (``_data["extra"]``: ``{file stem: drawer}``, a
    drawer taking the path) follow the main one.
    """
    d = record.get("_data") or {}
    figure = figure if figure is not None else scatter if "rows" in d else None
    files: list[str] = []
    if figure is not None:
        why = empty_reason(d)
        if why is None:
            files = figure(Path(out), name, d, record["title"])
        else:
            record["no_figure"] = why + "; the failed runs' final states are in the table below."
    for stem, drawer in (d.get("extra") or {}).items():
        files += drawer(Path(out) / f"{stem}.png")
    return files
