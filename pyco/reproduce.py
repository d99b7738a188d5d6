"""``pyco reproduce``: every simulation result of the paper, with our numbers beside its.

Each experiment is a function that runs the paper's setting (a shipped scenario
under ``scenarios/`` -- most of them sweeps under ``scenarios/paper/`` -- or the
stability analysis), draws its figure and returns a record::

    {"title", "figure", "fit", "paper", "ours", "difference", "settings", "notes", "seconds"}

``report.md`` and ``results.json`` are rewritten (atomically) after every
experiment, so an interrupted reproduction keeps what it finished; the sweeps
inside resume from their finished runs.  ``--quick`` uses reduced grids.
"""
from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np

from .errors import PycoError
from .fmu import repo_root
from .paths import scenario_dir
from .results import jsonable, write_atomic
from .sweep import linear_fit, run_sweep

SCENARIOS = scenario_dir()
PAPER = SCENARIOS / "paper"
WINDS_QUICK = "[-3.0, 0.0, 3.0]"


class _NoMeter:
    def update(self, done):
        pass

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass


class Context:
    """What an experiment gets: the output folder, ``quick``, ``jobs`` and progress meters.

    ``progress``, if given, is a factory ``progress(desc, total, unit)`` of objects with
    ``update(done)`` and ``close()`` (the CLI's bar or plain lines); the library prints nothing.
    """

    def __init__(self, out: Path, quick: bool, jobs, progress=None):
        self.out, self.quick, self.jobs = out, quick, jobs
        self._progress = progress

    def meter(self, desc, total, unit):
        return self._progress(desc, total, unit) if self._progress is not None else _NoMeter()

    def sweep(self, name, scenario, quick_overrides=(), overrides=()):
        ov = list(overrides) + (list(quick_overrides) if self.quick else [])
        meter = None

        def progress(done, total):
            nonlocal meter
            if meter is None:
                meter = self.meter(name, total, "runs")
            meter.update(done)

        try:
            return run_sweep(scenario, self.out / name / "runs", jobs=self.jobs, overrides=ov, progress=progress)
        finally:
            if meter is not None:
                meter.close()


def _save(fig, path):
    from .plots import save_figure

    save_figure(fig, path)
    return path.name


def _num(rows, key):
    return np.array([float(r[key]) if r.get(key) not in (None, "") else np.nan for r in rows])


def _scatter_fit(ctx, name, rows, xkey, ykey, colour_key, fit, paper_fit, xlabel, ylabel, title):
    from .plots import _figure

    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    x, y = _num(rows, xkey), _num(rows, ykey)
    c = _num(rows, colour_key) if colour_key else None
    sc = ax.scatter(x, y, c=c, s=28, edgecolors="k", linewidths=0.3, **({"cmap": "coolwarm"} if colour_key else {}))
    if colour_key:
        fig.colorbar(sc, ax=ax, label=colour_key.split(".")[-1])
    xs = np.linspace(0, np.nanmax(x) * 1.05 if np.any(np.isfinite(x)) else 1, 50)
    if fit.get("a") is not None:
        ax.plot(xs, fit["a"] * xs + fit["b"], "k--", lw=1, label=f"ours: z = {fit['a']:.3f} K {fit['b']:+.2f}")
    if paper_fit:
        ax.plot(xs, paper_fit[0] * xs + paper_fit[1], "g:", lw=1.2,
                label=f"paper: z = {paper_fit[0]:g} K {paper_fit[1]:+g}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, ctx.out / f"{name}.png")


# --------------------------------------------------------------------------- experiments
def perfect_landing_thrust(ctx):
    """Thrust of a perfect constant-divergence landing versus height (the plant FMU's own
    right-hand side, solved for the thrust that gives a_z = c^4 z at v_z = -c^2 z)."""
    from .analysis import ModelExchange, default_fmu
    from .plots import _figure

    c2 = 0.1  # not stated in the paper; it reproduces the paper's 4.5 m reading
    zs = np.linspace(0.0, 10.0, 201)
    cases = {"vacuum": {"rho": 0.0}, "still air": {}, "wind -1 m/s": {"wind_mean": -1.0},
             "wind +1 m/s": {"wind_mean": 1.0}}
    curves = {}
    for label, par in cases.items():
        me = ModelExchange(default_fmu("z"), par)
        try:
            thrusts = []
            thrust = 9.81
            for z in zs:
                target = c2 * c2 * z
                for _ in range(30):  # Newton on der(vz)(thrust) = target
                    f0 = me.derivatives([z, -c2 * z], {"thrust": thrust})[1] - target
                    f1 = me.derivatives([z, -c2 * z], {"thrust": thrust + 1e-6})[1] - target
                    step = f0 / ((f1 - f0) / 1e-6)
                    thrust -= step
                    if abs(step) < 1e-12:
                        break
                thrusts.append(thrust)
            curves[label] = np.array(thrusts)
        finally:
            me.close()
    # the still-air height whose thrust equals the thrust with a -1 m/s wind at z = 0
    target = curves["wind -1 m/s"][0]
    still = curves["still air"]
    k = int(np.argmax(still >= target))
    reading = float(np.interp(target, still[max(k - 1, 0):k + 1], zs[max(k - 1, 0):k + 1])) if k else float("nan")
    fit = linear_fit(zs, curves["vacuum"])
    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    for (label, th), st in zip(curves.items(), ("r-", "k:", "b--", "g-.")):
        ax.plot(zs, th, st, label=label)
    ax.axhline(target, color="0.4", lw=0.8)
    ax.axvline(reading, color="0.4", lw=0.8)
    ax.set_xlabel("height z [m]")
    ax.set_ylabel("thrust u_z' [N]")
    ax.set_title(f"perfect constant-divergence landing, c^2 = {c2}", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    figure = _save(fig, ctx.out / "perfect_landing_thrust.png")
    return {
        "title": "Thrust versus height in a perfect constant-divergence landing",
        "figure": figure,
        "fit": {**fit, "of": "vacuum thrust = a z + b (expected a = m c^4 = 0.01, b = m g = 9.81)"},
        "paper": {"still_air_height_equivalent_to_wind_-1_at_0m": 4.5},
        "ours": {"still_air_height_equivalent_to_wind_-1_at_0m": reading,
                 "thrust_at_0m": {k: float(v[0]) for k, v in curves.items()},
                 "thrust_at_10m": {k: float(v[-1]) for k, v in curves.items()}},
        "difference": {"still_air_height_equivalent_to_wind_-1_at_0m": reading - 4.5},
        "settings": {"m": 1.0, "rho": 1.204, "C_D": 0.25, "A": 0.25, "c2": c2},
        "notes": "The paper does not state c^2 for this figure; c^2 = 0.1 reproduces its reading. "
                 "The thrusts are solved from the plant FMU's right-hand side (Model Exchange).",
    }


def root_locus(ctx):
    from . import analysis as st
    from .analysis import default_fmu

    fmu = default_fmu("z")
    drag, theta_ref = 0.5, -0.01
    discrete, continuous = [], []
    for z in (1.0, 10.0):
        plant = st.plant_at(z, theta_ref * z, drag, 0.0, "z", fmu)
        discrete.append(st.critical_gain_discrete(z, 0.03, vz=theta_ref * z, drag=drag, plant=plant))
        continuous.append(st.continuous_gains(z, 0.15, 2, drag=drag, theta_ref=theta_ref, plant=plant))
    figs = st.write_root_locus_plots(str(ctx.out), "z", discrete, continuous)
    ours = {"discrete_critical_gain": {f"z={r.z:g}": r.critical_gain for r in discrete},
            "discrete_2z_over_T": {f"z={r.z:g}": 2 * r.z / r.period for r in discrete},
            "continuous_onset_gain": {f"z={r.z:g}": r.onset_gain for r in continuous},
            "continuous_instability_gain": {f"z={r.z:g}": r.instability_gain for r in continuous}}
    onset10 = continuous[1].onset_gain
    return {
        "title": "Root loci: ZOH loop (T = 0.03 s) and continuous loop with a 0.15 s delay (Pade 2)",
        "figure": ", ".join(Path(f).name for f in figs),
        "fit": {"a": None, "b": None, "mae": None},
        "paper": {"discrete_critical_gain": "K = 2 z / T (66.7 at 1 m, 667 at 10 m)", "continuous_onset_gain_z10": 24.3},
        "ours": ours,
        "difference": {"continuous_onset_gain_z10": onset10 - 24.3,
                       "discrete_rel_to_2z_over_T": {k: ours["discrete_critical_gain"][k] / v - 1
                                                     for k, v in ours["discrete_2z_over_T"].items()}},
        "settings": {"period": 0.03, "delay": 0.15, "pade_order": 2, "drag_per_mass": drag, "theta_ref": theta_ref},
        "notes": "Plant linearized from the FMU (Model Exchange). The caption's 0.15 s delay reproduces the "
                 "paper's 24.3; the text's 0.03 s would give about 121.",
    }


def fixed_gain_landing(ctx):
    from . import scenario as sc

    scn = sc.load(SCENARIOS / "fixed_gain_landing.toml")
    r = sc.run(scn)
    s = r.summary()
    fig = r.plot(ctx.out / "fixed_gain_landing.png")
    del fig
    h = s.get("detection_height")
    return {
        "title": "Fixed-gain landing, K = 20, c^2 = 0.2, with the detection of self-induced oscillations",
        "figure": "fixed_gain_landing.png",
        "fit": {"a": None, "b": None, "mae": None},
        "paper": {"detection_height": 0.7},
        "ours": {"detection_height": h, "detection_time": s.get("detection_time"), "stop_reason": s["stop_reason"]},
        "difference": {"detection_height": None if h is None else h - 0.7},
        "settings": {k: scn[k] for k in ("plant", "observer", "controller", "covariance", "detector") if scn.has(k)},
        "notes": "The paper reads the onset at about 0.7 m from its figure; noise-free, our detection "
                 "fires at the first sample where cov and theta both exceed 0.01.",
    }


def _detection(ctx, name, scenario, title, paper, notes, quick=()):
    res = ctx.sweep(name, scenario, quick_overrides=[f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"] + list(quick))
    rows = res["rows"]
    fit = res["fit"] or linear_fit(_num(rows, "detection_gain"), _num(rows, "detection_height"))
    spreads = {}
    for k in sorted({r["controller.gain"] for r in rows}):
        h = _num([r for r in rows if r["controller.gain"] == k], "detection_height")
        h = h[np.isfinite(h)]
        spreads[f"K={k:g}"] = float(np.ptp(h)) if len(h) else None
    detected = int(np.sum(np.isfinite(_num(rows, "detection_height"))))
    figure = _scatter_fit(ctx, name, rows, "detection_gain", "detection_height", "plant.parameters.wind_mean",
                          fit, paper.get("fit"), "gain K", "detection height z [m]", title)
    ours = {"fit": [fit["a"], fit["b"]], "spread_over_winds": spreads, "detected": detected, "runs": len(rows)}
    diff = {}
    if paper.get("fit") and fit["a"] is not None:
        diff = {"a": fit["a"] - paper["fit"][0], "b": fit["b"] - paper["fit"][1]}
    return {"title": title, "figure": figure, "fit": fit, "paper": paper, "ours": ours, "difference": diff,
            "settings": {"scenario": str(Path(scenario).relative_to(repo_root()))}, "notes": notes,
            "rows": len(rows)}


def detection_p(ctx):
    return _detection(ctx, "detection_p", PAPER / "detection_p.toml",
                      "Detection height versus gain, P controller, wind -3 ... 3 m/s",
                      {"fit": [0.04, -0.1], "spread_over_winds": 0.5},
                      "Drag with the wind section's rho = 1.204, C_D = A = 0.25 (with 1/2 rho C_D A = 0.5 a "
                      "3 m/s wind overwhelms the K = 10 loop).")


def detection_pi(ctx):
    return _detection(ctx, "detection_pi", PAPER / "detection_pi.toml",
                      "Detection height versus gain, PI controller (I = 1)",
                      {"fit": None, "spread": "much tighter than with the P controller"},
                      "Compare the spread over the winds with detection_p.")


def detection_gusts(ctx):
    rec = _detection(ctx, "detection_gusts", PAPER / "detection_gusts.toml",
                     "Detection height versus gain in gusts (W = 4, a = 1) with propeller efficiency",
                     {"fit": None, "relation": "positive and linear, more spread at large gains"},
                     "b = c = 0.05 instead of the paper's 0.5, see below.")
    # the literal b = c = 0.5: how far does the vehicle get?
    from . import scenario as sc

    scn = sc.load(PAPER / "detection_gusts.toml", ["plant.parameters.efficiency_slope=0.5",
                                                   "plant.parameters.efficiency_offset=0.5",
                                                   "controller.gain=30.0"])
    s = sc.run(scn).summary()
    rec["ours"]["literal_b_c_0.5"] = {"stop_reason": s["stop_reason"], "end_time": s["end_time"]}
    rec["notes"] += (f" With the paper's b = c = 0.5 the efficiency max(u - b v_air u - c v_air, 0) vanishes once "
                     f"v_air >= about 2 m/s, which the gust alone exceeds: the K = 30 run ends with "
                     f"'{s['stop_reason']}' after {s['end_time']:.2f} s. We therefore use b = c = 0.05.")
    return rec


def _converged(ctx, name, scenario, title, paper, notes, quick, colour="plant.parameters.wind_mean",
               xlabel="gain K at convergence"):
    res = ctx.sweep(name, scenario, quick_overrides=quick)
    rows = res["rows"]
    fit = res["fit"]
    figure = _scatter_fit(ctx, name, rows, "converged_gain", "converged_height", colour, fit, paper.get("fit"),
                          xlabel, "height z [m]", title)
    conv = sum(1 for r in rows if r["stop_reason"] == "converged")
    diff = {"a": fit["a"] - paper["fit"][0], "b": fit["b"] - paper["fit"][1]} if paper.get("fit") and fit["a"] else {}
    return {"title": title, "figure": figure, "fit": fit, "paper": paper,
            "ours": {"fit": [fit["a"], fit["b"]], "converged": conv, "runs": len(rows)}, "difference": diff,
            "settings": {"scenario": str(Path(scenario).relative_to(repo_root()))}, "notes": notes}


def hover_adaptive(ctx):
    return _converged(ctx, "hover_adaptive", PAPER / "hover_adaptive.toml",
                      "Hover with adaptive gain: gain and height when the covariance reaches its set point",
                      {"fit": [0.06, -0.2]},
                      "P = 0.15, I = 0.02 and noise 0.005 1/s are our choices (the paper gives neither). Our gain "
                      "settles near the discretized loop's critical gain with the 5-sample delay (about 9.5 z), "
                      "hence a slope near 0.1 where the paper finds 0.06.",
                      ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]", f"sweep.plant.parameters.wind_mean={WINDS_QUICK}"])


def edge_landing(ctx):
    res = ctx.sweep("edge_landing", PAPER / "edge_landing.toml",
                    quick_overrides=["sweep.plant.parameters.z0=[5.0, 10.0, 20.0, 30.0]"])
    from .plots import _figure

    ks, zs, z0s = [], [], []
    finals = {}
    for r in res["rows"]:
        landed = r["stop_reason"] == "final_landing" and (r["final_height"] or 1e9) < 1.0
        finals[f"z0={r['plant.parameters.z0']:g}"] = ("landed" if landed else
                                                      f"failed ({r['stop_reason']} at z = {r['final_height']:.1f} m)")
        if not landed:
            continue
        ts = ctx.out / "edge_landing" / "runs" / "runs" / r["run_id"] / "timeseries.csv"
        t, cols = _read_csv(ts, ("z", "gain", "phase", "cov_error"))
        landing = cols["phase"] == 1.0
        if not np.any(landing):
            continue
        t0 = t[landing][0]
        keep = landing & (t > t0 + 10.0) & (cols["z"] > 0.3)
        keep &= np.arange(len(t)) % 10 == 0
        ks.append(cols["gain"][keep])
        zs.append(cols["z"][keep])
        z0s.append(np.full(int(keep.sum()), r["plant.parameters.z0"]))
    K, Z, Z0 = (np.concatenate(a) if a else np.zeros(0) for a in (ks, zs, z0s))
    fit = linear_fit(K, Z)
    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    sc_ = ax.scatter(K, Z, c=Z0, cmap="viridis", s=4)
    fig.colorbar(sc_, ax=ax, label="z0 [m]")
    xs = np.linspace(0, K.max() * 1.05 if len(K) else 1, 50)
    if fit["a"] is not None:
        ax.plot(xs, fit["a"] * xs + fit["b"], "k--", label=f"ours: z = {fit['a']:.3f} K {fit['b']:+.2f}")
    ax.plot(xs, 0.1 * xs + 0.1, "g:", label="paper: z = 0.1 K + 0.1")
    ax.set_xlabel("gain K")
    ax.set_ylabel("height z [m]")
    ax.set_title("landing on the edge of oscillation: gain versus height in the landing phase", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    figure = _save(fig, ctx.out / "edge_landing.png")
    return {"title": "Landing on the edge of oscillation from z0 = 5 ... 50 m", "figure": figure, "fit": fit,
            "paper": {"fit": [0.1, 0.1]}, "ours": {"fit": [fit["a"], fit["b"]], "runs": finals},
            "difference": {"a": fit["a"] - 0.1, "b": fit["b"] - 0.1} if fit["a"] is not None else {},
            "settings": {"scenario": "scenarios/paper/edge_landing.toml",
                         "samples": "landing phase, from 10 s after its start, every 10th sample, z > 0.3 m"},
            "notes": "The fit uses the runs that landed (final landing below 1 m). The gain must fall by c^2 = 5 % "
                     "per second during the descent; the paper's I = 0.005 cannot do that with a covariance near its "
                     "set point, so the landing uses I = 0.1 (hover: 0.02) and a 10 s set-point ramp; a negative "
                     "covariance counts as zero (far beyond the edge the oscillation changes mode and the covariance "
                     "changes sign, which would otherwise drive the gain up). Runs that did not land: "
                     f"{', '.join(k for k, v in finals.items() if v != 'landed') or 'none'}."}


def _read_csv(path, names):
    with open(path, newline="") as f:
        rd = csv.reader(f)
        header = next(rd)
        data = np.array([[float(v) for v in row] for row in rd])
    idx = {n: header.index(n) for n in names}
    return data[:, 0], {n: data[:, i] for n, i in idx.items()}


def horizontal_hover(ctx):
    from . import analysis as st

    rec = _converged(ctx, "horizontal_hover", PAPER / "horizontal_hover.toml",
                     "Horizontal (theta_x) loop in hover with adaptive gain K_x",
                     {"fit": None, "law": "K_x = 2 z / T (ZOH, no delay), the same as the vertical loop"},
                     "The vertical loop holds the height with a fixed gain 2; K_x adapts on cov(thrust_x, theta_x).",
                     ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]"], colour="plant.parameters.z0",
                     xlabel="gain K_x at convergence")
    kc = st.critical_gain_discrete(1.0, 0.03, delay_samples=5, axis="x").critical_gain
    rec["ours"]["critical_gain_per_metre_with_delay"] = kc
    rec["ours"]["slope_predicted_by_analysis"] = 1.0 / kc
    return rec


def thrust_vs_stability(ctx):
    """Both height estimates in wind: thrust-based in a smooth fixed-gain landing,
    gain-based (z = a K + b, a and b fitted in still air) on the edge of oscillation."""
    from . import scenario as sc

    winds = [-3.0, -1.0, 0.0, 1.0, 3.0] if not ctx.quick else [-1.0, 0.0, 1.0]
    # thrust-based: a P landing at c^2 = 0.05 from 20 m, estimate averaged over 1 s
    thrust_err, gain_err = {}, {}
    edge_fit = thrust_cal = None
    samples = {}
    for w in [0.0] + [w for w in winds if w != 0.0]:
        scn = sc.load(PAPER / "edge_landing.toml", ["plant.parameters.z0=20.0", f"plant.parameters.wind_mean={w}"])
        r = sc.run(scn)
        landing = (r["phase"] == 1.0) & (r["z"] > 1.0) & (r["z"] < 15.0)
        t_land = r.time[landing]
        keep = landing & (r.time > (t_land[0] + 10.0 if len(t_land) else 0))
        if w == 0.0:
            edge_fit = linear_fit(r["gain"][keep], r["z"][keep])
        zhat = edge_fit["a"] * r["gain"][keep] + edge_fit["b"]
        gain_err[w] = float(np.mean(np.abs(zhat - r["z"][keep])))
        scn = sc.load(PAPER / "detection_p.toml", ["controller.gain=10.0", f"plant.parameters.wind_mean={w}",
                                                  "estimators.thrust=true"])
        r = sc.run(scn)
        m = (r["z"] > 2.0) & (r["z"] < 15.0)  # the smooth part of the landing, before the oscillation
        zt = np.convolve(r["z_hat_thrust"], np.ones(34) / 34, mode="same")  # 1 s average
        if w == 0.0:  # calibrate u_z / c^4 -> z in still air (the relation is nonlinear but invertible)
            thrust_cal = linear_fit(zt[m], r["z"][m])
        zc = thrust_cal["a"] * zt[m] + thrust_cal["b"]
        thrust_err[w] = float(np.mean(np.abs(zc - r["z"][m])))
        samples[w] = (r["z"][m][::20], zc[::20])
    from .plots import _figure

    plt, fig, axes = _figure(1, height=4.0)
    ax = axes[0]
    for w, (z, zt) in samples.items():
        ax.plot(z, zt, ".", ms=3, label=f"thrust-based, wind {w:+g}")
    ax.plot([0, 15], [0, 15], "k-", lw=0.8)
    ax.set_xlabel("true height z [m]")
    ax.set_ylabel("thrust-based estimate [m] (calibrated in still air)")
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    ax.set_title("thrust-based height in wind (1 s average); stability-based errors in results.json", fontsize=9)
    fig.tight_layout()
    figure = _save(fig, ctx.out / "thrust_vs_stability.png")
    return {"title": "Thrust-based versus stability-based height estimates under wind", "figure": figure,
            "fit": {**edge_fit, "of": "gain-based z = a K + b, still air"},
            "paper": {"claim": "wind distorts the thrust-based estimate; the stability-based one is hardly affected"},
            "ours": {"mae_thrust_based": thrust_err, "mae_gain_based": gain_err,
                     "thrust_calibration": [thrust_cal["a"], thrust_cal["b"]]},
            "difference": {"mae_ratio_thrust_over_gain": {w: thrust_err[w] / gain_err[w] if gain_err[w] else None
                                                          for w in thrust_err}},
            "settings": {"thrust_based": "P landing, K = 10, c^2 = 0.05, z0 = 20 m, 2 - 15 m, u_z/c^4 averaged "
                                         "over 1 s and calibrated linearly in still air",
                         "gain_based": "edge landing from 20 m, z = a K + b fitted in still air",
                         "winds": winds},
            "notes": "Both estimates are calibrated in still air and applied unchanged in every wind; errors are "
                     "mean absolute errors in m over 2 - 15 m (thrust-based) and 1 - 15 m of the landing phase "
                     "(gain-based)."}


def camera_hover_adaptive(ctx):
    from . import scenario as sc

    heights = [3.0, 4.0, 6.0, 8.0, 10.0] if not ctx.quick else [3.0, 6.0]
    rows = []
    for z0 in heights:
        scn = sc.load(SCENARIOS / "camera_hover_adaptive.toml", [f"plant.parameters.z0={z0}"])
        with ctx.meter(f"camera_hover_adaptive z0 = {z0:g} m", scn.run.end_time, "s") as meter:
            r = sc.run(scn, progress=meter.update)
        s = r.summary()
        r.write(ctx.out / "camera_hover_adaptive" / f"z0_{z0:g}", plot=False)
        rows.append({"z0": z0, "converged_gain": s.get("converged_gain"), "converged_height": s.get("converged_height"),
                     "stop_reason": s["stop_reason"]})
    fit = linear_fit(_num(rows, "converged_gain"), _num(rows, "converged_height"))
    figure = _scatter_fit(ctx, "camera_hover_adaptive", rows, "converged_gain", "converged_height", None, fit,
                          (0.81, 1.1), "gain K at convergence", "height z [m]",
                          "hover with adaptive gain, camera at 15 Hz, 0.4 s delay")
    return {"title": "Hover with adaptive gain, camera in the loop (15 Hz, processing delay)", "figure": figure,
            "fit": fit, "paper": {"fit": [0.81, 1.1], "median_ae": 0.28, "setting": "real AR drone, indoors"},
            "ours": {"fit": [fit["a"], fit["b"]], "median_ae": fit["median_ae"], "runs": rows},
            "difference": {"a": fit["a"] - 0.81, "b": fit["b"] - 1.1} if fit["a"] is not None else {},
            "settings": {"scenario": "scenarios/camera_hover_adaptive.toml", "heights": heights},
            "notes": "The paper's robot commanded a vertical velocity through the AR drone's own height loop "
                     "and had a 1 - 1.5 s delay; ours commands thrust with a 0.4 s delay and a 0.1 s low-pass, so "
                     "its loop reaches the edge of oscillation at a different gain per metre. The linear relation "
                     "is what carries over, not its slope."}


EXPERIMENTS = [
    ("perfect_landing_thrust", perfect_landing_thrust),
    ("root_locus", root_locus),
    ("fixed_gain_landing", fixed_gain_landing),
    ("detection_p", detection_p),
    ("detection_pi", detection_pi),
    ("detection_gusts", detection_gusts),
    ("hover_adaptive", hover_adaptive),
    ("edge_landing", edge_landing),
    ("horizontal_hover", horizontal_hover),
    ("thrust_vs_stability", thrust_vs_stability),
    ("camera_hover_adaptive", camera_hover_adaptive),
]


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items())
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return "-" if v is None else str(v)


def write_report(out: Path, records: dict, quick: bool, total: float, *, pending=(), interrupted=False,
                 reused=()) -> None:
    """``report.md``: one section per finished experiment; at its top, whether it is complete.

    ``pending`` lists the experiments not finished (``reused`` those taken from an earlier
    run): while the reproduction runs the
    report says it is in progress, after an interrupt that it was interrupted, and
    in both cases which experiments finished and which did not.
    """
    command = f"pyco reproduce{' --quick' if quick else ''} --out {out}"
    lines = ["# Reproduction of the paper's simulation results", ""]
    if pending:
        state = "interrupted" if interrupted else "in progress"
        lines += [f"**INCOMPLETE ({state})**: {len(records)} of {len(records) + len(pending)} experiments "
                  f"finished.", "",
                  f"- finished: {', '.join(records) or 'none'}",
                  f"- not finished: {', '.join(pending)}", "",
                  f"`{command}` resumes: finished experiments are reused, sweeps continue from their "
                  f"finished runs.", ""]
    again = f" ({len(reused)} of them reused from an earlier run in this folder)" if reused else ""
    lines += [f"`pyco reproduce{' --quick' if quick else ''}`: {len(records)} experiments{again} in {total:.1f} s "
              f"(ideal observer except the camera experiment).", ""]
    for name, rec in records.items():
        lines += [f"## {name}: {rec['title']}", ""]
        for fig in str(rec.get("figure", "")).split(", "):
            if fig:
                lines += [f"![{name}]({fig})", ""]
        fit = rec.get("fit") or {}
        if fit.get("a") is not None:
            of = fit.get("of", "z = a K + b")
            lines += [f"- fit ({of}): a = {fit['a']:.4f}, b = {fit['b']:+.3f} (mae {_fmt(fit.get('mae'))}, "
                      f"median {_fmt(fit.get('median_ae'))}, n = {fit.get('n')})"]
        lines += [f"- paper: {_fmt(rec.get('paper'))}", f"- ours: {_fmt(rec.get('ours'))}",
                  f"- difference: {_fmt(rec.get('difference'))}", f"- settings: {_fmt(rec.get('settings'))}",
                  f"- time: {rec['seconds']:.1f} s", "", rec.get("notes", ""), ""]
    write_atomic(out / "report.md", "\n".join(lines) + "\n")


def _reusable(out: Path, quick: bool) -> dict:
    """The finished records of an earlier reproduction in ``out`` made with the same settings."""
    from ._version import __version__

    try:
        old = json.loads((out / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(old, dict) or old.get("quick") != quick or old.get("pyco_version") != __version__:
        return {}
    records = old.get("experiments")
    if not isinstance(records, dict):
        return {}
    keep = {}
    for name, rec in records.items():
        figures = str(rec.get("figure", "")).split(", ") if isinstance(rec, dict) else []
        if isinstance(rec, dict) and "seconds" in rec and all((out / f).is_file() for f in figures if f):
            keep[name] = rec
    return keep


def reproduce(out, quick=False, jobs=None, only=None, log=print, *, fresh=False, progress=None) -> dict:
    """Run the experiments (all, or those in ``only``) into ``out``; returns their records.

    ``results.json`` and ``report.md`` are rewritten after every experiment; until the
    last one the report says at its top that it is incomplete.  An experiment that
    ``out`` already holds from a reproduction with the same ``quick`` and pyco version is
    reused unless ``fresh``.  On an interrupt (``KeyboardInterrupt``) the report says
    it was interrupted, with the experiments finished and not, and the interrupt is
    raised again.  ``progress`` is a meter factory (see :class:`Context`).
    """
    from ._version import __version__

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out, quick, jobs, progress)
    names = [name for name, _ in EXPERIMENTS if not only or name in only]
    earlier = {} if fresh else _reusable(out, quick)
    records = {}
    t_all = time.perf_counter()

    reused = []

    def save(pending, interrupted=False):
        total = time.perf_counter() - t_all
        write_atomic(out / "results.json", json.dumps({
            "quick": quick, "pyco_version": __version__, "seconds": total, "complete": not pending,
            "finished": list(records), "not_finished": list(pending), "reused": reused,
            "experiments": records}, indent=2) + "\n")
        write_report(out, records, quick, total, pending=pending, interrupted=interrupted, reused=reused)

    pending = list(names)
    try:
        for k, (name, fn) in enumerate(e for e in EXPERIMENTS if e[0] in names):
            if name in earlier:
                records[name] = earlier[name]
                reused.append(name)
                pending.remove(name)
                log(f"{name}: reused from {out / 'results.json'} ({earlier[name]['seconds']:.1f} s when it ran)")
                continue
            save(pending)
            log(f"{name} ({k + 1}/{len(names)}) ...")
            t0 = time.perf_counter()
            rec = fn(ctx)
            rec["seconds"] = time.perf_counter() - t0
            records[name] = jsonable(rec)
            pending.remove(name)
            log(f"{name}: {rec['seconds']:.1f} s")
    except KeyboardInterrupt:
        save(pending, interrupted=True)
        raise
    save([])
    return records
