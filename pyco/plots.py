"""Plots of co-simulation results (matplotlib's object API; files written atomically).

:func:`plot_result` draws the main signals that a result has, one panel per
quantity (the :class:`pyco.panels.Panel` declarations of :func:`declared_panels`), each
axis with its quantity and unit; set points, thresholds and phase changes are
labelled lines.  It draws into the caller's axes or into a new
:class:`matplotlib.figure.Figure` with an Agg canvas (:func:`new_figure`) and
returns the artists (:class:`ResultPlot`); neither matplotlib's backend nor
pyplot's state is changed, here or anywhere in pyco.

The height read from the gain is drawn only with the calibration it was made
for: the legend names the calibration file and its fit (the result's
``calibration`` setting, see :mod:`pyco.calibration`); a calibration made for
another loop is not drawn (the run's summary warns), and ``a, b`` typed in by
hand are labelled "uncalibrated".
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .atomic import write_atomic
from .events import Event
from .panels import Line, Panel, Shown, resolve, select
from .parts.declare import TitleSetting

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: at most this many characters of a scenario name in a title
TITLE_CHARS = 80


def new_figure(figsize) -> Figure:
    """A matplotlib Figure with an Agg canvas, made through the object API.

    Neither pyplot nor the global backend is touched: the figure belongs to no pyplot
    window, is freed when no longer referenced, and draws the same everywhere (headless too).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def figure_rows(nrows, height=2.0) -> tuple[Figure, np.ndarray]:
    """A new figure (:func:`new_figure`) of ``nrows`` panels sharing x, and its axes."""
    fig = new_figure((8, height * nrows))
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False)
    return fig, axes[:, 0]


def save_figure(fig, path) -> None:
    """Save a figure as PNG (110 dpi) atomically (:mod:`pyco.atomic`)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    write_atomic(path, buf.getvalue())


def _height_ylim(r) -> tuple[float, float] | None:
    """The height panel scaled to the true height: an estimate that runs away (u_z / c^4 while
    c^2 ramps up from 0) leaves the panel instead of flattening the true height to a line."""
    if not len(r.time) or "z" not in r:
        return None
    z = np.asarray(r["z"], dtype=float)
    z = z[np.isfinite(z)]
    if not len(z):
        return None
    lo, hi = min(0.0, float(z.min())), float(z.max())
    pad = 0.25 * (hi - lo) + 0.5
    return lo - 0.2 * pad, hi + pad


#: the panels of the plant's own signals (the true height; x of a planar plant); the parts add theirs
PLANT_PANELS: tuple[Panel, ...] = (
    Panel("height", "height z", (Line("z", "true height", {"color": "k", "lw": 1.0}),), order=10, ylim=_height_ylim),
    Panel("x", "x", (Line("x", "x", {"lw": 1.0}),), order=100),
)


#: the settings of the system itself in a title (its sample period and delay, the plant's start
#: height and wind); the parts add theirs (:attr:`pyco.parts.PartSpec.title`)
SYSTEM_TITLE: tuple[TitleSetting, ...] = (
    TitleSetting("period", "T = {:g} s", rank=40),
    TitleSetting("delay", "delay = {:g} s", rank=50),
    TitleSetting("z0", "z0 = {:g} m", rank=60),
    TitleSetting("wind_mean", "wind = {:g} m/s", rank=70),
)


def declared_panels() -> tuple[Panel, ...]:
    """Every panel a run's plot can have: the plant's, then each part's (:attr:`pyco.parts.PartSpec.panels`).

    The first declaration of a name (the plant's, then the parts' by their order) gives the panel
    its quantity, order, condition, unit and limits; a later declaration of the same name adds its
    lines and reference lines to it (the adaptive gain adds its set point to the covariance's panel).
    """
    from .parts import all_parts

    merged: dict[str, Panel] = {}
    for panel in (*PLANT_PANELS, *(p for part in all_parts() for p in part.panels)):
        first = merged.get(panel.name)
        if first is None:
            merged[panel.name] = panel
        else:
            lines, hlines = (*first.lines, *panel.lines), (*first.hlines, *panel.hlines)
            merged[panel.name] = replace(first, lines=lines, hlines=hlines)
    return tuple(merged.values())


def title_of(result, title=None) -> str:
    """The plot title: the scenario (shortened), the effective main settings and the FMUs of the components."""
    from .errors import printable

    s = result.summary()
    head = printable(title or str(result.metadata.get("scenario", "")))
    if len(head) > TITLE_CHARS:
        head = head[: TITLE_CHARS - 3] + "..."
    settings = [text for t in _title_settings() if (text := t.format(result)) is not None]
    extra = "; ".join([f"stop: {s['stop_reason']} at {s['end_time']:.2f} s", *_title_texts(result, s)])
    return "\n".join(x for x in (head, ", ".join(settings), _fmu_title(result), extra) if x)


def _fmu_title(result) -> str:
    """The FMUs the run's components come from (``summary["settings"]["fmus"]``), by file name and hash."""
    from pathlib import Path

    from .errors import printable

    fmus = result.settings.get("fmus") or {}
    return ", ".join(
        f"{name} from {printable(Path(r['file']).name)} (sha256 {r['sha256'][:8]})" for name, r in fmus.items()
    )


def _title_settings() -> list:
    """The settings a title shows: the system's (:data:`SYSTEM_TITLE`) and the parts', by rank."""
    from .parts import all_parts

    return sorted((*SYSTEM_TITLE, *(t for p in all_parts() for t in p.title)), key=lambda t: t.rank)


def _title_texts(result, s: dict) -> list[str]:
    """What the parts add to the last line of the title (:attr:`pyco.parts.Summary.title`), by rank."""
    from .parts import all_parts

    hooks = sorted((h for p in all_parts() for h in p.summary if h.title), key=lambda h: h.rank)
    return [text for h in hooks if (text := h.title(result, s))]  # type: ignore[misc]


def _declared_events() -> dict[str, Event]:
    """Every event kind the parts declare, by name (a kind recorded as a plain string is found here)."""
    from .parts import all_parts

    return {str(e): e for p in all_parts() for e in p.events}


def _kind(kind, declared: dict[str, Event]):
    return declared.get(str(kind), kind)


#: the width kept on the right of the panels for their legends, in inches
LEGEND_INCHES = 2.6
#: a zoom column is added when the event that matters lasts less than this fraction of the run
ZOOM_FRACTION = 0.2
#: the zoom shows this many control periods before the event (at least 2 % of the run)
ZOOM_PERIODS = 40


def zoom_window(result) -> tuple[float, float] | None:
    """The time window before the event that matters -- the first of a kind declared with
    ``zoom`` (:class:`pyco.events.Event`; the detection of the self-induced oscillation, which
    grows within a few periods) -- when it is short against the run; else None."""
    t = result.time
    if len(t) < 2:
        return None
    duration = float(t[-1] - t[0])
    declared = _declared_events()
    events = [e for e in result.events if getattr(_kind(e[2], declared), "zoom", False)]
    if not events or duration <= 0:
        return None
    te = float(events[0][0])
    period = result.settings.get("period") or result.settings.get("observer_period") or 0.03
    width = max(ZOOM_PERIODS * float(period), 0.02 * duration)
    if width > ZOOM_FRACTION * duration:
        return None
    return max(float(t[0]), te - width), min(float(t[-1]), te + 0.25 * width)


def _event_lines(result):
    """The events drawn as vertical lines: [(time, colour, style, label)], one label per kind and text.

    An event is drawn as its kind declares (:class:`pyco.events.EventLine`); a kind without a
    line (the envelope's runaway) is not drawn."""
    out, labelled = [], set()
    declared = _declared_events()
    for te, _comp, kind, d in result.events:
        line = getattr(_kind(kind, declared), "line", None)
        if line is None:
            continue
        text = line.label(kind, d)
        color, style = line.color, line.style(text)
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


@dataclass
class ResultPlot:
    """What :func:`plot_result` drew (as python-control's ``ControlPlot``).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The figure holding the axes (a new one, or the one of the axes given).
    axes : numpy.ndarray of Axes, shape (panels, columns)
        One row per panel, top to bottom; a second column is the zoom on a short event
        (only in a new figure).
    lines : numpy.ndarray of lists of Line2D, shape of ``axes``
        The signals' curves of each axes, in the order of ``panels[row].lines``; reference
        lines (events, thresholds) are not in them.
    legends : list of matplotlib.legend.Legend
        The legend of each row.
    panels : list of pyco.panels.Shown
        The panels drawn, by row: name, y label, and the lines (signal, label, style, values).
    """

    figure: Figure
    axes: np.ndarray
    lines: np.ndarray
    legends: list
    panels: list

    def panel(self, name: str) -> int:
        """The row of the panel ``name``."""
        for row, shown in enumerate(self.panels):
            if shown.name == name:
                return row
        raise KeyError(f"no panel {name!r}; drawn: {', '.join(s.name for s in self.panels)}")


def _chosen(result, panels) -> list[Shown]:
    """The panels to draw: every one the result can fill (``None``), or those named or given."""
    shown = resolve(declared_panels(), result)
    if panels is None:
        return shown
    if isinstance(panels, (str, Panel)):
        panels = [panels]
    out = []
    for p in panels:
        if isinstance(p, Panel):
            got = resolve([p], result)
            if not got:
                raise ValueError(f"panel {p.name!r}: the result has none of its signals ({p.lines[0].signal}, ...)")
            out += got
        else:
            out += select(shown, [p])
    return out


def _axes_given(ax, shown) -> np.ndarray:
    """The axes given as ``ax`` (one Axes, or a sequence or array of them), one per panel."""
    from matplotlib.axes import Axes

    if isinstance(ax, (str, bytes, os.PathLike)):
        raise TypeError("plot: ax is a matplotlib Axes or a sequence of Axes; to write a file, pass path=")
    axes = [ax] if isinstance(ax, Axes) else list(np.ravel(np.asarray(ax, dtype=object)))
    bad = [a for a in axes if not isinstance(a, Axes)]
    if bad:
        raise TypeError(f"plot: ax holds {type(bad[0]).__name__}, expected matplotlib Axes")
    if len(axes) != len(shown):
        names = ", ".join(s.name for s in shown)
        raise ValueError(
            f"plot: {len(axes)} axes given for {len(shown)} panels ({names}); "
            "give one Axes per panel, or choose the panels with panels=[...]"
        )
    return np.array(axes, dtype=object).reshape(len(axes), 1)


def _new_grid(shown, window) -> np.ndarray:
    ncols = 2 if window else 1
    fig = new_figure((11 if window else 9, 2.0 * len(shown)))
    return fig.subplots(
        len(shown),
        ncols,
        squeeze=False,
        sharex="col",
        gridspec_kw={"width_ratios": [3, 1.3]} if window else None,
    )


def _draw_panel(result, shown: Shown, axes_row, window, events, first: bool) -> list:
    """Draw one panel into each axes of its row; return the curves of each axes."""
    t = result.time
    curves = []
    for col, ax in enumerate(axes_row):
        drawn = [ax.plot(t, s.y, label=_wrap(s.label) if col == 0 else None, **s.style)[0] for s in shown.lines]
        curves.append(drawn)
        for value, label, style in shown.hlines:
            ax.axhline(value, label=label if col == 0 else None, **style)
        for te, color, style, label in events:
            ax.axvline(te, color=color, ls=style, lw=0.8, alpha=0.7, label=label if first and col == 0 else None)
        ax.grid(True, alpha=0.3)
        if window and col == 0:  # where the zoom is
            ax.axvspan(*window, color="0.85", alpha=0.5, lw=0)
        if col == 0:
            ax.set_ylabel(shown.ylabel, fontsize=8)
            if shown.ylim is not None:
                ax.set_ylim(*shown.ylim)
        else:
            _zoom_limits(ax, t, [s.y for s in shown.lines], window)
    return curves


def plot_result(result, ax=None, *, path=None, title=None, panels=None) -> ResultPlot:
    """The main signals of a result over time, one panel per quantity (:func:`declared_panels`).

    Detections, convergence and phase changes are vertical lines named in the legend of the top
    panel.  An estimate is drawn only where it is valid (the gain-based height from the
    convergence on, the thrust-based one where it says so).

    Everything goes through matplotlib's object API: the global backend and pyplot's state are
    left as they were.

    Parameters
    ----------
    result : pyco.results.Result
    ax : matplotlib Axes, or a sequence or array of Axes, optional
        Draw into these: one Axes per panel drawn, top to bottom (one Axes for one panel, e.g.
        ``panels=["gain"]``); their figure's layout and title are left to the caller, legends
        go inside the axes, there is no zoom column.  Without ``ax``, a new figure
        (:func:`new_figure`): legends beside the panels, so no label covers a legend or
        another label, a second column zooming on the event that matters (a detection) when
        it is short against the run, and a title (:func:`title_of`).
    path : str or Path, optional
        Also write the figure there as PNG, atomically.
    title : str, optional
        The scenario's name in the title of a new figure (default: the result's).
    panels : sequence of str or pyco.panels.Panel, optional
        The panels to draw, in that order: names of :func:`declared_panels` (a ValueError names one the
        result cannot fill) or declarations of your own; default: every one the result fills.

    Returns
    -------
    ResultPlot
        The figure, the axes, the curves of every signal, the legends and the panels drawn.
    """
    shown = _chosen(result, panels)
    new = ax is None
    window = zoom_window(result) if new else None
    grid = _new_grid(shown, window) if new else _axes_given(ax, shown)
    fig = grid[0, 0].figure
    events = _event_lines(result)
    lines = np.empty(grid.shape, dtype=object)
    legends = []
    for row, panel in enumerate(shown):
        for col, drawn in enumerate(_draw_panel(result, panel, grid[row], window, events, row == 0)):
            lines[row, col] = drawn
        if new:  # beside the last column, owned by the left panel: no label covers a curve, a legend or a label
            leg = grid[row, 0].legend(
                loc="upper left",
                bbox_to_anchor=(1.02, 1.0),
                bbox_transform=grid[row, -1].transAxes,
                fontsize=6,
                borderaxespad=0.0,
            )
            leg.set_in_layout(False)  # the layout keeps LEGEND_INCHES free on the right for it
        else:
            leg = grid[row, 0].legend(fontsize=6)
        legends.append(leg)
    for col in range(grid.shape[1]):
        grid[-1, col].set_xlabel("time [s]")
    if new:
        if window:
            grid[0, 1].set_title(f"zoom: {window[0]:.2f} to {window[1]:.2f} s", fontsize=8)
        fig.suptitle(title_of(result, title), fontsize=8, parse_math=False)  # a name is text, never mathtext
        width = fig.get_size_inches()[0]
        fig.tight_layout(rect=(0.0, 0.0, 1.0 - LEGEND_INCHES / width, 1.0))
    if path is not None:
        save_figure(fig, path)
    return ResultPlot(fig, grid, lines, legends, shown)
