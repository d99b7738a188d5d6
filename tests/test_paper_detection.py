"""The paper's P-controlled detection sweep (scenarios/paper/detection_p.toml) against an
independent simulation written here from the paper's equations and its stated parameters.

The paper (Section "Detection of Self-Induced Oscillations"): a ZOH model with T = 0.03 s,
1/2 rho C_D A = 0.5, m = 1 kg, a delay of 0.15 s; u' = m (g + K (theta* - theta)) with the
measurement theta delayed by the 0.15 s (5 samples); m dv/dt = u' + f_D - m g with
f_D = 1/2 rho C_D A v_air |v_air|, v_air = v_wind - v; detection at the first instant at which
the covariance of the thrust and theta over the previous 20 samples and theta both exceed
0.01; K in {10, 30, 50}, wind -3 ... 3 m/s, z0 = 20 m, v0 = -1 m/s, c^2 = 0.05.

Nothing of pyco is used for the reference: it integrates the plant with a fixed-step RK4 (4
steps per sample) for all 39 runs at once (NumPy arrays over the runs).  The one modelling
choice it shares with the scenario is the pairing of the covariance, stated in the scenario
file: each thrust (held over [t_k, t_k + T)) with theta captured at t_k + T, the first
measurement that reflects it, which reaches the robot one delay later.  A run that has not
detected by the scenario's end time (or has touched down, or climbed away) does not detect.

Pinned against the paper as well: its fit is z = 0.04 K - 0.1, which the reference gives
within the paper's one digit (the reference: 27 of 39 runs detect, z = 0.0416 K - 0.149 with
4 RK4 steps per sample; the issue's own independent simulation: 27 of 39, 0.041 K - 0.145).
"""

from __future__ import annotations

import numpy as np
import pytest

from pyco import scenario as sc
from pyco.paths import scenario_dir
from pyco.sweep import run_sweep

PATH = scenario_dir() / "paper" / "detection_p.toml"

# the paper's section "Simulation" (typed from the paper, not read from the scenario)
T, DELAY_SAMPLES, MASS, G, HALF_RHO_CDA = 0.03, 5, 1.0, 9.81, 0.5
GAINS, WINDS = (10.0, 30.0, 50.0), tuple(np.round(np.arange(-3.0, 3.0 + 1e-9, 0.5), 3))
Z0, V0, THETA_REF, WINDOW, THRESHOLD = 20.0, -1.0, -0.05, 20, 0.01
SUBSTEPS = 4


def _reference(end_time: float, climb_limit: float = 50.0):
    """Detection height of every (K, wind) run, NaN where it does not detect (independent)."""
    k, w = (a.ravel() for a in np.meshgrid(GAINS, WINDS, indexing="ij"))
    n_runs, n_steps = len(k), int(round(end_time / T))
    z, v = np.full(n_runs, Z0), np.full(n_runs, V0)
    thetas = np.empty((n_steps + 1, n_runs))  # theta(t_j) at every sample
    thrusts = np.empty((n_steps + 1, n_runs))  # thrust held over [t_j, t_j + T)
    height = np.full(n_runs, np.nan)
    alive = np.ones(n_runs, bool)

    def accel(v, u):
        air = w - v
        return (u + HALF_RHO_CDA * air * np.abs(air)) / MASS - G

    h = T / SUBSTEPS
    # the runs that stopped (touched down, climbed away) are masked; their overflow is harmless
    with np.errstate(over="ignore", invalid="ignore"):
        for n in range(n_steps + 1):
            thetas[n] = v / z
            measured = thetas[max(n - DELAY_SAMPLES, 0)]
            # pairs (thrust over [t_{j-1}, t_j), theta(t_j)) whose theta has arrived: j <= n - delay
            last = n - DELAY_SAMPLES
            if last - WINDOW + 1 >= 1:
                xs = thrusts[last - WINDOW : last]
                ys = thetas[last - WINDOW + 1 : last + 1]
                cov = ((xs - xs.mean(0)) * (ys - ys.mean(0))).sum(0) / (WINDOW - 1)
                hit = alive & (cov > THRESHOLD) & (measured > THRESHOLD)
                height[hit] = z[hit]
                alive &= ~hit
            if n == n_steps or not alive.any():
                break
            u = MASS * (G + k * (THETA_REF - measured))
            thrusts[n] = u
            for _ in range(SUBSTEPS):  # RK4 of dz = v, dv = a(v, u), u held (ZOH)
                a1 = accel(v, u)
                a2 = accel(v + 0.5 * h * a1, u)
                a3 = accel(v + 0.5 * h * a2, u)
                a4 = accel(v + h * a3, u)
                z = z + h * (v + h / 6 * (a1 + a2 + a3))
                v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            alive &= (z > 0.0) & (z < climb_limit)
    return k, w, height


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    scn = sc.load(PATH)
    # the scenario states the paper's parameters (one check of the file, the rest is the runs)
    p = scn.plant.parameters
    assert 0.5 * p["rho"] * p["C_D"] * p["A"] == HALF_RHO_CDA and p["m"] == MASS
    assert (scn.observer.period, scn.observer.delay) == (T, DELAY_SAMPLES * T)
    ref = _reference(scn.run.end_time)
    res = run_sweep(PATH, tmp_path_factory.mktemp("detection_p"), jobs=1)
    return ref, res["rows"]


def _fit(k, h):
    ok = np.isfinite(h)
    return np.polyfit(k[ok], h[ok], 1)


def test_the_same_runs_detect(both):
    (k, w, h), rows = both
    ref = {(float(a), float(b)) for a, b, c in zip(k, w, h, strict=True) if np.isfinite(c)}
    ours = {
        (float(r["controller.gain"]), round(float(r["plant.parameters.wind_mean"]), 3))
        for r in rows
        if r.get("detection_height") is not None
    }
    assert len(rows) == len(k) == 39
    assert ours == ref, f"only pyco: {sorted(ours - ref)}; only the reference: {sorted(ref - ours)}"


def test_the_detection_heights_and_the_fit_agree(both):
    (k, w, h), rows = both
    by = {(float(r["controller.gain"]), round(float(r["plant.parameters.wind_mean"]), 3)): r for r in rows}
    ours = np.array([by[(float(a), float(b))].get("detection_height") or np.nan for a, b in zip(k, w, strict=True)])
    # The detection height of a single run is sensitive: it is the first sample of a growing
    # oscillation at which both signals exceed their thresholds, and the reference itself moves
    # by up to 0.2 m at single runs (median 0.02 m) between 1, 2, 4, 8 and 16 RK4 steps per
    # sample (its fit by 0.0006 in the slope and 0.015 m in the intercept).  So the runs are
    # compared by their median difference, the line by the fit.
    ok = np.isfinite(ours) & np.isfinite(h)
    assert np.median(np.abs(ours[ok] - h[ok])) < 0.05
    a_ref, b_ref = _fit(k, h)
    a, b = _fit(k, ours)
    assert a == pytest.approx(a_ref, abs=0.003) and b == pytest.approx(b_ref, abs=0.06)
    # and the reference is the paper's line, which the paper gives to one digit (0.04 K - 0.1:
    # half a digit is 0.005 and 0.05 m; the intercept also moves by the reference's 0.015 m)
    assert a_ref == pytest.approx(0.04, abs=0.005) and b_ref == pytest.approx(-0.1, abs=0.065)
