"""Figures of the reproduction, drawn from the experiments' records (``record["_data"]``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plots import _figure, save_figure


def _line(ax, xs, fit, style, label):
    if fit and fit.get("a") is not None:
        ax.plot(xs, fit["a"] * xs + fit["b"], style, lw=1.1, label=f"{label}: z = {fit['a']:.3f} K {fit['b']:+.2f}")


def _scatter(out: Path, name: str, d: dict, title: str) -> list[str]:
    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    rows = d["rows"]
    x = np.array([float(r.get(d["x"]) or np.nan) for r in rows])
    y = np.array([float(r.get(d["y"]) or np.nan) for r in rows])
    colour = d.get("colour")
    if colour and rows and colour in rows[0]:
        c = np.array([float(r.get(colour) or np.nan) for r in rows])
        sc = ax.scatter(x, y, c=c, cmap="coolwarm", s=26, edgecolors="k", linewidths=0.3)
        fig.colorbar(sc, ax=ax, label=colour.split(".")[-1])
    else:
        ax.scatter(x, y, s=10, color="tab:blue", label="ours")
    top = np.nanmax(x) * 1.1 if np.any(np.isfinite(x)) else 1.0
    xs = np.linspace(0.0, top, 50)
    _line(ax, xs, d.get("fit"), "k--", "ours")
    if d.get("paper_fit"):
        _line(ax, xs, {"a": d["paper_fit"][0], "b": d["paper_fit"][1]}, "g:", "paper")
    _line(ax, xs, d.get("predicted"), "r-.", "analysis of this loop")
    _line(ax, xs, d.get("saturated"), "m-", "with the saturation (describing function)")
    ax.set_xlabel(d["xlabel"])
    ax.set_ylabel(d["ylabel"])
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _perfect_landing(out, name, d, title):
    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    for (label, th), st in zip(d["curves"].items(), ("r-", "k:", "b--", "g-."), strict=False):
        ax.plot(d["zs"], th, st, label=label)
    ax.axhline(d["target"], color="0.4", lw=0.8, label="thrust with a -1 m/s wind at 0 m")
    if d["reading"] is not None:
        ax.axvline(d["reading"], color="0.4", lw=0.8, ls="--", label=f"still-air height {d['reading']:.2f} m")
    ax.set_xlabel("height z [m]")
    ax.set_ylabel("thrust u_z' [N]")
    ax.set_title(f"{title}, c^2 = {d['c2']:g} 1/s", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _root_locus(out, name, d, title):
    from ..analysis import write_root_locus_plots

    return [Path(f).name for f in write_root_locus_plots(str(out), "z", d["discrete"], d["continuous"])]


def _fixed_gain(out, name, d, title):
    r = d["result"]
    fig = r.plot(None)
    t, z = d["onset"]
    if t is not None:
        for ax in fig.axes:
            ax.axvline(t, color="tab:purple", lw=0.8, ls="--")
        fig.axes[0].annotate(
            f"onset (first climb), z = {z:.2f} m",
            (t, 0.95),
            xycoords=("data", "axes fraction"),
            fontsize=6,
            color="tab:purple",
            rotation=90,
            va="top",
            ha="right",
        )
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _edge_landing(out, name, d, title):
    laws = d["laws"]
    plt, fig, axes = _figure(len(laws), height=3.2)
    for ax, (law, L) in zip(axes, laws.items(), strict=True):
        K, Z = np.asarray(L["K"]), np.asarray(L["Z"])
        if len(K):
            step = max(1, len(K) // 4000)
            sc = ax.scatter(K[::step], Z[::step], c=np.asarray(L["Z0"])[::step], cmap="viridis", s=3)
            fig.colorbar(sc, ax=ax, label="z0 [m]")
        xs = np.linspace(0.0, (K.max() if len(K) else 1.0) * 1.05, 50)
        _line(ax, xs, L["whole"], "k--", "ours")
        _line(ax, xs, {"a": d["paper_fit"][0], "b": d["paper_fit"][1]}, "g:", "paper")
        _line(ax, xs, d["predicted"], "r-.", "analysis")
        ax.set_ylabel("height z [m]", fontsize=8)
        ax.set_title(f"{law}: {L['landed']} of {L['runs']} landed", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    axes[-1].set_xlabel("gain K [m/s] (landing phase, |e_cov| < epsilon)")
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _estimates(out, name, d, title):
    plt, fig, axes = _figure(1, height=4.5)
    ax = axes[0]
    for w, (z, zg, zh) in d["samples"].items():
        ax.plot(z, zg, "o", ms=2.5, label=f"gain-based, wind {w:+g}")
        ax.plot(z, zh, "x", ms=3, label=f"thrust-based, wind {w:+g}")
    lo, hi = d["window"]
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8, label="true height")
    ax.set_xlabel("true height z [m]")
    ax.set_ylabel("estimated height [m] (calibrated on another run)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _hypotheses(out, name, d, title):
    """Converged (K, z) and the fit of each hypothesis' sweep, beside the paper's line."""
    plt, fig, axes = _figure(1, height=4.5)
    ax = axes[0]
    top = max([max(f["_points"][0], default=0.0) for _, f in d["series"]] + [1.0]) * 1.1
    xs = np.linspace(0.0, top, 50)
    for k, (label, fit) in enumerate(d["series"]):
        colour = f"C{k % 10}"
        K, Z = fit["_points"]
        ax.plot(K, Z, "o", ms=3, color=colour)
        if fit.get("a") is not None:
            ax.plot(
                xs,
                fit["a"] * xs + fit["b"],
                "-",
                color=colour,
                lw=0.9,
                label=f"{label}: z = {fit['a']:.3f} K {fit['b']:+.2f}",
            )
    _line(ax, xs, {"a": d["paper_fit"][0], "b": d["paper_fit"][1]}, "k:", "paper")
    ax.set_xlabel("gain K at convergence [m]")
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


DRAW = {
    "perfect_landing_thrust": _perfect_landing,
    "root_locus": _root_locus,
    "fixed_gain_landing": _fixed_gain,
    "edge_landing": _edge_landing,
    "thrust_vs_stability": _estimates,
    "robot_intercept": _hypotheses,
}


def draw(out: Path, name: str, record: dict) -> list[str]:
    """Draw the figure(s) of experiment ``name`` into ``out``; return the file names."""
    d = record.get("_data") or {}
    fn = DRAW.get(name, _scatter if "rows" in d else None)
    if fn is None:
        return []
    return fn(Path(out), name, d, record["title"])
