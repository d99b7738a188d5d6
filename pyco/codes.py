"""The legend of the coded columns of ``timeseries.csv``: what each number of a code means.

Every value of ``timeseries.csv`` is a float, so a state (the supervisor's phase) or a flag
(a detection, a valid estimate) is a number.  :func:`legend` gives, for the columns of a
result that hold codes, the meaning of each code; :meth:`pyco.results.Result.summary` writes
it as ``codes`` into ``summary.json`` and :func:`markdown_lines` into ``docs/scenarios.md``.
The phase names come from the supervisor (:data:`pyco.components.supervisor.PHASE_NAMES`).
"""

from __future__ import annotations

#: flags: the last part of a column's name -> (meaning of 0, meaning of 1)
FLAGS = {
    "detected": ("no oscillation detected", "oscillation detected (covariance and theta above their thresholds)"),
    "valid": ("no valid estimate at this sample (the value is not to be used)", "a valid estimate"),
    "adapt": ("gain frozen (the exponential descent)", "the covariance loop adapts the gain"),
}


def _phases() -> dict[str, str]:
    from .components.supervisor import PHASE_NAMES

    return {str(code): name for code, name in sorted(PHASE_NAMES.items())}


def _codes_of(column: str) -> dict[str, str] | None:
    last = column.rsplit(".", 1)[-1]
    if last == "phase":
        return _phases()
    for flag, (no, yes) in FLAGS.items():
        if last == flag or last.endswith(f"_{flag}"):
            return {"0": no, "1": yes}
    return None


def legend(columns) -> dict[str, dict[str, str]]:
    """``{column: {code: meaning}}`` for the columns of ``columns`` that hold codes."""
    out = {}
    for c in columns:
        codes = _codes_of(c)
        if codes is not None:
            out[c] = codes
    return out


def markdown_lines() -> list[str]:
    """The legend as Markdown bullet lines (for ``docs/scenarios.md``)."""
    phases = ", ".join(f"{k} {v}" for k, v in _phases().items())
    lines = [f"  * `phase` (and `supervisor.phase`): the supervisor's phase, {phases};"]
    for flag, (no, yes) in FLAGS.items():
        lines.append(f"  * `{flag}` and every column ending in `_{flag}` or `.{flag}`: 0 {no}, 1 {yes};")
    lines[-1] = lines[-1][:-1] + "."
    return lines
