"""The robot's experiments as the paper states them: its I = 0.075 and its scoring.

Shared by ``robot_hover``, ``robot_outdoor_hover`` and ``robot_landing``: a sweep of a
``scenarios/paper/robot_*.toml`` (the paper's cov* = 0.05, P = 2, I = 0.075; a
hover that never stops, a landing that starts at the first ``|e_cov| < 0.005``) and the
paper's fit over every scored instant (:mod:`pyco.reproduce.scoring`), with its median and
mean absolute errors, beside the paper's numbers.
"""

from __future__ import annotations

from ..compare import compare, compare_fit, variant
from ..context import PAPER, Context
from ..paper import paper
from ..scoring import Rule, scored_fit
from .common import settings

#: the columns the scoring reads
COLUMNS = ("z", "gain", "cov", "cov_error", "phase")
#: --quick: fewer heights, shorter hovers (a hover scored as the paper scores needs no convergence)
QUICK_HEIGHTS = [2.0, 5.0]
QUICK_END_TIME = 200.0
#: the setup's label in the rows
SETUP_LABEL = f"the paper's setup (I = {paper('robot.i'):g}, every scored instant)"


def rule(kind: str) -> Rule:
    """The paper's scoring rule: ``"indoor"`` (hover), ``"landing"`` or ``"outdoor"`` (hover)."""
    r = paper("robot")
    if kind == "indoor":
        return Rule(epsilon=r["epsilon"])
    if kind == "landing":
        return Rule(epsilon=r["epsilon"], phase=1.0)
    if kind == "outdoor":
        lo, hi = paper("robot.outdoor_hover")["marker_cov"]
        return Rule(cov_band=(lo, hi))
    raise ValueError(f"rule: expected indoor, landing or outdoor, got {kind!r}")


#: --quick overrides of a hover of the paper's setup
QUICK_HOVER = (f"run.end_time={QUICK_END_TIME!r}", f"sweep.plant.parameters.z0={QUICK_HEIGHTS}")


def flew(row) -> bool:
    """A hover of the paper's setup reached its goal when it flew its whole length (it has no other stop)."""
    return row.get("stop_reason") == "end_time"


def published_run(ctx: Context, name: str, scenario: str, *, quick=QUICK_HOVER, ok=None) -> dict:
    """The sweep of ``scenarios/paper/<scenario>.toml`` into ``<out>/<name>`` (``quick``: its --quick
    overrides; ``ok``: whether a run reached its goal, :meth:`Context.sweep`): rows, time series, period."""
    from ... import scenario as sc

    path = PAPER / f"{scenario}.toml"
    res = ctx.sweep(name, path, quick_overrides=list(quick), ok=ok)
    rows = res["rows"]
    series = [ctx.timeseries(name, r["run_id"], COLUMNS) for r in rows]
    scn = sc.load(path)
    return {"rows": rows, "series": series, "period": scn.observer.period, "path": path}


def published_fit(data: dict, kind: str) -> dict:
    """The paper's fit over the scored instants of a :func:`published_run`."""
    return scored_fit(data["series"], rule(kind), data["period"])


def published_rows(fit: dict, paper_key: str, errors=("median_ae", "mae")) -> list[dict]:
    """The rows of the paper's setup: slope, intercept, and the errors the paper gives."""
    p = paper(paper_key)
    from .robot import ERROR_NAMES

    rows = compare_fit(SETUP_LABEL, fit, p["fit"], "1")
    for e in errors:
        if e in p:  # the measure of the variants' rows of the same error: they share a line
            rows.append(compare(f"{SETUP_LABEL}: {ERROR_NAMES[e]}", fit.get(e), p[e], "m", measure=ERROR_NAMES[e]))
    return rows


def points(fit: dict, every: int = 1) -> list[dict]:
    """The scored instants as figure rows (``converged_gain``, ``converged_height``), every ``every``-th."""
    K, Z = fit["_points"]
    return [{"gain": k, "height": z} for k, z in zip(K[::every], Z[::every], strict=True)]


#: the P grid of the outer loop's margin (the paper's P = 2 is on it) and the covariance windows compared
P_GRID = [round(0.5 + 0.1 * k, 1) for k in range(146)]  # 0.5 ... 15.0
WINDOWS = (45, 20)


def margin_curves(path, i: float, p_paper: float, windows=WINDOWS) -> dict:
    """The outer loop's phase margin against P at ``i`` for each covariance window (in samples).

    ``{window: {"p": [...], "margin": [...], "best_p", "best", "at_paper_p", "period"}}``
    (:func:`pyco.analysis.saturation.outer_loop_margin` with the loop of ``path``).
    """
    from ...analysis.saturation import best_margin, outer_loop_margin
    from .robot import outer_setup

    setup = outer_setup(path)
    out = {}
    for w in windows:
        kw = {**setup, "window": w}
        p_best, best = best_margin(P_GRID, i=i, **kw)
        out[w] = {
            "p": P_GRID,
            "margin": [outer_loop_margin(p=p, i=i, **kw).margin for p in P_GRID],
            "best_p": p_best,
            "best": best.margin,
            "at_paper_p": outer_loop_margin(p=p_paper, i=i, **kw).margin,
            "seconds": w * kw["period"],
        }
    return out


def window_hypotheses(ctx: Context, path, i: float, p_paper: float, curves: dict, heights, skip=()) -> list[dict]:
    """Hovers at ``i`` with pyco's hold criterion for each window at the paper's P and at the window's best P
    (but the ``(window, P)`` pairs in ``skip``).

    Tests whether the analysis' margin decides convergence: ``[{window, p, margin, rows}]``.
    """
    out = []
    for w, c in curves.items():
        for p in sorted({p_paper, c["best_p"]}):
            if (w, p) in skip:
                continue
            name = f"robot_hover_window_{w}_p_{p:g}"
            ov = [
                f"adaptive.i={i!r}",
                f"adaptive.p={p!r}",
                f"covariance.window={w}",
                f"sweep.plant.parameters.z0={heights}",
            ]
            rows = ctx.sweep(name, path, overrides=ov)["rows"]
            margin = c["margin"][P_GRID.index(p)] if p in P_GRID else None
            out.append({"window": w, "p": p, "margin": margin, "rows": rows, "name": name})
    return out


def converged_rows_fit(rows) -> dict:
    """pyco's fit over the runs that converged (one (K, z) per run)."""
    from ...fitting import linear_fit
    from ..compare import enough
    from ..context import column

    ok = [r for r in rows if r.get("stop_reason") == "converged"]
    fit = enough(linear_fit(column(ok, "converged_gain"), column(ok, "converged_height")))
    fit["converged"], fit["runs"] = len(ok), len(rows)
    return fit


def not_converged(rows, what: str) -> list[dict]:
    """The failed-run entries of the rows that did not converge, each saying under which setting."""
    from ..context import failed

    return failed(
        rows,
        lambda r: r.get("stop_reason") == "converged",
        ["plant.parameters.z0", "seed"],
        lambda r: f"did not converge ({what})" if r.get("stop_reason") != "error" else f"the run failed ({what})",
    )


def published_hover_run(
    ctx: Context, *, scenario: str, variant: str, quick_heights, kind: str, converging=None
) -> dict:
    """The paper's setup of a robot hover (``scenario``), and pyco's hold criterion at the paper's I on
    ``variant`` (which hovers converge; ``converging``: those rows if already run); for the indoor hover
    also the covariance windows' hypotheses."""
    r = paper("robot")
    from .robot import variant_path

    path = variant_path(variant)
    out = {"published": published_run(ctx, f"{scenario}_paper_setup", scenario, ok=flew), "kind": kind}
    heights = quick_heights if ctx.quick else None
    if converging is None:
        ov = [f"adaptive.i={r['i']!r}"] + ([f"sweep.plant.parameters.z0={heights}"] if heights else [])
        quick = [f"run.end_time={QUICK_END_TIME!r}"]
        converging = ctx.sweep(f"{variant}_published_i", path, overrides=ov, quick_overrides=quick)["rows"]
    out["converging"] = converging
    if kind == "indoor":
        curves = margin_curves(path, r["i"], r["p"])
        out["curves"] = curves
        skip = {(sc_window(path), r["p"])}  # that one is ``converging``
        zs = heights[-1:] if heights else _grid(path)  # quick: the top height only
        out["hypotheses"] = window_hypotheses(ctx, path, r["i"], r["p"], curves, zs, skip)
    return out


def _grid(path) -> list[float]:
    from ... import scenario as sc

    return [float(z) for z in sc.load(path).raw["sweep"]["plant.parameters.z0"]]


def sc_window(path) -> int:
    from ... import scenario as sc

    return int(sc.load(path).covariance.window)


def _public(fit) -> dict:
    return {k: v for k, v in fit.items() if not k.startswith("_")}


def _alternatives(data) -> dict:
    """The paper's scoring under another stop rule (hovers that stop at pyco's hold criterion) and, outdoors,
    the indoor rule on the same instants: do they move the number?"""
    out: dict = {}
    if data.get("stopping"):
        out["stopping"] = _public(scored_fit(data["stopping"], rule(data["kind"]), data["published"]["period"]))
    if data["kind"] == "outdoor":
        out["indoor_rule"] = _public(published_fit(data["published"], "indoor"))
        out["indoor_rule_text"] = rule("indoor").describe()
    return out


def _hypotheses(data, nums, i) -> list[dict]:
    """The margin curves and the window hypotheses into ``nums``; their failed runs."""
    fails: list[dict] = []
    if "curves" not in data:
        return fails
    nums["curves"] = {w: {k: v for k, v in c.items() if k not in ("p", "margin")} for w, c in data["curves"].items()}
    nums["hypotheses"] = []
    for h in data["hypotheses"]:
        hf = converged_rows_fit(h["rows"])
        nums["hypotheses"].append({"window": h["window"], "p": h["p"], "margin": h["margin"], "fit": hf})
        fails += not_converged(h["rows"], f"hypothesis: window {h['window']}, P = {h['p']:g}, I = {i:g}")
    return fails


def published_hover_numbers(data: dict, paper_key: str) -> dict:
    """Rows, failed runs, fits and numbers of :func:`published_hover_run` (merged into a robot hover's record)."""
    p = paper(paper_key)
    r = paper("robot")
    fit = published_fit(data["published"], data["kind"])
    comps = published_rows(fit, paper_key)
    conv = converged_rows_fit(data["converging"])
    label = f"I = {r['i']:g}, the runs that converge (pyco's hold criterion)"
    why = (
        "the paper's I, but the fit over each run's converged (K, z) after pyco's hold criterion; the paper's over "
        "every instant with |e_cov| < epsilon"
    )
    comps += compare_fit(label, conv, p["fit"], "1", **variant(f"I = {r['i']:g}, converged runs", why))
    fails = not_converged(data["converging"], f"the paper's I = {r['i']:g}, pyco's hold criterion")
    nums: dict = {
        "published": _public(fit),
        "converging": conv,
        "converging_z0": [
            float(x["plant.parameters.z0"]) for x in data["converging"] if x.get("stop_reason") == "converged"
        ],
        "rule": rule(data["kind"]).describe(),
    }
    fails += _hypotheses(data, nums, r["i"])
    nums.update(_alternatives(data))
    return {
        "comparisons": comps,
        "failed": fails,
        "fits": {SETUP_LABEL: nums["published"], label: conv},
        "numbers": nums,
        "points": fit["_points"],
    }


def _line(f) -> str:
    return f"z = {f['a']:.3f} K {f['b']:+.2f}" if f.get("a") is not None else "no fit"


def _errors(f) -> str:
    if f.get("median_ae") is None:
        return ""
    return f" (median absolute error {f['median_ae']:.2f} m, mean {f['mae']:.2f} m)"


def published_hover_prose(n: dict, paper_key: str) -> list[str]:
    """The sentences of :func:`published_hover_numbers`' numbers."""
    p = paper(paper_key)
    r = paper("robot")
    f, c = n["published"], n["converging"]
    perr = f" (median {p['median_ae']:g} m, mean {p['mae']:g} m)" if "mae" in p else ""
    out = [
        f"The paper's setup (cov* = {r['cov_ref']:g}, P = {r['p']:g}, I = {r['i']:g}; each hover flown for its whole "
        f"length and scored at {n['rule']}): {_line(f)} from {f['n']} instants of {f['scoring_runs']} of "
        f"{f['runs']} hovers{_errors(f)}, against the paper's z = {p['fit'][0]:g} K {p['fit'][1]:+g}{perr}.",
        f"At I = {r['i']:g} with pyco's hold criterion {c['converged']} of {c['runs']} hovers converge"
        + (f" (from z0 = {', '.join(format(z, 'g') for z in n['converging_z0'])} m)" if n["converging_z0"] else "")
        + (
            f", their fit {_line(c)}"
            if c.get("a") is not None
            else f", too few for a fit ({c['n']} point{'s' if c['n'] != 1 else ''})"
        )
        + "; the others hunt and are listed among the failed runs.",
    ]
    if "stopping" in n:
        a = n["stopping"]
        out.append(
            f"The stop rule moves the number: scored the same way on hovers that stop once pyco's hold criterion "
            f"holds (the converging sweep above), {_line(a)} from {a['n']} instants{_errors(a)}."
        )
    if "indoor_rule" in n:
        a = n["indoor_rule"]
        out.append(
            f"The rule moves the number: scored at {n['indoor_rule_text']} instead, the same hovers give "
            f"{_line(a)} from {a['n']} instants{_errors(a)}."
        )
    if "curves" in n:
        out += _margin_prose(n, r)
    return out


def _margin_prose(n: dict, r: dict) -> list[str]:
    cv = n["curves"]
    parts = [
        f"{w} samples ({c['seconds']:.2f} s): at most {c['best']:+.1f} deg (P = {c['best_p']:g}), "
        f"{c['at_paper_p']:+.1f} deg at the paper's P = {r['p']:g}"
        for w, c in cv.items()
    ]
    negative = [w for w, c in cv.items() if c["best"] < 0]
    claim = (
        f'"no P makes the margin positive" holds for the {", ".join(str(w) for w in negative)}-sample window'
        + (" only" if len(negative) < len(cv) else "s")
        if negative
        else '"no P makes the margin positive" holds for none of these windows'
    )
    out = [
        f"The outer loop's phase margin at I = {r['i']:g} over P = 0.5-15, covariance window "
        + "; ".join(parts)
        + f": {claim}."
    ]
    hyp = n.get("hypotheses") or []
    if hyp:
        base = n["converging"]
        w0 = next(iter(cv))
        items = [(w0, r["p"], cv[w0]["at_paper_p"], base)] + [(h["window"], h["p"], h["margin"], h["fit"]) for h in hyp]
        agree = sum((m is not None and m > 0) == (f["converged"] == f["runs"]) for _, _, m, f in items)
        out.append(
            f"Simulated at I = {r['i']:g} with pyco's hold criterion: "
            + "; ".join(
                f"window {w}, P = {p:g} (margin {m:+.1f} deg): {f['converged']} of {f['runs']} converge"
                for w, p, m, f in items
            )
            + f". The sign of the margin matches whether every hover converges in {agree} of {len(items)} settings."
        )
    return out


def variant_label(i: float) -> str:
    """The label of pyco's robot variant: another I, one converged (K, z) per run after a hold criterion."""
    return f"pyco's variant (I = {i:g}, one converged (K, z) per hover)"


def merge_paper_setup(rec: dict, data: dict, paper_key: str, name: str, i_variant: float) -> dict:
    """A robot hover's record with the paper's setup first: its rows, failed runs, fits and figures;
    the record's own rows (pyco's variant) labelled as the variant."""
    from functools import partial

    from .robot_figures import margin_figure, scored_figure

    ps = published_hover_numbers(data, paper_key)
    label = variant_label(i_variant)  # the rows carry it as their setup (robot.setup)
    rec["comparisons"] = ps["comparisons"] + rec["comparisons"]
    rec["failed"] = ps["failed"] + rec["failed"]
    rec["fits"] = {**ps["fits"], **{f"{label}: {k}": v for k, v in rec["fits"].items()}}
    rec["_paper_setup"] = ps["numbers"]
    rec["_variant_label"] = label
    n, p = ps["numbers"], paper(paper_key)
    lines = [
        (SETUP_LABEL, n["published"], "k"),
        ("paper", {"a": p["fit"][0], "b": p["fit"][1]}, "g"),
        ("I = 0.075, the converged runs", n["converging"], "r"),
    ]
    extra = dict(rec["_data"].get("extra") or {})
    extra[f"{name}_paper_setup"] = partial(
        scored_figure,
        points=ps["points"],
        lines=[(lab, f["a"], f["b"], c) for lab, f, c in lines if f.get("a") is not None],
        title=f"{rec['title']}: the paper's setup, {n['rule']}",
    )
    if "curves" in data:
        sim = [(h["window"], h["p"], h["margin"], h["fit"]["converged"], h["fit"]["runs"]) for h in n["hypotheses"]]
        w0 = next(iter(data["curves"]))
        conv = n["converging"]
        sim.insert(0, (w0, paper("robot.p"), data["curves"][w0]["at_paper_p"], conv["converged"], conv["runs"]))
        extra[f"{name}_margin"] = partial(
            margin_figure,
            curves=data["curves"],
            p_paper=paper("robot.p"),
            simulated=sim,
            title=f"The outer loop's phase margin at I = {paper('robot.i'):g} against P, two covariance windows",
        )
    rec["_data"]["extra"] = extra
    rec["notes"] = (
        (rec.get("notes") or "")
        + f" {label}: with the paper's I the hovers below the command saturation hunt (robot_hover: the outer "
        "loop's margin), so pyco's rows hover at a smaller I until a hold criterion holds."
    ).strip()
    rec["settings"]["paper's setup"] = settings(data["published"]["path"])["scenario"]
    return rec
