"""The stability analysis checked in the time domain: co-simulations of the master
with the plant FMUs (issue #5, time-domain half).

The analytic side (:mod:`pyco.analysis`) linearizes the FMU, discretizes it with
ZOH and puts the delay of ``d`` samples on the *command* (``u[k]`` acts from
``k + d``).  The master instead delays the *measurement*: the controller at sample
``k`` sees the theta sampled at ``k - d``.  For a linear SISO loop both give the
same characteristic polynomial, ``w^d (w - 1) + K T / z = 0`` at hover in vacuum,
so the thresholds must agree.

Decision stable / unstable (:func:`growth_rate`): the run starts at hover with a
tiny velocity (``1e-3`` m/s, so the loop stays linear: the height moves by less
than a millimetre) and the per-sample growth of the envelope is measured as
``(A_late / A_early)^(1 / n)`` with ``A`` the rms of ``v`` over a window of two
oscillation periods, ``n`` samples apart, the first window after the fast modes
(``|w| ~ 0.75``) have died out.  A run that ends early (NaN, touchdown), is not
finite or grows past 100 times its initial velocity is unstable (a large
oscillation pumps the height up until the loop is marginally stable: a limit
cycle that the ratio alone would call stable).  Close to the threshold
(``K = (1 +- 0.02) K_c``) the dominant pole is at ``|w| = 1 +- 0.0026`` for
``d = 5``, so over ~500 samples the envelope changes by a factor ``e^(+-1.3)``:
the decision is clear, and a bisection on ``K`` over such runs locates the
threshold to 1e-4 (measured: 4.9e-5 below the prediction, the bisection's
resolution).

References: :func:`pyco.analysis.critical_gain_discrete` (checked here against the
closed form ``K_c = 2 sin(pi / (2 (2d + 1))) z / T`` of the delayed integrator, from
``|w - 1| = K T / z`` and the phase condition on ``|w| = 1``) and
:func:`pyco.analysis.continuous_gains` (Pade-approximated delay).
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pyco import scenario as sc
from pyco.analysis import continuous_gains, critical_gain_discrete

VZ0 = 1e-3  # initial velocity (m/s): tiny, the loop stays linear
LINEAR_LIMIT = 100.0  # |v| / |v(0)| above which a run counts as diverged


def cosim(K, T, z, d=0, samples=600, horizontal=None):
    """Run the P loop at hover in vacuum (theta_ref = 0), ``d`` samples of delay.

    ``horizontal=(K_x, K_z)``: the planar plant, ``K`` ignored; the vertical loop
    holds the height with ``K_z``, the horizontal loop starts at ``vx = VZ0``.
    """
    raw = {
        "run": {"end_time": round(samples * T, 9), "seed": 0, "stop_on_touchdown": False},
        "plant": {"fmu": "VerticalQuadrotor", "parameters": {"rho": 0.0, "z0": z, "vz0": VZ0}},
        "observer": {"period": T, "delay": round(d * T, 12)},
        "controller": {"kind": "P", "gain": K, "theta_ref": 0.0},
    }
    if horizontal is not None:
        kx, kz = horizontal
        raw["plant"] = {
            "fmu": "PlanarQuadrotor",
            "parameters": {"rho": 0.0, "z0": z, "vz0": 0.0, "x0": 0.0, "vx0": VZ0},
        }
        raw["controller"]["gain"] = kz
        raw["horizontal"] = {"gain": kx, "theta_ref": 0.0}
    return sc.run(sc.from_dict(raw))


def growth_rate(r, T, signal="vz", skip=0, window=4):
    """Per-sample growth of the envelope of ``signal`` (sampled at ``T``): ``> 1`` unstable.

    ``(rms over the last window / rms over the window starting at skip)^(1/n)``, ``n``
    the samples between the two windows (rms over whole oscillations: independent
    of the phase, unlike the largest sample).  ``inf`` for a run that did not reach
    its end time, went non-finite or left the linear regime (``|v|`` above
    ``LINEAR_LIMIT`` times its initial value: then the oscillation pumps the height
    up until it is marginally stable, a limit cycle that the ratio would miss).
    """
    if r.stop_reason != "end_time":
        return math.inf
    _, v = r.at_samples(signal, T)
    if not np.all(np.isfinite(v)) or np.max(np.abs(v)) > LINEAR_LIMIT * abs(v[0]):
        return math.inf
    early = np.sqrt(np.mean(v[skip : skip + window] ** 2))
    late = np.sqrt(np.mean(v[-window:] ** 2))
    n = len(v) - window - skip
    return (late / early) ** (1.0 / n)


def is_stable(K, T, z, d, samples=600, skip=60, window=44):
    """The vertical loop at gain ``K`` settles (:func:`growth_rate` < 1)."""
    return growth_rate(cosim(K, T, z, d, samples=samples), T, skip=skip, window=window) < 1.0


def bisect_threshold(stable, lo, hi, iterations=12):
    """Bisection of the stability boundary with ``stable(lo)`` and not ``stable(hi)``."""
    assert stable(lo) and not stable(hi), "the bracket does not contain the threshold"
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if stable(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def delayed_integrator_gain(z, T, d):
    """Closed form: ``w^d (w - 1) + a = 0`` meets ``|w| = 1`` first at ``w = e^{i phi}``,
    ``phi = pi / (2d + 1)``, with ``a = |w - 1| = 2 sin(phi / 2)``; ``K = a z / T``."""
    return 2.0 * math.sin(math.pi / (2 * (2 * d + 1))) * z / T


# ------------------------------------------------------------- no delay: K_c = 2 z / T


@pytest.mark.parametrize("z", [2.0, 10.0])
@pytest.mark.parametrize("T", [0.02, 0.05])
def test_vacuum_hover_threshold_is_2z_over_T(z, T):
    """K = 0.9 (and 0.98) * 2z/T settles, 1.1 (and 1.02) * 2z/T diverges.  The only mode
    the gain moves is ``w = 1 - K T / z``: the measured growth must be ``|1 - 2 f|``
    (0.8, 0.96, 1.04, 1.2) to 1e-4."""
    kc = 2.0 * z / T
    assert_allclose(critical_gain_discrete(z, T, vz=0.0, drag=0.0).critical_gain, kc, rtol=1e-6)
    factors = (0.9, 0.98, 1.02, 1.1)
    rates = {}
    for f in factors:
        # 20 samples: the unstable run grows by 1.2^20 ~ 38 (|vz| < 0.04 m/s: still linear;
        # after 40 samples the oscillation has pumped the height up by ~1 % and slowed the growth)
        r = cosim(f * kc, T, z, samples=20)
        rates[f] = growth_rate(r, T)
    assert rates[0.98] < 1.0 < rates[1.02]
    assert_allclose([rates[f] for f in factors], [abs(1 - 2 * f) for f in factors], rtol=1e-4)


# ------------------------------------------------------------------ delay of d samples


@pytest.mark.parametrize("z, T, d", [(10.0, 0.03, 5), (2.0, 0.03, 5), (10.0, 0.03, 2)])
def test_delay_threshold_matches_discrete_prediction(z, T, d):
    """Bisection over co-simulations versus critical_gain_discrete(delay_samples=d)
    (tolerance 2 %, achieved ~0.1 %) and the continuous Pade prediction."""
    pred = critical_gain_discrete(z, T, vz=0.0, drag=0.0, delay_samples=d)
    kd = pred.critical_gain
    assert_allclose(kd, delayed_integrator_gain(z, T, d), rtol=1e-6)
    # window: two oscillations at the threshold (2 (2d + 1) samples each)
    kw = {"samples": 600, "skip": 60, "window": 4 * (2 * d + 1)}

    # the bracket: 2 % either side of the prediction
    assert is_stable(0.98 * kd, T, z, d, **kw)
    assert not is_stable(1.02 * kd, T, z, d, **kw)
    # ... and the delay matters: the no-delay threshold 2z/T is far off (the test can fail)
    assert not is_stable(0.5 * 2 * z / T, T, z, d, **kw)

    k_td = bisect_threshold(lambda k: is_stable(k, T, z, d, **kw), 0.8 * kd, 1.2 * kd)
    assert abs(k_td / kd - 1) < 0.02, (k_td, kd)
    assert abs(k_td / kd - 1) < 3e-4, (k_td, kd)  # what is achieved (bisection: 1e-4)

    # Continuous loop with the delay tau = d T (Pade 2).  The ZOH adds about T/2 of
    # delay, so the sampled loop's threshold is *lower*: about d / (d + 1/2) of it
    # (exact delay: K = pi z / (2 tau)); 9 % lower for d = 5, 21 % for d = 2.
    kc = continuous_gains(z, d * T, 2, drag=0.0, theta_ref=0.0).instability_gain
    assert k_td < kc
    if d >= 5:
        assert abs(k_td / kc - 1) < 0.15
    # with the hold's half sample added to the delay the continuous prediction is close
    # (the half sample is a first-order equivalence: 1 % off for d = 5, 2.4 % for d = 2)
    kh = continuous_gains(z, (d + 0.5) * T, 2, drag=0.0, theta_ref=0.0).instability_gain
    assert_allclose(k_td, kh, rtol=0.03)


def test_delay_growth_rate_matches_spectral_radius():
    """The measured envelope growth is the spectral radius of the analysis' loop, to
    2e-4 per sample (the rms windows are not whole periods away from the threshold);
    2 % of gain moves it by 2.6e-3."""
    z, T, d = 10.0, 0.03, 5
    pred = critical_gain_discrete(z, T, vz=0.0, drag=0.0, delay_samples=d)
    for f in (0.9, 0.98, 1.02, 1.05):
        K = f * pred.critical_gain
        rho = float(np.max(np.abs(pred.loop.poles(K))))
        measured = growth_rate(cosim(K, T, z, d, samples=600), T, skip=60, window=44)
        assert abs(measured - rho) < 2e-4, (f, measured, rho)


# ------------------------------------------------------------------- horizontal loop


@pytest.mark.parametrize("z, T", [(2.0, 0.05), (10.0, 0.02)])
def test_horizontal_threshold_is_2z_over_T(z, T):
    """Planar plant: the vertical loop holds the height (K_z = 0.25 * 2z/T, hover,
    vz0 = 0), the theta_x loop has K_x = 0.9 / 1.1 * 2z/T."""
    kc = 2.0 * z / T
    assert_allclose(critical_gain_discrete(z, T, vx=0.0, axis="x", drag=0.0).critical_gain, kc, rtol=1e-6)
    rates = {}
    for f in (0.9, 1.1):
        r = cosim(None, T, z, samples=20, horizontal=(f * kc, 0.25 * kc))
        assert np.max(np.abs(r["z"] - z)) < 1e-9  # the height is held
        rates[f] = growth_rate(r, T, signal="plant.vx")
    assert rates[0.9] < 1.0 < rates[1.1]
    assert_allclose([rates[0.9], rates[1.1]], [0.8, 1.2], rtol=1e-4)


def test_horizontal_threshold_with_delay():
    """theta_x loop with 5 samples of delay: stable at 0.98, unstable at 1.02 times
    critical_gain_discrete(axis="x", delay_samples=5); the vertical loop (same
    observer delay) at 0.3 of its own threshold."""
    z, T, d = 5.0, 0.03, 5
    kx = critical_gain_discrete(z, T, vx=0.0, axis="x", drag=0.0, delay_samples=d).critical_gain
    assert_allclose(kx, delayed_integrator_gain(z, T, d), rtol=1e-6)
    kz = 0.3 * critical_gain_discrete(z, T, vz=0.0, drag=0.0, delay_samples=d).critical_gain
    kw = {"signal": "plant.vx", "skip": 60, "window": 44}
    for f, stable in ((0.98, True), (1.02, False)):
        r = cosim(None, T, z, d, samples=600, horizontal=(f * kx, kz))
        assert np.max(np.abs(r["z"] - z)) < 1e-9
        assert bool(growth_rate(r, T, **kw) < 1.0) is stable, f
