"""What the run plots show: the loop that was flown, a zoom on a short event, legends nothing covers,
units on every axis, and an estimate only where it is valid."""

from __future__ import annotations

import numpy as np
import pytest

from pyco import scenario as sc
from pyco.paths import scenario_path
from pyco.plots import plot_result, title_of

plt = pytest.importorskip("matplotlib.pyplot")


def _run(name, *overrides):
    return sc.run(sc.load(scenario_path(name), list(overrides)))


@pytest.fixture(scope="module")
def landing():
    return _run("fixed_gain_landing")  # detection after 17 s: the oscillation grows in its last second


def _ylabels(fig):
    return [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_horizontal_plot_shows_the_horizontal_loop():
    r = _run("paper/horizontal_hover", "run.end_time=2.0")
    title = title_of(r)
    assert "vertical K_z = 2 (fixed)" in title and "horizontal K_x = 50 at the start (adapted)" in title
    assert "K = 2" not in title
    fig = plot_result(r).figure
    labels = _ylabels(fig)
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    plt.close(fig)
    assert "theta_x [1/s]" in labels and "thrust u_x' [N]" in labels and "gain K_x [m/s]" in labels
    assert "cov(u_x', theta_x)" in legends and "cov(u_z', theta_z)" not in legends


def test_a_short_event_gets_a_zoom_and_legends_are_never_covered(landing):
    t_det = next(e[0] for e in landing.events if e[2] == "detection")
    fig = plot_result(landing).figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    left, zoom = fig.axes[0], fig.axes[1]
    lo, hi = zoom.get_xlim()
    assert lo < t_det <= hi + 1e-9 and (hi - lo) < 0.2 * landing.time[-1]  # the zoom holds the event
    assert left.get_xlim()[1] >= landing.time[-1]  # the left column holds the whole run
    axes_boxes = [ax.get_window_extent(renderer) for ax in fig.axes]
    legend_boxes = [ax.get_legend().get_window_extent(renderer) for ax in fig.axes if ax.get_legend()]
    width, height = fig.get_size_inches() * fig.dpi
    for i, box in enumerate(legend_boxes):
        assert box.x1 <= width + 1 and box.y0 >= -1 and box.y1 <= height + 1  # inside the figure
        assert not any(_overlap(box, ax) for ax in axes_boxes)  # covers no panel
        assert not any(_overlap(box, other) for j, other in enumerate(legend_boxes) if j != i)
    texts = [t for ax in fig.axes for t in ax.texts]  # no free-floating labels to cover anything
    plt.close(fig)
    assert texts == []


def test_every_axis_has_its_unit(landing):
    fig = plot_result(landing).figure
    labels = _ylabels(fig)
    plt.close(fig)
    assert labels and all(label.endswith("]") for label in labels), labels
    assert fig.axes[-1].get_xlabel() == "time [s]"


def test_the_gain_based_height_is_drawn_only_from_the_convergence():
    r = _run("edge_landing", "run.end_time=30.0")
    since = min(e[0] for e in r.events if e[2] == "phase" and e[3]["phase"] == "landing")
    fig = plot_result(r).figure
    line = next(ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("from the gain"))
    plt.close(fig)
    t, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata(), float)
    assert np.all(np.isnan(y[t < since])) and np.all(np.isfinite(y[t >= since]))
    assert f"drawn from t = {since:.2f} s" in line.get_label().replace("\n", " ")
