"""``[covariance]``: the covariance monitor of the loop named by ``axis``."""

from __future__ import annotations

import numpy as np

from ..components.covariance import CovarianceMonitor
from ..components.options import Covariance
from ..panels import Line, Panel
from .board import Board
from .declare import FinalValue, PartSpec


def wire(b: Board) -> None:
    cv = b.scn.covariance
    T = b.period
    mon = CovarianceMonitor("cov", T, window=cv.window, method=cv.method, lag=cv.lag, pairing_offset=cv.pairing_offset)
    if b.loop_command.endswith("vz_cmd") and cv.method != "theta_past":
        mon.units = {**mon.units, "cov": "m/s2"}  # cov(v_z', theta): (m/s) (1/s)
    b.add(mon)
    b.connect("cov.theta", b.loop_measurement, b.delay)
    if cv.method != "theta_past":
        # past thrusts only (one period late): breaks thrust -> cov -> gain -> thrust
        b.connect("cov.thrust", b.loop_command, T)
        b.connect("cov.thrust_stamp", f"{b.loop}.stamp", T)
    if cv.method == "aligned":
        b.connect("cov.theta_stamp", b.stamp, b.delay)
    b.main["cov"] = "cov.cov"
    b.settings.update({"window": cv.window, "cov_method": cv.method})


def _cov_label(r) -> str:
    from .horizontal import horizontal_loop

    if "vz_cmd" in r:
        return "cov(v_z', theta_z)"
    return "cov(u_x', theta_x)" if horizontal_loop(r) else "cov(u_z', theta_z)"


#: the covariance (the adaptive gain adds its set point, the detector its threshold)
PANELS = (
    Panel(
        "cov",
        "covariance",
        (Line("cov", _cov_label, {"lw": 1.0}),),
        order=70,
        when=lambda r: not np.all(np.isnan(r["cov"])) if "cov" in r else False,
    ),
)


PART = PartSpec(
    name="covariance",
    table=Covariance,
    order=40,
    wire=wire,
    fmu_component="cov",
    finals=(FinalValue("cov", "final_cov", "covariance at the end", rank=40, column=True, printed=True),),
    panels=PANELS,
)
