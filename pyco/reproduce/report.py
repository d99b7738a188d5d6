"""``report.md``: one section per experiment -- ours, the paper's, their differences, in numbers and sentences."""

from __future__ import annotations

from pathlib import Path

from ..results import write_atomic
from .compare import CLOSE, KIND_ORDER, tally


def _n(x, spec=".4g") -> str:
    return "-" if x is None else format(x, spec)


def _rel(x) -> str:
    return "-" if x is None else f"{x:+.1%}"


def _table(rows) -> list[str]:
    out = ["| quantity | ours | paper (or the reference named) | difference | relative |", "|---|---|---|---|---|"]
    for r in rows:
        unit = f" {r['unit']}" if r.get("unit") and r["unit"] != "1" else ""
        paper = _n(r["paper"]) + (f" ({r['what']})" if r.get("what") and r["paper"] is not None else "")
        out.append(
            f"| {r['quantity']} | {_n(r['ours'])}{unit} | {paper} | {_n(r['abs_diff'])} | {_rel(r['rel_diff'])} |"
        )
    return out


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


def _summary_table(records) -> list[str]:
    """Per experiment: the comparisons that agree with their reference, like compared with like."""
    kinds = [k for k in KIND_ORDER if any(k in tally(r.get("comparisons", [])) for r in records.values())]
    out = [
        f"Agreement, like compared with like: a number within {CLOSE:.0%} of the paper's, of an analytic "
        "formula's, or of the project's own analysis of the loop; a direction the paper claims "
        '(e.g. "the PI spread is smaller") counted by whether it holds; "other": another of our own '
        "simulations, named in the row (the camera hover against the same loop with an ideal observer). "
        "Rows without a reference number, or with a reference near 0 (intercepts), are not counted.",
        "",
        "| experiment | comparisons | " + " | ".join(kinds) + " |",
        "|---|---|" + "---|" * len(kinds),
    ]
    totals: dict = {}
    for name, rec in records.items():
        t = tally(rec.get("comparisons", []))
        for k, (good, n) in t.items():
            g0, n0 = totals.get(k, (0, 0))
            totals[k] = (g0 + good, n0 + n)
        cells = [f"{t[k][0]} of {t[k][1]}" if k in t else "-" for k in kinds]
        out.append(f"| {name} | {len(rec.get('comparisons', []))} | " + " | ".join(cells) + " |")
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
    return (
        f"Besides these, {name}'s ablation ({len(rows)} configurations of its safeguards and pairing, the "
        f"published law among them) ran {sum(stops.values())} runs: {stops.get('converged', 0)} converged, "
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


def _head(out, records, quick, total, pending, interrupted, reused) -> list[str]:
    """The report's top: whether it is complete, what ran, and the runs that failed."""
    command = f"pyco reproduce{' --quick' if quick else ''} --out {out}"
    lines = ["# Reproduction of the paper's simulation results", ""]
    if pending:
        state = "interrupted" if interrupted else "in progress"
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
    out: Path, records: dict, quick: bool, total: float, *, pending=(), interrupted=False, reused=()
) -> None:
    """Write ``report.md``; at its top, whether the reproduction is complete."""
    lines = _head(out, records, quick, total, pending, interrupted, reused)
    lines += _ablation_count(records)
    lines += _summary_table(records)
    for name, rec in records.items():
        lines += _section(name, rec)
    write_atomic(Path(out) / "report.md", "\n".join(lines) + "\n")
