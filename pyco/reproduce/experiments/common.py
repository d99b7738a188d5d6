"""What several experiments share: a scenario's settings, a converged sweep, the loop's analysis line."""

from __future__ import annotations

from ...fitting import linear_fit
from ..compare import compare_fit, describe_fit, enough, fit_line, variant
from ..context import SCENARIOS, column, failed
from ..paper import paper

#: the winds of a detection or hover sweep with --quick
WINDS_QUICK = "[-3.0, 0.0, 3.0]"


def settings(path, overrides=()) -> dict:
    """The tables of a scenario file as written (the file is the one source of the settings)."""
    from ... import scenario as sc

    scn = sc.load(path, overrides)
    keep = ("plant", "observer", "controller", "covariance", "detector", "adaptive", "supervisor")
    out: dict = {
        "scenario": str(path.relative_to(SCENARIOS.parent)) if path.is_relative_to(SCENARIOS.parent) else str(path)
    }
    for t in keep:
        if t in scn.raw:
            out[t] = dict(scn.raw[t])
    if overrides:
        out["overrides"] = list(overrides)
    return out


def key_label(path, key: str) -> str:
    """``key``'s last name with its unit, for a colour bar: a plant parameter's unit is the FMU's."""
    from ... import scenario as sc
    from ...fmu import read_description
    from ...scenario.load import resolve_fmu

    name = key.split(".")[-1]
    if not key.startswith("plant.parameters."):
        return name
    md = read_description(resolve_fmu(sc.load(path)))
    var = next((v for v in md.modelVariables if v.name == name), None)
    unit = var and (var.unit or (var.declaredType.unit if var.declaredType else None))
    return f"{name} [{unit}]" if unit else name


def swept_keys(rows) -> list[str]:
    """The swept settings of sweep rows (dotted keys, and the seed)."""
    return [k for k in rows[0] if "." in k or k == "seed"] if rows else []


def ab(line) -> dict | None:
    """A predicted line (``slope``/``intercept``) as a fit dict, for the figures."""
    return None if line is None else {"a": line.slope, "b": line.intercept}


def converged_fit(rows) -> dict:
    """The fit z = a K + b over the converged rows of a sweep (at least MIN_FIT_POINTS points)."""
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    return enough(linear_fit(column(ok, "converged_gain"), column(ok, "converged_height")))


def half_rho_cd_a(path) -> float:
    """The plant's 1/2 rho C_D A of a scenario (its parameters over the FMU's defaults), N s^2/m^2."""
    from ... import scenario as sc
    from ...fmu import FmuPlant
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    plant = FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters)
    return 0.5 * plant.parameter("rho") * plant.parameter("C_D") * plant.parameter("A")


def drag_setup(path) -> dict:
    """The setup keywords of a row whose only possible departure from the paper is the drag: none when the
    scenario's 1/2 rho C_D A is the simulation section's, else a variant naming both."""
    ours, theirs = half_rho_cd_a(path), paper("simulation.half_rho_cd_a")
    if abs(ours - theirs) <= 1e-9 * theirs:
        return {}
    return variant(
        f"1/2 rho C_D A = {ours:.3g}",
        f"the scenario's drag (its rho, C_D and A over the FMU's defaults) is not the {theirs:g} N s^2/m^2 "
        f"the paper's section '{paper('simulation.section')}' states for all its simulations",
    )


def thrust_loop_line(path, heights, theta_ref=0.0, axis="z", wind=0.0):
    """The analysis' edge-of-oscillation line of a scenario's loop (period, delay in samples, drag)."""
    from ... import scenario as sc
    from ...analysis import edge_of_oscillation_line
    from ...fmu import FmuPlant
    from ...scenario.load import resolve_fmu

    scn = sc.load(path)
    T = scn.controller.period or scn.observer.period
    n = int(round(scn.observer.delay / T))
    plant = FmuPlant(resolve_fmu(scn), parameters=scn.plant.parameters)
    drag = 0.5 * plant.parameter("rho") * plant.parameter("C_D") * plant.parameter("A") / plant.parameter("m")
    return edge_of_oscillation_line(heights, T, n, drag=drag, theta_ref=theta_ref, axis=axis, wind=wind)


def converged_numbers(
    rows,
    path,
    title,
    paper_fit,
    predicted=None,
    *,
    colour="plant.parameters.wind_mean",
    xlabel="gain K at convergence [m/s]",
    section="",
    unit_a="s",
    quick=False,
    setup=None,
) -> dict:
    """The record of a hover sweep: the converged (K, z), their fit beside the paper's and the analysis'.

    ``setup``: the keywords of the rows against the paper's fit (:func:`~pyco.reproduce.compare.variant`;
    none: the paper's setup).
    """
    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    fit = converged_fit(rows)
    fails = failed(
        rows,
        lambda r: r.get("stop_reason") == "converged",
        swept_keys(rows),
        lambda r: "did not converge" if r["stop_reason"] != "error" else "the run failed",
    )
    comps = compare_fit("ours against the paper", fit, paper_fit, unit_a, **(setup or {}))
    if predicted is not None:
        line = [predicted.slope, predicted.intercept]
        comps += compare_fit("ours against the loop's analysis", fit, line, unit_a, what="analysis", **(setup or {}))
    return {
        "title": title,
        "section": section,
        "comparisons": comps,
        "failed": fails,
        "fits": {"converged height = a K + b": fit},
        "settings": settings(path),
        "notes": "",
        "_converged": {
            "fit": fit,
            "paper_fit": paper_fit,
            "predicted": predicted,
            "ok": len(ok),
            "runs": len(rows),
            "failed": len(fails),
        },
        "_quick": quick,
        "_data": {
            "rows": ok,
            "fit": fit,
            "paper_fit": paper_fit,
            "x": "converged_gain",
            "y": "converged_height",
            **_colours(path, colour),
            "xlabel": xlabel,
            "ylabel": "height z [m]",
            "predicted": ab(predicted),
        },
    }


def _colours(path, colour) -> dict:
    return {"colour": colour, "colour_label": key_label(path, colour) if colour else None}


def converged_prose(rec: dict) -> list[str]:
    """The sentences of :func:`converged_numbers`: the fit, the analysis' line, how many converged."""
    c = rec["_converged"]
    fit, predicted = c["fit"], c["predicted"]
    out = [describe_fit("Converged gain and height", fit, c["paper_fit"], quick=rec["_quick"])]
    if predicted is not None:
        out.append(
            f"The stability analysis of this loop predicts {fit_line(predicted)} "
            f"(critical gain K* over the same heights); our slope is "
            f"{fit['a'] / predicted.slope:.2f} times that."
            if fit.get("a") is not None
            else f"The stability analysis of this loop predicts {fit_line(predicted)}."
        )
    n_fail = c["failed"]
    out.append(f"{c['ok']} of {c['runs']} runs converged" + (f"; {n_fail} did not (listed below)." if n_fail else "."))
    return out
