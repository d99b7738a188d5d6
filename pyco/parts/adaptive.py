"""``[adaptive]``: the adaptive gain driving the monitored loop's ``gain`` input."""

from __future__ import annotations

from ..components.adaptive import AdaptiveGain
from ..components.options import Adaptive
from ..panels import Line, Panel
from .board import Board
from .declare import PartSpec


def wire(b: Board) -> None:
    ad = b.scn.adaptive
    gain0 = b.scn.controller.gain if b.axis == "z" else b.scn.horizontal.gain
    # the loop's set point, for the feed-forward (a supervisor, if any, connects its own)
    theta_ref = b.scn.controller.theta_ref if b.axis == "z" else 0.0
    gain = AdaptiveGain(
        "adaptive",
        b.period,
        gain0=gain0,
        p=ad.p,
        i=ad.i,
        cov_ref=ad.cov_ref,
        error_clip=ad.error_clip,
        error_max=ad.error_max,
        error_min=ad.error_min,
        gain_min=ad.gain_min,
        used_gain_min=ad.used_gain_min,
        gain_max=ad.gain_max,
        feedforward=ad.feedforward,
        theta_ref=theta_ref,
    )
    if b.loop_command.endswith("vz_cmd"):  # a velocity loop: K in m, cov(v_z', theta) in m/s2
        gain.units = {"gain": "m", "gain_state": "m", "cov_error": "m/s2"}
        gain.input_units = {**gain.input_units, "cov": "m/s2", "cov_ref": "m/s2", "i": "s2/m"}
    b.add(gain)
    b.connect("adaptive.cov", "cov.cov")
    b.connect(f"{b.loop}.gain", "adaptive.gain")
    b.main.update(
        {"gain_state": "adaptive.gain_state", "cov_error": "adaptive.cov_error", "cov_ref": "adaptive.cov_ref"}
    )
    b.settings.update(
        {
            "cov_ref": ad.cov_ref,
            "p": ad.p,
            "i": ad.i,
            "gain_min": ad.gain_min,
            "gain_max": ad.gain_max,
            "feedforward": ad.feedforward,
        }
    )
    # the safeguards, when set (unset: the paper's law, and the settings of older runs unchanged)
    for k in ("error_min", "used_gain_min"):
        if getattr(ad, k) is not None:
            b.settings[k] = getattr(ad, k)


def _k(r) -> str:
    from .horizontal import horizontal_loop

    return "K_x" if horizontal_loop(r) else "K"


#: added to the covariance's and the controller's panels: the set point cov*, the gain state K'
PANELS = (
    Panel("cov", "", (Line("cov_ref", "set point cov*", {"color": "0.4", "lw": 0.8, "ls": ":"}),)),
    Panel("gain", "", (Line("gain_state", lambda r: f"gain state {_k(r)}'", {"lw": 0.8, "ls": "--"}),)),
)


def _gain_bounds(result) -> list[str]:
    """The gain beyond the adaptive gain's bounds gain_max, gain_min (the run's settings)."""
    lo, hi = result.settings.get("gain_min"), result.settings.get("gain_max")
    if "gain" not in result.main or (hi is None and lo is None):
        return []
    blocks = [(float(c.min()), float(c.max())) for c in result.chunks("gain")]
    gmin, gmax = min(b[0] for b in blocks), max(b[1] for b in blocks)
    out = []
    if hi is not None and gmax > hi * (1 + 1e-12):
        out.append(f"the gain exceeded gain_max = {hi:g} (max {gmax:.4g})")
    if lo is not None and lo > 0 and gmin < lo * (1 - 1e-12):
        out.append(f"the gain fell below gain_min = {lo:g} (min {gmin:.4g})")
    return out


PART = PartSpec(
    name="adaptive",
    table=Adaptive,
    order=50,
    wire=wire,
    needs=("covariance",),
    fmu_component="adaptive",
    warnings=(_gain_bounds,),
    panels=PANELS,
)
