"""The paper's robot experiments in simulation: the velocity-commanded loop's critical gain
and an adaptive-gain hover with the VelocityQuadrotor FMU.

Run from the repository root:  python docs/robot_study.py

Prints
  1. the slope z/K* of the critical gain against height for the robot's delays
     (1.0, 1.25, 1.5 s) at 15 Hz with the FMU's onboard time constant, beside the
     paper's real-drone fits, with its sensitivity to tau and to a theta filter;
  2. the same quantity for the thrust-controlled loop of the paper's simulations;
  3. the covariance cov(v_z', theta) a fixed gain produces, against K/K*, at a few
     heights (with the FMU's command saturation at 0.75 m/s);
  4. adaptive-gain hovers (cov* = 0.05, P = 2, I = 0.075) at those heights: where the
     gain settles relative to K* of the height actually flown.
  5. the adaptive outer loop's phase margin against P at I = 0.075 for the robot scenarios'
     45-sample covariance window and a 20-sample one (whether any P makes it positive).
Every number is computed here; nothing is typed in from a previous run.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pyco.analysis.velocity import continuous_critical_gain, critical_gain
from pyco.components.adaptive import AdaptiveGain
from pyco.components.covariance import CovarianceMonitor
from pyco.components.filters import LowPassFilter
from pyco.components.observer import IdealObserver
from pyco.components.velocity import VelocityController
from pyco.export import default_fmu_path
from pyco.fmu import FmuPlant
from pyco.master import Connection, Master, System

#: the paper's real-drone fits z = a K + b (section "Real-world Experiments")
PAPER_FITS = {"indoor hover": (0.81, 1.1), "indoor landing": (0.67, -0.2), "outdoor hover": (1.03, 1.4)}
#: the paper's robot loop: ~15 Hz images, 1-1.5 s delay, adaptive law settings
PERIOD = 1 / 15
DELAYS = (1.0, 1.25, 1.5)
COV_REF, P_GAIN, I_GAIN = 0.05, 2.0, 0.075
#: the paper's simulations (thrust-controlled): T = 0.03 s, delay 0.15 s
SIM_PERIOD, SIM_DELAY = 0.03, 0.15
#: this study's choices
HEIGHTS = (2.0, 3.5, 5.0)
WINDOWS = (20, 40)  # covariance window: the project's default, about one period
MARGIN_WINDOWS = (45, 20)  # the robot scenarios' window (3 s) and a shorter one
NOISE = 0.01  # std of theta noise in 1/s (excites the loop in hover)
HOVER_TIME, LATE = 240.0, 60.0
STUDY_DELAY = 1.0

FMU = default_fmu_path("VelocityQuadrotor", 2)


def plant_default(name):
    return FmuPlant(FMU).parameter(name)


TAU = plant_default("tau")
VZ_CMD_MAX = plant_default("vz_cmd_max")


def build(z0, *, gain0, adaptive, window, delay=STUDY_DELAY, filter_tau=0.0, seed=1):
    plant = FmuPlant(FMU, parameters={"z0": z0})
    C = Connection
    comps = [
        IdealObserver("observer", PERIOD, noise_std=NOISE, seed=seed),
        VelocityController("controller", PERIOD, gain=gain0, vz_cmd_max=plant.parameter("vz_cmd_max")),
        CovarianceMonitor("cov", PERIOD, window=window),
    ]
    meas = "observer.theta_z"
    cons = [
        C("observer.z", "plant.z"),
        C("observer.vz", "plant.vz"),
        C("plant.vz_cmd", "controller.vz_cmd"),
        C("cov.thrust", "controller.vz_cmd", PERIOD),
        C("cov.thrust_stamp", "controller.stamp", PERIOD),
        C("cov.theta_stamp", "observer.stamp", delay),
    ]
    if filter_tau:
        comps.append(LowPassFilter("filter", PERIOD, tau=filter_tau, unit="1/s"))
        cons.append(C("filter.x", "observer.theta_z"))
        meas = "filter.y"
    cons += [C("controller.theta", meas, delay), C("cov.theta", meas, delay)]
    if adaptive:
        comps.append(AdaptiveGain("adaptive", PERIOD, gain0=gain0, p=P_GAIN, i=I_GAIN, cov_ref=COV_REF))
        cons += [C("adaptive.cov", "cov.cov"), C("controller.gain", "adaptive.gain")]
    return System(plant, comps, cons)


def late(result, name):
    t, v = result.at_samples(name, PERIOD)
    return v[t > t[-1] - LATE]


def section_slopes():
    print(
        f"1. Critical gain of the velocity loop, K* = z / slope (T = 1/15 s, tau = {TAU:g} s from the FMU, ideal theta)"
    )
    print(
        f"   {'delay':>6} {'lag':>4} {'slope z/K*':>11} {'continuous':>11} {'osc. period':>12}"
        + "".join(f" {name + ' ' + str(a):>22}" for name, (a, _) in PAPER_FITS.items())
    )
    for d in DELAYS:
        k = critical_gain(1.0, period=PERIOD, delay=d, tau=TAU)
        kc, _ = continuous_critical_gain(1.0, d, tau=TAU)
        diffs = "".join(f" {k.slope - a:+11.3f} ({(k.slope - a) / a:+6.1%})" for a, _ in PAPER_FITS.values())
        print(f"   {d:6.2f} {k.lag:4d} {k.slope:11.3f} {1 / kc:11.3f} {k.oscillation_period:10.2f} s" + diffs)
    print("   (difference columns: ours - paper, relative to the paper's slope)")
    print("   sensitivity of the slope (delay 1.0 / 1.25 / 1.5 s):")
    for label, kw in (
        ("tau = 0 (ideal tracking)", dict(tau=0.0)),
        ("tau = 0.15 s", dict(tau=0.15)),
        ("tau = 0.6 s", dict(tau=0.6)),
        (f"tau = {TAU:g} s, theta filter 0.2 s", dict(tau=TAU, filter_tau=0.2)),
        (f"tau = {TAU:g} s, theta filter 0.5 s", dict(tau=TAU, filter_tau=0.5)),
    ):
        s = [critical_gain(1.0, period=PERIOD, delay=d, **kw).slope for d in DELAYS]
        print(f"     {label:36s} " + " / ".join(f"{v:.3f}" for v in s))
    lo, hi = (
        min(critical_gain(1.0, period=PERIOD, delay=d, tau=TAU).slope for d in DELAYS),
        max(critical_gain(1.0, period=PERIOD, delay=d, tau=TAU).slope for d in DELAYS),
    )
    paper = [a for a, _ in PAPER_FITS.values()]
    print(
        f"   predicted slopes {lo:.3f}-{hi:.3f} for the 1-1.5 s delay; the paper's real-drone "
        f"slopes span {min(paper):.2f}-{max(paper):.2f}"
    )


def section_thrust_loop():
    print("\n2. The thrust-controlled loop of the paper's simulations (K in m/s, slope in s)")
    k0 = critical_gain(1.0, period=SIM_PERIOD, command="acceleration")
    k1 = critical_gain(1.0, period=SIM_PERIOD, delay=SIM_DELAY, command="acceleration")
    print(f"   T = {SIM_PERIOD} s, no delay: z/K* = {k0.slope:.4f} s (= T/2)")
    print(
        f"   T = {SIM_PERIOD} s, delay {SIM_DELAY} s: z/K* = {k1.slope:.4f} s, oscillation period "
        f"{k1.oscillation_period:.2f} s"
    )
    vel = critical_gain(1.0, period=PERIOD, delay=STUDY_DELAY, tau=TAU)
    print(
        f"   velocity loop (delay {STUDY_DELAY} s) / thrust loop of the simulations: "
        f"{vel.slope:.3f} / {k1.slope:.4f} s = {vel.slope / k1.slope:.1f} per second -- a "
        "dimensionless slope against one in seconds"
    )
    for d in DELAYS:
        ka = critical_gain(1.0, period=PERIOD, delay=d, command="acceleration")
        print(
            f"   a thrust-controlled drone with the robot's timing (T = 1/15 s, delay {d} s): "
            f"z/K* = {ka.slope:.3f} s (2d/pi = {2 * d / math.pi:.3f} s), oscillation period "
            f"{ka.oscillation_period:.2f} s"
        )


def section_fixed_gain():
    print(
        f"\n3. cov(v_z', theta) of fixed gains (delay {STUDY_DELAY} s, |v_z'| <= {VZ_CMD_MAX:g} m/s, "
        f"theta noise {NOISE} 1/s; mean over the last {LATE:.0f} s of {HOVER_TIME:.0f} s)"
    )
    factors = (0.8, 0.9, 1.0, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0)
    for window in WINDOWS:
        print(f"   window {window} samples ({window * PERIOD:.2f} s)")
        print(f"   {'z0':>5} " + "".join(f"{f:>8.2f}K*" for f in factors) + "   K/K* at cov* = 0.05")
        ceilings = []
        for z0 in HEIGHTS:
            ks = critical_gain(z0, period=PERIOD, delay=STUDY_DELAY, tau=TAU).gain
            covs = []
            for f in factors:
                r = Master(build(z0, gain0=f * ks, adaptive=False, window=window)).run(HOVER_TIME)
                covs.append(float(np.mean(late(r, "cov.cov"))) if r.stop_reason == "end_time" else math.nan)
            cross = next((i for i, c in enumerate(covs) if c >= COV_REF), None)
            if cross is None:
                where = f"never (max {np.nanmax(covs):.4f})"
            elif cross == 0:
                where = f"<= {factors[0]}"
            else:  # linear interpolation between the grid points around the crossing
                f0, f1, c0, c1 = factors[cross - 1], factors[cross], covs[cross - 1], covs[cross]
                where = f"{f0 + (COV_REF - c0) * (f1 - f0) / (c1 - c0):.3f}"
            print(f"   {z0:5.1f} " + "".join(f"{c:10.4f}" for c in covs) + f"   {where}")
            ceilings.append(np.nanmax(covs) * z0)
        c = float(np.mean(ceilings))
        print(
            f"   largest covariance x height: {', '.join(f'{v:.3f}' for v in ceilings)} m2/s2 "
            f"(mean {c:.3f}): with the saturation cov* = {COV_REF} is out of reach above "
            f"z = {c / COV_REF:.1f} m"
        )


def section_adaptive():
    print(
        f"\n4. Adaptive-gain hover (cov* = {COV_REF}, P = {P_GAIN}, I = {I_GAIN}, K0 = 1 m, "
        f"delay {STUDY_DELAY} s; last {LATE:.0f} s of {HOVER_TIME:.0f} s)"
    )
    for window in WINDOWS:
        print(f"   window {window} samples")
        print(
            f"   {'z0':>5} {'z late':>12} {'K* (z)':>7} {'K late':>7} {'K/K*':>6} {'cov':>7} "
            f"{'|e|<.005':>8} {'|vz|max':>7} {'sat.':>5}  stop"
        )
        zs, ks = [], []
        for z0 in HEIGHTS:
            r = Master(build(z0, gain0=1.0, adaptive=True, window=window)).run(HOVER_TIME)
            z = late(r, "plant.z")
            kl = late(r, "adaptive.gain_state")
            cov = late(r, "cov.cov")
            vc = late(r, "controller.vz_cmd")
            zm = float(np.mean(z))
            kstar = critical_gain(zm, period=PERIOD, delay=STUDY_DELAY, tau=TAU).gain
            zs.append(zm)
            ks.append(float(np.mean(kl)))
            print(
                f"   {z0:5.1f} {z.min():5.2f}-{z.max():5.2f} {kstar:7.2f} {np.mean(kl):7.2f} "
                f"{np.mean(kl) / kstar:6.2f} {np.mean(cov):7.4f} "
                f"{np.mean(np.abs(COV_REF - cov) < 0.005):8.2f} "
                f"{np.max(np.abs(late(r, 'plant.vz'))):7.2f} "
                f"{np.mean(np.abs(vc) >= VZ_CMD_MAX * (1 - 1e-9)):5.2f}  {r.stop_reason}"
            )
        a, b = np.polyfit(ks, zs, 1)
        print(
            f"   fit over these {len(zs)} points: z = {a:.3f} K {b:+.3f} (paper indoor hover "
            f"{PAPER_FITS['indoor hover'][0]} K {PAPER_FITS['indoor hover'][1]:+.1f})"
        )


def section_outer_loop():
    """The adaptive outer loop's phase margin against P at the paper's I, for two covariance windows."""
    from pyco.analysis.saturation import best_margin, growth_slope, outer_loop_margin
    from pyco.analysis.velocity import lag_samples

    print(f"\n5. The outer loop's phase margin at I = {I_GAIN} (delay {STUDY_DELAY} s, linearized at 3 m)")
    loop = dict(period=PERIOD, delay=STUDY_DELAY, tau=TAU)
    k = critical_gain(3.0, **loop)
    setup = dict(cov_ref=COV_REF, period=PERIOD, lag=lag_samples(STUDY_DELAY, PERIOD))
    setup["sigma_slope"] = growth_slope(3.0, k.gain, **loop)
    ps = [round(0.5 + 0.1 * j, 1) for j in range(146)]
    for window in MARGIN_WINDOWS:
        p_best, best = best_margin(ps, i=I_GAIN, window=window, **setup)
        at_p = outer_loop_margin(p=P_GAIN, i=I_GAIN, window=window, **setup).margin
        verdict = "no P makes it positive" if best.margin < 0 else f"positive from some P (best P = {p_best:g})"
        print(
            f"   window {window} samples ({window * PERIOD:.2f} s): {at_p:+.1f} deg at P = {P_GAIN:g}, "
            f"at most {best.margin:+.1f} deg (P = {p_best:g}) over P = {ps[0]:g}-{ps[-1]:g}: {verdict}"
        )


if __name__ == "__main__":
    section_slopes()
    section_thrust_loop()
    section_fixed_gain()
    section_adaptive()
    section_outer_loop()
