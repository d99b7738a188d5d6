"""Landing on the edge of oscillation (the paper's figure of the landing on the edge).

The paper's setup first (``scenarios/paper/edge_landing.toml``, literally: the landing starts at the
first hover covariance >= 0.2), the other readings of its start condition as tested hypotheses,
then pyco's three variants (``scenarios/paper/variants/edge_landing_safeguards.toml``: the adaptive
law with the landing I the descent needs, its feed-forward, the exponential gain)."""

from __future__ import annotations

import numpy as np

from ...fitting import linear_fit
from ...plots import figure_rows
from ..compare import compare_fit, describe_fit, fit_line, variant
from ..context import PAPER, failed
from ..figures import fit_line_plot, save
from ..paper import paper
from .common import ab, settings, thrust_loop_line
from .setups import VARIANTS as VARIANT_DIR
from .setups import hypothesis, open_parameters

NAME = "edge_landing"
#: the paper's setup
PAPER_PATH = PAPER / "edge_landing.toml"
#: pyco's variants' scenario (the landing pyco flies)
PATH = VARIANT_DIR / "edge_landing_safeguards.toml"
REASON = (
    "with the paper's settings the landing does not start (a hover that regulates cov* = 0.05 does not "
    "reach 0.2) or the gain flips sign; pyco starts at |e_cov| < 0.005, ramps the set point, clips a "
    "negative covariance, and its drag is 0.0376"
)
QUICK = ["sweep.plant.parameters.z0=[5.0, 15.0, 30.0, 50.0]"]
#: the readings' reduced grid (--quick): a height that lands and one that does not with the paper's setup
QUICK_READINGS = ["sweep.plant.parameters.z0=[5.0, 30.0]"]
#: the readings --quick runs (the other readings only in the full reproduction, for its time), on QUICK_READINGS
READINGS_QUICK = ("the paper's setup",)
#: the markers' fits are split at this height (the paper's two slopes)
Z_SPLIT = 15.0
LANDED = ("final_landing", "touchdown")

#: the paper's setup and the other readings of its start condition:
#: (sweep folder, overrides of scenarios/paper/edge_landing.toml, setup label)
READINGS = {
    "the paper's setup": ("edge_landing", [], "the paper's setup"),
    "reading: the hover regulates cov* = 0.2": ("edge_landing_hover_cov02", ["adaptive.cov_ref=0.2"], "hypothesis"),
    "reading: the caption's start at cov >= 0.05": (
        "edge_landing_start_005",
        ["supervisor.start_cov=0.05"],
        "hypothesis",
    ),
}
#: pyco's three landing laws: (sweep folder, overrides of scenarios/paper/variants/edge_landing_safeguards.toml)
LAWS = {
    "adaptive law, landing I = 0.1": (
        "edge_landing_paper_law",
        ["adaptive.feedforward=false", "supervisor.landing_i=0.1"],
    ),
    "feed-forward": ("edge_landing_feed_forward", []),
    "exponential": ("edge_landing_exponential", ['supervisor.landing_method="exponential"']),
}
#: each law as a variant of the paper's setup (none of them runs the paper's literal settings): its name, why
VARIANTS = {
    "adaptive law, landing I = 0.1": "the paper's law, landing I = 0.1",
    "feed-forward": "feed-forward",
    "exponential": "exponential gain",
}
REASONS = {
    "adaptive law, landing I = 0.1": "the paper's adaptive law alone, but with the landing I raised to what the "
    "descent needs (supervisor.landing_i = 0.1) and pyco's start, ramp, clip and drag (" + REASON + ")",
    "feed-forward": "pyco's feed-forward of the descent (adaptive.feedforward), which the paper's law does not "
    "have (" + REASON + ")",
    "exponential": "the exponential gain schedule of Ho, de Croon et al., not this paper's law (" + REASON + ")",
}


def landing_markers(ctx, name, rows, eps):
    """(K, z, z0) where the landing phase has |e_cov| < eps (the paper's markers), and the landed runs."""
    ks, zs, z0s, n_runs = [], [], [], 0
    for r in rows:
        if r.get("stop_reason") not in LANDED:
            continue
        ts = ctx.timeseries(name, r["run_id"], ("z", "gain", "phase", "cov_error"))
        keep = (ts["phase"] == 1.0) & (np.abs(ts["cov_error"]) < eps) & (ts["z"] > 0.0)
        ks.append(ts["gain"][keep])
        zs.append(ts["z"][keep])
        z0s.append(np.full(int(keep.sum()), float(r.get("plant.parameters.z0", np.nan))))
        n_runs += 1
    K, Z, Z0 = (np.concatenate(a) if a else np.zeros(0) for a in (ks, zs, z0s))
    return K, Z, Z0, n_runs


def run(ctx) -> dict:
    """Each law's sweep and its markers; the analysis' lines at the landing's operating point and in hover."""
    from ... import scenario as sc

    scn = sc.load(PATH)
    eps = scn.supervisor.epsilon
    laws = {}
    todo = [
        (law, key, PAPER_PATH, ov, setup)
        for law, (key, ov, setup) in READINGS.items()
        if not ctx.quick or law in READINGS_QUICK
    ]
    todo += [(law, key, PATH, ov, f"variant: {law}") for law, (key, ov) in LAWS.items()]
    for law, key, path, ov, setup in todo:
        quick = QUICK if setup.startswith("variant") else QUICK_READINGS
        rows = ctx.sweep(key, path, quick_overrides=quick, overrides=ov)["rows"]
        K, Z, Z0, _ = landing_markers(ctx, key, rows, eps)
        laws[law] = {"rows": rows, "K": K, "Z": Z, "Z0": Z0, "setup": setup, "hover": _hover_state(ctx, key, rows)}
    heights = [5.0, 15.0, 30.0, 50.0] if ctx.quick else [5.0 * k for k in range(1, 11)]
    return {
        "quick": ctx.quick,
        "eps": eps,
        "laws": laws,
        "pred": thrust_loop_line(PATH, heights, theta_ref=scn.supervisor.landing_theta_ref),
        "pred_hover": thrust_loop_line(PATH, heights),
    }


def _hover_state(ctx, key, rows) -> list[dict]:
    """For each run that did not land: the largest covariance of its hover, its final height and gain."""
    out = []
    for r in rows:
        if r.get("stop_reason") in LANDED:
            continue
        ts = ctx.timeseries(key, r["run_id"], ("cov", "phase"))
        cov = ts["cov"][ts["phase"] == 0.0]
        out.append(
            {
                "z0": r.get("plant.parameters.z0"),
                "stop_reason": r.get("stop_reason"),
                "final_height": r.get("final_height"),
                "final_gain": r.get("final_gain"),
                "landing_started": bool((ts["phase"] > 0).any()),
                "max_hover_cov": float(np.max(cov)) if len(cov) else None,
            }
        )
    return out


def _law_numbers(law, d) -> tuple[dict, list[dict]]:
    rows, K, Z = d["rows"], d["K"], d["Z"]
    lo, hi = Z_SPLIT > Z, Z_SPLIT <= Z
    fails = [
        {**f, "why": f"{law}: {f['why']}"}
        for f in failed(
            rows, lambda r: r.get("stop_reason") in LANDED, ["plant.parameters.z0"], lambda r: "did not land"
        )
    ]
    summary = {
        "below_15m": linear_fit(K[lo], Z[lo]),
        "above_15m": linear_fit(K[hi], Z[hi]),
        "whole": linear_fit(K, Z),
        "landed": sum(r.get("stop_reason") in LANDED for r in rows),
        "runs": len(rows),
        "K": K,
        "Z": Z,
        "Z0": d["Z0"],
        "setup": d["setup"],
        "not_landed": d["hover"],
    }
    return summary, fails


def numbers(data) -> dict:
    p = paper(NAME)
    laws, comps, fails = {}, [], []
    for law, d in data["laws"].items():
        laws[law], f = _law_numbers(law, d)
        fails += f
        if law in VARIANTS:
            setup = variant(VARIANTS[law], REASONS[law])
        elif laws[law]["setup"] == "hypothesis":
            setup = hypothesis(law)
        else:
            setup = {}
        comps += compare_fit(law, laws[law]["whole"], p["fit"], **setup)
    pred = data["pred"]
    comps += compare_fit(
        "feed-forward against the landing loop's analysis",
        laws["feed-forward"]["whole"],
        [pred.slope, pred.intercept],
        what="analysis",
        **variant(VARIANTS["feed-forward"], REASONS["feed-forward"]),
    )
    summary = {law: {k: v for k, v in d.items() if k not in ("K", "Z", "Z0")} for law, d in laws.items()}
    return {
        "title": "Landing on the edge of oscillation: the paper's setup, its readings, and pyco's three laws",
        "section": p["section"],
        "comparisons": comps,
        "failed": fails,
        "fits": summary,
        "settings": {**settings(PAPER_PATH), "variants": settings(PATH)},
        "notes": f"Markers: the landing phase where |e_cov| < {data['eps']:g} (the paper's rule). The paper's "
        "setup and its readings run scenarios/paper/edge_landing.toml; the variants run "
        "scenarios/paper/variants/edge_landing_safeguards.toml: 'adaptive law, landing I = 0.1' is "
        "the adaptive law alone with the landing I the descent needs; 'feed-forward' multiplies the "
        "gain state by exp(theta* T) each period; 'exponential' schedules K = K_h exp(theta* t) "
        "after the hover (Ho, de Croon et al.). The scenario file says why each setting is chosen. "
        f"The paper's setup: {open_parameters(PAPER_PATH)}",
        "_edge": {"pred": pred, "pred_hover": data["pred_hover"], "quick": data["quick"]},
        "_data": {"laws": laws, "paper_fit": p["fit"], "predicted": ab(pred)},
    }


def prose(rec) -> list[str]:
    out = []
    for law, L in rec["fits"].items():
        if L["not_landed"]:
            out.append(_not_landed_sentence(law, L["not_landed"]))
        below, above, whole = L["below_15m"], L["above_15m"], L["whole"]
        ratio = above["a"] / below["a"] if above.get("a") and below.get("a") else None
        out.append(
            f"{law}: {L['landed']} of {L['runs']} runs landed; {fit_line(whole)} over {whole['n']} "
            f"markers; slope {below.get('a') or float('nan'):.3f} below 15 m and "
            f"{above.get('a') or float('nan'):.3f} above" + (f" (ratio {ratio:.2f})." if ratio else ".")
        )
    e, ff = rec["_edge"], rec["fits"]["feed-forward"]["whole"]
    out.append(
        f"The analysis of this loop predicts {fit_line(e['pred'])} at the landing's operating "
        f"point (v_z = theta* z) and {fit_line(e['pred_hover'])} in hover; the feed-forward "
        f"landing's slope is {ff['a'] / e['pred'].slope:.2f} times the landing prediction."
        if ff.get("a")
        else "No landing markers."
    )
    out.append(describe_fit("Feed-forward landing", ff, paper(NAME)["fit"], quick=e["quick"]))
    return out


def _not_landed_sentence(law: str, runs: list[dict]) -> str:
    """Why the runs of ``law`` did not land: the landing never started (the hover's largest covariance
    against the start condition), or it started and the run ended otherwise."""
    parts = []
    for r in runs:
        cov = f", largest hover covariance {r['max_hover_cov']:.3f} N/s" if r["max_hover_cov"] is not None else ""
        parts.append(
            f"z0 = {r['z0']:g} m: {'landing started' if r['landing_started'] else 'the landing never started'}"
            f"{cov}, ended '{r['stop_reason']}' at z = {r['final_height']:.1f} m with K = {r['final_gain']:.4g}"
        )
    return f"{law}, runs that did not land: " + "; ".join(parts) + "."


def figure(out, name, d, title) -> list[str]:
    laws = d["laws"]
    fig, axes = figure_rows(len(laws), height=3.2)
    for ax, (law, L) in zip(axes, laws.items(), strict=True):
        K, Z = np.asarray(L["K"]), np.asarray(L["Z"])
        if len(K):
            sc = ax.scatter(K, Z, c=np.asarray(L["Z0"]), cmap="viridis", s=3, rasterized=True)
            fig.colorbar(sc, ax=ax, label="z0 [m]")
        xs = np.linspace(0.0, (K.max() if len(K) else 1.0) * 1.05, 50)
        fit_line_plot(ax, xs, L["whole"], "k--", "ours")
        fit_line_plot(ax, xs, {"a": d["paper_fit"][0], "b": d["paper_fit"][1]}, "g:", "paper")
        fit_line_plot(ax, xs, d["predicted"], "r-.", "analysis")
        ax.set_ylabel("height z [m]", fontsize=8)
        ax.set_title(f"{law}: {L['landed']} of {L['runs']} landed", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    axes[-1].set_xlabel("gain K [m/s] (landing phase, |e_cov| < epsilon)")
    return save(fig, out, name)
