"""The horizontal (theta_x) loop in hover with an adaptive gain K_x (the paper's appendix)."""

from __future__ import annotations

from ..compare import compare_fit
from ..context import PAPER
from ..figures import scatter
from ..paper import paper
from .common import converged_numbers, converged_prose, thrust_loop_line

NAME = "horizontal_hover"
PATH = PAPER / "horizontal_hover.toml"
QUICK = ["sweep.plant.parameters.z0=[5.0, 20.0, 50.0]"]


def run(ctx) -> dict:
    heights = [5.0, 20.0, 50.0] if ctx.quick else [5.0, 10.0, 20.0, 30.0, 40.0, 50.0]
    pred = thrust_loop_line(PATH, heights, axis="x")
    return {"quick": ctx.quick, "pred": pred, "rows": ctx.sweep(NAME, PATH, quick_overrides=QUICK)["rows"]}


def numbers(data) -> dict:
    from ... import scenario as sc

    rec = converged_numbers(
        data["rows"],
        PATH,
        "Horizontal (theta_x) loop in hover with adaptive gain K_x",
        None,
        data["pred"],
        colour="plant.parameters.z0",
        xlabel="gain K_x at convergence [m/s]",
        section=paper(NAME)["section"],
        quick=data["quick"],
    )
    T = sc.load(PATH).observer.period
    fit = rec["fits"]["converged height = a K + b"]
    rec["comparisons"] += compare_fit(
        "ours against the paper's law z = K_x T / 2 (no delay)", fit, [T / 2, 0.0], what="analytic"
    )
    rec["_period"] = T
    return rec


def prose(rec) -> list[str]:
    out = converged_prose(rec)
    T, pred = rec["_period"], rec["_converged"]["predicted"]
    fit = rec["fits"]["converged height = a K + b"]
    if fit.get("a") is not None:
        out.append(
            f"The paper's law z = K_x T / 2 is the ZOH loop without delay (slope {T / 2:g}); our loop has the "
            f"delay of the scenario, and its own analysis gives slope {pred.slope:.4f}, {pred.slope / (T / 2):.1f} "
            f"times the no-delay law: our measured slope {fit['a']:.4f} is {fit['a'] / pred.slope:.2f} times the "
            "analysis' and is to be read against it, not against the paper's law."
        )
    return out


figure = scatter
