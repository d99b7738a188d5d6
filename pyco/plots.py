"""Plots of co-simulation results (matplotlib, Agg backend; files written atomically).

:func:`plot_result` draws the main signals that a result has, one panel per
quantity, each axis with its quantity and unit; set points, thresholds and
phase changes are labelled lines.  The height read from the gain is drawn only
with the calibration it was made for: the legend names the calibration file and
its fit (the result's ``calibration`` setting, see :mod:`pyco.calibration`); a
calibration made for another loop is not drawn (the run's summary warns), and
``a, b`` typed in by hand are labelled "uncalibrated".
"""

from __future__ import annotations

import io

import numpy as np

from .atomic import write_atomic
from .events import CONVERGED, DETECTION, KINDS, PHASE

#: at most this many characters of a scenario name in a title
TITLE_CHARS = 80


def _figure(nrows, height=2.0):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, figsize=(8, height * nrows), sharex=True, squeeze=False)
    return plt, fig, axes[:, 0]


def save_figure(fig, path) -> None:
    """Save a figure as PNG atomically and close it."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_atomic(path, buf.getvalue())


def _label(result, name, quantity):
    unit = result.unit(name)
    return f"{quantity} [{unit}]" if unit and unit != "1" else quantity


def _gain_height_legend(p) -> str | None:
    """The legend of the gain-based height, or None when it must not be drawn.

    With a calibration file: its name and fit, if it applies to the run's loop (else None).  With
    ``a, b`` given by hand: the numbers, marked uncalibrated.  Otherwise (an unknown origin): None.
    """
    cal = p.get("calibration")
    if isinstance(cal, dict):
        if not cal.get("applies"):
            return None
        return f"from the gain, calibration {cal.get('label') or cal.get('name')}"
    a, b = p.get("gain_a"), p.get("gain_b")
    if a is None or b is None:
        return None
    return f"from the gain: z = {a:g} K {'+' if b >= 0 else '-'} {abs(b):g} m (uncalibrated: a, b given)"


def _panels(result):
    """(title of the y axis, [(signal, style, legend)]) for each panel the result can fill."""
    r = result
    panels = []
    height = [("z", {"color": "k", "lw": 1.0}, "true height")]
    legend = _gain_height_legend(r.settings) if "z_hat_gain" in r else None
    if legend is not None:
        height.append(("z_hat_gain", {"color": "tab:orange", "lw": 0.8, "ls": "--"}, legend))
    if "z_hat_thrust" in r and "z_hat_thrust_valid" in r and np.any(r["z_hat_thrust_valid"] > 0.5):
        valid = r["z_hat_thrust_valid"] > 0.5
        height.append(
            (
                "z_hat_thrust",
                {"color": "tab:blue", "lw": 0.8, "ls": ":", "mask": valid},
                "from the thrust: u_z / c^4 (where valid)",
            )
        )
    panels.append((_label(r, "z", "height z"), height))
    theta = [
        (n, st, lg)
        for n, st, lg in (
            ("theta_z", {"color": "k", "lw": 1.0}, "true v_z / z"),
            ("theta_measured", {"color": "m", "lw": 0.8, "ls": "--"}, "measured (as the controller sees it)"),
            ("theta_ref", {"color": "0.4", "lw": 0.8, "ls": ":"}, "set point theta*"),
        )
        if n in r
    ]
    if theta:
        panels.append((_label(r, "theta_z", "theta_z"), theta))
    if "vz_cmd" in r:
        panels.append(
            (_label(r, "vz_cmd", "velocity command v_z'"), [("vz_cmd", {"lw": 1.0}, "commanded (efference copy)")])
        )
        if "thrust" in r:
            panels.append((_label(r, "thrust", "thrust"), [("thrust", {"lw": 1.0}, "of the onboard velocity loop")]))
    elif "thrust" in r:
        panels.append((_label(r, "thrust", "thrust u_z'"), [("thrust", {"lw": 1.0}, "commanded (efference copy)")]))
    if "cov" in r and not np.all(np.isnan(r["cov"])):
        cov: list[tuple[str, dict, str]] = [
            ("cov", {"lw": 1.0}, "cov(v_z', theta)" if "vz_cmd" in r else "cov(u_z', theta)")
        ]
        if "cov_ref" in r:
            cov.append(("cov_ref", {"color": "0.4", "lw": 0.8, "ls": ":"}, "set point cov*"))
        panels.append((_label(r, "cov", "covariance"), cov))
    if "gain" in r:
        gain: list[tuple[str, dict, str]] = [("gain", {"lw": 1.0}, "gain K")]
        if "gain_state" in r:
            gain.append(("gain_state", {"lw": 0.8, "ls": "--"}, "gain state K'"))
        panels.append((_label(r, "gain", "gain"), gain))
    if "tracked" in r:
        panels.append(("tracked corners", [("tracked", {"lw": 1.0}, "tracked")]))
    if "x" in r:
        panels.append((_label(r, "x", "x"), [("x", {"lw": 1.0}, "x")]))
    return panels


def _height_limits(ax, z) -> None:
    """Scale the height panel to the true height: an estimate that runs away (u_z / c^4 while
    c^2 ramps up from 0) leaves the panel instead of flattening the true height to a line."""
    z = z[np.isfinite(z)]
    if len(z):
        lo, hi = min(0.0, float(z.min())), float(z.max())
        pad = 0.25 * (hi - lo) + 0.5
        ax.set_ylim(lo - 0.2 * pad, hi + pad)


def title_of(result, title=None) -> str:
    """The plot title: the scenario (shortened) and the effective main settings."""
    s = result.summary()
    head = title or str(result.metadata.get("scenario", ""))
    if len(head) > TITLE_CHARS:
        head = head[: TITLE_CHARS - 3] + "..."
    p = result.settings
    settings = []
    for key, fmt in (
        ("gain", "K = {:g}"),
        ("theta_ref", "theta* = {:g} 1/s"),
        ("period", "T = {:g} s"),
        ("delay", "delay = {:g} s"),
        ("z0", "z0 = {:g} m"),
        ("wind_mean", "wind = {:g} m/s"),
    ):
        if p.get(key) is not None:
            settings.append(fmt.format(p[key]))
    extra = f"stop: {s['stop_reason']} at {s['end_time']:.2f} s"
    if s.get("detection_height") is not None:
        extra += f"; detection at z = {s['detection_height']:.2f} m, K = {s['detection_gain']:.1f}"
    return "\n".join(x for x in (head, ", ".join(settings), extra) if x)


def plot_result(result, path=None, title=None):
    """The main signals of a result over time, one panel per quantity.

    Detections, convergence and phase changes are labelled vertical lines; the
    detector's thresholds are drawn on the covariance panel.  Returns the
    figure (or writes ``path`` and returns None).
    """
    panels = _panels(result)
    plt, fig, axes = _figure(len(panels))
    t = result.time
    p = result.settings
    for ax, (ylabel, lines) in zip(axes, panels, strict=True):
        for name, style, legend in lines:
            style = dict(style)
            mask = style.pop("mask", None)
            y = np.array(result[name], dtype=float)
            if mask is not None:
                y = np.where(mask, y, np.nan)
            ax.plot(t, y, label=legend, **style)
        if ylabel.startswith("height") and len(t):
            _height_limits(ax, np.asarray(result["z"], dtype=float))
        if ylabel.startswith("covariance") and p.get("cov_threshold") is not None:
            ax.axhline(
                p["cov_threshold"], color="r", lw=0.7, ls="-.", label=f"detector threshold {p['cov_threshold']:g}"
            )
        ax.set_ylabel(ylabel, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=6)
    labelled = set()
    for te, _comp, kind, d in result.events:
        if kind not in KINDS:
            continue
        text = d.get("phase", kind) if kind == PHASE else kind
        color = {DETECTION: "r", CONVERGED: "b"}.get(kind, "g")
        for ax in axes:
            ax.axvline(te, color=color, lw=0.8, alpha=0.7)
        if (kind, text) not in labelled:
            axes[0].annotate(
                text,
                (te, 1.0),
                xycoords=("data", "axes fraction"),
                fontsize=6,
                color=color,
                rotation=90,
                va="top",
                ha="right",
            )
            labelled.add((kind, text))
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title_of(result, title), fontsize=8)
    fig.tight_layout()
    if path is None:
        return fig
    save_figure(fig, path)
    return None
