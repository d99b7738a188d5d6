"""The paper's scoring of the robot fits (pyco.reproduce.scoring) and the outer loop's margin
against P for two covariance windows (pyco.analysis.saturation.best_margin).

References are computed here: the instants are selected by hand from the time series, the
line by ``numpy.linalg.lstsq``, the errors with :mod:`statistics`; the outer loop's phase
from its complex transfer function ``L(j w)`` on a dense grid.
"""

import csv
import statistics

import numpy as np
import pytest

from pyco import scenario as sc
from pyco.reproduce.scoring import Rule, sample_mask, scored_fit, scored_instants

T = 1 / 15


def _series(n, *, z, gain, cov_ref=0.05, cov, phase=0.0, extra_rows=True):
    """A run's time series with sample rows at k T and, if ``extra_rows``, a row between each two
    (a delayed value arriving: it repeats the last sample's gain and covariance)."""
    t = np.arange(n) * T
    cols = {"time": t, "z": np.asarray(z, float), "gain": np.asarray(gain, float), "cov": np.asarray(cov, float)}
    cols["cov_error"] = cov_ref - cols["cov"]
    cols["phase"] = np.full(n, float(phase))
    if not extra_rows:
        return cols
    out = {}
    for k, v in cols.items():
        mid = t + 0.75 * T if k == "time" else v
        out[k] = np.ravel(np.column_stack([v, mid]))
    return out


def _lstsq(K, Z):
    A = np.column_stack([K, np.ones(len(K))])
    (a, b), *_ = np.linalg.lstsq(A, np.asarray(Z, float), rcond=None)
    return a, b


def test_sample_mask_keeps_one_row_per_sample_instant():
    ts = _series(30, z=np.ones(30), gain=np.ones(30), cov=np.zeros(30))
    m = sample_mask(ts["time"], T)
    assert m.sum() == 30
    assert np.allclose(np.diff(ts["time"][m]), T)


def test_every_instant_in_the_band_counts_not_one_point_per_run():
    rng = np.random.default_rng(3)
    n = 600
    # a run that hunts: the covariance swings through its set point and never settles
    hunt_cov = 0.05 + 0.04 * np.sin(2 * np.pi * np.arange(n) * T / 22.0)
    hunt = _series(n, z=2.0 + 0.1 * rng.standard_normal(n), gain=1.2 + 0.3 * rng.standard_normal(n), cov=hunt_cov)
    # a run that settles on its set point after a rise
    settle_cov = np.where(np.arange(n) < 200, np.linspace(0, 0.05, n), 0.05 + 0.002 * rng.standard_normal(n))
    settle = _series(n, z=4.5 + 0.05 * rng.standard_normal(n), gain=5.0 + 0.2 * rng.standard_normal(n), cov=settle_cov)
    fit = scored_fit([hunt, settle], Rule(epsilon=0.005), T)

    # the reference: the sample instants with |e_cov| < 0.005, picked by hand
    K, Z, counts = [], [], []
    for run in (hunt, settle):
        c = 0
        for i in range(0, len(run["time"]), 2):  # the sample rows (every other row)
            if abs(run["cov_error"][i]) < 0.005:
                K.append(run["gain"][i])
                Z.append(run["z"][i])
                c += 1
        counts.append(c)
    assert fit["n"] == len(K) == sum(counts)
    assert fit["per_run"] == counts
    assert counts[0] > 0 and counts[1] > counts[0]  # the hunting run is scored too
    a, b = _lstsq(K, Z)
    assert fit["a"] == pytest.approx(a, rel=1e-9)
    assert fit["b"] == pytest.approx(b, rel=1e-9)
    res = [abs(z - (a * k + b)) for k, z in zip(K, Z, strict=True)]
    assert fit["median_ae"] == pytest.approx(statistics.median(res), rel=1e-9)
    assert fit["mae"] == pytest.approx(statistics.fmean(res), rel=1e-9)


def test_the_outdoor_band_and_the_landing_phase():
    n = 300
    cov = np.linspace(0.0, 0.08, n)
    ts = _series(n, z=np.linspace(3, 1, n), gain=np.linspace(4, 1, n), cov=cov, extra_rows=False)
    K, Z = scored_instants(ts, Rule(cov_band=(0.005, 0.015)), T)
    sel = (cov >= 0.005) & (cov <= 0.015)
    assert np.array_equal(K, ts["gain"][sel]) and np.array_equal(Z, ts["z"][sel])
    ts["phase"][: 3 * n // 5] = 0.0
    ts["phase"][3 * n // 5 :] = 1.0
    K1, _ = scored_instants(ts, Rule(epsilon=0.01, phase=1), T)
    sel1 = (np.abs(ts["cov_error"]) < 0.01) & (ts["phase"] == 1.0)
    assert np.array_equal(K1, ts["gain"][sel1]) and 0 < len(K1) < (np.abs(ts["cov_error"]) < 0.01).sum()


def test_a_rule_needs_a_band():
    with pytest.raises(ValueError, match="needs epsilon or cov_band"):
        Rule()
    with pytest.raises(ValueError, match="lo <= hi"):
        Rule(cov_band=(0.02, 0.01))


def test_the_published_hover_scores_the_instants_a_run_flies(tmp_path):
    """A shortened hover of scenarios/paper/robot_hover.toml (the paper's setup): it does not stop as
    converged, and the scored instants are those of its time series file read here."""
    from pyco.paths import scenario_dir

    scn = sc.load(scenario_dir() / "paper" / "robot_hover.toml", ["run.end_time=80", "plant.parameters.z0=4.5"])
    r = sc.run(scn)
    assert r.stop_reason == "end_time"
    r.write(tmp_path)
    with open(tmp_path / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ts = {k: np.array([float(x[k]) for x in rows]) for k in ("time", "z", "gain", "cov", "cov_error")}
    K, Z = scored_instants(ts, Rule(epsilon=scn.supervisor.epsilon), scn.observer.period)
    ref = [
        (float(x["gain"]), float(x["z"]))
        for x in rows
        if abs(float(x["time"]) * 15 - round(float(x["time"]) * 15)) < 1e-6 and abs(float(x["cov_error"])) < 0.005
    ]
    assert len(ref) > 10
    assert list(zip(K.tolist(), Z.tolist(), strict=True)) == ref


def _phase_margin(w_grid, *, p, i, cov_ref, period, lag, window, sigma_slope):
    """The margin from L(j w) itself (the outer loop of pyco.analysis.saturation's docstring)."""
    s = 1j * w_grid
    W = window * period
    L = (2 * sigma_slope * cov_ref / s) * (p + i / (period * s)) * np.exp(-s * (lag + 1) * period)
    L = L * (1 - np.exp(-s * W)) / (s * W)
    below = w_grid < 2 * np.pi / W  # before the window's first notch
    mag, ph = np.abs(L[below]), np.unwrap(np.angle(L[below]))
    k = np.flatnonzero(mag < 1.0)[0]  # |L| falls through 1
    return (np.degrees(ph[k]) + 360.0) % 360.0 - 180.0  # the margin in (-180, 180]


@pytest.fixture(scope="module")
def outer_setup():
    from pyco.analysis.saturation import growth_slope
    from pyco.analysis.velocity import critical_gain, lag_samples
    from pyco.fmu import FmuPlant
    from pyco.paths import scenario_dir
    from pyco.scenario.load import resolve_fmu

    scn = sc.load(scenario_dir() / "paper" / "robot_hover.toml")  # the paper's setup: its period, delay, cov*
    T_, d = scn.observer.period, scn.observer.delay
    # the FMU's onboard lag, its drag left out
    kw = {"period": T_, "delay": d, "tau": FmuPlant(resolve_fmu(scn)).parameter("tau")}
    k = critical_gain(3.0, **kw)
    return {
        "cov_ref": scn.adaptive.cov_ref,
        "period": T_,
        "lag": lag_samples(d, T_),
        "sigma_slope": growth_slope(3.0, k.gain, **kw),
    }


def test_no_p_makes_the_margin_positive_with_45_samples_but_one_does_with_20(outer_setup):
    from pyco.analysis.saturation import best_margin, outer_loop_margin

    ps = np.arange(0.5, 15.0, 0.1)
    w = np.linspace(1e-4, 5.0, 100001)
    found = {}
    for window in (45, 20):
        p_best, loop = best_margin(ps, i=0.075, window=window, **outer_setup)
        found[window] = (p_best, loop.margin)
        ref = [_phase_margin(w, p=p, i=0.075, window=window, **outer_setup) for p in ps[::10]]
        ours = [outer_loop_margin(p=p, i=0.075, window=window, **outer_setup).margin for p in ps[::10]]
        assert np.allclose(ours, ref, atol=0.05)
        assert loop.margin >= max(ours) - 1e-12
    assert found[45][1] < 0 < found[20][1]
    assert 4.0 < found[20][0] < 8.0
