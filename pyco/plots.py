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
from .events import CONVERGED, DETECTION, PHASE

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


def horizontal_loop(result) -> bool:
    """Whether the result's adapted loop is the horizontal one (the gain K_x on cov(u_x', theta_x))."""
    return "thrust_x" in result and str(result.main.get("gain", "")).startswith("horizontal.")


def gain_height_valid_from(result) -> float | None:
    """When the gain-based height becomes valid: the hover's convergence (the gain on the edge of
    oscillation), or the start of the landing; None if the run never got there."""
    times = [e[0] for e in result.events if e[2] == "converged"]
    times += [e[0] for e in result.events if e[2] == "phase" and e[3].get("phase") in ("landing", "final_landing")]
    return min(times) if times else None


def _panels(result):
    """(title of the y axis, [(signal, style, legend)]) for each panel the result can fill."""
    r = result
    panels = []
    horizontal = horizontal_loop(r)
    height = [("z", {"color": "k", "lw": 1.0}, "true height")]
    legend = _gain_height_legend(r.settings) if "z_hat_gain" in r else None
    if legend is not None:
        since = gain_height_valid_from(r)
        valid = r.time >= since if since is not None else np.zeros(len(r), bool)
        when = f"drawn from t = {since:.2f} s, the convergence" if since is not None else "not valid: never converged"
        height.append(
            ("z_hat_gain", {"color": "tab:orange", "lw": 0.8, "ls": "--", "mask": valid}, f"{legend} ({when})")
        )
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
            ("theta_ref", {"color": "0.4", "lw": 0.8, "ls": ":"}, "set point theta_z*"),
        )
        if n in r
    ]
    if theta:
        panels.append((_label(r, "theta_z", "theta_z"), theta))
    theta_x = [
        (n, st, lg)
        for n, st, lg in (
            ("theta_x", {"color": "k", "lw": 1.0}, "true v_x / z"),
            ("theta_x_measured", {"color": "m", "lw": 0.8, "ls": "--"}, "measured (as the controller sees it)"),
            ("theta_ref_x", {"color": "0.4", "lw": 0.8, "ls": ":"}, "set point theta_x*"),
        )
        if n in r
    ]
    if theta_x and "thrust_x" in r:
        panels.append((_label(r, "theta_x", "theta_x"), theta_x))
    if "vz_cmd" in r:
        panels.append(
            (_label(r, "vz_cmd", "velocity command v_z'"), [("vz_cmd", {"lw": 1.0}, "commanded (efference copy)")])
        )
        if "thrust" in r:
            panels.append((_label(r, "thrust", "thrust"), [("thrust", {"lw": 1.0}, "of the onboard velocity loop")]))
    elif "thrust" in r:
        what = "commanded by the vertical loop (fixed gain)" if horizontal else "commanded (efference copy)"
        panels.append((_label(r, "thrust", "thrust u_z'"), [("thrust", {"lw": 1.0}, what)]))
    if "thrust_x" in r:
        panels.append(
            (_label(r, "thrust_x", "thrust u_x'"), [("thrust_x", {"lw": 1.0}, "commanded by the horizontal loop")])
        )
    if "cov" in r and not np.all(np.isnan(r["cov"])):
        name = "cov(v_z', theta_z)" if "vz_cmd" in r else "cov(u_x', theta_x)" if horizontal else "cov(u_z', theta_z)"
        cov: list[tuple[str, dict, str]] = [("cov", {"lw": 1.0}, name)]
        if "cov_ref" in r:
            cov.append(("cov_ref", {"color": "0.4", "lw": 0.8, "ls": ":"}, "set point cov*"))
        panels.append((_label(r, "cov", "covariance"), cov))
    if "gain" in r:
        k = "K_x" if horizontal else "K"
        gain: list[tuple[str, dict, str]] = [
            ("gain", {"lw": 1.0}, f"gain {k} of the horizontal loop" if horizontal else "gain K")
        ]
        if "gain_state" in r:
            gain.append(("gain_state", {"lw": 0.8, "ls": "--"}, f"gain state {k}'"))
        panels.append((_label(r, "gain", f"gain {k}"), gain))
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
    from .errors import printable

    s = result.summary()
    head = printable(title or str(result.metadata.get("scenario", "")))
    if len(head) > TITLE_CHARS:
        head = head[: TITLE_CHARS - 3] + "..."
    p = result.settings
    gains = (
        (("gain", "vertical K_z = {:g} (fixed)"), ("gain_x", "horizontal K_x = {:g} at the start (adapted)"))
        if horizontal_loop(result)
        else (("gain", "K = {:g}"),)
    )
    settings = []
    for key, fmt in (
        *gains,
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
        k = "K_x" if horizontal_loop(result) else "K"
        extra += f"; detection at z = {s['detection_height']:.2f} m, {k} = {s['detection_gain']:.1f}"
    return "\n".join(x for x in (head, ", ".join(settings), extra) if x)


#: the width kept on the right of the panels for their legends, in inches
LEGEND_INCHES = 2.6
#: a zoom column is added when the event that matters lasts less than this fraction of the run
ZOOM_FRACTION = 0.2
#: the zoom shows this many control periods before the event (at least 2 % of the run)
ZOOM_PERIODS = 40


def zoom_window(result) -> tuple[float, float] | None:
    """The time window before the event that matters -- the detection of the self-induced
    oscillation, which grows within a few periods -- when it is short against the run; else None."""
    t = result.time
    if len(t) < 2:
        return None
    duration = float(t[-1] - t[0])
    events = [e for e in result.events if e[2] == "detection"]
    if not events or duration <= 0:
        return None
    te = float(events[0][0])
    period = result.settings.get("period") or result.settings.get("observer_period") or 0.03
    width = max(ZOOM_PERIODS * float(period), 0.02 * duration)
    if width > ZOOM_FRACTION * duration:
        return None
    return max(float(t[0]), te - width), min(float(t[-1]), te + 0.25 * width)


def _event_lines(result):
    """The events drawn as vertical lines: [(time, colour, style, label)], one label per kind."""
    out, labelled = [], set()
    for te, _comp, kind, d in result.events:
        if kind not in (DETECTION, PHASE, CONVERGED):
            continue
        text = f"phase {d.get('phase')}" if kind == PHASE else kind
        color = {DETECTION: "r", CONVERGED: "b"}.get(kind, "g")
        style = {"phase landing": "--", "phase final_landing": ":"}.get(text, "-")
        label = f"{text} at t = {te:.2f} s" if (kind, text) not in labelled else None
        labelled.add((kind, text))
        out.append((te, color, style, label))
    return out


#: legend entries are wrapped at this many characters (they sit in LEGEND_INCHES)
LEGEND_CHARS = 46


def _wrap(text: str) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, LEGEND_CHARS)) or text


def _zoom_limits(ax, t, ys, window) -> None:
    lo, hi = window
    m = (t >= lo) & (t <= hi)
    vals = np.concatenate([y[m] for y in ys]) if ys else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    ax.set_xlim(lo, hi)
    if len(vals):
        a, b = float(vals.min()), float(vals.max())
        pad = 0.08 * (b - a) or 0.05 * max(abs(a), 1e-9)
        ax.set_ylim(a - pad, b + pad)


def plot_result(result, path=None, title=None):
    """The main signals of a result over time, one panel per quantity.

    Detections, convergence and phase changes are vertical lines named in the legend of the top
    panel (legends sit beside the panels, so no label covers a legend or another label).  When
    the event that matters (a detection) is short against the run, a second column zooms on it.
    An estimate is drawn only where it is valid (the gain-based height from
    the convergence on, the thrust-based one where it says so).  Returns the figure (or writes
    ``path`` and returns None).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    panels = _panels(result)
    window = zoom_window(result)
    ncols = 2 if window else 1
    fig, grid = plt.subplots(
        len(panels),
        ncols,
        figsize=(11 if window else 9, 2.0 * len(panels)),
        squeeze=False,
        sharex="col",
        gridspec_kw={"width_ratios": [3, 1.3]} if window else None,
    )
    t = result.time
    p = result.settings
    events = _event_lines(result)
    for row, (ylabel, lines) in enumerate(panels):
        drawn = []
        for col in range(ncols):
            ax = grid[row, col]
            for name, style, legend in lines:
                style = dict(style)
                mask = style.pop("mask", None)
                y = np.array(result[name], dtype=float)
                if mask is not None:
                    y = np.where(mask, y, np.nan)
                ax.plot(t, y, label=_wrap(legend) if col == 0 else None, **style)
                if col == 0:
                    drawn.append(y)
            if ylabel.startswith("covariance") and p.get("cov_threshold") is not None:
                ax.axhline(
                    p["cov_threshold"],
                    color="r",
                    lw=0.7,
                    ls="-.",
                    label=f"detector threshold {p['cov_threshold']:g}" if col == 0 else None,
                )
            for te, color, style, label in events:
                ax.axvline(te, color=color, ls=style, lw=0.8, alpha=0.7, label=label if row == col == 0 else None)
            ax.grid(True, alpha=0.3)
            if window and col == 0:  # where the zoom is
                ax.axvspan(*window, color="0.85", alpha=0.5, lw=0)
            if col == 0:
                ax.set_ylabel(ylabel, fontsize=8)
                if ylabel.startswith("height") and len(t):
                    _height_limits(ax, np.asarray(result["z"], dtype=float))
            else:
                _zoom_limits(ax, t, drawn, window)
        # beside the last column, owned by the left panel: no label ever covers a curve, a legend or a label
        leg = grid[row, 0].legend(
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            bbox_transform=grid[row, -1].transAxes,
            fontsize=6,
            borderaxespad=0.0,
        )
        leg.set_in_layout(False)  # the layout keeps LEGEND_INCHES free on the right for it
    for col in range(ncols):
        grid[-1, col].set_xlabel("time [s]")
    if window:
        grid[0, 1].set_title(f"zoom: {window[0]:.2f} to {window[1]:.2f} s", fontsize=8)
    fig.suptitle(title_of(result, title), fontsize=8)
    width = fig.get_size_inches()[0]
    fig.tight_layout(rect=(0.0, 0.0, 1.0 - LEGEND_INCHES / width, 1.0))
    if path is None:
        return fig
    save_figure(fig, path)
    return None
