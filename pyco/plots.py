"""Plots of co-simulation results (matplotlib, Agg backend; files written atomically)."""
from __future__ import annotations

import io

import numpy as np

from .results import write_atomic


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


def plot_result(result, path=None, title=None):
    """Height, theta (true and measured), thrust, covariance and gain over time.

    Detections and phase changes are drawn as vertical lines.  Returns the figure
    (or writes ``path`` and returns None).
    """
    panels = [("z", "height z [m]")]
    panels.append(("theta", "theta_z [1/s]"))
    panels.append(("thrust", "thrust [N]"))
    if not np.all(np.isnan(result["cov"])):
        panels.append(("cov", "cov(thrust, theta)"))
    panels.append(("gain", "gain K"))
    if "tracked" in result:
        panels.append(("tracked", "tracked corners"))
    plt, fig, axes = _figure(len(panels))
    t = result.time
    for ax, (key, label) in zip(axes, panels):
        if key == "theta":
            ax.plot(t, result["theta_z"], color="k", lw=1.0, label="true v_z/z")
            ax.plot(t, result["theta_measured"], color="m", lw=0.8, ls="--", label="measured (delayed)")
            if "theta_ref" in result:
                ax.plot(t, result["theta_ref"], color="0.5", lw=0.8, ls=":", label="set point")
            ax.legend(loc="best", fontsize=7)
        elif key == "z" and "z_hat_gain" in result:
            ax.plot(t, result["z"], lw=1.0, label="true height")
            ax.plot(t, result["z_hat_gain"], lw=0.8, ls="--", color="tab:orange", label="from the gain: a K + b")
            ax.legend(loc="best", fontsize=7)
        else:
            ax.plot(t, result[key], lw=1.0)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, alpha=0.3)
        for te, comp, kind, d in result.events:
            if kind in ("detection", "phase", "converged"):
                ax.axvline(te, color="r" if kind == "detection" else "g", lw=0.8, alpha=0.7)
    axes[-1].set_xlabel("time [s]")
    s = result.summary()
    head = title or result.metadata.get("scenario", "")
    extra = f"stop: {s['stop_reason']} at {s['end_time']:.2f} s"
    if "detection_height" in s:
        extra += f"; detection at z = {s['detection_height']:.2f} m, K = {s['detection_gain']:.1f}"
    axes[0].set_title(f"{head}\n{extra}", fontsize=9)
    fig.tight_layout()
    if path is None:
        return fig
    save_figure(fig, path)
    return None
