"""Figures of the reproduction, drawn from the experiments' records (``record["_data"]``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plots import figure_rows, save_figure


def _line(ax, xs, fit, style, label):
    if fit and fit.get("a") is not None:
        ax.plot(xs, fit["a"] * xs + fit["b"], style, lw=1.1, label=f"{label}: z = {fit['a']:.3f} K {fit['b']:+.2f}")


def _save(fig, out: Path, name: str) -> list[str]:
    """Lay the figure out, write ``out/<name>.png`` (atomically) and name it."""
    fig.tight_layout()
    save_figure(fig, out / f"{name}.png")
    return [f"{name}.png"]


def _scatter(out: Path, name: str, d: dict, title: str) -> list[str]:
    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    rows = d["rows"]
    x = np.array([float(r.get(d["x"]) or np.nan) for r in rows])
    y = np.array([float(r.get(d["y"]) or np.nan) for r in rows])
    colour = d.get("colour")
    if colour and rows and colour in rows[0]:
        c = np.array([float(r.get(colour) or np.nan) for r in rows])
        sc = ax.scatter(x, y, c=c, cmap="coolwarm", s=26, edgecolors="k", linewidths=0.3)
        fig.colorbar(sc, ax=ax, label=d.get("colour_label") or colour.split(".")[-1])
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
    if ax.get_legend_handles_labels()[0]:  # no fit and colour-coded points: nothing to name
        ax.legend(fontsize=7)
    return _save(fig, out, name)


def _perfect_landing(out, name, d, title):
    fig, axes = figure_rows(1, height=4.0)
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
    return _save(fig, out, name)


def _root_locus(out, name, d, title):
    from ..analysis import write_root_locus_plots

    return [Path(f).name for f in write_root_locus_plots(str(out), "z", d["discrete"], d["continuous"])]


def _fixed_gain(out, name, d, title):
    r = d["result"]
    fig = r.plot().figure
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
    fig, axes = figure_rows(len(laws), height=3.2)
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
    return _save(fig, out, name)


def _estimates(out, name, d, title):
    fig, axes = figure_rows(1, height=4.5)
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
    return _save(fig, out, name)


def _camera_hover(out, name, d, title):
    """Converged (K, z) of the camera and of the ideal loop; not drawn without a converged camera run
    (the report's failed-run list then gives their final states)."""
    if not d.get("camera"):
        return []
    fig, axes = figure_rows(1, height=4.0)
    ax = axes[0]
    top = 1.0
    for key, style, label in (("camera", "o", "camera"), ("ideal", "x", "ideal observer, camera noise")):
        K = np.array([r["converged_gain"] for r in d.get(key, [])], float)
        Z = np.array([r["converged_height"] for r in d.get(key, [])], float)
        if len(K):
            ax.plot(K, Z, style, ms=6, label=label)
            top = max(top, float(K.max()) * 1.1)
    xs = np.linspace(0.0, top, 50)
    _line(ax, xs, d.get("fit"), "k--", "camera")
    _line(ax, xs, d.get("ideal_fit"), "b:", "ideal")
    ax.set_xlabel("gain K at convergence [m/s]")
    ax.set_ylabel("height z [m]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out, name)


def _hypotheses(out, name, d, title):
    """Converged (K, z) and the fit of each hypothesis' sweep, beside the paper's line."""
    fig, axes = figure_rows(1, height=4.5)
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
    return _save(fig, out, name)


def hover_mechanism(path: Path, edges, traces) -> list[str]:
    """The hover's z/K against height (measured, the analysis, the clip's prediction) and the runaways."""
    ok = [e for e in edges if e.get("stop_reason") == "converged"]
    if not ok and not traces:
        return []
    fig, _ = figure_rows(1)
    fig.clf()
    fig.set_size_inches(10, 3.6)
    axes = fig.subplots(1, 2 if traces else 1, squeeze=False)[0]
    ax = axes[0]
    if ok:
        h = [e["height"] for e in ok]
        ax.plot(h, [e["z_over_k"] for e in ok], "ko-", ms=4, label="ours: converged z/K (still air)")
        ax.plot(h, [e["analysis_z_over_k"] for e in ok], "r-.", label="analysis: z/K*")
        ax.plot(h, [e["predicted_z_over_k"] for e in ok], "b--", label="analysis with the clip at 0 N: N z/K*")
    ax.set_xlabel("height z [m]", fontsize=8)
    ax.set_ylabel("z / K [s]", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6)
    ax.set_title("hover on the edge: the propellers' clip at 0 N lowers z/K", fontsize=8)
    if traces:
        ax = axes[1]
        for m in traces:
            d = m["_series"]
            ax.plot(d["t"], d["z"], lw=0.9, label=f"z0 = {m['z0']:g} m ({m['cause']})")
            if m.get("first_clip_time") is not None:
                ax.plot([m["first_clip_time"]], [m["first_clip_height"]], "kv", ms=4)
        ax.set_xlabel("time [s] (triangles: the thrust first clipped at 0 N; lines end at the stop)", fontsize=7)
        ax.set_ylabel("height z [m]", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    return [Path(path).name]


DRAW = {
    "perfect_landing_thrust": _perfect_landing,
    "root_locus": _root_locus,
    "fixed_gain_landing": _fixed_gain,
    "edge_landing": _edge_landing,
    "thrust_vs_stability": _estimates,
    "camera_hover_adaptive": _camera_hover,
    "robot_intercept": _hypotheses,
}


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


def draw(out: Path, name: str, record: dict) -> list[str]:
    """Draw the figure(s) of experiment ``name`` into ``out``; return the file names.

    A figure whose data has no points is not drawn: ``record["no_figure"]`` then says why
    (the report prints it above the table of the failed runs and their final states).
    Extra figures an experiment asks for (``_data["extra"]``: ``{file stem: drawer}``, a
    drawer taking ``(path, data)``) follow the main one.
    """
    d = record.get("_data") or {}
    fn = DRAW.get(name, _scatter if "rows" in d else None)
    files: list[str] = []
    if fn is not None:
        why = empty_reason(d)
        if why is None:
            files = fn(Path(out), name, d, record["title"])
        else:
            record["no_figure"] = why + "; the failed runs' final states are in the table below."
    for stem, drawer in (d.get("extra") or {}).items():
        files += drawer(Path(out) / f"{stem}.png")
    return files
