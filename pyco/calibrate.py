"""Making a calibration: plan a scenario's hover sweep, run it, fit it, write ``calibration.json``.

The file, its checks and the fit are :mod:`pyco.calibration` (below the
scenarios, which read calibrations); this module sits above the sweeps it runs.
It prints nothing (the command is :mod:`pyco.cli.calibrate`).
"""

from __future__ import annotations

import hashlib
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .calibration import FILE_NAME, FIT, LOOP_KEYS, Calibration, _same, fit_converged, loop_settings
from .errors import ScenarioError

if TYPE_CHECKING:
    from .sweep import SweepPlan

__all__ = ["FILE_NAME", "CalibrationPlan", "calibrate", "command_text", "plan_calibration"]


# --------------------------------------------------------------------------- the command's work
@dataclass
class CalibrationPlan:
    """A validated calibration: the sweep plan, the source record and the loop it is for."""

    sweep: SweepPlan
    source: dict
    applies_to: dict

    @property
    def runs(self) -> int:
        return len(self.sweep.runs)


def _scenario_name(path: Path, given) -> str:
    """A shipped scenario by its name (``paper/hover_adaptive``), any other by the path as given."""
    from .paths import scenario_dir

    try:
        rel = path.resolve().relative_to(scenario_dir().resolve())
    except ValueError:
        return str(given)
    return rel.with_suffix("").as_posix()


def command_text(scenario: str, overrides=()) -> str:
    """The ``pyco calibrate`` command line that makes a calibration (``--out`` aside)."""
    parts = ["pyco", "calibrate", scenario]
    for ov in overrides:
        parts += ["--set", ov]
    return " ".join(shlex.quote(p) for p in parts)


def plan_calibration(scenario, overrides=()) -> CalibrationPlan:
    """Read a scenario, validate its hover sweep and the loop it calibrates; nothing runs.

    The ``[sweep]`` needs ``fit = {x = "converged_gain", y = "converged_height"}`` and must not vary a
    setting of :data:`LOOP_KEYS` (one calibration is for one loop).
    """
    from . import scenario as sc
    from ._version import __version__
    from .paths import scenario_path
    from .scenario.load import effective_loop
    from .sweep import plan_sweep

    path = scenario_path(scenario)
    overrides = [str(o) for o in overrides]
    plan = plan_sweep(path, overrides)
    fit = plan.options.get("fit")
    if fit != FIT:
        raise ScenarioError(
            f'{path}: [sweep] fit: got {fit!r}, expected {{x = "converged_gain", '
            f'y = "converged_height"}} (a hover sweep whose converged gain and height are fitted)'
        )
    settings: dict | None = None
    varied: list[str] = []
    for spec in plan.runs:
        point = sc.from_dict(plan.raw, spec.overrides, path=path)
        ls = loop_settings(point, **effective_loop(point))
        if settings is None:
            settings = ls
        else:
            varied += [k for k in LOOP_KEYS if not _same(settings[k], ls[k]) and k not in varied]
    if varied:
        raise ScenarioError(
            f"{path}: [sweep]: varies {', '.join(varied)}; a calibration is for one loop, "
            f"expected a sweep over heights and disturbances only"
        )
    if settings is None or settings["adaptive.cov_ref"] is None:
        raise ScenarioError(f"{path}: [adaptive]: missing, expected an adaptive hover (the gain on the edge)")
    from .safeio import read_bytes
    from .scenario.load import MAX_FILE_BYTES as MAX_SCENARIO_BYTES

    text = read_bytes(path, limit=MAX_SCENARIO_BYTES, what="scenario file")  # read once already: bounded again
    name = _scenario_name(path, scenario)
    source = {
        "scenario": name,
        "sha256": hashlib.sha256(text).hexdigest(),
        "overrides": overrides,
        "pyco_version": __version__,
        "command": command_text(name, overrides),
    }
    return CalibrationPlan(sweep=plan, source=source, applies_to=settings)


def calibrate(
    plan: CalibrationPlan,
    out_dir,
    *,
    jobs=None,
    progress=None,
    warn=None,
    retry_failed: bool = False,
    overwrite: bool = False,
) -> Calibration:
    """Run (or resume) a calibration's sweep in ``out_dir``, fit it, write ``out_dir/calibration.json``.

    Parameters
    ----------
    plan : CalibrationPlan
        From :func:`plan_calibration`.
    out_dir : path
        The sweep's folder (resumed if it holds an earlier run of the same grid).
    jobs, progress, warn, retry_failed, overwrite
        As for :func:`pyco.sweep.run_sweep`.

    Returns
    -------
    Calibration
        With ``path`` the file written.  Failed and non-converged runs are in ``excluded``.
    """
    from .sweep import run_sweep

    res = run_sweep(
        plan.sweep.path,
        out_dir,
        plan=plan.sweep,
        jobs=jobs,
        progress=progress,
        warn=warn,
        retry_failed=retry_failed,
        overwrite=overwrite,
    )
    f = fit_converged(res["rows"], plan.sweep.keys)
    path = Path(out_dir) / FILE_NAME
    cal = Calibration(
        a=f["a"],
        b=f["b"],
        n=f["n"],
        mae=f["mae"],
        median_ae=f["median_ae"],
        max_ae=f["max_ae"],
        source=plan.source,
        applies_to=plan.applies_to,
        points=f["points"],
        excluded=f["excluded"],
        runs=len(res["rows"]),
        path=path,
    )
    cal.write(path)
    return cal
