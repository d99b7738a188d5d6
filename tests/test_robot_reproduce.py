"""The robot rows of ``pyco reproduce`` on the paper's setup are scored as the paper scores.

A short sweep of ``scenarios/paper/robot_hover.toml`` (the paper's setup; two heights, 80 s) goes through
the experiment's own code (:mod:`pyco.reproduce.experiments.robot_published`); the reference is
computed here from the ``timeseries.csv`` files the sweep kept, read with :mod:`csv`: every
sample instant with ``|cov_ref - cov| < 0.005``, the line by ``numpy.linalg.lstsq``, the errors
with :mod:`statistics`.  Scored over converged runs instead (one (K, z) per converged run), the
rows would have no line at all here: none of these short hovers converges.
"""

import csv
import statistics

import numpy as np
import pytest

from pyco.reproduce.context import Context
from pyco.reproduce.experiments import robot_published as published
from pyco.reproduce.experiments.robot import variant_path
from pyco.reproduce.paper import paper

QUICK = ("run.end_time=80.0", "sweep.plant.parameters.z0=[2.0, 4.5]")


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    ctx = Context(tmp_path_factory.mktemp("robot"), quick=True, jobs=1)
    data = published.published_run(ctx, "hover", "robot_hover", quick=QUICK)
    conv = ctx.sweep("conv", variant_path("robot_hover"), overrides=["adaptive.i=0.075", *QUICK[1:]])
    data_all = {"published": data, "kind": "indoor", "converging": conv["rows"]}
    return ctx, data, published.published_hover_numbers(data_all, "robot.indoor_hover")


def _reference(ctx, rows, eps=0.005, rate=15.0):
    K, Z, per_run = [], [], []
    for r in rows:
        with open(ctx.sweep_dir("hover") / "runs" / r["run_id"] / "timeseries.csv", newline="") as f:
            n = 0
            for x in csv.DictReader(f):
                k = float(x["time"]) * rate
                if abs(k - round(k)) < 1e-6 and abs(float(x["cov_ref"]) - float(x["cov"])) < eps:
                    K.append(float(x["gain"]))
                    Z.append(float(x["z"]))
                    n += 1
            per_run.append(n)
    return np.array(K), np.array(Z), per_run


def test_the_paper_setup_rows_are_the_fit_over_every_scored_instant(setup):
    ctx, data, res = setup
    K, Z, per_run = _reference(ctx, data["rows"])
    assert all(r["stop_reason"] == "end_time" for r in data["rows"])  # the paper's hover does not stop
    assert all(n > 0 for n in per_run) and len(K) > 10 * len(per_run)
    (a, b), *_ = np.linalg.lstsq(np.column_stack([K, np.ones(len(K))]), Z, rcond=None)
    e = np.abs(Z - (a * K + b))
    rows = {r["quantity"]: r for r in res["comparisons"]}
    lead = published.SETUP_LABEL
    assert rows[f"{lead}: slope a"]["ours"] == pytest.approx(a, rel=1e-9)
    assert rows[f"{lead}: intercept b"]["ours"] == pytest.approx(b, rel=1e-9)
    assert rows[f"{lead}: median absolute error of the fit"]["ours"] == pytest.approx(statistics.median(e), rel=1e-9)
    assert rows[f"{lead}: mean absolute error of the fit"]["ours"] == pytest.approx(statistics.fmean(e), rel=1e-9)
    p = paper("robot.indoor_hover")
    assert rows[f"{lead}: slope a"]["paper"] == p["fit"][0]
    assert rows[f"{lead}: median absolute error of the fit"]["paper"] == p["median_ae"]
    assert res["numbers"]["published"]["n"] == len(K)
    assert res["numbers"]["published"]["per_run"] == per_run


def test_the_hovers_that_do_not_converge_at_the_papers_i_are_failed_runs(setup):
    _, _, res = setup
    conv = res["numbers"]["converging"]
    bad = [f for f in res["failed"] if "the paper's I = 0.075" in f["why"]]
    assert len(bad) == conv["runs"] - conv["converged"] > 0
    assert {f["values"]["z0"] for f in bad} <= {2.0, 4.5}


def _csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _samples(ts, rate=15.0):
    k = ts["time"] * rate
    return np.abs(k - np.round(k)) < 1e-6


def test_the_fixed_gain_landings_mark_where_the_time_series_first_reaches_the_papers_covariance(tmp_path):
    from pyco.reproduce.experiments import robot_fixed_gain_landing as m

    ctx = Context(tmp_path, quick=True, jobs=1)
    rec = m.numbers(m.run(ctx))
    mark = paper("robot.fixed_gain_landing")["cov_mark"]
    for g in rec["_numbers"]["per_gain"]:
        (row,) = [r for r in ctx.sweeps[m.NAME][0] if float(r["controller.gain"]) == g["gain"]]
        ts = _csv(ctx.sweep_dir(m.NAME) / "runs" / row["run_id"] / "timeseries.csv")
        on = _samples(ts) & (ts["cov"] >= mark)
        if on.any():
            assert g["mark_height"] == pytest.approx(ts["z"][np.argmax(on)], abs=1e-12)
        else:
            assert g["mark_height"] is None and any(f["values"]["gain"] == g["gain"] for f in rec["failed"])
    assert [g["gain"] for g in rec["_numbers"]["per_gain"]] == paper("robot.fixed_gain_landing")["gains"]


def test_the_zoom_settles_where_its_time_series_says(tmp_path):
    from pyco.reproduce.experiments import robot_zoom as m

    ctx = Context(tmp_path, quick=True, jobs=1)
    rec = m.numbers(m.run(ctx))
    (row,) = ctx.sweeps[m.NAME][0]
    ts = _csv(ctx.sweep_dir(m.NAME) / "runs" / row["run_id"] / "timeseries.csv")
    on = _samples(ts)
    t, g, cov = ts["time"][on], ts["gain_state"][on], ts["cov"][on]
    n = rec["_numbers"]
    assert n["settled"] == pytest.approx(statistics.median(g[t >= t[-1] / 2].tolist()), rel=1e-12)
    assert n["t_set"] == pytest.approx(t[np.argmax(cov >= 0.05)], abs=1e-9)
    assert n["start_gain"] == paper("robot.zoom")["start_gain"] and g[0] == pytest.approx(n["start_gain"])
    rows = {r["quantity"]: r for r in rec["comparisons"]}
    assert rows["settled gain K' (median over the second half)"]["paper"] == paper("robot.zoom")["settled_gain"]
