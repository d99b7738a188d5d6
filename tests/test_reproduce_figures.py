"""Figures you can trust: every point of an experiment's table is in its figure, no line lies hidden
under another, and the numbers of the titles are written as a person writes them."""

import csv
import math
import re

import numpy as np
import pytest

from pyco.reproduce.figures import number, save, scatter

#: the tests of the session's quick reproduction run in one worker (it is made once per worker)
pytestmark = pytest.mark.xdist_group("quick_reproduction")

#: the sweeps whose figure is the scatter of the runs that reached their goal: (sweep folder, goal)
SWEEP_FIGURES = {
    "detection_p": "detected",
    "detection_pi": "detected",
    "detection_gusts": "detected",
    "hover_adaptive": "converged",
    "horizontal_hover": "converged",
    "robot_hover": "converged",
    "robot_outdoor_hover": "converged",
    "robot_camera_hover": "converged",
}


def points(axes) -> int:
    """The points a figure shows: scatter offsets with a finite position (and colour value, if coloured),
    and the finite points of the lines drawn with markers only."""
    n = 0
    for ax in axes:
        for offsets, colour in ax["points"]:
            ok = np.all(np.isfinite(offsets), axis=1) if len(offsets) else np.zeros(0, bool)
            if colour is not None and len(colour) == len(ok):
                ok &= np.isfinite(colour)
            n += int(ok.sum())
        for x, y, marker, style, _ in ax["lines"]:
            if marker not in ("None", "", None, " ") and style in ("None", "", " "):
                n += int(np.sum(np.isfinite(x) & np.isfinite(y)))
    return n


def _sweep_points(out, folder, goal) -> int:
    with open(out / folder / "runs" / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if goal == "detected":
        return sum(r["detection_height"] not in ("", None) and r["detection_gain"] not in ("", None) for r in rows)
    return sum(r["stop_reason"] == "converged" for r in rows)


def expected_points(out, name, e) -> int | None:
    """How many points the experiment's table has: its sweep's runs that reached their goal, or the
    markers and samples its fits count; None: a figure of curves, not of points."""
    if name in SWEEP_FIGURES:
        return _sweep_points(out, name, SWEEP_FIGURES[name])
    fits = e.get("fits", {})
    if name == "edge_landing":
        return sum(law["whole"]["n"] for law in fits.values())
    if name == "robot_landing":
        return fits["landing markers z = a K + b"]["n"]
    if name == "thrust_vs_stability":  # the gain-based and the thrust-based estimate at each edge sample
        return 2 * sum(w["samples"] for w in fits["errors"].values())
    if name == "robot_intercept":
        return sum(f["converged"] for f in fits.values())
    if name == "camera_hover_adaptive":
        return sum(r["stop_reason"] == "converged" for r in e["rows"] + e["ideal_rows"])
    return None


def test_every_point_of_each_quick_table_is_in_its_figure(quick_reproduction):
    out, drawn = quick_reproduction["out"], quick_reproduction["drawn"]
    checked = []
    for name, e in quick_reproduction["results"]["experiments"].items():
        want = expected_points(out, name, e)
        if want is None or f"{name}.png" not in e["figures"]:
            continue
        assert points(drawn[f"{name}.png"]) == want, name
        checked.append(name)
    assert len(checked) >= 12, checked


def _identical_lines(axes) -> list[str]:
    bad = []
    for ax in axes:
        lines = [(x, y, label) for x, y, _, _, label in ax["lines"] if len(x) >= 2]
        for i, (x, y, label) in enumerate(lines):
            for x2, y2, label2 in lines[i + 1 :]:
                if x.shape == x2.shape and np.array_equal(x, x2) and np.array_equal(y, y2):
                    bad.append(f"{label} = {label2}")
    return bad


def test_no_line_of_a_quick_figure_lies_hidden_under_another(quick_reproduction):
    drawn = quick_reproduction["drawn"]
    figures = [f for e in quick_reproduction["results"]["experiments"].values() for f in e["figures"]]
    assert len(figures) >= 16 and all(f in drawn for f in figures)
    assert {f: _identical_lines(drawn[f]) for f in figures if _identical_lines(drawn[f])} == {}


NUMBER = re.compile(r"(?<![\w.])\d+\.\d+")


def test_the_numbers_of_the_quick_titles_are_written_as_a_person_writes_them(quick_reproduction):
    drawn = quick_reproduction["drawn"]
    figures = [f for e in quick_reproduction["results"]["experiments"].values() for f in e["figures"]]
    long = [
        (f, t)
        for f in figures
        for t in (ax["title"] for ax in drawn[f])
        for x in NUMBER.findall(t)
        if len(x.replace(".", "").lstrip("0")) > 4
    ]
    assert long == []


def test_a_number_is_written_exactly_in_few_digits_or_as_a_unit_fraction():
    assert [number(x) for x in (0.03, 0.15, 50.0, 1.32, 1 / 30, 1 / 15, 2 / 3)] == [
        "0.03",
        "0.15",
        "50",
        "1.32",
        "1/30",
        "1/15",
        "0.67",
    ]


def test_a_scatter_shows_the_runs_whose_colour_value_is_zero(tmp_path, monkeypatch):
    """A still-air run (wind 0) is a point like any other (the colour once read 0 as missing)."""
    import pyco.reproduce.figures as F

    seen = {}

    def keep(fig, path):
        seen["offsets"] = [np.asarray(c.get_offsets(), float) for c in fig.axes[0].collections]
        seen["colours"] = [np.ma.filled(np.ma.asarray(c.get_array(), float), np.nan) for c in fig.axes[0].collections]

    monkeypatch.setattr(F, "save_figure", keep)
    rows = [{"k": 10.0 * i, "z": 0.4 * i, "w": w} for i, w in enumerate((-3.0, 0.0, 3.0), start=1)]
    d = {"rows": rows, "x": "k", "y": "z", "colour": "w", "xlabel": "K", "ylabel": "z"}
    scatter(tmp_path, "s", d, "t")
    (offsets,), (colours,) = seen["offsets"], seen["colours"]
    assert len(offsets) == 3 and np.all(np.isfinite(colours)) and list(colours) == [-3.0, 0.0, 3.0]


def test_two_identical_lines_are_drawn_once_with_both_labels(tmp_path, monkeypatch):
    import pyco.reproduce.figures as F
    from pyco.plots import figure_rows

    seen = {}
    monkeypatch.setattr(F, "save_figure", lambda fig, path: seen.update(lines=list(fig.axes[0].get_lines())))
    fig, (ax,) = figure_rows(1)
    xs = np.linspace(0, 1, 5)
    ax.plot(xs, 2 * xs, label="analysis")
    ax.plot(xs, 2 * xs, label="with the saturation")
    ax.plot(xs, 3 * xs, label="ours")
    ax.legend()
    save(fig, tmp_path, "f")
    labels = [ln.get_label() for ln in seen["lines"]]
    assert labels == ["analysis; the same line: with the saturation", "ours"]
    assert not math.isnan(seen["lines"][0].get_ydata()[1])
