"""``[estimators]``: the thrust-based and the gain-based height estimates.

The gain-based height ``z = a K + b`` is wired only when the scenario says where
``a, b`` come from: a calibration file of ``pyco calibrate`` (``calibration``),
checked here against the scenario's own loop, or numbers typed in by hand
(``gain_a``, ``gain_b``).  What was used is recorded in the run's settings
(``calibration``, ``gain_a``, ``gain_b``); a calibration made for another loop
is a warning of the run, and the plot then leaves the estimate out.
"""

from __future__ import annotations

import numpy as np

from ..components.estimators import GainHeightEstimator, ThrustHeightEstimator
from ..components.options import Estimators
from ..errors import ScenarioError
from ..events import CONVERGED, PHASE
from ..panels import Line, Panel
from .board import Board
from .declare import VALID, FmuSlot, PartSpec, Summary, SummaryField, never_valid


def wire(b: Board) -> None:
    es = b.scn.estimators
    T = b.period
    if es.thrust and b.command != "controller.thrust":
        raise ScenarioError(
            f"{b.where('estimators', 'thrust')}: got true, expected false: the thrust-based "
            f"estimate needs a thrust-controlled plant ({b.plant.path.name} takes vz_cmd)"
        )
    if es.thrust:
        b.add(ThrustHeightEstimator("thrust_estimator", T, mass=b.mass, g=b.g, theta_ref=b.scn.controller.theta_ref))
        b.connect("thrust_estimator.thrust", "controller.thrust")
        if b.scn.has("supervisor"):
            b.connect("thrust_estimator.theta_ref", "supervisor.theta_ref")
        b.main.update({"z_hat_thrust": "thrust_estimator.z_hat", "z_hat_thrust_valid": "thrust_estimator.valid"})
    _wire_gain(b)


def _wire_gain(b: Board) -> None:
    from ..calibration import loop_settings, read_calibration

    es = b.scn.estimators
    if es.calibration is None and es.gain_a is None:
        return
    if not b.scn.has("adaptive"):
        key = "calibration" if es.calibration is not None else "gain_a"
        raise ScenarioError(
            f"{b.where('estimators', key)}: the gain-based height reads the adaptive gain, expected an [adaptive] table"
        )
    if es.calibration is not None:
        cal = read_calibration(es.calibration)  # checked when the scenario was read
        sup = b.scn.supervisor
        landing_cov_ref = sup.landing_cov_ref if sup is not None and sup.landing else None
        settings = loop_settings(b.scn, plant=b.settings["plant"], period=b.period, mass=b.mass)
        b.settings["calibration"] = cal.used(settings, landing_cov_ref=landing_cov_ref)
        a, c = cal.a, cal.b
    else:
        a, c = es.gain_a, es.gain_b
    b.add(GainHeightEstimator("gain_estimator", b.period, a=a, b=c))
    b.connect("gain_estimator.gain", "adaptive.gain")
    b.main["z_hat_gain"] = "gain_estimator.z_hat"
    b.settings.update({"gain_a": a, "gain_b": c})


def gain_height_legend(p) -> str | None:
    """The legend of the gain-based height, or None when it must not be drawn.

    With a calibration file: its name and fit, if it applies to the run's loop (else None).  With
    ``a, b`` given by hand: the numbers, marked uncalibrated.  Otherwise (an unknown origin): None.
    """
    cal = p.get("calibration")
    if isinstance(cal, dict):
        if not cal.get("applies"):
            return None
        return f"from the gain, calibration {cal.get('label') or cal.get('name')}"
    a, b = p.get("gain_a"), p.get("gain_b")
    if a is None or b is None:
        return None
    return f"from the gain: z = {a:g} K {'+' if b >= 0 else '-'} {abs(b):g} m (uncalibrated: a, b given)"


def gain_height_valid_from(result) -> float | None:
    """When the gain-based height becomes valid: the hover's convergence (the gain on the edge of
    oscillation), or the start of the landing; None if the run never got there."""
    times = [e[0] for e in result.events if e[2] == CONVERGED]
    times += [e[0] for e in result.events if e[2] == PHASE and e[3].get("phase") in ("landing", "final_landing")]
    return min(times) if times else None


def _gain_height_valid(r) -> np.ndarray:
    since = gain_height_valid_from(r)
    return r.time >= since if since is not None else np.zeros(len(r), bool)


def _gain_height_label(r) -> str:
    since = gain_height_valid_from(r)
    when = f"drawn from t = {since:.2f} s, the convergence" if since is not None else "not valid: never converged"
    return f"{gain_height_legend(r.settings)} ({when})"


def _gain_height_adapting(r) -> np.ndarray:
    """Before the gain-based height is valid (and the last valid sample, so the two lines join)."""
    valid = _gain_height_valid(r)
    first = np.argmax(valid) if valid.any() else len(valid)
    return np.arange(len(valid)) <= first


def _gain_estimate(result, s: dict) -> dict:
    """The height read from the gain where it becomes valid and at the end, beside the true height."""
    if "z_hat_gain" not in result.main or gain_height_legend(result.settings) is None or not len(result):
        return {}
    out: dict = {}
    since = gain_height_valid_from(result)
    if since is not None:
        k = min(int(np.searchsorted(result.time, since - 1e-12)), len(result) - 1)
        z_hat, z = float(result["z_hat_gain"][k]), float(result["z"][k])
        out.update({"height_estimate": z_hat, "height_estimate_true": z, "height_estimate_error": z_hat - z})
    out.update({"final_height_estimate": result.last("z_hat_gain"), "final_height_estimate_true": result.last("z")})
    return out


def _estimate_lines(s: dict) -> list[str]:
    lines = []
    if "height_estimate" in s:
        lines.append(
            f"height from the gain where it became valid: {s['height_estimate']:.3f} m "
            f"(true {s['height_estimate_true']:.3f} m, error {s['height_estimate_error']:+.3f} m)"
        )
    if "final_height_estimate" in s:
        lines.append(
            f"height from the gain at the end: {s['final_height_estimate']:.3f} m "
            f"(true {s['final_height_estimate_true']:.3f} m)"
        )
    return lines


def _thrust_height_valid(r) -> np.ndarray:
    return r["z_hat_thrust_valid"] > 0.5


#: added to the plant's height panel: the two estimates, where they are valid
PANELS = (
    Panel(
        "height",
        "",
        (
            Line(
                "z_hat_gain",
                _gain_height_label,
                {"color": "tab:orange", "lw": 0.8, "ls": "--", "marker": "o", "ms": 3, "markevery": [-1]},
                valid=_gain_height_valid,
                when=lambda r: gain_height_legend(r.settings) is not None,
            ),
            Line(
                "z_hat_gain",
                "while the gain adapts, the same a K + b (not yet on the edge of oscillation)",
                {"color": "tab:orange", "lw": 0.6, "ls": "--", "alpha": 0.45},
                valid=_gain_height_adapting,
                when=lambda r: gain_height_legend(r.settings) is not None,
            ),
            Line(
                "z_hat_thrust",
                "from the thrust: u_z / c^4 (where valid)",
                {"color": "tab:blue", "lw": 0.8, "ls": ":"},
                valid=_thrust_height_valid,
                when=lambda r: "z_hat_thrust_valid" in r and bool(np.any(_thrust_height_valid(r))),
            ),
        ),
    ),
)


def _calibration_warning(result) -> list[str]:
    """A calibration made for another loop (:meth:`pyco.calibration.Calibration.used`)."""
    cal = result.settings.get("calibration")
    return [cal["warning"]] if isinstance(cal, dict) and cal.get("warning") else []


PART = PartSpec(
    name="estimators",
    table=Estimators,
    order=80,
    wire=wire,
    warnings=(
        never_valid("z_hat_thrust_valid", "the thrust-based height estimate never became valid"),
        _calibration_warning,
    ),
    summary=(
        Summary(
            _gain_estimate,
            (
                SummaryField("height_estimate", "height read from the gain where it became valid", unit_of="z"),
                SummaryField("height_estimate_true", "true height at that instant", unit_of="z", column=False),
                SummaryField("height_estimate_error", "height from the gain minus the true height", unit_of="z"),
                SummaryField("final_height_estimate", "height from the gain at the end", unit_of="z", column=False),
                SummaryField("final_height_estimate_true", "true height at the end", unit_of="z", column=False),
            ),
            rank=75,
            lines=_estimate_lines,
        ),
    ),
    codes=(VALID,),
    panels=PANELS,
    fmu_slots=(FmuSlot("thrust_estimator", prefix="thrust_"), FmuSlot("gain_estimator", prefix="gain_")),
)
