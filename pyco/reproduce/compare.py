"""Ours beside the paper's: one comparison per quantity, and sentences made from the numbers.

Every claim the report makes about a difference is computed here from the two
values, so no sentence carries a typed figure.
"""

from __future__ import annotations

import math


def _f(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


#: a number agrees with its reference within this relative difference
CLOSE = 0.1
#: what a comparison's reference is (``what`` of :func:`compare`) -> the kind it is counted as
KINDS = {"": "paper", "analytic": "analytic", "analysis": "own analysis"}
#: the kinds in the order the report counts them; a row with a ``claim`` counts as "direction"
KIND_ORDER = ("paper", "analytic", "own analysis", "direction", "other")


def compare(
    quantity: str, ours, paper, unit: str = "", *, what: str = "", relative: bool = True, claim: str | None = None
) -> dict:
    """One row of a comparison table: ours, the paper's, the absolute and relative difference.

    ``what`` names the reference when it is not the paper's number: ``"analytic"`` (a formula),
    ``"analysis"`` (the project's own analysis of the loop) or another run (``"P controller"``).
    ``claim``: the paper claims a direction rather than a number, ``"smaller"`` (ours below the
    reference) or ``"larger"``; such a row is counted by whether the direction holds.
    """
    if claim not in (None, "smaller", "larger"):
        raise ValueError(f"claim: expected 'smaller', 'larger' or None, got {claim!r}")
    o, p = _f(ours), _f(paper)
    diff = None if o is None or p is None else o - p
    # a relative difference to a value near 0 (an intercept) says nothing: only the absolute one is given
    rel = None if diff is None or p is None or abs(p) < 1e-6 or relative is False else diff / abs(p)
    row = {"quantity": quantity, "unit": unit, "ours": o, "paper": p, "abs_diff": diff, "rel_diff": rel, "what": what}
    if claim is not None:
        row["claim"] = claim
    return row


def kind(row: dict) -> str:
    """What a row is compared with: paper, analytic, own analysis, direction (a claimed direction) or other."""
    if row.get("claim"):
        return "direction"
    return KINDS.get(row.get("what") or "", "other")


def holds(row: dict, close: float = CLOSE) -> bool | None:
    """Whether a row agrees with its reference: a claimed direction holds, or ours is within
    ``close`` (relative) of the reference; None when it cannot be judged (no number, or a
    reference near 0 without a claim)."""
    o, p = row.get("ours"), row.get("paper")
    if o is None or p is None:
        return None
    if row.get("claim") == "smaller":
        return o < p
    if row.get("claim") == "larger":
        return o > p
    r = row.get("rel_diff")
    return None if r is None else abs(r) <= close


def tally(rows, close: float = CLOSE) -> dict:
    """``{kind: (agreeing, judged)}`` over comparison rows, like compared with like (see :func:`kind`)."""
    out: dict = {}
    for row in rows:
        h = holds(row, close)
        if h is None:
            continue
        k = kind(row)
        good, n = out.get(k, (0, 0))
        out[k] = (good + int(h), n + 1)
    return out


def compare_fit(name: str, fit: dict | None, paper_fit, unit_a: str = "s", *, what: str = "") -> list[dict]:
    """Rows for the slope and the intercept of ``z = a K + b`` (``paper_fit`` = [a, b] or None).

    ``unit_a``: the slope's unit, m per unit of the gain (s for a thrust loop, whose gain is in
    m/s; 1 for a velocity loop, whose gain is in m).
    """
    fit = fit or {}
    pa, pb = (paper_fit or (None, None))[:2]
    return [
        compare(f"{name}: slope a", fit.get("a"), pa, unit_a, what=what),
        compare(f"{name}: intercept b", fit.get("b"), pb, "m", what=what, relative=False),
    ]


def _num(x, spec=".3g") -> str:
    return "n/a" if x is None else format(x, spec)


def describe(row: dict, close: float = CLOSE) -> str:
    """A sentence on one comparison: how far ours is from the paper's, in both senses."""
    q, o, p, d, r = row["quantity"], row["ours"], row["paper"], row["abs_diff"], row["rel_diff"]
    unit = f" {row['unit']}" if row["unit"] else ""
    if o is None:
        return f"{q}: we have no value (the paper's is {_num(p)}{unit})."
    ref = {
        "analytic": "the analytic value",
        "analysis": "the analysis' prediction",
        "P controller": "the P controller's",
    }.get(row.get("what") or "", f"the reference ({row['what']})" if row.get("what") else "the paper's")
    if p is None:
        return f"{q}: ours is {_num(o)}{unit}; the paper gives no number to compare with."
    if row.get("claim"):
        word = "below" if row["claim"] == "smaller" else "above"
        verdict = "as" if holds(row) else "against what"
        return (
            f"{q}: ours, {_num(o)}{unit}, is {'' if holds(row) else 'not '}{word} {ref} {_num(p)}{unit} "
            f"({verdict} the paper claims: {row['claim']})."
        )
    if r is None:
        return f"{q}: ours is {_num(o)}{unit} against {ref} {_num(p)}{unit} (difference {d:+.3g}{unit})."
    how = "agrees with" if abs(r) <= close else "is above" if d > 0 else "is below"
    return f"{q}: ours, {_num(o)}{unit}, {how} {ref} {_num(p)}{unit} (difference {d:+.3g}{unit}, {r:+.0%})."


def describe_fit(name: str, fit: dict | None, paper_fit=None, *, quick: bool = False) -> str:
    """A sentence on a fit: its line, its errors and its size, and how it relates to the paper's."""
    if not fit or fit.get("a") is None:
        n = (fit or {}).get("n", 0)
        return f"{name}: no fit ({n} point{'s' if n != 1 else ''}; a fit needs at least {MIN_FIT_POINTS})."
    text = (
        f"{name}: z = {fit['a']:.3f} K {fit['b']:+.2f} from {fit['n']} points "
        f"(mean absolute error {_num(fit.get('mae'))} m, median {_num(fit.get('median_ae'))} m)"
    )
    if quick:
        text += ", a quick fit over a reduced grid"
    if paper_fit:
        a, b = paper_fit[:2]
        ratio = fit["a"] / a if a else None
        text += (
            f"; our slope is {_num(ratio, '.2f')} times the paper's {a:g} and our intercept is "
            f"{fit['b'] - b:+.2f} m from its {b:+g} m"
        )
    return text + "."


def fit_line(fit) -> str:
    """``z = a K + b`` of a fit dict or of a predicted line (``slope``/``intercept``)."""
    if fit is not None and not isinstance(fit, dict):
        fit = {"a": fit.slope, "b": fit.intercept}
    if not fit or fit.get("a") is None:
        return "no fit"
    return f"z = {fit['a']:.3f} K {fit['b']:+.2f}"


#: a fit needs at least this many points to be reported
MIN_FIT_POINTS = 3


def enough(fit: dict) -> dict:
    """``fit`` if it has at least :data:`MIN_FIT_POINTS` points, else an empty fit with its count."""
    if fit.get("a") is not None and fit.get("n", 0) >= MIN_FIT_POINTS:
        return fit
    return {"a": None, "b": None, "mae": None, "median_ae": None, "n": fit.get("n", 0)}
