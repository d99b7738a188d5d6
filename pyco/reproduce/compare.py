"""Ours beside the paper's: one comparison per quantity, and sentences made from the numbers.

Every claim the report makes about a difference is computed here from the two
values, so no sentence carries a typed figure.
"""

from __future__ import annotations

import math

from ..fitting import MIN_FIT_POINTS  # a fit needs at least this many points to be reported


def _f(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


#: a number agrees with its reference within this relative difference
CLOSE = 0.1
#: an intercept (a height at K = 0, its reference near 0) agrees with the paper's within this many metres:
#: a relative difference to a number near 0 says nothing, and the paper's own markers scatter about its
#: lines by about this much (the median absolute errors of its robot fits, paper.toml; the report prints
#: them beside this tolerance)
INTERCEPT_TOLERANCE = 0.3
#: the ``setup`` of a row run exactly as the paper states it (parameters, start, law, stop and scoring rule)
PAPER_SETUP = "paper"
#: what a row's reference is (``what`` of :func:`compare`) -> its kind, for a row on the paper's setup
KINDS = {"": "paper setup", "analytic": "analytic", "analysis": "own analysis"}
#: the kinds in the order the report counts them: the paper's number on its own setup, on one of pyco's
#: variants, an analytic formula, the project's own analysis, a direction the paper claims, another of
#: our simulations
KIND_ORDER = ("paper setup", "variant", "analytic", "own analysis", "direction", "other")


def _kind(what: str, claim, setup: str) -> str:
    if claim:
        return "direction"
    k = KINDS.get(what or "", "other")
    return "variant" if k == "paper setup" and setup != PAPER_SETUP else k


def _checked(quantity, unit, claim, setup, reason, relative, tolerance) -> float | None:
    """Refuse a malformed row; the absolute tolerance of the row (None: compared relatively)."""
    if claim not in (None, "smaller", "larger"):
        raise ValueError(f"claim: expected 'smaller', 'larger' or None, got {claim!r}")
    if setup != PAPER_SETUP and not reason:
        raise ValueError(f"{quantity}: the variant {setup!r} needs its reason")
    if tolerance is None and relative is False:
        if unit != "m":
            raise ValueError(f"{quantity}: an absolute comparison in {unit or 'no unit'} needs its tolerance")
        return INTERCEPT_TOLERANCE
    return tolerance


def compare(
    quantity: str,
    ours,
    paper,
    unit: str = "",
    *,
    what: str = "",
    relative: bool = True,
    claim: str | None = None,
    setup: str = PAPER_SETUP,
    reason: str | None = None,
    measure: str | None = None,
    tolerance: float | None = None,
) -> dict:
    """One row of a comparison table: ours, the reference, the absolute and relative difference.

    ``what`` names the reference when it is not the paper's number: ``"analytic"`` (a formula),
    ``"analysis"`` (the project's own analysis of the loop) or another run (``"P controller"``).
    ``claim``: the paper claims a direction rather than a number, ``"smaller"`` (ours below the
    reference) or ``"larger"``; such a row is counted by whether the direction holds.
    ``setup``: :data:`PAPER_SETUP` when ours ran as the paper states it, else the name of pyco's
    variant, with its ``reason`` (required).  ``measure``: what the paper's number is of, the same for
    the paper's setup and its variants (default: ``quantity``).  ``relative=False`` (or a ``tolerance``)
    compares the absolute difference with ``tolerance`` (default :data:`INTERCEPT_TOLERANCE`, for metres).
    """
    tolerance = _checked(quantity, unit, claim, setup, reason, relative, tolerance)
    o, p = _f(ours), _f(paper)
    diff = None if o is None or p is None else o - p
    # a relative difference to a value near 0 says nothing: only the absolute one is given
    rel = None if diff is None or p is None or abs(p) < 1e-6 or tolerance is not None else diff / abs(p)
    row = {"quantity": quantity, "unit": unit, "ours": o, "paper": p, "abs_diff": diff, "rel_diff": rel, "what": what}
    if claim is not None:
        row["claim"] = claim
    row.update(setup=setup, reason=reason, measure=measure or quantity, tolerance=tolerance)
    row["kind"] = _kind(what, claim, setup)
    row["holds"] = holds(row)
    return row


def variant(name: str, reason: str) -> dict:
    """The keywords of :func:`compare` (and :func:`compare_fit`) for a row on pyco's variant ``name``."""
    return {"setup": name, "reason": reason}


def kind(row: dict) -> str:
    """What a row is: the paper's number on its setup or on a variant, analytic, own analysis, direction, other."""
    return row.get("kind") or _kind(row.get("what") or "", row.get("claim"), row.get("setup", PAPER_SETUP))


def holds(row: dict, close: float = CLOSE) -> bool | None:
    """Whether a row agrees with its reference: a claimed direction holds, ours is within ``close``
    (relative) of the reference, or within the row's absolute ``tolerance``; None when it cannot be
    judged (no number, or a reference near 0 without a tolerance or a claim)."""
    o, p = row.get("ours"), row.get("paper")
    if o is None or p is None:
        return None
    if row.get("claim") == "smaller":
        return o < p
    if row.get("claim") == "larger":
        return o > p
    if row.get("tolerance") is not None:
        return abs(o - p) <= row["tolerance"]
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


def compare_fit(
    name: str, fit: dict | None, paper_fit, unit_a: str = "s", *, what: str = "", measure: str = "", **setup
) -> list[dict]:
    """Rows for the slope and the intercept of ``z = a K + b`` (``paper_fit`` = [a, b] or None).

    ``unit_a``: the slope's unit, m per unit of the gain (s for a thrust loop, whose gain is in
    m/s; 1 for a velocity loop, whose gain is in m).  The slope is compared by its relative
    difference, the intercept in metres against :data:`INTERCEPT_TOLERANCE`.  ``setup``: the
    ``setup``/``reason`` keywords of :func:`compare` (:func:`variant`); ``measure``: what the fit is
    of (the rows' measures are ``"<measure>: slope a"`` and ``"<measure>: intercept b"``, default
    ``"slope a"``/``"intercept b"``).
    """
    fit = fit or {}
    pa, pb = (paper_fit or (None, None))[:2]
    head = f"{measure}: " if measure else ""
    return [
        compare(f"{name}: slope a", fit.get("a"), pa, unit_a, what=what, measure=f"{head}slope a", **setup),
        compare(
            f"{name}: intercept b",
            fit.get("b"),
            pb,
            "m",
            what=what,
            relative=False,
            measure=f"{head}intercept b",
            **setup,
        ),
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


def enough(fit: dict) -> dict:
    """``fit`` if it has at least :data:`MIN_FIT_POINTS` points, else an empty fit with its count."""
    if fit.get("a") is not None and fit.get("n", 0) >= MIN_FIT_POINTS:
        return fit
    return {"a": None, "b": None, "mae": None, "median_ae": None, "n": fit.get("n", 0)}
