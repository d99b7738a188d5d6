"""The paper's setup first, pyco's variants beside it: the labels of comparison rows and failed runs.

A row of the paper's setup (the shipped scenario under ``scenarios/paper/`` that runs what the
paper states) carries ``setup = "the paper's setup"``; a variant's row (a scenario under
``scenarios/paper/variants/``) carries the variant's name in ``setup`` and in its quantity, and
the reason the variant exists in ``reason``.
"""

from __future__ import annotations

from pathlib import Path

from ..compare import PAPER_SETUP, kind, variant
from ..context import PAPER

VARIANTS = PAPER / "variants"
#: the reason of a row that tests an unstated detail (what="hypothesis: ..."; counted as "other")
HYPOTHESIS_REASON = "a tested hypothesis of what the paper must have done (one unstated detail changed; not adopted)"


def hypothesis(detail: str) -> dict:
    """The keywords of :func:`pyco.reproduce.compare.compare` for a row that tests ``detail``."""
    return {"what": f"hypothesis: {detail}", **variant(f"hypothesis: {detail}", HYPOTHESIS_REASON)}


def paper_rows(rows: list[dict]) -> list[dict]:
    """The rows of the paper's setup (``compare``'s default setup): checked, returned as they are."""
    assert all(r.get("setup", PAPER_SETUP) == PAPER_SETUP for r in rows), [r["quantity"] for r in rows]
    return rows


def variant_rows(rows: list[dict], name: str, reason: str) -> list[dict]:
    """Label ``rows`` as the variant ``name`` (its quantity says so too), with its reason; a row already
    labelled as another variant keeps its label.  The kind follows the setup."""
    for r in rows:
        r["quantity"] = f"variant ({name}): {r['quantity']}"
        if r.get("setup", PAPER_SETUP) == PAPER_SETUP:
            r["setup"], r["reason"] = name, reason
            r.pop("kind", None)
            r["kind"] = kind(r)
    return rows


def variant_failed(fails: list[dict], name: str) -> list[dict]:
    """The failed runs of a variant, their ``why`` naming it."""
    return [{**f, "why": f"variant ({name}): {f['why']}"} for f in fails]


#: why the drag variant exists (the paper states two drags: see the scenario files)
DRAG_REASON = (
    "the perfect-landing figure's drag (rho = 1.204, C_D = A = 0.25: 1/2 rho C_D A = 0.0376), which the "
    "project used before; the simulation section states 1/2 rho C_D A = 0.5 for all its simulations"
)


def open_parameters(path) -> str:
    """The scenario file's own list of what the paper leaves open (its comment block "Left open by
    the paper ..."), as one paragraph for the report: the file is the one source of the choices."""
    out, inside = [], False
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if "Left open by the paper" in line:
            inside = True
        elif inside and (not line.startswith("#") or line.startswith("# pyco's variant")):
            break
        if inside:
            out.append(line.lstrip("#").strip())
    return " ".join(x for x in out if x)
