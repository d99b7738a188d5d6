"""``report.md``: one section per experiment -- ours, the paper's, their differences, in numbers and sentences."""

from __future__ import annotations

from pathlib import Path

from ..results import write_atomic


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
        if f.get("error"):
            why += f" ({f['error'] if isinstance(f['error'], str) else f['error'].get('message', '')})"[:200]
        out.append(
            f"| {vals} | {why} | {f.get('stop_reason')} | {_n(f.get('end_time'))} | "
            f"{_n(f.get('final_height'))} | {_n(f.get('final_vz'))} | {_n(f.get('final_gain'))} |"
        )
    return out + [""]


def _settings(s: dict) -> str:
    parts = []
    for k, v in s.items():
        if isinstance(v, dict):
            inner = ", ".join(f"{a} = {b}" for a, b in v.items())
            parts.append(f"`[{k}]` {inner}")
        else:
            parts.append(f"{k} = {v}")
    return "; ".join(parts)


def write_report(
    out: Path, records: dict, quick: bool, total: float, *, pending=(), interrupted=False, reused=()
) -> None:
    """Write ``report.md``; at its top, whether the reproduction is complete."""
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
    n_failed = sum(len(r.get("failed", [])) for r in records.values())
    lines += [
        f"Runs that did not detect, converge or land: {n_failed} (listed in their sections).",
        "",
        "| experiment | comparisons | within 10 % of their reference |",
        "|---|---|---|",
    ]
    for name, rec in records.items():
        rows = [r for r in rec.get("comparisons", []) if r["rel_diff"] is not None]
        close = sum(1 for r in rows if abs(r["rel_diff"]) <= 0.1)
        lines.append(f"| {name} | {len(rec.get('comparisons', []))} | {close} of {len(rows)} |")
    lines.append("")
    for name, rec in records.items():
        lines += [f"## {name}: {rec['title']}", "", f"*Paper: {rec.get('section', '')}.*", ""]
        for fig in rec.get("figures", []):
            lines += [f"![{name}]({fig})", ""]
        if rec.get("comparisons"):
            lines += _table(rec["comparisons"]) + [""]
        for s in rec.get("findings", []):
            lines.append(f"- {s}")
        lines.append("")
        lines += _failed(rec.get("failed", []))
        if rec.get("notes"):
            lines += [rec["notes"], ""]
        lines += [f"Settings: {_settings(rec.get('settings', {}))}.", "", f"Time: {rec['seconds']:.1f} s.", ""]
    write_atomic(Path(out) / "report.md", "\n".join(lines) + "\n")
