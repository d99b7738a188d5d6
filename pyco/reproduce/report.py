"""``report.md``: one section per experiment -- ours, the paper's, their differences, in numbers and sentences."""

from __future__ import annotations

from pathlib import Path

from ..results import write_atomic
from .compare import CLOSE, INTERCEPT_TOLERANCE, KIND_ORDER, PAPER_SETUP, holds, kind, tally
from .paper import paper


def _n(x, spec=".4g") -> str:
    return "-" if x is None else format(x, spec)


def _rel(x) -> str:
    return "-" if x is None else f"{x:+.1%}"


def _unit(r) -> str:
    return f" {r['unit']}" if r.get("unit") and r["unit"] != "1" else ""


def _verdict(r) -> str:
    h = holds(r)
    return "-" if h is None else "yes" if h else "no"


def _table(rows) -> list[str]:
    out = [
        "| quantity | setup | ours | paper (or the reference named) | difference | relative | agrees |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        paper_ = _n(r["paper"]) + (f" ({r['what']})" if r.get("what") and r["paper"] is not None else "")
        setup = "the paper's" if r.get("setup", PAPER_SETUP) == PAPER_SETUP else r["setup"]
        out.append(
            f"| {r['quantity']} | {setup} | {_n(r['ours'])}{_unit(r)} | {paper_} | {_n(r['abs_diff'])} | "
            f"{_rel(r['rel_diff'])} | {_verdict(r)} |"
        )
    reasons = {r["setup"]: r["reason"] for r in rows if r.get("setup", PAPER_SETUP) != PAPER_SETUP}
    if reasons:
        out += ["", "Variants of the paper's setup:"] + [f"- *{k}*: {v}." for k, v in reasons.items()]
    return out


def _cell(r) -> str:
    """A row's number and its difference from the paper's, for the first table."""
    if r["ours"] is None:
        return "no value"
    if r["abs_diff"] is None:
        return f"{_n(r['ours'])}{_unit(r)}"
    tol = r.get("tolerance")
    how = (
        f"{r['rel_diff']:+.1%}"
        if r["rel_diff"] is not None
        else f"within {tol:g}{_unit(r)}: {_verdict(r)}"
        if tol
        else "-"
    )
    return f"{_n(r['ours'])}{_unit(r)} ({r['abs_diff']:+.3g}, {how})"


def _cells(rows, named) -> str:
    return "; ".join((f"*{r['setup']}*: " if named else "") + _cell(r) for r in rows)


def _measure(r) -> str:
    return r.get("measure") or r["quantity"]


def _against_paper(rows) -> list[dict]:
    return [r for r in rows if kind(r) in ("paper setup", "variant") and r.get("paper") is not None]


def _paper_lines(name, rows) -> list[str]:
    """The first table's lines of one experiment: per number of the paper, its setup in pyco and the variants."""
    rows = _against_paper(rows)
    if not rows:
        return [f"| {name} | (no number of the paper compared) | - | - | - |"]
    out = []
    for measure in dict.fromkeys(_measure(r) for r in rows):
        group = [r for r in rows if _measure(r) == measure]
        mine = _cells([r for r in group if kind(r) == "paper setup"], False) or "not run"
        var = _cells([r for r in group if kind(r) == "variant"], True) or "-"
        out.append(f"| {name} | {measure} | {_n(group[0]['paper'])}{_unit(group[0])} | {mine} | {var} |")
    return out


def _paper_table(records) -> list[str]:
    """The report's first table: every number of the paper beside its setup in pyco and pyco's variants."""
    out = [
        "## The paper's numbers, its setups in pyco and pyco's variants",
        "",
        "Each number of the paper beside pyco run on the paper's own setup (its parameters, start, law, stop and "
        "scoring rule) and beside each of pyco's variants (each named, with its reason in its section); the "
        "difference ours - paper, relative for a slope or a value, in metres for an intercept.",
        "",
        "| experiment | quantity | paper | pyco, the paper's setup | pyco's variants |",
        "|---|---|---|---|---|",
    ]
    for name, rec in records.items():
        out += _paper_lines(name, rec.get("comparisons", []))
    return out + [""]


def _failed(rows) -> list[str]:
    if not rows:
        return []
    out = [
        "Runs that did not detect, converge or land:",
        "",
        "| run | why | stop | end time [s] | final z [m] | final v_z [m/s] | final gain |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in rows:
        vals = ", ".join(f"{k} = {v}" for k, v in (f.get("values") or {}).items())
        why = f.get("why", "")
        if f.get("runaway"):
            why += f": {f['runaway']}"
        if f.get("error"):
            why += f" ({f['error'] if isinstance(f['error'], str) else f['error'].get('message', '')})"[:200]
        out.append(
            f"| {vals} | {why} | {f.get('stop_reason')} | {_n(f.get('end_time'))} | "
            f"{_n(f.get('final_height'))} | {_n(f.get('final_vz'))} | {_n(f.get('final_gain'))} |"
        )
    out.append("")
    away = [f for f in rows if f.get("stop_reason") == "runaway"]
    if away:
        if len(rows) == 1:
            who, verb = "This run", "it stopped"
        elif len(away) == len(rows):
            who, verb = f"All {len(rows)} of these runs", "each stopped"
        else:
            who, verb = f"{len(away)} of these {len(rows)} runs", "each stopped"
        out += [
            f"{who} ran away: {verb} (stop reason `runaway`) when it left its experiment's envelope "
            "([envelope], pyco/components/envelope.py) instead of flying on to its end time; the table gives "
            "the state that caused " + ("the stop." if len(rows) == 1 else "each stop."),
            "",
        ]
    return out


#: what each kind of row compares, for the summary
KIND_TEXT = {
    "paper setup": "the paper's number, pyco on the paper's own setup",
    "variant": "the paper's number, pyco on one of its variants (named in the row)",
    "analytic": "an analytic formula",
    "own analysis": "the project's own analysis of the loop",
    "direction": "a direction the paper claims (counted by whether it holds)",
    "other": "another of our simulations, named in the row",
}


def _totals(records) -> dict:
    totals: dict = {}
    for rec in records.values():
        for k, (good, n) in tally(rec.get("comparisons", [])).items():
            g0, n0 = totals.get(k, (0, 0))
            totals[k] = (g0 + good, n0 + n)
    return totals


def _tolerance_text() -> str:
    errs = [paper(f"robot.{k}")["median_ae"] for k in ("indoor_hover", "indoor_landing", "outdoor_hover")]
    return (
        f"a slope or a value agrees within {CLOSE:.0%} of its reference; an intercept (a reference near 0, where a "
        f"relative difference says nothing) within {INTERCEPT_TOLERANCE:g} m, about the scatter of the paper's own "
        f"markers about its lines (the median absolute errors of its robot fits: {min(errs):g} - {max(errs):g} m)"
    )


def _kind_summary(records) -> list[str]:
    """One summary by kind, and the count on the paper's own setups."""
    totals = _totals(records)
    good, n = totals.get("paper setup", (0, 0))
    out = [
        f"**On the paper's own setups: {good} of {n} numbers agree with the paper's** ({_tolerance_text()}).",
        "",
        "| kind | agree | judged | compared with |",
        "|---|---|---|---|",
    ]
    for k in KIND_ORDER:
        g, m = totals.get(k, (0, 0))
        out.append(f"| {k} | {g} | {m} | {KIND_TEXT[k]} |")
    return out + [""]


def _summary_table(records) -> list[str]:
    """Per experiment: the comparisons that agree with their reference, like compared with like."""
    kinds = [k for k in KIND_ORDER if any(k in tally(r.get("comparisons", [])) for r in records.values())]
    out = [
        "Agreement per experiment, like compared with like (the kinds above); rows without a reference "
        "number are not counted.",
        "",
        "| experiment | comparisons | " + " | ".join(kinds) + " |",
        "|---|---|" + "---|" * len(kinds),
    ]
    for name, rec in records.items():
        t = tally(rec.get("comparisons", []))
        cells = [f"{t[k][0]} of {t[k][1]}" if k in t else "-" for k in kinds]
        out.append(f"| {name} | {len(rec.get('comparisons', []))} | " + " | ".join(cells) + " |")
    totals = _totals(records)
    cells = [f"{totals[k][0]} of {totals[k][1]}" if k in totals else "-" for k in kinds]
    out.append("| **all** | " + str(sum(len(r.get("comparisons", [])) for r in records.values())) + " | ")
    out[-1] += " | ".join(cells) + " |"
    return out + [""]


def _stops_of(rows) -> dict:
    stops: dict = {}
    for a in rows:
        for k, n in a["stops"].items():
            stops[k] = stops.get(k, 0) + n
    return stops


def _ablation_line(name, rows, camera_published) -> str:
    stops = _stops_of(rows)
    away = sum(n for k, n in stops.items() if k.startswith("runaway"))
    other = "".join(
        f", {n} ended with {k}" for k, n in sorted(stops.items()) if k != "converged" and not k.startswith("runaway")
    )
    extra = camera_published or {}
    camera = (
        f"; its camera run with the published configuration ended with {extra['stop_reason']}"
        if extra.get("stop_reason")
        else ""
    )
    total, conv = sum(stops.values()), stops.get("converged", 0)
    return (
        f"Of them, {total - conv} are runs of {name}'s ablation ({len(rows)} configurations of its safeguards and "
        f"pairing, the published law among them, shown for contrast), which ran {total} runs: {conv} converged, "
        f"{away} ran away and were stopped as `runaway`"
        + other
        + camera
        + " (each configuration's outcome and its mechanism in the section)."
    )


def _ablation_count(records) -> list[str]:
    """How the runs of the ablations (configurations with safeguards off, shown for contrast) ended."""
    out = []
    for name, rec in records.items():
        rows = [a for a in rec.get("ablation") or [] if isinstance(a, dict) and isinstance(a.get("stops"), dict)]
        if rows:
            out.append(_ablation_line(name, rows, rec.get("camera_published")))
    return out + [""] if out else []


def _settings(s: dict) -> str:
    parts = []
    for k, v in s.items():
        if isinstance(v, dict):
            inner = ", ".join(f"{a} = {b}" for a, b in v.items())
            parts.append(f"`[{k}]` {inner}")
        else:
            parts.append(f"{k} = {v}")
    return "; ".join(parts)


def _head(out, records, quick, total, pending, how, reused) -> list[str]:
    """The report's top: whether it is complete, what ran, and the runs that failed (``how``:
    "interrupted", True when the command ended with only some experiments asked for, else False)."""
    command = f"pyco reproduce{' --quick' if quick else ''} --out {out}"
    lines = ["# Reproduction of the paper's simulation results", ""]
    if pending:
        state = how if how == "interrupted" else ("the others not asked for: --only" if how else "in progress")
        lines += [
            f"**INCOMPLETE ({state})**: {len(records)} of {len(records) + len(pending)} experiments finished.",
            "",
            f"- finished: {', '.join(records) or 'none'}",
            f"- not finished: {', '.join(pending)}",
            "",
            f"`{command}` resumes: finished experiments are reused, sweeps continue from their finished runs.",
            "",
        ]
    again = f" ({len(reused)} of them reused from an earlier run in this folder)" if reused else ""
    lines += [f"`pyco reproduce{' --quick' if quick else ''}`: {len(records)} experiments{again} in {total:.1f} s.", ""]
    if quick:
        lines += ["**Quick**: reduced grids; every fit below is over fewer points than the paper's and says so.", ""]
    fails = [(name, f) for name, r in records.items() for f in r.get("failed", [])]
    away = [name for name, f in fails if f.get("stop_reason") == "runaway"]
    where = ", ".join(f"{n} ({away.count(n)})" for n in dict.fromkeys(away))
    return lines + [
        f"Runs that did not detect, converge or land: {len(fails)} (listed in their sections); "
        f"{len(away)} of them ran away and were stopped as `runaway`" + (f": {where}." if away else "."),
        "",
    ]


def _section(name, rec) -> list[str]:
    """One experiment's section: its figures, table, findings, failed runs, notes and settings."""
    lines = [f"## {name}: {rec['title']}", "", f"*Paper: {rec.get('section', '')}.*", ""]
    for fig in rec.get("figures", []):
        lines += [f"![{name}]({fig})", ""]
    if rec.get("no_figure"):
        lines += [f"*No figure: {rec['no_figure']}*", ""]
    if rec.get("comparisons"):
        lines += _table(rec["comparisons"]) + [""]
    lines += [f"- {s}" for s in rec.get("findings", [])]
    lines.append("")
    lines += _failed(rec.get("failed", []))
    if rec.get("notes"):
        lines += [rec["notes"], ""]
    return lines + [f"Settings: {_settings(rec.get('settings', {}))}.", "", f"Time: {rec['seconds']:.1f} s.", ""]


def write_report(
    out: Path, records: dict, quick: bool, total: float, *, pending=(), interrupted=False, reused=(), ended=False
) -> None:
    """Write ``report.md``; at its top, whether the reproduction is complete (``ended``: the command
    finished, and what is pending was not asked for by ``--only``)."""
    lines = _head(out, records, quick, total, pending, "interrupted" if interrupted else ended, reused)
    lines += _ablation_count(records)
    lines += _paper_table(records)
    lines += _kind_summary(records)
    lines += _summary_table(records)
    for name, rec in records.items():
        lines += _section(name, rec)
    write_atomic(Path(out) / "report.md", "\n".join(lines) + "\n")
